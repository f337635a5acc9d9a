//! Newmark time integration constants (MODEL.md, Time integration).
//!
//! In displacement form: `(K + a0 M + a1 C) u1 = F1 + M (a0 u0 + a2 v0 + a3 a0_)
//! + C (a1 u0 + a4 v0 + a5 a0_)`, then `a1_ = a0 (u1 - u0) - a2 v0 - a3 a0_` and
//! `v1 = v0 + dt ((1 - gamma) a0_ + gamma a1_)`.

/// The integration constants `a0..a5` of one step size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Newmark {
    pub beta: f64,
    pub gamma: f64,
    pub dt: f64,
    pub a0: f64,
    pub a1: f64,
    pub a2: f64,
    pub a3: f64,
    pub a4: f64,
    pub a5: f64,
}

impl Newmark {
    pub fn new(beta: f64, gamma: f64, dt: f64) -> Self {
        Self {
            beta,
            gamma,
            dt,
            a0: 1.0 / (beta * dt * dt),
            a1: gamma / (beta * dt),
            a2: 1.0 / (beta * dt),
            a3: 1.0 / (2.0 * beta) - 1.0,
            a4: gamma / beta - 1.0,
            a5: dt / 2.0 * (gamma / beta - 2.0),
        }
    }

    /// The average-acceleration rule (`beta = 1/4`, `gamma = 1/2`).
    pub fn average_acceleration(dt: f64) -> Self {
        Self::new(0.25, 0.5, dt)
    }

    /// The "mass" combination `a0 u + a2 v + a3 a` of a state.
    #[inline]
    pub fn inertia_history(&self, u: f64, v: f64, a: f64) -> f64 {
        self.a0 * u + self.a2 * v + self.a3 * a
    }

    /// The "damping" combination `a1 u + a4 v + a5 a` of a state.
    #[inline]
    pub fn damping_history(&self, u: f64, v: f64, a: f64) -> f64 {
        self.a1 * u + self.a4 * v + self.a5 * a
    }

    /// Updates `(u, v, a)` in place to the new displacement `u1`.
    #[inline]
    pub fn advance(&self, u: &mut f64, v: &mut f64, a: &mut f64, u1: f64) {
        let a1 = self.a0 * (u1 - *u) - self.a2 * *v - self.a3 * *a;
        *v += self.dt * ((1.0 - self.gamma) * *a + self.gamma * a1);
        *a = a1;
        *u = u1;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// One Newmark run of `m u'' + c u' + k u = 0` from `u = 1`, returns the states.
    fn oscillator(nm: Newmark, m: f64, c: f64, k: f64, steps: usize) -> Vec<(f64, f64)> {
        let (mut u, mut v) = (1.0, 0.0);
        let mut a = -k * u / m;
        let keff = k + nm.a0 * m + nm.a1 * c;
        let mut out = vec![(u, v)];
        for _ in 0..steps {
            let rhs = m * nm.inertia_history(u, v, a) + c * nm.damping_history(u, v, a);
            nm.advance(&mut u, &mut v, &mut a, rhs / keff);
            out.push((u, v));
        }
        out
    }

    #[test]
    fn average_acceleration_conserves_energy_of_undamped_free_vibration() {
        let (m, k) = (2.0, 50.0);
        let nm = Newmark::average_acceleration(0.05);
        let energy = |(u, v): (f64, f64)| 0.5 * m * v * v + 0.5 * k * u * u;
        let states = oscillator(nm, m, 0.0, k, 10_000);
        let e0 = energy(states[0]);
        let drift = states
            .iter()
            .map(|&s| (energy(s) - e0).abs() / e0)
            .fold(0.0, f64::max);
        assert!(drift < 1e-12, "relative energy drift {drift}");
    }

    #[test]
    fn average_acceleration_converges_at_second_order() {
        // Damped oscillator, exact u(t) = e^{-zeta w t} (cos wd t + zeta w / wd sin wd t).
        let (m, c, k): (f64, f64, f64) = (1.0, 0.4, 100.0);
        let (w, zeta) = ((k / m).sqrt(), c / (2.0 * (k * m).sqrt()));
        let wd = w * (1.0 - zeta * zeta).sqrt();
        let t_end = 2.0;
        let exact =
            (-zeta * w * t_end).exp() * ((wd * t_end).cos() + zeta * w / wd * (wd * t_end).sin());
        let errors: Vec<f64> = [200, 400, 800, 1600]
            .iter()
            .map(|&n| {
                let states =
                    oscillator(Newmark::average_acceleration(t_end / n as f64), m, c, k, n);
                (states[n].0 - exact).abs()
            })
            .collect();
        for pair in errors.windows(2) {
            let order = (pair[0] / pair[1]).log2();
            assert!(
                (order - 2.0).abs() < 0.05,
                "observed order {order}, errors {errors:?}"
            );
        }
    }
}
