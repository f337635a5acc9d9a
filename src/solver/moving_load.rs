//! Forces moving at constant speed along the rail lines of a modal deck
//! (MODEL.md, Moving forces, on `analysis.solver: "modal"`), the run a
//! design-check sweep repeats hundreds of times.
//!
//! Without vehicle DOFs the wheel loads are known in advance, so the modes
//! decouple: mode `i` of span `s` obeys `q'' + c_i q' + ω_i² q = F_i(t)`
//! with the generalised force
//!
//! ```text
//! F_i(t) = -Σ_c P_c φ_i(x_c(t), y_c)        (c on span s, P_c downward)
//! ```
//!
//! and a probe's displacement is `w_p = N_p Φ q - Σ_c P_c N_c R N_p^T`, the
//! modes kept plus the quasi-static residual of the modes left out
//! ([`super::modal::ModalBasis::residual_towards`]). Each mode is
//! integrated exactly for a force linear over each step ([`ExactStep`]),
//! so the only time discretisation is the sampling of `F_i` and of the
//! peaks; the coupled loop of `coupled.rs` (Newmark) on the same deck
//! converges to it as `(ω dt)²`.
//!
//! The mode shapes and the residual towards the probes are tabulated along
//! each rail line once per deck and probe set ([`RailTables`]: values at
//! `TABLE_INTERVALS + 1` equally spaced points, interpolated linearly,
//! error `h²/8 max|f''|`), so a run evaluates no row of the span model: it
//! costs `O(samples × contacts on the deck × (modes + probes))` for the
//! loads, `O(samples × modes)` for the recursion and `O(samples × modes ×
//! probes)` for the probes.

use std::f64::consts::TAU;
use std::ops::Range;

use super::SolveError;
use super::modal::{ModalBasis, ModalDamping};
use super::output::Probe;
use crate::model::bridge::{InterpolationRow, SpanModel};
use crate::model::train::ContactPoint;

/// Intervals of the tables along a span: `h = L / 2048` (1.6 cm on the
/// paper's 32 m span, next to its 0.5 m elements or node spacing).
pub const TABLE_INTERVALS: usize = 2048;

/// A modal deck's modes, and its residual flexibility towards a set of
/// probes, along both rail lines; and the modes at the probes.
pub struct RailTables {
    /// The probes, in the caller's order.
    probes: Vec<Probe>,
    modes: usize,
    /// Circular frequencies of the modes, rad/s.
    omegas: Vec<f64>,
    spacing: f64,
    /// `φ_i` along each rail: `phi[rail][k * modes + i]` at `x = k h`.
    phi: [Vec<f64>; 2],
    /// `N(x_k) R N_p^T` along each rail: `residual[rail][k * probes + p]`
    /// (internal probe order); empty without the residual.
    residual: [Vec<f64>; 2],
    /// `N_p Φ`: `probe_phi[i * probes + p]` (internal probe order).
    probe_phi: Vec<f64>,
    /// Internal probe indices of each span's probes.
    span_probes: Vec<Range<usize>>,
    /// The caller's index of each internal probe (probes grouped by span).
    order: Vec<usize>,
}

