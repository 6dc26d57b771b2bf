//! The CSV time series, rewritten atomically each time it is saved so a stopped run keeps
//! every row written so far.

use std::io;
use std::path::Path;

use crate::output::atomic::write_atomic;
use crate::output::diagnostics::Sample;

/// Column names of the time series, SI units.
pub const HEADER: &str = "t_s,tn,front_m,column_height_m,e_kin_J_per_m,e_pot_J_per_m,e_el_J_per_m,max_speed_m_per_s,rho_min,rho_max";

/// The columns without the surge front's two, for flows where a front means nothing.
pub const HEADER_NO_FRONT: &str =
    "t_s,tn,e_kin_J_per_m,e_pot_J_per_m,e_el_J_per_m,max_speed_m_per_s,rho_min,rho_max";

/// Writes all rows to `path`; `front` keeps the surge front and column height columns.
pub fn write_series(path: &Path, rows: &[Sample], front: bool) -> io::Result<()> {
    write_atomic(path, |w| {
        writeln!(w, "{}", if front { HEADER } else { HEADER_NO_FRONT })?;
        for r in rows {
            write!(w, "{:.8},{:.6},", r.t, r.tn)?;
            if front {
                write!(w, "{:.6},{:.6},", r.front, r.column_height)?;
            }
            writeln!(
                w,
                "{:.8e},{:.8e},{:.8e},{:.6},{:.4},{:.4}",
                r.e_kin, r.e_pot, r.e_elastic, r.max_speed, r.rho_min, r.rho_max
            )?;
        }
        Ok(())
    })
}
