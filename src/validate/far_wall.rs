//! The far-wall pressure of the square dam break at its lowest gauge: after the surge has hit
//! the wall and its run-up has fallen back, the water against the wall is nearly hydrostatic
//! for a while; the mean over that plateau should converge with resolution, and the scatter
//! about a moving mean is the pressure noise a user sees on a gauge.

/// The gauge: 4 mm inside the far wall (x = 0.5 m) and 4 mm above the floor, as in
/// `scenes/dambreak.ron`.
pub const GAUGE: (f64, f64) = (0.496, 0.004);
/// The plateau window in T = t·√(g/a).
pub const PLATEAU: (f64, f64) = (4.6, 5.6);
/// Width of the moving mean the noise is measured about, in T.
pub const SMOOTHING: f64 = 0.2;
/// T at which the far-wall runs end.
pub const T_END: f64 = 5.8;

/// Plateau mean and noise of a gauge series (T, p/(ρ0 g a)).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Plateau {
    /// Mean over [`PLATEAU`].
    pub mean: f64,
    /// Standard deviation about the centred moving mean of width [`SMOOTHING`], over the window.
    pub noise: f64,
}

/// The plateau figures of `series` (sorted by T); `None` with fewer than 10 samples in the window.
pub fn plateau(series: &[(f64, f64)]) -> Option<Plateau> {
    let inside: Vec<usize> = (0..series.len())
        .filter(|&i| (PLATEAU.0..=PLATEAU.1).contains(&series[i].0))
        .collect();
    if inside.len() < 10 {
        return None;
    }
    let mean = inside.iter().map(|&i| series[i].1).sum::<f64>() / inside.len() as f64;
    let mut sq = 0.0;
    for &i in &inside {
        let t = series[i].0;
        let near: Vec<f64> = series
            .iter()
            .filter(|p| (p.0 - t).abs() <= 0.5 * SMOOTHING)
            .map(|p| p.1)
            .collect();
        let local = near.iter().sum::<f64>() / near.len() as f64;
        sq += (series[i].1 - local).powi(2);
    }
    Some(Plateau {
        mean,
        noise: (sq / inside.len() as f64).sqrt(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_smooth_plateau_has_its_mean_and_no_noise_and_alternating_noise_is_measured() {
        let smooth: Vec<(f64, f64)> = (0..700).map(|i| (i as f64 * 0.01, 0.8)).collect();
        let p = plateau(&smooth).unwrap();
        assert!((p.mean - 0.8).abs() < 1e-12 && p.noise < 1e-12);
        let noisy: Vec<(f64, f64)> = (0..700)
            .map(|i| (i as f64 * 0.01, 0.8 + if i % 2 == 0 { 0.1 } else { -0.1 }))
            .collect();
        let p = plateau(&noisy).unwrap();
        assert!((p.mean - 0.8).abs() < 0.01, "{p:?}");
        assert!((p.noise - 0.1).abs() < 0.01, "{p:?}");
        assert!(
            plateau(&smooth[..400]).is_none(),
            "the window is not reached"
        );
    }
}