impl RailTables {
    /// Tabulates `basis` (a span of `span`, rails at `rail_y`) for `probes`
    /// on `spans` spans.
    pub fn new(
        basis: &ModalBasis,
        span: &dyn SpanModel,
        rail_y: [f64; 2],
        spans: usize,
        probes: &[Probe],
    ) -> Result<Self, SolveError> {
        let m = basis.omegas().len();
        let length = span.length();
        let spacing = length / TABLE_INTERVALS as f64;
        let mut order: Vec<usize> = (0..probes.len()).collect();
        order.sort_by_key(|&p| probes[p].span);
        let span_probes = (0..spans)
            .map(|s| {
                let start = order.partition_point(|&p| probes[p].span < s);
                let end = order.partition_point(|&p| probes[p].span <= s);
                start..end
            })
            .collect();

        let np = probes.len();
        let mut probe_phi = vec![0.0; m * np];
        let mut towards = Vec::with_capacity(np);
        let mut row = InterpolationRow::new();
        for (internal, &p) in order.iter().enumerate() {
            span.deflection_row(probes[p].x, probes[p].y, &mut row)?;
            let phi = basis.project(&row);
            for (i, v) in phi.iter().enumerate() {
                probe_phi[i * np + internal] = *v;
            }
            towards.extend(basis.residual_towards(&row, &phi));
        }

        let mut phi = [Vec::new(), Vec::new()];
        let mut residual = [Vec::new(), Vec::new()];
        let mut band_row = Vec::new();
        for (rail, &y) in rail_y.iter().enumerate() {
            phi[rail].reserve((TABLE_INTERVALS + 1) * m);
            if !towards.is_empty() {
                residual[rail].reserve((TABLE_INTERVALS + 1) * np);
            }
            for k in 0..=TABLE_INTERVALS {
                let x = (k as f64 * spacing).min(length);
                span.deflection_row(x, y, &mut row)?;
                phi[rail].extend(basis.project(&row));
                if !towards.is_empty() {
                    basis.band_row(&row, &mut band_row)?;
                    residual[rail].extend(
                        towards.iter().map(|r: &Vec<f64>| {
                            band_row.iter().map(|&(b, v)| v * r[b]).sum::<f64>()
                        }),
                    );
                }
            }
        }
        Ok(Self {
            probes: probes.to_vec(),
            modes: m,
            omegas: basis.omegas().to_vec(),
            spacing,
            phi,
            residual,
            probe_phi,
            span_probes,
            order,
        })
    }

    /// The probes, in the caller's order.
    pub fn probes(&self) -> &[Probe] {
        &self.probes
    }

    /// Whether these tables were made for `probes` on `spans` spans.
    pub fn fits(&self, spans: usize, probes: &[Probe]) -> bool {
        self.span_probes.len() == spans && self.probes == probes
    }

    /// Memory held, bytes.
    pub fn bytes(&self) -> usize {
        let values: usize = self.phi.iter().chain(&self.residual).map(Vec::len).sum();
        8 * (values + self.probe_phi.len() + self.order.len())
    }

    /// The table interval of `x` on a span and the weight of its right end.
    fn locate(&self, x: f64) -> (usize, f64) {
        let u = x / self.spacing;
        let k = (u.max(0.0) as usize).min(TABLE_INTERVALS - 1);
        (k, (u - k as f64).clamp(0.0, 1.0))
    }
}

/// The exact one-step map of `q'' + c q' + ω² q = F(t)` for `F` linear
/// over the step: `[q, q']_{n+1} = Φ [q, q']_n + g0 F_n + g1 F_{n+1}`,
/// from the exponential of the system augmented with `F` and its constant
/// rate (any damping, under- or over-critical).
struct ExactStep {
    phi: [[f64; 2]; 2],
    g0: [f64; 2],
    g1: [f64; 2],
}

impl ExactStep {
    fn new(omega: f64, c: f64, dt: f64) -> Self {
        // z = [q, q', F, F'], z' = [q', F - c q' - ω² q, F', 0].
        #[rustfmt::skip]
        let e = (nalgebra::Matrix4::new(
            0.0, 1.0, 0.0, 0.0,
            -omega * omega, -c, 1.0, 0.0,
            0.0, 0.0, 0.0, 1.0,
            0.0, 0.0, 0.0, 0.0,
        ) * dt)
            .exp();
        // F' = (F_{n+1} - F_n) / dt.
        let g = |r: usize| (e[(r, 2)] - e[(r, 3)] / dt, e[(r, 3)] / dt);
        let ((a0, a1), (b0, b1)) = (g(0), g(1));
        Self {
            phi: [[e[(0, 0)], e[(0, 1)]], [e[(1, 0)], e[(1, 1)]]],
            g0: [a0, b0],
            g1: [a1, b1],
        }
    }

