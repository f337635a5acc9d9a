//! Steady-state response of a sprung train on a **rigid** track to a harmonic
//! rail irregularity (MODEL.md, "Train" and "Wheel–rail contact").
//!
//! On a rigid track the contact displacement is the rail irregularity alone,
//! `z_contact = r(x_j(t))`, and contact point `j` (half a wheelset, one rail)
//! pulls its bogie point `e_j^T u = z_t + lever φ_t` through `k_j = k_p/2` and
//! `c_j = c_p/2`. The train equations are then
//!
//! `M ü + C u̇ + K u = Σ_j e_j (k_j r_j + c_j ṙ_j)`
//!
//! with `M, C, K` of [`Train::matrices`] (paper Eq. 5; `K` already holds the
//! primary springs against the wheelsets). For `r_j(t) = Re(R_j e^{iωt})` the
//! steady state is `u(t) = Re(U e^{iωt})`,
//!
//! `(K - ω² M + iω C) U = Σ_j e_j (k_j + iω c_j) R_j`,
//!
//! solved by dense complex LU. For the irregularity `A cos(Ω x + φ)` passed at
//! speed `v` by a contact at `x_j(t) = s0 + v t - offset_j`, `ω = Ω v` and
//! `R_j = A e^{i(Ω (s0 - offset_j) + φ)}`.

use nalgebra::{Complex, DMatrix, DVector};

use crate::model::irregularity::Harmonic;
use crate::model::train::Train;

/// Why a frequency response could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum CarResponseError {
    /// The phasors do not match [`Train::contact_points`].
    #[error("expected one rail phasor per contact point ({expected}), got {got}")]
    PhasorCount { expected: usize, got: usize },
    /// `omega` in rad/s; only for a train without suspension stiffness.
    #[error("the dynamic stiffness K - w^2 M + i w C is singular at w = {omega} rad/s")]
    Singular { omega: f64 },
}

/// Complex amplitudes `U` (m for bounce, rad for pitch, over the train DOFs)
/// of the steady state at circular frequency `omega` (rad/s), given the rail
/// phasor `R_j` (m) under every contact point, in the order of
/// [`Train::contact_points`]. A moving-force train has no DOFs: empty `U`.
pub fn steady_state(
    train: &Train,
    omega: f64,
    rail_phasors: &[Complex<f64>],
) -> Result<DVector<Complex<f64>>, CarResponseError> {
    let points = train.contact_points();
    if rail_phasors.len() != points.len() {
        return Err(CarResponseError::PhasorCount {
            expected: points.len(),
            got: rail_phasors.len(),
        });
    }
    let n = train.dofs();
    if n == 0 {
        return Ok(DVector::zeros(0));
    }
    let (m, c, k) = train.matrices();
    let dynamic = DMatrix::from_fn(n, n, |i, j| {
        Complex::new(k[(i, j)] - omega * omega * m[(i, j)], omega * c[(i, j)])
    });
    let mut force = DVector::<Complex<f64>>::zeros(n);
    for (point, &phasor) in points.iter().zip(rail_phasors) {
        if let Some(bogie) = point.bogie {
            let f = Complex::new(point.stiffness, omega * point.damping) * phasor;
            force[bogie.z_dof] += f;
            force[bogie.phi_dof] += f * bogie.lever;
        }
    }
    dynamic
        .lu()
        .solve(&force)
        .ok_or(CarResponseError::Singular { omega })
}

/// The steady state of a train passing the harmonic irregularity
/// `A cos(2πx/λ + φ)` (the same on both rails) at constant speed.
#[derive(Debug, Clone, PartialEq)]
pub struct HarmonicResponse {
    omega: f64,
    amplitudes: DVector<Complex<f64>>,
}

