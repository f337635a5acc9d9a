//! Constant forces moving over a simply supported Euler–Bernoulli beam: the
//! closed-form modal solution (Frýba, *Vibration of solids and structures under
//! moving loads*, ch. 1; MODEL.md, "Moving forces" and "Damping").
//!
//! Mode `n` of a span of length `L`, `EI`, `m` has the shape `sin(nπx/L)` and
//! the circular frequency `ω_n = (nπ/L)² sqrt(EI/m)`. A downward force `F`
//! entering at `t' = 0` and crossing at speed `v` drives it by
//!
//! `q̈ + 2 ζ_n ω_n q̇ + ω_n² q = -(2F/(mL)) sin(Ω_n t')`, `Ω_n = nπv/L`,
//!
//! for `0 <= t' <= T = L/v`, and the mode vibrates freely afterwards; the
//! deflection is `w(x, t) = Σ_n q_n(t) sin(nπx/L)` (z up, so a downward force
//! gives a negative deflection). Every step below is exact: no time
//! integration, so the tests of the numerical solver can lean on it.

use std::f64::consts::PI;

use nalgebra::Complex;

/// A simply supported Euler–Bernoulli beam (one span), SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimplySupportedBeam {
    /// `L`, m.
    pub length: f64,
    /// `EI`, N m².
    pub flexural_rigidity: f64,
    /// `m`, kg/m.
    pub mass_per_length: f64,
}

/// Modal displacement, velocity and acceleration of one mode at one time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ModalState {
    /// `q`, m.
    pub q: f64,
    /// `q̇`, m/s.
    pub velocity: f64,
    /// `q̈`, m/s².
    pub acceleration: f64,
}

impl SimplySupportedBeam {
    /// `ω_n = (nπ/L)² sqrt(EI/m)`, rad/s, `n >= 1`.
    pub fn circular_frequency(&self, n: usize) -> f64 {
        (n as f64 * PI / self.length).powi(2)
            * (self.flexural_rigidity / self.mass_per_length).sqrt()
    }

    /// Static deflection at `x` under a downward point force `force` (N) at
    /// `a` (both m from the left support, within `[0, L]`): the influence line
    /// `-F b x (L² - b² - x²) / (6 EI L)` for `x <= a`, `b = L - a`, and its
    /// mirror image for `x > a`. m, negative down.
    pub fn static_deflection(&self, a: f64, force: f64, x: f64) -> f64 {
        let l = self.length;
        // Mirror so that the evaluation point is left of the load.
        let (a, x) = if x <= a { (a, x) } else { (l - a, l - x) };
        let b = l - a;
        -force * b * x * (l * l - b * b - x * x) / (6.0 * self.flexural_rigidity * l)
    }

    /// State of mode `n` at time `t` (s) under one downward force `force` (N)
    /// that enters the span (reaches `x = 0`) at `t = entry` and moves at
    /// `speed` (m/s, > 0); `zeta` the modal damping ratio (>= 0).
    pub fn modal_state(
        &self,
        n: usize,
        force: f64,
        speed: f64,
        entry: f64,
        t: f64,
        zeta: f64,
    ) -> ModalState {
        let omega = self.circular_frequency(n);
        let amplitude = -2.0 * force / (self.mass_per_length * self.length);
        let forcing = n as f64 * PI * speed / self.length;
        sine_pulse_response(
            omega,
            zeta,
            amplitude,
            forcing,
            self.length / speed,
            t - entry,
        )
    }

    /// Deflection `w(x, t)`, m (negative down), of `modes` modes under constant
    /// forces `(offset behind the first force m, downward force N)` whose first
    /// force is at `first_position` (m from the left support, negative before
    /// the span) at `t = 0` and which move at `speed` (m/s, > 0). `damping`
    /// gives `ζ_n` from `ω_n` (rad/s), e.g. Rayleigh `ζ_n = a/(2ω_n) + b ω_n/2`
    /// (MODEL.md, Damping), or `|_| 0.0`.
    #[allow(clippy::too_many_arguments)]
    pub fn deflection(
        &self,
        forces: &[(f64, f64)],
        speed: f64,
        first_position: f64,
        x: f64,
        t: f64,
        modes: usize,
        damping: impl Fn(f64) -> f64,
    ) -> f64 {
        self.superpose(forces, speed, first_position, x, t, modes, damping, |s| s.q)
    }