    fn advance(&self, q: f64, v: f64, f0: f64, f1: f64) -> (f64, f64) {
        let [[p00, p01], [p10, p11]] = self.phi;
        (
            p00 * q + p01 * v + self.g0[0] * f0 + self.g1[0] * f1,
            p10 * q + p11 * v + self.g0[1] * f0 + self.g1[1] * f1,
        )
    }
}

/// One run of moving forces over the deck.
pub struct MovingForces<'a> {
    /// The train's contact points (moving forces: `static_force` only).
    pub contacts: &'a [ContactPoint],
    pub spans: usize,
    /// m/s
    pub speed: f64,
    /// Position of the first axle at `t = 0`, m.
    pub start_position: f64,
    pub steps: usize,
    /// s
    pub dt: f64,
    pub damping: ModalDamping,
    /// Every mode in static equilibrium with the loads (`q_i = F_i /
    /// ω_i²`): the static response along the same crossing.
    pub quasi_static: bool,
}

/// The probes' response at every sample `n = 0..=steps` (`t = n dt`).
pub struct ProbeResponse {
    pub samples: usize,
    pub probes: usize,
    /// `displacement[n * probes + p]`, m (the caller's probe order).
    pub displacement: Vec<f64>,
    /// `q_i''` of every span's modes: `[(s * modes + i) * samples + n]`.
    modal_acceleration: Vec<f64>,
}

impl ProbeResponse {
    /// The probes' accelerations counting every mode up to `band_hz` (EN
    /// 1990 A2.4.4.2.1(4)P; the residual stands for modes above those
    /// kept), `[n * probes + p]`, m/s², the caller's probe order.
    pub fn acceleration(&self, tables: &RailTables, band_hz: f64) -> Vec<f64> {
        let n = self.samples;
        let m = tables.modes;
        let mut kept = self.modal_acceleration.clone();
        for (k, history) in kept.chunks_exact_mut(n).enumerate() {
            if tables.omegas[k % m] / TAU > band_hz {
                history.fill(0.0);
            }
        }
        let mut internal = vec![0.0; n * tables.order.len()];
        project_into(tables, n, &kept, &mut internal);
        reorder(tables, n, internal)
    }
}

/// Adds `Σ_i N_p φ_i x_{s,i}[n]` to `out[n * probes + p]` (internal
/// probe order) for the modal histories `x` (`[(s * modes + i) * samples + n]`).
fn project_into(tables: &RailTables, samples: usize, x: &[f64], out: &mut [f64]) {
    let np = tables.order.len();
    for (s, range) in tables.span_probes.iter().enumerate() {
        if range.is_empty() {
            continue;
        }
        for i in 0..tables.modes {
            let history = &x[(s * tables.modes + i) * samples..][..samples];
            let phi = &tables.probe_phi[i * np..][range.clone()];
            for (n, &q) in history.iter().enumerate() {
                if q != 0.0 {
                    let row = &mut out[n * np..][range.clone()];
                    for (o, p) in row.iter_mut().zip(phi) {
                        *o += q * p;
                    }
                }
            }
        }
    }
}

/// Internal probe order to the caller's.
fn reorder(tables: &RailTables, samples: usize, internal: Vec<f64>) -> Vec<f64> {
    if tables.order.iter().enumerate().all(|(a, &b)| a == b) {
        return internal;
    }
    let np = tables.order.len();
    let mut out = vec![0.0; internal.len()];
    for n in 0..samples {
        for (a, &b) in tables.order.iter().enumerate() {
            out[n * np + b] = internal[n * np + a];
        }
    }
    out
}

