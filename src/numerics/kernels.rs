//! Smoothing kernels as small types, so the pair loops are monomorphised per kernel.

use bevy_ecs::prelude::*;
use glam::DVec2;
use std::f64::consts::PI;
use std::sync::Arc;

use crate::scene::KernelChoice;

/// A 2D smoothing kernel W(r, h) with compact support. The pair loops, the cell size of the
/// neighbour grid and the particle mass all take the kernel from here, so a kernel of another
/// support (a quintic spline's 3h) is one type in one file.
pub trait Kernel: Copy + Send + Sync + 'static {
    /// Name shown in the plan; a scene names a user's kernel by it (`kernel: Named("…")`).
    const NAME: &'static str;
    /// Builds the kernel for smoothing length `h`, m.
    fn new(h: f64) -> Self;
    /// Support radius, m: W = 0 for r ≥ support.
    fn support(&self) -> f64;
    /// The normalisation σ, 1/m²: W(r) = σ f(r/h) with ∫W dA = 1.
    fn normalisation(&self) -> f64;
    /// W(r), 1/m².
    fn w(&self, r: f64) -> f64;
    /// (1/r)·dW/dr, finite at r = 0, so that ∇_a W_ab = r_ab · grad_factor(|r_ab|).
    fn grad_factor(&self, r: f64) -> f64;
    /// ∇_a W_ab for r_ab = r_a − r_b.
    #[inline(always)]
    fn grad(&self, rab: DVec2, r: f64) -> DVec2 {
        rab * self.grad_factor(r)
    }
}

/// The paper's cubic spline, eq. (21): support 2h.
#[derive(Clone, Copy, Debug)]
pub struct CubicSpline {
    inv_h: f64,
    sigma: f64,
    /// σ/h², with 2.25 σ/h² and −0.75 σ/h: the gradient's constants, folded once so the pair
    /// pass's chain from the square root to ∇W is two or three products long.
    grad_c: f64,
    grad_c1: f64,
    grad_outer: f64,
}

impl Kernel for CubicSpline {
    const NAME: &'static str = "cubic spline";

    fn new(h: f64) -> Self {
        let sigma = 10.0 / (7.0 * PI * h * h);
        let grad_c = sigma / (h * h);
        CubicSpline {
            inv_h: 1.0 / h,
            sigma,
            grad_c,
            grad_c1: 2.25 * grad_c,
            grad_outer: -0.75 * sigma / h,
        }
    }

    fn support(&self) -> f64 {
        2.0 / self.inv_h
    }

    fn normalisation(&self) -> f64 {
        self.sigma
    }

    #[inline(always)]
    fn w(&self, r: f64) -> f64 {
        let s = r * self.inv_h;
        if s < 1.0 {
            self.sigma * (1.0 - 1.5 * s * s + 0.75 * s * s * s)
        } else if s < 2.0 {
            let t = 2.0 - s;
            self.sigma * 0.25 * t * t * t
        } else {
            0.0
        }
    }

    #[inline(always)]
    fn grad_factor(&self, r: f64) -> f64 {
        let s = r * self.inv_h;
        let c = self.sigma * self.inv_h * self.inv_h;
        if s < 1.0 {
            c * (-3.0 + 2.25 * s)
        } else if s < 2.0 {
            let t = 2.0 - s;
            c * (-0.75 * t * t / s)
        } else {
            0.0
        }
    }

    /// As `rab * grad_factor(r)`, but the outer shell's 1/s is h·r/|r_ab|² with |r_ab|² from
    /// r_ab: its division then runs beside the square root instead of after it, which the pair
    /// pass waits on. Equal to the default within rounding.
    #[inline(always)]
    fn grad(&self, rab: DVec2, r: f64) -> DVec2 {
        let s = r * self.inv_h;
        // Finite at r = 0, where the inner shell is taken anyway.
        let inv_r2 = 1.0 / rab.length_squared().max(f64::MIN_POSITIVE);
        let t = 2.0 - s;
        // −0.75 σ/h² t²/s = t² · (−0.75 σ/h) r/|r_ab|²: the second factor does not wait on t.
        let outer = (t * t) * (self.grad_outer * r * inv_r2);
        let f = if s < 1.0 {
            self.grad_c1 * s - 3.0 * self.grad_c
        } else if s < 2.0 {
            outer
        } else {
            0.0
        };
        rab * f
    }
}

