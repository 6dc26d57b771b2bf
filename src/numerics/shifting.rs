//! The δ+-SPH particle shift (Sun et al. 2017) in the form of Lind et al. (2012):
//! δr_a = −C h² Σ_b V_b (1 + R (W_ab/W(l0))^n) ∇_a W_ab, limited in length. The sum is the
//! gradient of the particle concentration; moving against it evens the spacing, and the
//! anti-clumping term (R, n) repels pairs closer than l0 harder (Monaghan's tensile correction).

use bevy_ecs::prelude::*;
use glam::DVec2;

use crate::scene::ShiftOptions;

/// The shift law of a scene, resolved to SI units once.
#[derive(Resource, Clone, Copy, Debug, PartialEq)]
pub struct ShiftLaw {
    /// `Some(C)`: a constant coefficient; `None`: Sun's C = 4 u_max Δt / h.
    pub coefficient: Option<f64>,
    /// R of the anti-clumping term.
    pub r: f64,
    /// Exponent n of the anti-clumping term.
    pub n: i32,
    /// W(l0), 1/m²: the kernel at the initial spacing.
    pub w_l0: f64,
    /// Smoothing length h, m.
    pub h: f64,
    /// Largest shift per step, m.
    pub max_shift: f64,
    /// Whether the velocity is corrected to the shifted position, u += (∇u)·δr.
    pub velocity_correction: bool,
}

impl ShiftLaw {
    /// The law of `o` for smoothing length `h` and kernel value `w_l0` = W(l0).
    pub fn new(o: &ShiftOptions, h: f64, w_l0: f64) -> Self {
        ShiftLaw {
            coefficient: o.coefficient,
            r: o.r,
            n: o.n as i32,
            w_l0,
            h,
            max_shift: o.max_shift * h,
            velocity_correction: o.velocity_correction,
        }
    }

    /// The weight 1 + R (W_ab/W(l0))^n of one pair's ∇W.
    #[inline(always)]
    pub fn pair_weight(&self, w: f64) -> f64 {
        1.0 + self.r * powi_inline(w / self.w_l0, self.n.unsigned_abs())
    }

    /// C h², m²: the factor of the concentration gradient. Sun's CFL·Ma·(2h)² is
    /// (u_max Δt / h)·4h², so the shift scales with how far the fastest particle moves.
    pub fn factor(&self, u_max: f64, dt: f64) -> f64 {
        match self.coefficient {
            Some(c) => c * self.h * self.h,
            None => 4.0 * u_max * dt * self.h,
        }
    }

    /// The shift of a particle whose weighted gradient sum is `sum`, with its normal component
    /// removed when `normal` is given, and its length limited to [`ShiftLaw::max_shift`].
    pub fn shift(&self, sum: DVec2, factor: f64, normal: Option<DVec2>) -> DVec2 {
        let mut dr = -factor * sum;
        if let Some(n) = normal {
            dr = tangential(dr, n);
        }
        limit(dr, self.max_shift)
    }
}

/// x^n by repeated squaring, inline: the operations of the runtime's `powi` for a power known
/// only at run time (`__powidf2`), so the same bits for n ≥ 0 without the library call (a
/// branch that multiplied n = 4 inline was folded back into that call by the compiler).
#[inline(always)]
pub fn powi_inline(mut x: f64, mut n: u32) -> f64 {
    let mut r = 1.0;
    loop {
        if n & 1 == 1 {
            r *= x;
        }
        n /= 2;
        if n == 0 {
            return r;
        }
        x *= x;
    }
}

/// `v` without its component along the unit vector `n`: (I − n⊗n) v.
#[inline]
pub fn tangential(v: DVec2, n: DVec2) -> DVec2 {
    v - n * n.dot(v)
}

/// `v` scaled down to length `max` if longer.
#[inline]
pub fn limit(v: DVec2, max: f64) -> DVec2 {
    let l = v.length();
    if l > max { v * (max / l) } else { v }
}

/// (∇u)·δr, `grad[i]` the gradient of velocity component i: the first-order change of the
/// velocity field over the shift.
#[inline]
pub fn velocity_change(grad: [DVec2; 2], dr: DVec2) -> DVec2 {
    DVec2::new(grad[0].dot(dr), grad[1].dot(dr))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> ShiftLaw {
        ShiftLaw {
            coefficient: Some(0.5),
            r: 0.2,
            n: 4,
            w_l0: 2.0,
            h: 0.1,
            max_shift: 0.005,
            velocity_correction: false,
        }
    }

    #[test]
    fn the_shift_goes_down_the_concentration_gradient_and_is_limited() {
        let l = law();
        let f = l.factor(0.0, 0.0);
        assert!((f - 0.005).abs() < 1e-15);
        let dr = l.shift(DVec2::new(0.2, 0.0), f, None);
        assert!((dr - DVec2::new(-0.001, 0.0)).length() < 1e-15);
        let big = l.shift(DVec2::new(100.0, 0.0), f, None);
        assert!((big.length() - 0.005).abs() < 1e-15);
    }

    #[test]
    fn the_inline_power_has_the_bits_of_powi() {
        // A power the compiler cannot see, as the scene's n is.
        let ns: Vec<u32> = std::hint::black_box((0..=16).collect());
        for &n in &ns {
            for x in [0.0, 0.37, 0.5, 0.9999, 1.0, 1.3, 7.25e-3] {
                assert_eq!(
                    powi_inline(x, n).to_bits(),
                    x.powi(n as i32).to_bits(),
                    "{x}^{n}"
                );
            }
        }
    }

    #[test]
    fn the_normal_component_is_removed() {
        let l = law();
        let dr = l.shift(DVec2::new(0.1, 0.3), 0.01, Some(DVec2::Y));
        assert_eq!(dr.y, 0.0);
        assert!(dr.x < 0.0);
    }

    #[test]
    fn pairs_closer_than_l0_weigh_more() {
        let l = law();
        assert_eq!(l.pair_weight(2.0), 1.2);
        assert!(l.pair_weight(3.0) > 1.2 && l.pair_weight(1.0) < 1.2);
    }

    #[test]
    fn sun_scaling_follows_the_fastest_particle() {
        let mut l = law();
        l.coefficient = None;
        assert!((l.factor(2.0, 1e-3) - 4.0 * 2.0 * 1e-3 * 0.1).abs() < 1e-18);
    }
}
