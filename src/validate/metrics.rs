//! Error measures between curves: against experimental points (raw and after the best time
//! shift) and between two simulated curves; the observed order of convergence.

/// Value of a curve sorted by x at `x`: linear in between, its first value before it starts
/// (a front or column is at rest before t = 0), `None` after it ends.
pub fn value_at(curve: &[(f64, f64)], x: f64) -> Option<f64> {
    let first = curve.first()?;
    if x <= first.0 {
        return Some(first.1);
    }
    let i = curve.partition_point(|p| p.0 < x);
    if i >= curve.len() {
        return None;
    }
    let (a, b) = (curve[i - 1], curve[i]);
    Some(a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0))
}

/// Slope of the least-squares line through `points`; `None` with fewer than two points or
/// no spread in x.
pub fn slope(points: &[(f64, f64)]) -> Option<f64> {
    let n = points.len() as f64;
    let (sx, sy) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x, b + y));
    let (mx, my) = (sx / n, sy / n);
    let (num, den) = points.iter().fold((0.0, 0.0), |(a, b), (x, y)| {
        (a + (x - mx) * (y - my), b + (x - mx) * (x - mx))
    });
    (points.len() >= 2 && den > 0.0).then(|| num / den)
}

/// RMS of sim(T − shift) − y over the reference points the simulation covers; with the count.
/// A positive shift delays the simulation (the experiment's gate takes time to lift).
pub fn rms_shifted(
    sim: &[(f64, f64)],
    reference: &[(f64, f64)],
    shift: f64,
) -> Option<(f64, usize)> {
    let mut sum = 0.0;
    let mut n = 0;
    for &(t, y) in reference {
        if let Some(v) = value_at(sim, t - shift) {
            sum += (v - y).powi(2);
            n += 1;
        }
    }
    (n > 0).then(|| ((sum / n as f64).sqrt(), n))
}

/// The shift in [−0.5, 1.5] minimising the RMS over the same reference points as the unshifted
/// comparison (so no shift can win by dropping points); returns (shift, RMS).
pub fn best_shift(sim: &[(f64, f64)], reference: &[(f64, f64)]) -> Option<(f64, f64)> {
    let (_, n0) = rms_shifted(sim, reference, 0.0)?;
    scan_shifts((-0.5, 1.5), 2000, |s| {
        rms_shifted(sim, reference, s).and_then(|(r, n)| (n == n0).then_some(r))
    })
}

/// The shift among `steps` + 1 evenly spaced in `range` at which `rms` is least (the first such
/// one); returns (shift, RMS). A fine brute-force scan: the RMS is cheap and need not be unimodal.
pub fn scan_shifts(
    (lo, hi): (f64, f64),
    steps: u32,
    rms: impl Fn(f64) -> Option<f64>,
) -> Option<(f64, f64)> {
    let mut best: Option<(f64, f64)> = None;
    for k in 0..=steps {
        let s = lo + (hi - lo) * k as f64 / steps as f64;
        if let Some(r) = rms(s)
            && best.is_none_or(|(_, b)| r < b)
        {
            best = Some((s, r));
        }
    }
    best
}

/// RMS difference of two curves on `n` evenly spaced x in [x0, x1] (where both are defined).
pub fn curve_rms(a: &[(f64, f64)], b: &[(f64, f64)], x0: f64, x1: f64, n: usize) -> Option<f64> {
    let mut sum = 0.0;
    let mut k = 0;
    for i in 0..n {
        let x = x0 + (x1 - x0) * i as f64 / (n - 1).max(1) as f64;
        if let (Some(u), Some(v)) = (value_at(a, x), value_at(b, x)) {
            sum += (u - v).powi(2);
            k += 1;
        }
    }
    (k > 0).then(|| (sum / k as f64).sqrt())
}

/// The first x at which a curve reaches `y` (linear in between), if it does.
pub fn first_reach(curve: &[(f64, f64)], y: f64) -> Option<f64> {
    curve.windows(2).find_map(|w| {
        let ((x0, y0), (x1, y1)) = (w[0], w[1]);
        (y0 < y && y1 >= y).then(|| x0 + (x1 - x0) * (y - y0) / (y1 - y0))
    })
}

