//! The quintic spline of Morris, Fox & Zhu (1997), "Modeling low Reynolds number incompressible
//! flows using SPH", J. Comput. Phys. 136: support 3h, smoother than the cubic spline and less
//! prone to pairing. One type implementing the library's `Kernel` trait is all a new kernel
//! needs: the pair loops, the neighbour grid's cells and the particle mass all take it from here.

use sph_ecs::numerics::kernels::Kernel;
use std::f64::consts::PI;

/// Morris's quintic spline in 2D, σ = 7/(478 π h²), support 3h.
#[derive(Clone, Copy, Debug)]
pub struct Quintic {
    inv_h: f64,
    sigma: f64,
}

/// The kernel's shape f(q), q = r/h, so that W = σ f(q).
fn shape(q: f64) -> f64 {
    let p5 = |t: f64| t * t * t * t * t;
    if q < 1.0 {
        p5(3.0 - q) - 6.0 * p5(2.0 - q) + 15.0 * p5(1.0 - q)
    } else if q < 2.0 {
        p5(3.0 - q) - 6.0 * p5(2.0 - q)
    } else if q < 3.0 {
        p5(3.0 - q)
    } else {
        0.0
    }
}

/// f'(q)/q, written out for q < 1 so it stays finite at q = 0 (f'(0) = 0).
fn shape_slope_over_q(q: f64) -> f64 {
    let p4 = |t: f64| t * t * t * t;
    if q < 1.0 {
        // f = 66 − 60q² + 30q⁴ − 10q⁵ on [0, 1), expanded.
        -120.0 + q * q * (120.0 - 50.0 * q)
    } else if q < 2.0 {
        -5.0 * (p4(3.0 - q) - 6.0 * p4(2.0 - q)) / q
    } else if q < 3.0 {
        -5.0 * p4(3.0 - q) / q
    } else {
        0.0
    }
}

impl Kernel for Quintic {
    const NAME: &'static str = "quintic spline";

    fn new(h: f64) -> Self {
        Quintic {
            inv_h: 1.0 / h,
            sigma: 7.0 / (478.0 * PI * h * h),
        }
    }

    fn support(&self) -> f64 {
        3.0 / self.inv_h
    }

    fn normalisation(&self) -> f64 {
        self.sigma
    }

    #[inline(always)]
    fn w(&self, r: f64) -> f64 {
        self.sigma * shape(r * self.inv_h)
    }

    #[inline(always)]
    fn grad_factor(&self, r: f64) -> f64 {
        // (1/r) dW/dr = σ/h² · f'(q)/q.
        self.sigma * self.inv_h * self.inv_h * shape_slope_over_q(r * self.inv_h)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use glam::DVec2;

    #[test]
    fn the_integral_over_the_plane_is_one() {
        // A midpoint sum over a lattice of 600 × 600 cells covering the support.
        let h = 0.005;
        let k = Quintic::new(h);
        let n = 600;
        let d = 6.0 * h / n as f64;
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n {
                let p = DVec2::new(i as f64 + 0.5, j as f64 + 0.5) * d - DVec2::splat(3.0 * h);
                sum += k.w(p.length()) * d * d;
            }
        }
        assert!((sum - 1.0).abs() < 1e-4, "∫W dA = {sum}");
    }

    #[test]
    fn the_gradient_matches_finite_differences() {
        let h = 0.005;
        let k = Quintic::new(h);
        let eps = 1e-7 * h;
        let scale = k.w(0.0) / h;
        // r/h from 0.025 to 3.2, crossing the joints at 1, 2 and the support at 3.
        for i in 1..=128 {
            let r = i as f64 * 0.025 * h;
            let fd = (k.w(r + eps) - k.w(r - eps)) / (2.0 * eps);
            let an = k.grad_factor(r) * r;
            assert!(
                (fd - an).abs() < 1e-6 * scale,
                "r/h = {}: {fd} vs {an}",
                r / h
            );
        }
        // The vector gradient is ∂W/∂x_a along r_ab, and finite at r = 0.
        let rab = DVec2::new(0.7 * h, -1.1 * h);
        let g = k.grad(rab, rab.length());
        let w_at = |x: DVec2| k.w(x.length());
        let fd = DVec2::new(
            w_at(rab + DVec2::X * eps) - w_at(rab - DVec2::X * eps),
            w_at(rab + DVec2::Y * eps) - w_at(rab - DVec2::Y * eps),
        ) / (2.0 * eps);
        assert!((g - fd).length() < 1e-6 * scale, "{g:?} vs {fd:?}");
        assert!(k.grad_factor(0.0).is_finite());
    }

    #[test]
    fn the_kernel_vanishes_at_three_h() {
        let h = 0.005;
        let k = Quintic::new(h);
        assert_eq!(k.support(), 3.0 * h);
        assert_eq!(k.w(3.0 * h), 0.0);
        assert_eq!(k.grad_factor(3.0 * h), 0.0);
        assert_eq!(k.w(4.0 * h), 0.0);
        assert!(k.w(2.999 * h) > 0.0);
        // σ f(0) = 66 σ: the kernel's peak.
        assert!((k.w(0.0) - 66.0 * k.normalisation()).abs() < 1e-9 * k.w(0.0));
    }
}