    /// Vertical acceleration `∂²w/∂t²(x, t)`, m/s², same arguments as
    /// [`Self::deflection`]; exact (each `q̈_n` from its equation of motion).
    #[allow(clippy::too_many_arguments)]
    pub fn acceleration(
        &self,
        forces: &[(f64, f64)],
        speed: f64,
        first_position: f64,
        x: f64,
        t: f64,
        modes: usize,
        damping: impl Fn(f64) -> f64,
    ) -> f64 {
        self.superpose(forces, speed, first_position, x, t, modes, damping, |s| {
            s.acceleration
        })
    }

    /// Peak magnitudes of deflection and acceleration at `x` over the times
    /// `times` (s), and the time of the acceleration peak: the exact modal
    /// solution under forced and free vibration alike (nothing is cut off
    /// when the last force leaves). Arguments as [`Self::deflection`].
    #[allow(clippy::too_many_arguments)]
    pub fn peaks(
        &self,
        forces: &[(f64, f64)],
        speed: f64,
        first_position: f64,
        x: f64,
        times: impl IntoIterator<Item = f64>,
        modes: usize,
        damping: impl Fn(f64) -> f64,
    ) -> ResponsePeaks {
        let zetas: Vec<f64> = (1..=modes)
            .map(|n| damping(self.circular_frequency(n)))
            .collect();
        let mut peaks = ResponsePeaks::default();
        for t in times {
            let (mut w, mut a) = (0.0, 0.0);
            for n in 1..=modes {
                let shape = (n as f64 * PI * x / self.length).sin();
                for &(offset, force) in forces {
                    let entry = (offset - first_position) / speed;
                    let s = self.modal_state(n, force, speed, entry, t, zetas[n - 1]);
                    w += s.q * shape;
                    a += s.acceleration * shape;
                }
            }
            peaks.displacement = peaks.displacement.max(w.abs());
            if a.abs() > peaks.acceleration {
                peaks.acceleration = a.abs();
                peaks.acceleration_time = t;
            }
        }
        peaks
    }

    #[allow(clippy::too_many_arguments)]
    fn superpose(
        &self,
        forces: &[(f64, f64)],
        speed: f64,
        first_position: f64,
        x: f64,
        t: f64,
        modes: usize,
        damping: impl Fn(f64) -> f64,
        pick: impl Fn(ModalState) -> f64,
    ) -> f64 {
        (1..=modes)
            .map(|n| {
                let zeta = damping(self.circular_frequency(n));
                let shape = (n as f64 * PI * x / self.length).sin();
                let modal: f64 = forces
                    .iter()
                    .map(|&(offset, force)| {
                        // The force is at first_position - offset + v t.
                        let entry = (offset - first_position) / speed;
                        pick(self.modal_state(n, force, speed, entry, t, zeta))
                    })
                    .sum();
                modal * shape
            })
            .sum()
    }
}

/// Peaks of a response history (see [`SimplySupportedBeam::peaks`]).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct ResponsePeaks {
    /// Largest `|w|`, m.
    pub displacement: f64,
    /// Largest `|∂²w/∂t²|`, m/s².
    pub acceleration: f64,
    /// When the acceleration peak happens, s.
    pub acceleration_time: f64,
}

