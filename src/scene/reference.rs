//! Experimental reference curves (Martin & Moyce 1952), read from the CSV files in `data/`.

use std::path::Path;

/// Reads a two-column CSV: `#` lines are comments, the first other line is the header.
pub fn read_xy(path: &Path) -> Result<Vec<(f64, f64)>, String> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| format!("{}: cannot read: {e}", path.display()))?;
    let mut out = Vec::new();
    let mut header_seen = false;
    for (n, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        if !header_seen {
            header_seen = true;
            continue;
        }
        let mut cols = line.split(',').map(str::trim);
        let parse = |c: Option<&str>| c.and_then(|c| c.parse::<f64>().ok());
        match (parse(cols.next()), parse(cols.next())) {
            (Some(x), Some(y)) => out.push((x, y)),
            _ => {
                return Err(format!(
                    "{}:{}: expected two numbers, got `{line}`",
                    path.display(),
                    n + 1
                ));
            }
        }
    }
    if out.is_empty() {
        return Err(format!("{}: no data rows", path.display()));
    }
    Ok(out)
}

/// RMS of `sim(T) − Z` over the reference points inside the simulated time range, with the
/// simulation linearly interpolated; `None` when no point overlaps.
pub fn rms_against(sim: &[(f64, f64)], reference: &[(f64, f64)], shift: f64) -> Option<f64> {
    let mut sum = 0.0;
    let mut n = 0;
    for &(t, z) in reference {
        if let Some(v) = interpolate(sim, t - shift) {
            sum += (v - z).powi(2);
            n += 1;
        }
    }
    (n > 0).then(|| (sum / n as f64).sqrt())
}

/// Linear interpolation in a curve sorted by x; `None` outside it.
pub fn interpolate(curve: &[(f64, f64)], x: f64) -> Option<f64> {
    let i = curve.partition_point(|p| p.0 < x);
    if i == 0 {
        return (curve.first()?.0 == x).then(|| curve[0].1);
    }
    if i >= curve.len() {
        return None;
    }
    let (a, b) = (curve[i - 1], curve[i]);
    Some(a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn interpolation_and_rms() {
        let c = [(0.0, 0.0), (1.0, 2.0), (2.0, 2.0)];
        assert_eq!(interpolate(&c, 0.5), Some(1.0));
        assert_eq!(interpolate(&c, 0.0), Some(0.0));
        assert_eq!(interpolate(&c, 2.5), None);
        assert_eq!(rms_against(&c, &[(1.0, 2.0), (1.5, 2.0)], 0.0), Some(0.0));
        assert!((rms_against(&c, &[(0.5, 0.0)], 0.0).unwrap() - 1.0).abs() < 1e-12);
    }

    #[test]
    fn reads_the_shipped_data() {
        let p = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("data/martin_moyce_1952_n2_1_a2.25in_front.csv");
        let d = read_xy(&p).unwrap();
        assert_eq!(d.len(), 20);
        assert_eq!(d[0], (0.43, 1.11));
    }
}
