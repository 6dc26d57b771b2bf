//! Why the dam-break front converges slowly: its late speed against Ritter's frictionless tip,
//! and the successive-resolution difference after the best time shift.
//!
//! Ritter's solution of the shallow-water dam break puts depth δ at dx/dt = 2√(gH) − 3√(gδ), so
//! in Z = x/a, T = t·√(g/a) (square column, H = a) the tip runs at dZ/dT = 2 and a point of the
//! layer δ deep at 2 − 3√(δ/a). A front carried by the leading particle sits where the layer is
//! about one particle deep: if δ stays a fixed fraction of l0, its speed deficit falls as √l0.

use super::metrics::{curve_rms, first_reach, scan_shifts, slope};

/// The late window of the front's speed, in T: after the surge's acceleration, before the far
/// wall (Z = 5 in the validation tank).
pub const SPEED_WINDOW: (f64, f64) = (2.0, 2.5);

/// Ritter's tip speed in Z per unit T (2√(gH) over √(ga), H = a).
pub const RITTER_TIP_SPEED: f64 = 2.0;

/// Largest time shift tried between two runs' fronts, in T.
const MAX_SHIFT: f64 = 0.3;

/// Least-squares slope dZ/dT of `front` (T, Z) over the samples inside `window`; `None` with
/// fewer than three samples there.
pub fn front_speed(front: &[(f64, f64)], window: (f64, f64)) -> Option<f64> {
    let inside: Vec<(f64, f64)> = front
        .iter()
        .copied()
        .filter(|p| p.0 >= window.0 && p.0 <= window.1)
        .collect();
    slope(&inside).filter(|_| inside.len() >= 3)
}

/// The layer depth δ/a at which Ritter's solution moves at `speed` (dZ/dT): ((2 − speed)/3)²;
/// `None` for a front at or above the tip's speed.
pub fn ritter_depth(speed: f64) -> Option<f64> {
    let deficit = RITTER_TIP_SPEED - speed;
    (deficit > 0.0).then(|| (deficit / 3.0).powi(2))
}

/// The time shift s (in T, within ±0.3) that minimises the RMS of coarse(T − s) − fine(T) over T
/// from 0 to where `fine` reaches `z_max` (the unshifted difference's range); returns (s, RMS).
pub fn shifted_difference(
    coarse: &[(f64, f64)],
    fine: &[(f64, f64)],
    z_max: f64,
) -> Option<(f64, f64)> {
    let t1 = first_reach(fine, z_max)?;
    scan_shifts((-MAX_SHIFT, MAX_SHIFT), 600, |s| {
        let moved: Vec<(f64, f64)> = coarse.iter().map(|&(t, z)| (t + s, z)).collect();
        curve_rms(&moved, fine, 0.0, t1, 200)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A front that accelerates until T = 1.5 and then moves as Ritter's layer δ/a = d deep,
    /// Z = 1 + (2 − 3√d) T from there: only the speed inside the window gives d back.
    fn ritter_front(d: f64) -> Vec<(f64, f64)> {
        let late = RITTER_TIP_SPEED - 3.0 * d.sqrt();
        (0..=300)
            .map(|i| {
                let t = i as f64 * 0.01;
                let z = if t < 1.5 {
                    1.0 + late * (1.5 - (1.5 - t).powi(2) / 1.5) - 0.75 * late
                } else {
                    1.0 + late * t - 0.75 * late
                };
                (t, z)
            })
            .collect()
    }

    #[test]
    fn the_depth_of_a_ritter_front_is_recovered_from_its_speed() {
        for d in [0.0025, 0.01, 0.04] {
            let s = front_speed(&ritter_front(d), SPEED_WINDOW).unwrap();
            let got = ritter_depth(s).unwrap();
            assert!((got - d).abs() < 1e-9 * d, "{d}: {got}");
        }
        // At or above the tip's speed there is no depth.
        assert_eq!(ritter_depth(RITTER_TIP_SPEED), None);
        assert_eq!(front_speed(&[(2.1, 1.0), (2.2, 1.1)], SPEED_WINDOW), None);
    }

    #[test]
    fn the_shifted_difference_finds_a_delay_and_leaves_only_the_rest() {
        let curve = |delay: f64, offset: f64| -> Vec<(f64, f64)> {
            (0..=300)
                .map(|i| {
                    let t = i as f64 * 0.01;
                    (t, 1.0 + (t - delay).max(0.0).powi(2) + offset)
                })
                .collect()
        };
        let fine = curve(0.0, 0.0);
        let t1 = first_reach(&fine, 3.7).unwrap();
        // A coarse run that is the fine one 0.05 later: the shift finds the delay, nothing is left.
        let (s, r) = shifted_difference(&curve(0.05, 0.0), &fine, 3.7).unwrap();
        assert!((s + 0.05).abs() < 2e-3, "shift {s}");
        assert!(r < 2e-3, "rms {r}");
        // With a constant 0.01 on top, what is left is at most that offset, and well below the raw
        // difference.
        let coarse = curve(0.05, 0.01);
        let raw = curve_rms(&coarse, &fine, 0.0, t1, 200).unwrap();
        let (_, r) = shifted_difference(&coarse, &fine, 3.7).unwrap();
        assert!(r <= 0.0101 && raw > 5.0 * r, "rms {r}, raw {raw}");
    }
}