/// Exact response of `q̈ + 2ζω q̇ + ω² q = p sin(Ω t)` for `0 <= t <= duration`,
/// free vibration afterwards, at rest for `t <= 0` (Frýba's single mode under
/// a moving force). `omega` rad/s (> 0), `zeta` >= 0 (under-, critically and
/// over-damped alike), `p` m/s², `forcing` `Ω` rad/s (>= 0), `duration` s.
///
/// Two exact forms, chosen so that neither loses accuracy:
/// - `ζ < 1/2`: the Duhamel integral in closed form, which has no
///   `1/(ω² - Ω²)` and so stays exact at and near undamped resonance;
/// - `ζ >= 1/2`: steady state plus the free vibration that cancels its initial
///   state; there `(ω² - Ω²)² + (2ζωΩ)² >= 3ω⁴/4`, and the impulse response in
///   divided-difference form is exact through critical damping.
pub fn sine_pulse_response(
    omega: f64,
    zeta: f64,
    p: f64,
    forcing: f64,
    duration: f64,
    t: f64,
) -> ModalState {
    if t <= 0.0 {
        return ModalState::default();
    }
    let impulse = ImpulseResponse::new(omega, zeta);
    let forced_until = t.min(duration);
    let (q, v) = if zeta < 0.5 {
        impulse.duhamel_sine(p, forcing, forced_until)
    } else {
        steady_plus_transient(&impulse, p, forcing, forced_until)
    };
    let c = 2.0 * zeta * omega;
    if t <= duration {
        return ModalState {
            q,
            velocity: v,
            acceleration: p * (forcing * t).sin() - c * v - omega * omega * q,
        };
    }
    let (q, v) = impulse.free(q, v, t - duration);
    ModalState {
        q,
        velocity: v,
        acceleration: -c * v - omega * omega * q,
    }
}

/// `φ(z) = (e^z - 1)/z`, by its Taylor series where the quotient cancels.
fn phi(z: Complex<f64>) -> Complex<f64> {
    if z.norm() < 0.1 {
        // Terms up to z^8/9!: truncation < 0.1^9/10! ≈ 3e-16.
        let mut term = Complex::new(1.0, 0.0);
        let mut sum = term;
        for k in 2..=9 {
            term *= z / k as f64;
            sum += term;
        }
        sum
    } else {
        (z.exp() - 1.0) / z
    }
}

/// Impulse response `h(t) = (e^{s_a t} - e^{s_b t})/(s_a - s_b)` of
/// `q̈ + 2ζω q̇ + ω² q`, with `s_a, s_b` the roots of `s² + 2ζωs + ω²`.
struct ImpulseResponse {
    omega: f64,
    zeta: f64,
    /// The root with the larger real part (slower decay).
    s_a: Complex<f64>,
    s_b: Complex<f64>,
}

impl ImpulseResponse {
    fn new(omega: f64, zeta: f64) -> Self {
        let (s_a, s_b) = if zeta < 1.0 {
            let wd = omega * (1.0 - zeta * zeta).sqrt();
            (
                Complex::new(-zeta * omega, wd),
                Complex::new(-zeta * omega, -wd),
            )
        } else {
            // Real roots; the small one from the product s_a s_b = ω², which
            // avoids the cancellation of -ζω + ω sqrt(ζ² - 1).
            let big = -omega * (zeta + (zeta * zeta - 1.0).sqrt());
            (
                Complex::new(omega * omega / big, 0.0),
                Complex::new(big, 0.0),
            )
        };
        Self {
            omega,
            zeta,
            s_a,
            s_b,
        }
    }

    /// `(h(t), ḣ(t))`. `h = t e^{s_a t} φ((s_b - s_a) t)` is exact as the roots
    /// merge (critical damping) and never forms `0 * ∞` since `Re(s_b - s_a) <= 0`;
    /// `ḣ = s_b h + e^{s_a t}`.
    fn at(&self, t: f64) -> (f64, f64) {
        let growth = (self.s_a * t).exp();
        let h = growth * t * phi((self.s_b - self.s_a) * t);
        let dh = self.s_b * h + growth;
        (h.re, dh.re)
    }

    /// Free vibration from `(q0, v0)` after time `t`:
    /// `q = q0 ḣ + (v0 + 2ζω q0) h`, `q̇ = q0 ḧ + (v0 + 2ζω q0) ḣ`, `ḧ = -2ζω ḣ - ω² h`.
    fn free(&self, q0: f64, v0: f64, t: f64) -> (f64, f64) {
        let (h, dh) = self.at(t);
        let c = 2.0 * self.zeta * self.omega;
        let ddh = -c * dh - self.omega * self.omega * h;
        let b = v0 + c * q0;
        (q0 * dh + b * h, q0 * ddh + b * dh)
    }