/// The response of `basis` to `run` at the probes of `tables`.
pub fn respond(
    tables: &RailTables,
    length: f64,
    run: &MovingForces<'_>,
) -> Result<ProbeResponse, SolveError> {
    if run.contacts.iter().any(|c| c.bogie.is_some()) {
        return Err(SolveError::ModelContract(
            "moving-force response of a train with vehicle DOFs".into(),
        ));
    }
    let m = tables.modes;
    let sm = run.spans * m;
    let samples = run.steps + 1;
    let np = tables.order.len();
    let dt = run.dt;
    let bridge_length = length * run.spans as f64;

    // Generalised forces (sample-major) and the residual at the probes.
    let mut force = vec![0.0; samples * sm];
    let mut displacement = vec![0.0; samples * np];
    let step_travel = run.speed * dt;
    for c in run.contacts {
        let rail = c.rail.index();
        let (phi, residual) = (&tables.phi[rail], &tables.residual[rail]);
        let x_at = |n: usize| run.start_position + run.speed * (n as f64 * dt) - c.offset;
        // The coupled loop's own test of being on the bridge, from the first
        // sample that can pass it.
        let first = ((c.offset - run.start_position) / step_travel).floor() - 1.0;
        let mut n = if first > 0.0 { first as usize } else { 0 };
        while n < samples {
            let x = x_at(n);
            if x >= bridge_length {
                break;
            }
            if x >= 0.0 {
                let s = ((x / length) as usize).min(run.spans - 1);
                let (k, w) = tables.locate((x - s as f64 * length).clamp(0.0, length));
                let p = -c.static_force;
                let (a, b) = (p * (1.0 - w), p * w);
                let f = &mut force[n * sm + s * m..][..m];
                for ((o, l), r) in f.iter_mut().zip(&phi[k * m..]).zip(&phi[(k + 1) * m..]) {
                    *o += a * l + b * r;
                }
                let range = tables.span_probes[s].clone();
                if !residual.is_empty() && !range.is_empty() {
                    let out = &mut displacement[n * np..][range.clone()];
                    let (l, r) = (
                        &residual[k * np..][range.clone()],
                        &residual[(k + 1) * np..][range],
                    );
                    for ((o, l), r) in out.iter_mut().zip(l).zip(r) {
                        *o += a * l + b * r;
                    }
                }
            }
            n += 1;
        }
    }

    let omegas = &tables.omegas;
    // Both mode-major: `[k * samples + n]`, k = s * modes + i.
    let mut q = vec![0.0; samples * sm];
    let mut modal_acceleration = vec![0.0; samples * sm];
    for k in 0..sm {
        let (omega, force) = (omegas[k % m], |n: usize| force[n * sm + k]);
        let (q, a) = (
            &mut q[k * samples..][..samples],
            &mut modal_acceleration[k * samples..][..samples],
        );
        if run.quasi_static {
            for (n, q) in q.iter_mut().enumerate() {
                *q = force(n) / (omega * omega);
            }
            continue;
        }
        let c = run.damping.coefficient(omega);
        let step = ExactStep::new(omega, c, dt);
        // At rest at t = 0; the force there (if any) accelerates the mode.
        let (mut u, mut v) = (0.0, 0.0);
        a[0] = force(0);
        for n in 1..samples {
            let (f0, f1) = (force(n - 1), force(n));
            if u == 0.0 && v == 0.0 && f0 == 0.0 && f1 == 0.0 {
                continue;
            }
            (u, v) = step.advance(u, v, f0, f1);
            q[n] = u;
            a[n] = f1 - c * v - omega * omega * u;
        }
    }
    project_into(tables, samples, &q, &mut displacement);
    if displacement.iter().any(|v| !v.is_finite()) {
        return Err(SolveError::Diverged {
            step: run.steps,
            t: run.steps as f64 * dt,
        });
    }
    Ok(ProbeResponse {
        samples,
        probes: np,
        displacement: reorder(tables, samples, displacement),
        modal_acceleration,
    })
}

#[cfg(test)]
mod tests {
    use crate::solver::output::SimulationOutput;
    use crate::solver::{
        BridgeOrigin, Control, PreparedBridge, moving_force_response, simulate_on,
    };
    use crate::spec::Spec;