/// Wendland C2 in 2D: support 2h, no pairing instability.
#[derive(Clone, Copy, Debug)]
pub struct WendlandC2 {
    inv_h: f64,
    sigma: f64,
    /// 0.5/h and −5σ/h², folded once (see `grad_factor`).
    half_inv_h: f64,
    grad_c: f64,
}

impl Kernel for WendlandC2 {
    const NAME: &'static str = "Wendland C2";

    fn new(h: f64) -> Self {
        let sigma = 7.0 / (4.0 * PI * h * h);
        WendlandC2 {
            inv_h: 1.0 / h,
            sigma,
            half_inv_h: 0.5 / h,
            grad_c: -5.0 * sigma / (h * h),
        }
    }

    fn support(&self) -> f64 {
        2.0 / self.inv_h
    }

    fn normalisation(&self) -> f64 {
        self.sigma
    }

    #[inline(always)]
    fn w(&self, r: f64) -> f64 {
        let q = r * self.inv_h;
        if q < 2.0 {
            let t = 1.0 - 0.5 * q;
            self.sigma * t * t * t * t * (2.0 * q + 1.0)
        } else {
            0.0
        }
    }

    #[inline(always)]
    fn grad_factor(&self, r: f64) -> f64 {
        // t = 1 − q/2 > 0 inside the support; (c t)(t t) is two products deep after t, so the
        // pair pass waits less between the square root and ∇W.
        let t = 1.0 - r * self.half_inv_h;
        if t > 0.0 {
            (self.grad_c * t) * (t * t)
        } else {
            0.0
        }
    }
}

/// A kernel behind a pointer, for code off the hot path (gauges, obstacle loads) that must work
/// with any kernel a program adds without being monomorphised for it.
pub trait KernelFn: Send + Sync {
    /// Support radius, m.
    fn support(&self) -> f64;
    /// W(r), 1/m².
    fn w(&self, r: f64) -> f64;
    /// ∇_a W_ab for r_ab = r_a − r_b.
    fn grad(&self, rab: DVec2, r: f64) -> DVec2;
}

impl<K: Kernel> KernelFn for K {
    fn support(&self) -> f64 {
        Kernel::support(self)
    }
    fn w(&self, r: f64) -> f64 {
        Kernel::w(self, r)
    }
    fn grad(&self, rab: DVec2, r: f64) -> DVec2 {
        Kernel::grad(self, rab, r)
    }
}

/// The scene's kernel for code off the hot path (gauges, obstacle loads).
#[derive(Resource, Clone)]
pub struct ActiveKernel(pub Arc<dyn KernelFn>);

/// Something generic over the kernel, run once the scene's kernel type is known.
pub trait KernelVisitor {
    /// What the visit returns.
    type Out;
    /// Runs with the kernel type `K`.
    fn visit<K: Kernel>(self) -> Self::Out;
}

/// A list of kernel types, `(K1, (K2, ()))`, a scene can choose from by name.
pub trait KernelList: 'static {
    /// Runs `v` with the kernel named `name`, or gives `v` back if no kernel has that name.
    fn visit_named<V: KernelVisitor>(name: &str, v: V) -> Result<V::Out, V>;
    /// The names of the kernels, in order.
    fn names() -> Vec<&'static str>;
}

impl KernelList for () {
    fn visit_named<V: KernelVisitor>(_: &str, v: V) -> Result<V::Out, V> {
        Err(v)
    }
    fn names() -> Vec<&'static str> {
        Vec::new()
    }
}

impl<K: Kernel, R: KernelList> KernelList for (K, R) {
    fn visit_named<V: KernelVisitor>(name: &str, v: V) -> Result<V::Out, V> {
        if name == K::NAME {
            Ok(v.visit::<K>())
        } else {
            R::visit_named(name, v)
        }
    }
    fn names() -> Vec<&'static str> {
        let mut n = vec![K::NAME];
        n.extend(R::names());
        n
    }
}

