//! VTK XML output: one `.vtu` per snapshot (binary by default, ASCII on request) and a `.pvd`
//! collection tying them into an animation, so ParaView (or meshio) can open a run directly.

use std::io::{self, Write};
use std::path::Path;

use super::Snapshot;
use super::atomic::write_atomic;
use super::vtk_binary::write_binary_to;

/// VTK cell type of a single point.
pub(super) const VTK_VERTEX: u8 = 1;

/// How `.vtu` snapshots are encoded (defined with the scene, which names it).
pub use crate::scene::VtkFormat;

/// Writes `snap` as a VTK UnstructuredGrid with one vertex cell per particle, atomically.
pub fn write_vtu(path: &Path, snap: &Snapshot, format: VtkFormat) -> io::Result<()> {
    check_lengths(snap)?;
    match format {
        VtkFormat::Binary => write_atomic(path, |w| write_binary_to(w, snap)),
        VtkFormat::Ascii => write_atomic(path, |w| write_vtu_to(w, snap)),
    }
}

/// Every per-particle array must have one entry per particle, or the file would be corrupt.
fn check_lengths(snap: &Snapshot) -> io::Result<()> {
    let n = snap.len();
    let lens = [
        ("velocity", snap.velocity.len()),
        ("density", snap.density.len()),
        ("pressure", snap.pressure.len()),
        ("kind", snap.kind.len()),
        ("free_surface", snap.free_surface.len()),
    ];
    match lens.iter().find(|(_, len)| *len != n) {
        Some((name, len)) => Err(io::Error::new(
            io::ErrorKind::InvalidInput,
            format!("snapshot has {n} positions but {len} {name} values"),
        )),
        None => Ok(()),
    }
}

