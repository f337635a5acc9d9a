//! Rayleigh damping of the bridge (MODEL.md, Damping; paper Eqs. 44–45).

use super::output::RayleighCoefficients;

/// `a = 2 zeta w1 w2 / (w1 + w2)`, `b = 2 zeta / (w1 + w2)`: the damping
/// ratio is exactly `zeta` at the two circular frequencies `w1, w2` (rad/s).
pub fn rayleigh_coefficients(zeta: f64, w1: f64, w2: f64) -> RayleighCoefficients {
    RayleighCoefficients {
        a: 2.0 * zeta * w1 * w2 / (w1 + w2),
        b: 2.0 * zeta / (w1 + w2),
    }
}

/// Damping ratio of a mode at `omega` under `C = a M + b K`: `a / (2 w) + b w / 2`.
pub fn modal_damping_ratio(c: RayleighCoefficients, omega: f64) -> f64 {
    c.a / (2.0 * omega) + c.b * omega / 2.0
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_ratio_is_exact_at_both_frequencies_and_lower_between() {
        let c = rayleigh_coefficients(0.05, 26.0, 104.0);
        assert!((modal_damping_ratio(c, 26.0) - 0.05).abs() < 1e-15);
        assert!((modal_damping_ratio(c, 104.0) - 0.05).abs() < 1e-15);
        assert!(modal_damping_ratio(c, 52.0) < 0.05);
    }
}
