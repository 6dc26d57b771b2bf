//! Tait equation of state, eqs. (12, 13), and the hydrostatic start, eq. (18).

use crate::ecs::resources::SimParams;

/// Tait EOS p = B((ρ/ρ0)^γ − 1).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tait {
    /// Reference density ρ0, kg/m³.
    pub rho0: f64,
    /// Stiffness B = ρ0 C²/γ, Pa.
    pub b: f64,
    /// Exponent γ (7 for water).
    pub gamma: f64,
}

impl Tait {
    /// The run's EOS, from its parameters.
    pub fn of(params: &SimParams) -> Self {
        Tait {
            rho0: params.rho0,
            b: params.tait_b,
            gamma: params.gamma,
        }
    }

    /// The EOS for sound speed `c` (m/s) and exponent `gamma`.
    pub fn new(rho0: f64, c: f64, gamma: f64) -> Self {
        Tait {
            rho0,
            b: rho0 * c * c / gamma,
            gamma,
        }
    }

    /// Gauge pressure at density `rho`, Pa.
    #[inline(always)]
    pub fn pressure(&self, rho: f64) -> f64 {
        let x = rho / self.rho0;
        // γ = 7 is the common case: three multiplications instead of powf.
        let xg = if self.gamma == 7.0 {
            let x2 = x * x;
            x2 * x2 * x2 * x
        } else {
            x.powf(self.gamma)
        };
        self.b * (xg - 1.0)
    }

    /// Density at which the EOS gives pressure `p`, kg/m³.
    pub fn density(&self, p: f64) -> f64 {
        self.rho0 * (1.0 + p / self.b).powf(1.0 / self.gamma)
    }

    /// Elastic energy stored per unit mass at density `rho`, J/kg: the work ∫ p/ρ² dρ from ρ0 to
    /// ρ with p = B((ρ/ρ0)^γ − 1) + `background` (Pa). For ρ = ρ0(1 + ε) it is c²ε²/2 − p_b ε/ρ0
    /// to second order; written with `expm1`/`ln_1p` so small ε does not cancel.
    pub fn elastic_energy(&self, rho: f64, background: f64) -> f64 {
        let eps = rho / self.rho0 - 1.0;
        let g1 = self.gamma - 1.0;
        // B/((γ−1)ρ0) ((1+ε)^(γ−1) − 1) + (B − p_b)(1/ρ − 1/ρ0), with 1/ρ − 1/ρ0 = −ε/(ρ0(1+ε)).
        let stiff = self.b / (g1 * self.rho0) * (g1 * eps.ln_1p()).exp_m1();
        stiff - (self.b - background) * eps / (self.rho0 * (1.0 + eps))
    }

    /// Hydrostatic density at `depth` below the free surface under gravity `g`, eq. (18).
    pub fn hydrostatic_density(&self, depth: f64, g: f64) -> f64 {
        self.density(self.rho0 * g * depth.max(0.0))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn elastic_energy_is_the_work_of_the_pressure() {
        let eos = Tait::new(1000.0, 14.0, 7.0);
        assert_eq!(eos.elastic_energy(1000.0, 0.0), 0.0);
        // Small compressions: c² ε²/2, from either side.
        for eps in [1e-6, -1e-6, 1e-4, -1e-4] {
            let e = eos.elastic_energy(1000.0 * (1.0 + eps), 0.0);
            let expect = 0.5 * 14.0 * 14.0 * eps * eps;
            assert!(
                (e - expect).abs() < 1e-3 * expect,
                "ε = {eps}: {e} vs {expect}"
            );
        }
        // A large one against the midpoint sum of p/ρ².
        for pb in [0.0, 500.0] {
            let (a, b, n) = (1000.0, 1030.0, 100_000);
            let d = (b - a) / n as f64;
            let sum: f64 = (0..n)
                .map(|i| {
                    let r = a + (i as f64 + 0.5) * d;
                    (eos.pressure(r) + pb) / (r * r) * d
                })
                .sum();
            let e = eos.elastic_energy(b, pb);
            assert!(
                (e - sum).abs() < 1e-8 * sum.abs(),
                "p_b = {pb}: {e} vs {sum}"
            );
        }
    }

    #[test]
    fn pressure_zero_at_rest_density() {
        let eos = Tait::new(1000.0, 14.0, 7.0);
        assert_eq!(eos.pressure(1000.0), 0.0);
        assert!(eos.pressure(1001.0) > 0.0);
        assert!(eos.pressure(999.0) < 0.0);
    }

    #[test]
    fn stiffness_and_sound_speed() {
        // dp/dρ at ρ0 is C².
        let c = 14.0;
        let eos = Tait::new(1000.0, c, 7.0);
        assert!((eos.b - 1000.0 * c * c / 7.0).abs() < 1e-9);
        let d = 1e-4;
        let dpdrho = (eos.pressure(1000.0 + d) - eos.pressure(1000.0 - d)) / (2.0 * d);
        assert!((dpdrho - c * c).abs() < 1e-6 * c * c);
        // The fast γ = 7 path agrees with powf.
        let slow = Tait {
            gamma: 7.000000001,
            ..eos
        };
        assert!((eos.pressure(1020.0) - slow.pressure(1020.0)).abs() < 1e-3);
    }

    #[test]
    fn hydrostatic_start_gives_rho0_g_depth() {
        let eos = Tait::new(1000.0, (200.0f64 * 9.81 * 0.1).sqrt(), 7.0);
        for depth in [0.0, 0.01, 0.05, 0.1] {
            let rho = eos.hydrostatic_density(depth, 9.81);
            let p = eos.pressure(rho);
            assert!(
                (p - 1000.0 * 9.81 * depth).abs() < 1e-9 * (1.0 + p),
                "depth {depth}: p {p}"
            );
        }
        assert!(eos.hydrostatic_density(0.1, 9.81) > eos.hydrostatic_density(0.05, 9.81));
    }
}