/// The file up to the opening `<Piece>`, `compressor` naming the VTK compressor if any.
pub(super) fn write_head(
    w: &mut dyn Write,
    snap: &Snapshot,
    compressor: Option<&str>,
) -> io::Result<()> {
    let n = snap.len();
    let compressor = compressor.map_or(String::new(), |c| format!(r#" compressor="{c}""#));
    writeln!(w, r#"<?xml version="1.0"?>"#)?;
    writeln!(
        w,
        r#"<VTKFile type="UnstructuredGrid" version="1.0" byte_order="LittleEndian" header_type="UInt64"{compressor}>"#
    )?;
    writeln!(w, "  <UnstructuredGrid>")?;
    // The time is kept as field data so a single file still says when it was taken; as text, so
    // it stays exact (Float64) in binary files too.
    writeln!(w, "    <FieldData>")?;
    writeln!(
        w,
        r#"      <DataArray type="Float64" Name="TimeValue" NumberOfTuples="1" format="ascii">{}</DataArray>"#,
        snap.time
    )?;
    writeln!(w, "    </FieldData>")?;
    writeln!(w, r#"    <Piece NumberOfPoints="{n}" NumberOfCells="{n}">"#)
}

/// The file after the point data.
pub(super) fn write_tail(w: &mut dyn Write) -> io::Result<()> {
    writeln!(w, "    </Piece>")?;
    writeln!(w, "  </UnstructuredGrid>")?;
    writeln!(w, "</VTKFile>")
}

/// The ASCII body of [`write_vtu`]; `{}` on f64 prints the shortest string that round-trips.
fn write_vtu_to(w: &mut dyn Write, snap: &Snapshot) -> io::Result<()> {
    let n = snap.len();
    write_head(w, snap, None)?;
    writeln!(w, "      <Points>")?;
    open_array(w, "Float64", "Points", 3)?;
    for p in &snap.position {
        writeln!(w, "{} {} 0", p.x, p.y)?;
    }
    close_array(w)?;
    writeln!(w, "      </Points>")?;

    // One VTK_VERTEX per particle: ParaView renders and filters cells, not bare points.
    writeln!(w, "      <Cells>")?;
    open_array(w, "Int64", "connectivity", 1)?;
    write_lines(w, 0..n)?;
    close_array(w)?;
    open_array(w, "Int64", "offsets", 1)?;
    write_lines(w, 1..=n)?;
    close_array(w)?;
    open_array(w, "UInt8", "types", 1)?;
    write_lines(w, std::iter::repeat_n(VTK_VERTEX, n))?;
    close_array(w)?;
    writeln!(w, "      </Cells>")?;

    writeln!(
        w,
        r#"      <PointData Scalars="pressure" Vectors="velocity">"#
    )?;
    open_array(w, "Float64", "velocity", 3)?;
    for v in &snap.velocity {
        writeln!(w, "{} {} 0", v.x, v.y)?;
    }
    close_array(w)?;
    open_array(w, "Float64", "density", 1)?;
    write_lines(w, &snap.density)?;
    close_array(w)?;
    open_array(w, "Float64", "pressure", 1)?;
    write_lines(w, &snap.pressure)?;
    close_array(w)?;
    open_array(w, "Int32", "kind", 1)?;
    write_lines(w, snap.kind.iter().map(|k| k.code()))?;
    close_array(w)?;
    open_array(w, "Int32", "free_surface", 1)?;
    write_lines(w, snap.free_surface.iter().map(|&f| u8::from(f)))?;
    close_array(w)?;
    writeln!(w, "      </PointData>")?;
    write_tail(w)
}

/// Opens an ASCII `DataArray` element.
fn open_array(w: &mut dyn Write, ty: &str, name: &str, components: usize) -> io::Result<()> {
    writeln!(
        w,
        r#"        <DataArray type="{ty}" Name="{name}" NumberOfComponents="{components}" format="ascii">"#
    )
}

/// Closes a `DataArray` element.
fn close_array(w: &mut dyn Write) -> io::Result<()> {
    writeln!(w, "        </DataArray>")
}

/// Writes one value per line.
fn write_lines<T: std::fmt::Display>(
    w: &mut dyn Write,
    values: impl IntoIterator<Item = T>,
) -> io::Result<()> {
    values.into_iter().try_for_each(|v| writeln!(w, "{v}"))
}

/// Writes a ParaView collection listing `(time, file)` pairs, files relative to the `.pvd`.
pub fn write_pvd(path: &Path, entries: &[(f64, String)]) -> io::Result<()> {
    write_atomic(path, |w| {
        writeln!(w, r#"<?xml version="1.0"?>"#)?;
        writeln!(
            w,
            r#"<VTKFile type="Collection" version="1.0" byte_order="LittleEndian">"#
        )?;
        writeln!(w, "  <Collection>")?;
        for (time, file) in entries {
            writeln!(
                w,
                r#"    <DataSet timestep="{time}" group="" part="0" file="{}"/>"#,
                xml_escape(file)
            )?;
        }
        writeln!(w, "  </Collection>")?;
        writeln!(w, "</VTKFile>")
    })
}

/// Escapes the characters that may not appear literally in an XML attribute.
fn xml_escape(s: &str) -> String {
    let mut out = String::with_capacity(s.len());
    for c in s.chars() {
        match c {
            '&' => out.push_str("&amp;"),
            '<' => out.push_str("&lt;"),
            '>' => out.push_str("&gt;"),
            '"' => out.push_str("&quot;"),
            '\'' => out.push_str("&apos;"),
            _ => out.push(c),
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::ecs::components::Kind;
    use glam::DVec2;

    fn sample() -> Snapshot {
        Snapshot {
            time: 0.125,
            tn: 0.5,
            position: vec![
                DVec2::new(0.1, 0.2),
                DVec2::new(1.0 / 3.0, 0.0),
                DVec2::ZERO,
            ],
            velocity: vec![DVec2::new(1.5, -2.0), DVec2::ZERO, DVec2::ZERO],
            density: vec![1000.0 + 1.0 / 3.0, 1001.25, 999.5],
            pressure: vec![12.5, 0.0, -3.0],
            mass: vec![0.1; 3],
            kind: vec![Kind::Fluid, Kind::Wall, Kind::Ghost],
            free_surface: vec![true, false, false],
        }
    }

    /// The text of the `DataArray` named `name`, split into numbers.
    fn array(xml: &str, name: &str) -> Vec<f64> {
        let start = xml.find(&format!(r#"Name="{name}""#)).expect(name);
        let body = &xml[start..];
        let body = &body[body.find('>').unwrap() + 1..body.find("</DataArray>").unwrap()];
        body.split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect()
    }

    #[test]
    fn vtu_structure_matches_snapshot() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("s.vtu");
        let snap = sample();
        write_vtu(&path, &snap, VtkFormat::Ascii).unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();

        assert!(xml.contains(r#"NumberOfPoints="3" NumberOfCells="3""#));
        assert_eq!(array(&xml, "Points").len(), 9);
        assert_eq!(array(&xml, "connectivity"), [0.0, 1.0, 2.0]);
        assert_eq!(array(&xml, "offsets"), [1.0, 2.0, 3.0]);
        assert_eq!(array(&xml, "types"), [1.0; 3]);
        assert_eq!(
            array(&xml, "velocity"),
            [1.5, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
        );
        assert_eq!(array(&xml, "density"), snap.density);
        assert_eq!(array(&xml, "pressure"), snap.pressure);
        assert_eq!(array(&xml, "kind"), [0.0, 1.0, 2.0]);
        assert_eq!(array(&xml, "free_surface"), [1.0, 0.0, 0.0]);
        // Full precision: 1/3 must come back bit for bit.
        assert_eq!(array(&xml, "Points")[3], 1.0 / 3.0);
        // No temporary left behind.
        assert_eq!(std::fs::read_dir(dir.path()).unwrap().count(), 1);
    }

    #[test]
    fn empty_snapshot_is_valid() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("e.vtu");
        write_vtu(&path, &Snapshot::default(), VtkFormat::Ascii).unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        assert!(xml.contains(r#"NumberOfPoints="0" NumberOfCells="0""#));
    }

    #[test]
    fn mismatched_lengths_are_rejected() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("bad.vtu");
        let mut snap = sample();
        snap.pressure.pop();
        let err = write_vtu(&path, &snap, VtkFormat::Binary).unwrap_err();
        assert_eq!(err.kind(), io::ErrorKind::InvalidInput);
        assert!(!path.exists());
    }

    #[test]
    fn pvd_lists_every_entry() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("run.pvd");
        let entries = vec![
            (0.0, "snap_0000.vtu".to_string()),
            (0.05, "snap_0001.vtu".to_string()),
            (0.1, "a&b.vtu".to_string()),
        ];
        write_pvd(&path, &entries).unwrap();
        let xml = std::fs::read_to_string(&path).unwrap();
        assert!(xml.contains(r#"type="Collection""#));
        assert_eq!(xml.matches("<DataSet ").count(), 3);
        assert!(xml.contains(r#"timestep="0.05" group="" part="0" file="snap_0001.vtu""#));
        assert!(xml.contains(r#"file="a&amp;b.vtu""#));
    }
}