/// The kernels every program has.
pub type BuiltinKernels = (CubicSpline, (WendlandC2, ()));

/// The kernel name a scene's choice stands for.
pub fn kernel_name(choice: &KernelChoice) -> &str {
    match choice {
        KernelChoice::CubicSpline => CubicSpline::NAME,
        KernelChoice::WendlandC2 => WendlandC2::NAME,
        KernelChoice::Named(n) => n,
    }
}

#[cfg(test)]
mod tests {
    use super::{CubicSpline, Kernel, WendlandC2};
    use glam::DVec2;

    /// ∫W dA over a fine lattice, by a midpoint sum.
    fn integral<K: Kernel>(k: K, h: f64) -> f64 {
        let n = 400;
        let d = 4.0 * h / n as f64;
        let mut sum = 0.0;
        for i in 0..n {
            for j in 0..n {
                let x = -2.0 * h + (i as f64 + 0.5) * d;
                let y = -2.0 * h + (j as f64 + 0.5) * d;
                sum += k.w((x * x + y * y).sqrt()) * d * d;
            }
        }
        sum
    }

    fn check_gradient<K: Kernel>(k: K, h: f64) {
        let eps = 1e-7 * h;
        for i in 1..40 {
            let r = i as f64 * 0.05 * h;
            let fd = (k.w(r + eps) - k.w(r - eps)) / (2.0 * eps);
            let an = k.grad_factor(r) * r;
            let scale = k.w(0.0) / h;
            assert!(
                (fd - an).abs() < 1e-6 * scale,
                "{} at r/h={}: fd {fd} vs {an}",
                K::NAME,
                r / h
            );
        }
        // The vector gradient points from b to a times dW/dr.
        let rab = DVec2::new(0.3 * h, -0.4 * h);
        let g = k.grad(rab, rab.length());
        let fd_x = (k.w((rab + DVec2::X * eps).length()) - k.w((rab - DVec2::X * eps).length()))
            / (2.0 * eps);
        assert!((g.x - fd_x).abs() < 1e-6 * k.w(0.0) / h);
    }

    #[test]
    fn cubic_spline_normalised() {
        let h = 0.004;
        let i = integral(CubicSpline::new(h), h);
        assert!((i - 1.0).abs() < 1e-4, "∫W = {i}");
    }

    #[test]
    fn wendland_normalised() {
        let h = 0.0065;
        let i = integral(WendlandC2::new(h), h);
        assert!((i - 1.0).abs() < 1e-4, "∫W = {i}");
    }

    #[test]
    fn gradients_match_finite_differences() {
        check_gradient(CubicSpline::new(0.004), 0.004);
        check_gradient(WendlandC2::new(0.004), 0.004);
    }

    #[test]
    fn cubic_vector_gradient_is_the_factor_times_r_ab() {
        // The override takes 1/s as h·r/|r_ab|²: the same as r_ab · grad_factor(r) to rounding,
        // in both shells, at r = 0 and beyond the support.
        let h = 0.004;
        let k = CubicSpline::new(h);
        let scale = k.normalisation() / (h * h);
        assert_eq!(k.grad(DVec2::ZERO, 0.0), DVec2::ZERO);
        for i in 1..=250 {
            let q = 0.01 * i as f64;
            let rab = DVec2::from_angle(0.37 * i as f64) * (q * h);
            let r = rab.length();
            let (g, want) = (k.grad(rab, r), rab * k.grad_factor(r));
            assert!(
                (g - want).length() <= 1e-14 * scale * r,
                "q = {q}: {g} against {want}"
            );
        }
    }

    #[test]
    fn kernels_vanish_at_support() {
        let k = CubicSpline::new(1.0);
        assert_eq!(k.w(2.0), 0.0);
        assert_eq!(k.grad_factor(2.5), 0.0);
        assert!(k.w(1.999) > 0.0);
        let w = WendlandC2::new(1.0);
        assert_eq!(w.w(2.0), 0.0);
    }
}