/// Observed order from the differences of successive refinements by 2: log2(e_coarse / e_fine).
pub fn observed_order(e_coarse: f64, e_fine: f64) -> Option<f64> {
    (e_coarse > 0.0 && e_fine > 0.0).then(|| (e_coarse / e_fine).log2())
}

/// For each point (wall time, error) of `better`, the error of `other` at the same wall time
/// (log-log interpolation between its points; `None` outside their range) over `better`'s:
/// how many times lower the error is at equal cost.
pub fn error_ratio_at_equal_time(better: &[(f64, f64)], other: &[(f64, f64)]) -> Vec<Option<f64>> {
    let mut o: Vec<(f64, f64)> = other
        .iter()
        .filter(|p| p.0 > 0.0 && p.1 > 0.0)
        .map(|p| (p.0.ln(), p.1.ln()))
        .collect();
    o.sort_by(|a, b| a.0.total_cmp(&b.0));
    better
        .iter()
        .map(|&(t, e)| {
            let lt = t.ln();
            let (lo, hi) = (o.first()?.0, o.last()?.0);
            if !(lo..=hi).contains(&lt) || e <= 0.0 {
                return None;
            }
            value_at(&o, lt).map(|le| le.exp() / e)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_error_ratio_at_equal_time_interpolates_in_log_log_and_refuses_to_extrapolate() {
        // other: error 1e-1 at 1 s, 1e-3 at 100 s (slope −1 in log-log): 1e-2 at 10 s.
        let other = [(1.0, 1e-1), (100.0, 1e-3)];
        let r = error_ratio_at_equal_time(&[(10.0, 2.5e-3), (1000.0, 1e-4)], &other);
        assert!((r[0].unwrap() - 4.0).abs() < 1e-9, "{r:?}");
        assert_eq!(r[1], None);
    }

    #[test]
    fn a_delayed_copy_is_found_by_the_shift() {
        let truth = |t: f64| 1.0 + 0.5 * t * t;
        let sim: Vec<(f64, f64)> = (0..=300)
            .map(|i| (i as f64 * 0.01, truth(i as f64 * 0.01)))
            .collect();
        // The "experiment" lags the simulation by 0.2.
        let exp: Vec<(f64, f64)> = [0.5, 1.0, 1.5, 2.0, 2.5]
            .iter()
            .map(|&t| (t, truth(t - 0.2)))
            .collect();
        let (raw, n) = rms_shifted(&sim, &exp, 0.0).unwrap();
        assert_eq!(n, 5);
        assert!(raw > 0.1);
        let (s, r) = best_shift(&sim, &exp).unwrap();
        assert!((s - 0.2).abs() < 2e-3, "shift {s}");
        assert!(r < 1e-3, "rms {r}");
    }

    #[test]
    fn the_slope_of_a_noisy_line_and_of_too_few_points() {
        // Alternating ±0.1 about y = 3 − 2x: the residuals move the slope by about 0.01.
        let pts: Vec<(f64, f64)> = (0..10)
            .map(|i| {
                let x = i as f64 * 0.5;
                (x, 3.0 - 2.0 * x + if i % 2 == 0 { 0.1 } else { -0.1 })
            })
            .collect();
        let s = slope(&pts).unwrap();
        assert!((s + 2.0).abs() < 0.05, "{s}");
        assert_eq!(slope(&pts[..1]), None);
        assert_eq!(slope(&[(1.0, 0.0), (1.0, 2.0)]), None, "no spread in x");
    }

    #[test]
    fn curve_differences_and_order() {
        let a = [(0.0, 0.0), (1.0, 1.0)];
        let b = [(0.0, 0.1), (1.0, 1.1)];
        assert!((curve_rms(&a, &b, 0.0, 1.0, 11).unwrap() - 0.1).abs() < 1e-12);
        assert!((observed_order(0.4, 0.1).unwrap() - 2.0).abs() < 1e-12);
        assert_eq!(observed_order(0.0, 0.1), None);
        assert!((first_reach(&a, 0.25).unwrap() - 0.25).abs() < 1e-12);
        assert_eq!(first_reach(&a, 2.0), None);
        assert_eq!(value_at(&a, -1.0), Some(0.0));
        assert_eq!(value_at(&a, 2.0), None);
    }
}
