//! Geometric free-surface detection of Marrone et al. (2010): the renormalisation matrix
//! B⁻¹ = Σ_b V_b (x_b − x_a)⊗∇_a W_ab (with ∇_a W_ab = (x_a − x_b) W'/r; the brief's minus sign
//! belongs to writing it with r_ab = x_a − x_b) is the identity inside a full kernel support and loses
//! rank towards a surface, so its smallest eigenvalue λ says how much of the support is empty;
//! the normal is n = −normalised(B Σ_b V_b ∇_a W_ab), and between the two thresholds a scan of
//! the cone along n decides.

use glam::{DMat2, DVec2};

use crate::numerics::moments::moment_term;

/// At or below this λ a particle is on the surface.
pub const LAMBDA_SURFACE: f64 = 0.2;
/// Above this λ a particle is interior; between the two the cone scan decides.
pub const LAMBDA_INTERIOR: f64 = 0.75;

/// The two sums of one particle over its neighbours.
#[derive(Clone, Copy, Debug)]
pub struct GeometrySums {
    /// B⁻¹ = Σ_b V_b (x_b − x_a)⊗∇_a W_ab = −Σ_b V_b r_ab⊗∇_a W_ab, dimensionless (≈ I inside).
    pub b_inv: DMat2,
    /// Σ_b V_b ∇_a W_ab, 1/m.
    pub grad_sum: DVec2,
}

impl Default for GeometrySums {
    /// Empty sums (glam's `DMat2::default()` is the identity, not zero).
    fn default() -> Self {
        GeometrySums {
            b_inv: DMat2::ZERO,
            grad_sum: DVec2::ZERO,
        }
    }
}

impl GeometrySums {
    /// Adds neighbour b: `rab` = x_a − x_b, `grad` = ∇_a W_ab, `vol` = V_b.
    #[inline(always)]
    pub fn add(&mut self, rab: DVec2, grad: DVec2, vol: f64) {
        // B⁻¹ is the first moment, positive semi-definite: ∇W = r_ab W'/r with W' < 0.
        self.b_inv += moment_term(vol, grad, rab);
        self.grad_sum += grad * vol;
    }

    /// The smallest eigenvalue λ of B⁻¹ (symmetric, since ∇W ∥ r_ab).
    pub fn lambda(&self) -> f64 {
        smallest_eigenvalue(self.b_inv)
    }

    /// The outward unit normal −B Σ V ∇W / |…|; where B⁻¹ is singular (a lone particle, a thin
    /// sheet) −Σ V ∇W itself. Zero when the sum vanishes (a full, even support).
    pub fn normal(&self) -> DVec2 {
        let m = self.b_inv;
        let v = if m.determinant().abs() > 1e-6 {
            -(m.inverse() * self.grad_sum)
        } else {
            -self.grad_sum
        };
        v.normalize_or_zero()
    }
}

/// The smallest eigenvalue of a 2×2 matrix taken as symmetric (its off-diagonal averaged).
pub fn smallest_eigenvalue(m: DMat2) -> f64 {
    let (a, d) = (m.x_axis.x, m.y_axis.y);
    let b = 0.5 * (m.x_axis.y + m.y_axis.x);
    let mean = 0.5 * (a + d);
    let half = 0.5 * (a - d);
    mean - (half * half + b * b).sqrt()
}

/// Whether neighbour b (at `x_ba` = x_b − x_a) lies in the scan region of a particle with
/// outward normal `n`: the circle of radius h around T = x_a + h n beyond √2 h from a, or the
/// cone (a square rotated 45° about T) within √2 h of a. A particle with a neighbour there is
/// interior.
pub fn in_scan_region(x_ba: DVec2, n: DVec2, h: f64) -> bool {
    let x_bt = x_ba - n * h;
    if x_ba.length() >= std::f64::consts::SQRT_2 * h {
        x_bt.length() < h
    } else {
        let tau = n.perp();
        n.dot(x_bt).abs() + tau.dot(x_bt).abs() < h
    }
}

/// Whether a particle of eigenvalue `lambda` is on the surface, given whether any neighbour lies
/// in its scan region (only asked between the two thresholds).
pub fn is_surface(lambda: f64, scan_occupied: impl FnOnce() -> bool) -> bool {
    if lambda <= LAMBDA_SURFACE {
        true
    } else if lambda <= LAMBDA_INTERIOR {
        !scan_occupied()
    } else {
        false
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn eigenvalues_of_a_diagonal_and_a_rotated_matrix() {
        let m = DMat2::from_cols(DVec2::new(1.0, 0.0), DVec2::new(0.0, 0.3));
        assert!((smallest_eigenvalue(m) - 0.3).abs() < 1e-15);
        // [[2, 1], [1, 2]] has eigenvalues 1 and 3.
        let r = DMat2::from_cols(DVec2::new(2.0, 1.0), DVec2::new(1.0, 2.0));
        assert!((smallest_eigenvalue(r) - 1.0).abs() < 1e-15);
    }

    #[test]
    fn the_scan_region_is_the_cone_and_the_circle_above() {
        let (n, h) = (DVec2::Y, 1.0);
        assert!(in_scan_region(DVec2::new(0.0, 0.5), n, h));
        assert!(
            !in_scan_region(DVec2::new(0.9, 0.2), n, h),
            "beside: outside the cone"
        );
        assert!(
            in_scan_region(DVec2::new(0.0, 1.8), n, h),
            "in the circle above"
        );
        assert!(!in_scan_region(DVec2::new(0.0, -0.5), n, h), "below");
    }
}