    const TRAIN: &str = r#""train": {"kind": "moving_forces", "speed_kmh": 250, "axles": [
        {"offset": 0, "force": 150000}, {"offset": 2.5, "force": 150000},
        {"offset": 17, "force": 200000}]}"#;

    fn spec(bridge: &str, probes: &str, dx: f64) -> Spec {
        let json = format!(
            r#"{{"bridge": {bridge}, {TRAIN}, "irregularity": {{"kind": "none"}},
                "analysis": {{"solver": "modal", "lead_in": 0, "lead_out": 5, "tail": 0.2,
                              "dx": {dx}}},
                "outputs": {{"every": 1, "probes": {probes}}}}}"#
        );
        Spec::parse(json.as_bytes()).expect("test specs are valid")
    }

    fn column<'a>(out: &'a SimulationOutput, name: &str, p: usize) -> &'a [f64] {
        let s = out.series.iter().find(|s| s.name == name).unwrap();
        &s.columns[p].values
    }

    /// The largest difference between the coupled loop (Newmark) and the
    /// exact recursion on the same modal deck, relative to the loop's peak,
    /// over the probes: `[displacement, acceleration]` (the acceleration
    /// only without the residual, whose convective acceleration the loop
    /// adds and the modes kept leave out).
    fn difference(bridge: &str, probes: &str, dx: f64, residual: bool) -> [f64; 2] {
        let spec = spec(bridge, probes, dx);
        let bridge = PreparedBridge::prepare_with(&spec, residual).unwrap();
        let out = simulate_on(&bridge, BridgeOrigin::Reused, &spec, &mut |_| {
            Control::Continue
        })
        .unwrap();
        let (tables, response) = moving_force_response(&spec, &bridge, false)
            .unwrap()
            .expect("moving forces on a modal deck");
        let acceleration = response.acceleration(&tables, f64::INFINITY);
        let np = response.probes;
        assert_eq!(response.samples, out.series[0].t.len());
        let worst = |name: &str, fast: &[f64]| {
            (0..np)
                .map(|p| {
                    let slow = column(&out, name, p);
                    let peak = slow.iter().fold(0f64, |m, v| m.max(v.abs()));
                    assert!(peak > 0.0, "{name} at probe {p} is zero");
                    let worst = slow
                        .iter()
                        .enumerate()
                        .map(|(n, v)| (fast[n * np + p] - v).abs())
                        .fold(0f64, f64::max);
                    worst / peak
                })
                .fold(0f64, f64::max)
        };
        [
            worst("bridge_displacement", &response.displacement),
            if residual {
                f64::NAN
            } else {
                worst("bridge_acceleration", &acceleration)
            },
        ]
    }

    /// The coupled loop on a modal deck (Newmark, its contact system the
    /// identity for moving forces) converges to the exact recursion at
    /// Newmark's second order: halving the step divides the difference by
    /// 3.5 to 4.5, so nothing else (the tables' interpolation at h = L /
    /// 2048, the probes' order regrouped by span, on and off the rail
    /// lines, the residual) differs. On the plate the accelerations only
    /// agree to 5 %: its RPIM interpolation jumps where a node enters a
    /// support domain, which the loop samples at its steps and the table
    /// spreads over one interval.
    #[test]
    fn the_coupled_loop_converges_to_the_exact_recursion_on_two_spans() {
        let plate = r#"{"model": "plate", "spans": 2, "plate": {"nodes_x": 17, "nodes_y": 8}}"#;
        let plate_probes = r#"[{"span": 1, "x": 16, "y": 3.5}, {"span": 0, "x": 16, "y": 2.5},
            {"span": 0, "x": 9.3, "y": 4.0}, {"span": 1, "x": 20, "y": 1.0}]"#;
        let beam = r#"{"model": "beam", "spans": 2, "beam": {"elements_per_span": 16}}"#;
        let beam_probes = r#"[{"span": 1, "x": 16, "y": 1.0}, {"span": 0, "x": 9.3, "y": 1.0}]"#;
        let rate = |coarse: f64, fine: f64, what: &str| {
            let ratio = coarse / fine;
            assert!(
                (3.5..=4.5).contains(&ratio),
                "{what}: {coarse:e} then {fine:e}"
            );
        };
        for residual in [true, false] {
            let [w0, a0] = difference(beam, beam_probes, 0.1, residual);
            let [w1, a1] = difference(beam, beam_probes, 0.05, residual);
            rate(w0, w1, "beam displacement");
            if !residual {
                rate(a0, a1, "beam acceleration");
            }
            let [w0, _] = difference(plate, plate_probes, 0.1, residual);
            let [w1, a1] = difference(plate, plate_probes, 0.05, residual);
            rate(w0, w1, "plate displacement");
            if !residual {
                assert!(a1 < 0.05, "plate acceleration: {a1}");
            }
        }
    }

    /// The exact step against closed forms over 200 steps: a damped
    /// oscillator under a suddenly applied constant force, and an undamped
    /// one under a ramp `F = α t`, `q = α / ω² (t - sin(ω t) / ω)`; to 1e-10
    /// of the static deflection.
    #[test]
    fn the_exact_step_reproduces_step_and_ramp_responses() {
        let (omega, dt) = (2.0 * std::f64::consts::PI * 4.0, 0.003);
        let zeta: f64 = 0.05;
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let step = super::ExactStep::new(omega, 2.0 * zeta * omega, dt);
        let (mut q, mut v) = (0.0, 0.0);
        for n in 1..=200 {
            (q, v) = step.advance(q, v, 1.0, 1.0);
            let t = n as f64 * dt;
            let exact = (1.0
                - (-zeta * omega * t).exp()
                    * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()))
                / (omega * omega);
            assert!(
                (q - exact).abs() < 1e-10 / (omega * omega),
                "step at {t}: {q} against {exact}"
            );
        }
        let step = super::ExactStep::new(omega, 0.0, dt);
        let (mut q, mut v, alpha) = (0.0, 0.0, 3.0);
        for n in 1..=200 {
            let t = n as f64 * dt;
            (q, v) = step.advance(q, v, alpha * (t - dt), alpha * t);
            let exact = alpha / (omega * omega) * (t - (omega * t).sin() / omega);
            assert!(
                (q - exact).abs() < 1e-10 * alpha / (omega * omega),
                "ramp at {t}: {q} against {exact}"
            );
        }
    }

    /// A single axle crawling over the paper's beam: the static mid-span
    /// deflection `P L^3 / (48 EI)` (the elements' Hermite interpolation is
    /// exact at the nodes under nodal loads) to 1e-6 with the residual; the
    /// modes up to 100 Hz alone miss it by more than 0.1 %.
    #[test]
    fn the_quasi_static_response_is_the_static_deflection() {
        let json = r#"{"bridge": {"model": "beam"},
            "train": {"kind": "moving_forces", "speed_kmh": 5, "axles": [{"offset": 0, "force": 100000}]},
            "irregularity": {"kind": "none"},
            "analysis": {"solver": "modal", "lead_in": 0, "lead_out": 0, "dx": 0.1},
            "outputs": {"probes": [{"span": 0, "x": 16, "y": 1.0}]}}"#;
        let spec = Spec::parse(json.as_bytes()).unwrap();
        let b = &spec.bridge;
        let h = b.thickness.unwrap();
        let ei = b.youngs_modulus * b.width * h.powi(3) / 12.0;
        let exact = 100000.0 * b.span_length.powi(3) / (48.0 * ei);
        for (residual, tolerance) in [(true, 1e-6), (false, f64::INFINITY)] {
            let bridge = PreparedBridge::prepare_with(&spec, residual).unwrap();
            let (_, response) = moving_force_response(&spec, &bridge, true)
                .unwrap()
                .unwrap();
            let peak = response.displacement.iter().fold(0f64, |m, v| m.max(-v));
            let error = (peak - exact).abs() / exact;
            if residual {
                assert!(error < tolerance, "{peak} against {exact}: {error:e}");
            } else {
                assert!(
                    error > 1e-3,
                    "modes alone: {peak} against {exact}: {error:e}"
                );
            }
        }
    }
}