impl HarmonicResponse {
    /// Steady state for `speed` (m/s) and the first axle at `first_axle_position`
    /// (m along the track) at `t = 0`; `ω = 2π v / λ`.
    pub fn new(
        train: &Train,
        harmonic: &Harmonic,
        speed: f64,
        first_axle_position: f64,
    ) -> Result<Self, CarResponseError> {
        let wavenumber = harmonic.wavenumber();
        let omega = wavenumber * speed;
        let phasors: Vec<Complex<f64>> = train
            .contact_points()
            .iter()
            .map(|p| {
                let angle = wavenumber * (first_axle_position - p.offset) + harmonic.phase;
                Complex::from_polar(harmonic.amplitude, angle)
            })
            .collect();
        let amplitudes = steady_state(train, omega, &phasors)?;
        Ok(Self { omega, amplitudes })
    }

    /// `ω = Ω v`, rad/s.
    pub fn circular_frequency(&self) -> f64 {
        self.omega
    }

    /// Complex amplitudes `U` over the train DOFs (m or rad).
    pub fn amplitudes(&self) -> &DVector<Complex<f64>> {
        &self.amplitudes
    }

    /// `u_dof(t) = Re(U e^{iωt})`, m or rad.
    pub fn displacement(&self, dof: usize, t: f64) -> f64 {
        self.at(dof, t, Complex::new(1.0, 0.0))
    }

    /// `u̇_dof(t) = Re(iω U e^{iωt})`, m/s or rad/s.
    pub fn velocity(&self, dof: usize, t: f64) -> f64 {
        self.at(dof, t, Complex::new(0.0, self.omega))
    }

    /// `ü_dof(t) = Re(-ω² U e^{iωt})`, m/s² or rad/s².
    pub fn acceleration(&self, dof: usize, t: f64) -> f64 {
        self.at(dof, t, Complex::new(-self.omega * self.omega, 0.0))
    }