    /// `(q, q̇)` at `t` of `∫_0^t h(t-τ) p sin(Ωτ) dτ` in closed form:
    /// `q = Im[p e^{iΩt} t (φ((s_a - iΩ)t) - φ((s_b - iΩ)t)) / (s_a - s_b)]`, and
    /// `q̇` the same with `s_a φ_a - s_b φ_b` (since `h(0) = 0`). Exact while
    /// the roots are well apart (`ζ` away from 1).
    fn duhamel_sine(&self, p: f64, forcing: f64, t: f64) -> (f64, f64) {
        let i_omega = Complex::new(0.0, forcing);
        let phi_a = phi((self.s_a - i_omega) * t);
        let phi_b = phi((self.s_b - i_omega) * t);
        let scale = (i_omega * t).exp() * (p * t) / (self.s_a - self.s_b);
        let q = scale * (phi_a - phi_b);
        let v = scale * (self.s_a * phi_a - self.s_b * phi_b);
        (q.im, v.im)
    }
}

/// Steady state `q_p = a sin Ωt + b cos Ωt` plus the free vibration from
/// `(-q_p(0), -q̇_p(0))`, giving rest at `t = 0`; `(q, q̇)` at `t`.
fn steady_plus_transient(impulse: &ImpulseResponse, p: f64, forcing: f64, t: f64) -> (f64, f64) {
    let (w, z) = (impulse.omega, impulse.zeta);
    let stiff = w * w - forcing * forcing;
    let damp = 2.0 * z * w * forcing;
    let det = stiff * stiff + damp * damp;
    let (a, b) = (p * stiff / det, -p * damp / det);
    let (s, c) = (forcing * t).sin_cos();
    let (qh, vh) = impulse.free(-b, -a * forcing, t);
    (a * s + b * c + qh, forcing * (a * c - b * s) + vh)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The paper's 32 m span as a beam: C40-like concrete box, illustrative values.
    fn beam() -> SimplySupportedBeam {
        SimplySupportedBeam {
            length: 32.0,
            flexural_rigidity: 3.4e10 * 13.0 * 2.6f64.powi(3) / 12.0,
            mass_per_length: 2500.0 * 13.0 * 2.6,
        }
    }

    /// Classical RK4 of the same SDOF (test only), state `(q, q̇)`: the forced
    /// phase and the free phase are integrated separately so that no step
    /// straddles the switch-off of the load.
    fn rk4(
        omega: f64,
        zeta: f64,
        p: f64,
        forcing: f64,
        duration: f64,
        t_end: f64,
        h: f64,
    ) -> (f64, f64) {
        let mut state = (0.0, 0.0);
        let phases = [(0.0, t_end.min(duration), p), (duration, t_end, 0.0)];
        for (from, to, load) in phases {
            if to <= from {
                continue;
            }
            let f = |t: f64, (q, v): (f64, f64)| {
                (
                    v,
                    load * (forcing * t).sin() - 2.0 * zeta * omega * v - omega * omega * q,
                )
            };
            let steps = ((to - from) / h).ceil() as usize;
            let h = (to - from) / steps as f64;
            for k in 0..steps {
                let t = from + k as f64 * h;
                let (q, v) = state;
                let k1 = f(t, state);
                let k2 = f(t + h / 2.0, (q + h / 2.0 * k1.0, v + h / 2.0 * k1.1));
                let k3 = f(t + h / 2.0, (q + h / 2.0 * k2.0, v + h / 2.0 * k2.1));
                let k4 = f(t + h, (q + h * k3.0, v + h * k3.1));
                state = (
                    q + h / 6.0 * (k1.0 + 2.0 * k2.0 + 2.0 * k3.0 + k4.0),
                    v + h / 6.0 * (k1.1 + 2.0 * k2.1 + 2.0 * k3.1 + k4.1),
                );
            }
        }
        state
    }

    #[test]
    fn sdof_closed_form_matches_rk4() {
        // ω = 2π·4 rad/s, RK4 step 1e-4 s: (ω h)⁴ ω t ≈ 1e-8, well below the
        // 1e-6 asked. Both solution paths (ζ < 1/2 and ζ >= 1/2), exact and
        // near resonance, critical and over-damping, forced and free phases.
        let (omega, p, duration) = (8.0 * PI, -3.0, 1.5);
        for zeta in [0.0, 0.02, 0.3, 0.5, 0.7, 1.0, 1.0 + 1e-9, 2.5] {
            for forcing in [0.5, 3.0, omega, 0.999_999 * omega, 40.0] {
                for t_end in [0.7, 1.5, 2.3] {
                    let (q_ref, v_ref) = rk4(omega, zeta, p, forcing, duration, t_end, 1e-4);
                    let s = sine_pulse_response(omega, zeta, p, forcing, duration, t_end);
                    let scale_q = q_ref.abs().max(1e-3 * p.abs() / (omega * omega));
                    let scale_v = v_ref.abs().max(1e-3 * p.abs() / omega);
                    let ctx = format!(
                        "zeta {zeta} forcing {forcing} t {t_end}: {s:?} vs ({q_ref}, {v_ref})"
                    );
                    assert!((s.q - q_ref).abs() <= 1e-6 * scale_q, "{ctx}");
                    assert!((s.velocity - v_ref).abs() <= 1e-6 * scale_v, "{ctx}");
                }
            }
        }
    }

    proptest::proptest! {
        /// The two exact forms (Duhamel, steady state + transient) agree
        /// wherever both are well conditioned, away from ζ = 0 and ζ = 1.
        #[test]
        fn both_closed_forms_agree(
            zeta in 0.05f64..0.9,
            omega in 1.0f64..200.0,
            ratio in 0.0f64..3.0,
            cycles in 0.01f64..5.0,
        ) {
            let (p, forcing) = (1.0, ratio * omega);
            let t = cycles * 2.0 * PI / omega;
            let impulse = ImpulseResponse::new(omega, zeta);
            let (q1, v1) = impulse.duhamel_sine(p, forcing, t);
            let (q2, v2) = steady_plus_transient(&impulse, p, forcing, t);
            // Scale: the static modal deflection p/ω² and its rate p/ω.
            proptest::prop_assert!((q1 - q2).abs() < 1e-10 * p / (omega * omega) / zeta);
            proptest::prop_assert!((v1 - v2).abs() < 1e-10 * p / omega / zeta);
        }
    }

    #[test]
    fn sdof_acceleration_satisfies_the_equation_of_motion_by_differences() {
        // q̈ vs a central difference of q̇ inside the forced and free phases.
        let (omega, zeta, p, forcing, duration) = (20.0, 0.05, 1.0, 13.0, 1.0);
        for t in [0.3, 0.8, 1.4, 3.0] {
            let h = 1e-6;
            let dv = (sine_pulse_response(omega, zeta, p, forcing, duration, t + h).velocity
                - sine_pulse_response(omega, zeta, p, forcing, duration, t - h).velocity)
                / (2.0 * h);
            let a = sine_pulse_response(omega, zeta, p, forcing, duration, t).acceleration;
            assert!(
                (a - dv).abs() < 1e-6 * a.abs().max(1e-3),
                "t {t}: {a} vs {dv}"
            );
        }
        // At rest before entry.
        assert_eq!(
            sine_pulse_response(omega, zeta, p, forcing, duration, -1.0),
            ModalState::default()
        );
    }

    #[test]
    fn quasi_static_passage_gives_the_static_deflection() {
        // v → 0: the modal series of the static mid-span deflection F L³/(48 EI)
        // converges like n⁻⁴ (9 modes: 3e-5 short); the dynamic part is of
        // order Ω_1/ω_1 ≈ 1e-5 at 0.01 m/s.
        let beam = beam();
        let (force, speed) = (1e5, 0.01);
        let exact = -force * beam.length.powi(3) / (48.0 * beam.flexural_rigidity);
        assert!((beam.static_deflection(16.0, force, 16.0) - exact).abs() < 1e-15);
        // The load at mid-span at t = L / (2v) when it enters at t = 0.
        let t = beam.length / (2.0 * speed);
        let w = beam.deflection(&[(0.0, force)], speed, 0.0, 16.0, t, 9, |_| 0.02);
        assert!((w / exact - 1.0).abs() < 1e-3, "{w} vs {exact}");
        // Elsewhere along the influence line: load at a = 8 m, read at x = 20 m.
        let t = 8.0 / speed;
        let w = beam.deflection(&[(0.0, force)], speed, 0.0, 20.0, t, 9, |_| 0.02);
        let reference = beam.static_deflection(8.0, force, 20.0);
        assert!((w / reference - 1.0).abs() < 1e-3, "{w} vs {reference}");
        // Maxwell reciprocity of the influence line.
        assert!((reference - beam.static_deflection(20.0, force, 8.0)).abs() < 1e-15);
    }

    #[test]
    fn forces_superpose() {
        let beam = beam();
        let rayleigh = |w: f64| 0.5 / w + 1e-4 * w;
        let forces = [(0.0, 1.7e5), (2.5, 1.2e5)];
        for t in [0.1, 0.3, 0.55, 1.2] {
            let both_w = beam.deflection(&forces, 80.0, -5.0, 13.0, t, 6, rayleigh);
            let both_a = beam.acceleration(&forces, 80.0, -5.0, 13.0, t, 6, rayleigh);
            let (mut w, mut a) = (0.0, 0.0);
            for f in forces {
                w += beam.deflection(&[f], 80.0, -5.0, 13.0, t, 6, rayleigh);
                a += beam.acceleration(&[f], 80.0, -5.0, 13.0, t, 6, rayleigh);
            }
            assert!((both_w - w).abs() <= 1e-12 * w.abs());
            assert!((both_a - a).abs() <= 1e-12 * a.abs());
        }
        // The second force trails by 2.5 m: its response is the first one's
        // delayed by 2.5 / v.
        let lead = beam.deflection(&[(0.0, 1e5)], 80.0, -5.0, 13.0, 0.4, 6, rayleigh);
        let trail = beam.deflection(
            &[(2.5, 1e5)],
            80.0,
            -5.0,
            13.0,
            0.4 + 2.5 / 80.0,
            6,
            rayleigh,
        );
        assert!((lead - trail).abs() <= 1e-12 * lead.abs());
    }

    #[test]
    fn critical_speed_gives_fryba_amplification() {
        // α = v / (2 f_1 L) = 1, undamped: Ω_1 = ω_1, mode 1 is resonant and
        // q_1 = q_st/2 (sin ω t - ω t cos ω t), q_st = -2F/(m L ω_1²). At the
        // exit (ω T = π): q_1 = π/2 q_st and q̇_1 = 0, so the free vibration
        // after the passage has amplitude π/2 times the static modal deflection
        // (Frýba, ch. 1, α = 1).
        let beam = beam();
        let force = 1e5;
        let w1 = beam.circular_frequency(1);
        let speed = 2.0 * (w1 / (2.0 * PI)) * beam.length;
        let exit = beam.length / speed;
        let q_st = -2.0 * force / (beam.mass_per_length * beam.length * w1 * w1);
        let w = beam.deflection(&[(0.0, force)], speed, 0.0, 16.0, exit, 1, |_| 0.0);
        assert!(
            (w - PI / 2.0 * q_st).abs() < 1e-12 * q_st.abs(),
            "{w} vs {}",
            PI / 2.0 * q_st
        );
        // Peak over one full period (0.24 s) of the free vibration that follows.
        let peak = (0..3000)
            .map(|k| {
                beam.deflection(
                    &[(0.0, force)],
                    speed,
                    0.0,
                    16.0,
                    exit + k as f64 * 1e-4,
                    1,
                    |_| 0.0,
                )
            })
            .fold(0.0f64, |m, w| m.max(w.abs()));
        assert!((peak / (PI / 2.0 * q_st.abs()) - 1.0).abs() < 1e-6);
        // Mid-span acceleration at exit: q̈ = -ω² q (force gone, q̇ = 0).
        let a = beam.acceleration(&[(0.0, force)], speed, 0.0, 16.0, exit + 1e-12, 1, |_| 0.0);
        assert!((a + w1 * w1 * PI / 2.0 * q_st).abs() < 1e-6 * a.abs());
    }

    #[test]
    fn frequencies_follow_n_squared() {
        let beam = beam();
        let w1 = beam.circular_frequency(1);
        assert!((beam.circular_frequency(3) - 9.0 * w1).abs() < 1e-12 * w1);
        let expected = (PI / 32.0).powi(2) * (beam.flexural_rigidity / beam.mass_per_length).sqrt();
        assert!((w1 - expected).abs() < 1e-12 * w1);
    }
}