    fn at(&self, dof: usize, t: f64, factor: Complex<f64>) -> f64 {
        (factor * self.amplitudes[dof] * Complex::from_polar(1.0, self.omega * t)).re
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::train::{CarParameters, MovingAxle};
    use std::f64::consts::PI;

    fn one_car(params: CarParameters) -> Train {
        Train::sprung(&[params], 25.0)
    }

    #[test]
    fn very_long_wavelength_car_follows_the_rail() {
        // λ = 100 km at 10 m/s: ω = 6e-4 rad/s, far below every car mode,
        // and the axles see the rail within Ω · 20 m ≈ 1e-3 rad of each other.
        let train = one_car(CarParameters::MOTOR);
        let (a, lambda, phase, s0) = (3e-3, 1e5, 0.4, -50.0);
        let h = Harmonic {
            amplitude: a,
            wavelength: lambda,
            phase,
        };
        let response = HarmonicResponse::new(&train, &h, 10.0, s0).unwrap();
        let u = response.amplitudes();
        let Train::Sprung { cars } = &train else {
            unreachable!()
        };
        let wavenumber = 2.0 * PI / lambda;
        // Each body follows the rail phasor under its own centre (car centre,
        // bogie centres at ∓ l_c behind the first axle relative to it).
        let rail_at = |offset: f64| Complex::from_polar(a, wavenumber * (s0 - offset) + phase);
        let centre = rail_at(cars[0].centre_offset);
        let slope = Complex::new(0.0, wavenumber) * centre;
        let bodies = [
            (0, cars[0].centre_offset),
            (2, cars[0].centre_offset - cars[0].params.l_c),
            (4, cars[0].centre_offset + cars[0].params.l_c),
        ];
        for (dof, offset) in bodies {
            let expected = rail_at(offset);
            assert!(
                (u[dof] - expected).norm() < 1e-5 * a,
                "dof {dof}: {} vs {expected}",
                u[dof]
            );
        }
        // Carbody and bogies pitch with the rail slope, nose-up where the rail
        // ahead is higher (the sign convention of train.rs).
        for dof in [1, 3, 5] {
            assert!(
                (u[dof] - slope).norm() < 1e-3 * slope.norm(),
                "dof {dof}: {} vs {slope}",
                u[dof]
            );
        }
    }

    /// Classical RK4 of `M ü + C u̇ + K u = f(t)` from rest (test only).
    fn rk4_car(
        train: &Train,
        harmonic: &Harmonic,
        speed: f64,
        s0: f64,
        t_end: f64,
        h: f64,
    ) -> Vec<(f64, Vec<f64>, Vec<f64>)> {
        let (m, c, k) = train.matrices();
        let m_inv = m.try_inverse().unwrap();
        let points = train.contact_points();
        let omega = harmonic.wavenumber();
        // Generalised force of the rail under every contact, written out per
        // contact point: e_j (k_j r_j + c_j ṙ_j).
        let force = |t: f64| {
            let mut f = DVector::zeros(train.dofs());
            for p in &points {
                let b = p.bogie.unwrap();
                let arg = omega * (s0 + speed * t - p.offset) + harmonic.phase;
                let r = harmonic.amplitude * arg.cos();
                let r_dot = -harmonic.amplitude * omega * speed * arg.sin();
                let pull = p.stiffness * r + p.damping * r_dot;
                f[b.z_dof] += pull;
                f[b.phi_dof] += pull * b.lever;
            }
            f
        };
        let rhs = |t: f64, u: &DVector<f64>, v: &DVector<f64>| -> (DVector<f64>, DVector<f64>) {
            (v.clone(), &m_inv * (force(t) - &c * v - &k * u))
        };
        let n = train.dofs();
        let (mut u, mut v) = (DVector::zeros(n), DVector::zeros(n));
        let steps = (t_end / h).round() as usize;
        let mut out = Vec::new();
        for step in 0..steps {
            let t = step as f64 * h;
            let (k1u, k1v) = rhs(t, &u, &v);
            let (k2u, k2v) = rhs(
                t + h / 2.0,
                &(&u + &k1u * (h / 2.0)),
                &(&v + &k1v * (h / 2.0)),
            );
            let (k3u, k3v) = rhs(
                t + h / 2.0,
                &(&u + &k2u * (h / 2.0)),
                &(&v + &k2v * (h / 2.0)),
            );
            let (k4u, k4v) = rhs(t + h, &(&u + &k3u * h), &(&v + &k3v * h));
            u += (k1u + k2u * 2.0 + k3u * 2.0 + k4u) * (h / 6.0);
            v += (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
            let t = t + h;
            let a = &m_inv * (force(t) - &c * &v - &k * &u);
            out.push((t, u.iter().copied().collect(), a.iter().copied().collect()));
        }
        out
    }

    #[test]
    fn one_car_agrees_with_direct_time_integration_after_transients() {
        // The slowest car modes (bounce, pitch, ~1 Hz) have ζ ≈ 0.35: after
        // 30 s the start-up transient is down by e^-60. RK4 at 2 ms leaves
        // ~1e-6 of the peak (observed, in the accelerations); the brief asks
        // 1e-3, the test holds 1e-5 of each DOF's peak over the last 2 s.
        let train = one_car(CarParameters::MOTOR);
        let (speed, s0) = (300.0 / 3.6, -100.0);
        for wavelength in [20.0, 80.0] {
            let h = Harmonic {
                amplitude: 2e-3,
                wavelength,
                phase: 0.3,
            };
            let reference = HarmonicResponse::new(&train, &h, speed, s0).unwrap();
            let history = rk4_car(&train, &h, speed, s0, 32.0, 2e-3);
            for dof in 0..6 {
                let tail: Vec<_> = history.iter().filter(|(t, _, _)| *t > 30.0).collect();
                let peak_u = tail
                    .iter()
                    .map(|(_, u, _)| u[dof].abs())
                    .fold(0.0, f64::max);
                let peak_a = tail
                    .iter()
                    .map(|(_, _, a)| a[dof].abs())
                    .fold(0.0, f64::max);
                for (t, u, a) in &tail {
                    let (ur, ar) = (
                        reference.displacement(dof, *t),
                        reference.acceleration(dof, *t),
                    );
                    assert!(
                        (u[dof] - ur).abs() < 1e-5 * peak_u,
                        "λ {wavelength} dof {dof} t {t}: {} vs {ur}",
                        u[dof]
                    );
                    assert!(
                        (a[dof] - ar).abs() < 1e-5 * peak_a,
                        "λ {wavelength} dof {dof} t {t}: {} vs {ar}",
                        a[dof]
                    );
                }
            }
        }
    }

    #[test]
    fn in_phase_forcing_matches_the_symmetric_two_dof_model_near_bounce_resonance() {
        // All contact points moving together (phasor A) excite only the
        // symmetric bounce of carbody and bogies. A second, naive model of
        // that motion alone, (z_c, z_t):
        //   m_c z̈_c + 2 c_s (ż_c - ż_t) + 2 k_s (z_c - z_t) = 0
        //   m_t z̈_t + c_s (ż_t - ż_c) + k_s (z_t - z_c) + 2 c_p ż_t + 2 k_p z_t = 2 (k_p r + c_p ṙ)
        // must agree with the full train at every frequency.
        let p = CarParameters::TRAILER;
        let train = one_car(p);
        let a = Complex::new(1e-3, 0.0);
        let phasors = vec![a; 8];
        let naive = |w: f64| {
            let i = Complex::new(0.0, w);
            let (ks, cs, kp, cp) = (p.k_s, p.c_s, p.k_p, p.c_p);
            let m = nalgebra::Matrix2::new(
                p.m_c * -w * w + (ks + i * cs) * 2.0,
                -(ks + i * cs) * 2.0,
                -(ks + i * cs),
                p.m_t * -w * w + ks + i * cs + (kp + i * cp) * 2.0,
            );
            let f = nalgebra::Vector2::new(Complex::new(0.0, 0.0), (kp + i * cp) * 2.0 * a);
            m.lu().solve(&f).unwrap()
        };
        let mut peak = (0.0, 0.0);
        for k in 1..=3000 {
            let w = 0.01 * k as f64;
            let u = steady_state(&train, w, &phasors).unwrap();
            let reduced = naive(w);
            assert!((u[0] - reduced[0]).norm() < 1e-10 * reduced[0].norm());
            assert!((u[2] - reduced[1]).norm() < 1e-10 * reduced[1].norm());
            // Symmetry: no pitch, both bogies alike.
            for dof in [1, 3, 5] {
                assert!(u[dof].norm() < 1e-12 * a.norm(), "w {w}: {}", u[dof]);
            }
            assert!((u[2] - u[4]).norm() < 1e-12 * u[2].norm());
            if u[0].norm() > peak.1 {
                peak = (w, u[0].norm());
            }
        }
        // Quasi-static limit: the carbody follows the rail.
        let low = steady_state(&train, 1e-4, &phasors).unwrap();
        assert!((low[0] - a).norm() < 1e-6 * a.norm());
        // The peak sits near the undamped bounce frequency of the carbody on
        // its secondary and primary springs in series, amplified above A:
        // with ζ ≈ 0.3 the transmissibility peak lies a little below ω_n
        // (observed: 5.08 vs 5.29 rad/s for the trailer).
        let k_series = 1.0 / (1.0 / (2.0 * p.k_s) + 1.0 / (4.0 * p.k_p));
        let w_bounce = (k_series / p.m_c).sqrt();
        assert!(
            (peak.0 / w_bounce - 1.0).abs() < 0.1,
            "peak at {} rad/s, bounce {w_bounce}",
            peak.0
        );
        assert!(peak.1 > 1.2 * a.norm());
    }

    #[test]
    fn moving_forces_have_no_response_and_bad_input_is_an_error() {
        let train = Train::MovingForces {
            axles: vec![MovingAxle {
                offset: 0.0,
                force: 1e5,
            }],
        };
        assert_eq!(
            steady_state(&train, 3.0, &[Complex::new(1.0, 0.0); 2])
                .unwrap()
                .len(),
            0
        );
        let car = one_car(CarParameters::MOTOR);
        assert_eq!(
            steady_state(&car, 3.0, &[Complex::new(1.0, 0.0); 3]),
            Err(CarResponseError::PhasorCount {
                expected: 8,
                got: 3
            })
        );
    }
}
