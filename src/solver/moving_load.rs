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
//! ([`super::modal::ModalBasis::probe_residuals`]). Each mode is
//! integrated exactly for a force linear over each step ([`ExactStep`]),
//! so the only time discretisation is the sampling of `F_i` and of the
//! peaks; the coupled loop of `coupled.rs` (Newmark) on the same deck
//! converges to it as `(ω dt)²`.
//!
//! The mode shapes and the residual towards the probes are tabulated along
//! each rail line once per deck and probe set ([`RailTables`]: values at
//! `TABLE_INTERVALS + 1` equally spaced points), and resampled at the
//! distance a load travels in one step, `h = v dt`: every load then sits
//! at a fixed fraction between two resampled points for its whole
//! crossing, so its contribution to every mode and probe is one
//! contiguous `axpy` over the samples it spends on a span (linear
//! interpolation throughout, error `h²/8 max|f''|`). These load histories
//! depend on the train and `h` only, so the runs of one train at every
//! speed of a sweep (`dt = dx / v`, `h = dx`) share them. A run evaluates
//! no row of the span model: it costs `O(contacts × samples on a span ×
//! (modes + probes))` for the loads (once per train), `O(samples × modes)`
//! for the recursion (four modes side by side) and `O(samples × modes ×
//! probes)` for the probes (matrix products).

use std::f64::consts::TAU;

use faer::linalg::matmul::matmul;
use faer::{Accum, MatMut, MatRef, Par};

use super::SolveError;
use super::linear::all_finite;
use super::modal::{ModalBasis, ModalDamping};
use super::output::Probe;
use super::vector_state;
use crate::model::bridge::{InterpolationRow, SpanModel};
use crate::model::train::ContactPoint;

/// Intervals of the tables along a span: `h = L / 2048` (1.6 cm on the
/// paper's 32 m span, next to its 0.5 m elements or node spacing).
pub const TABLE_INTERVALS: usize = 2048;

/// The table index of both rails' sum (after the rails' own, 0 and 1).
const BOTH_RAILS: usize = 2;

/// A modal deck's modes, and its residual flexibility towards a set of
/// probes, along both rail lines; and the modes at the probes.
pub struct RailTables {
    /// Tells these tables from any other (unlike an address, never reused).
    id: u64,
    probes: Vec<Probe>,
    spans: usize,
    modes: usize,
    /// Circular frequencies of the modes, rad/s.
    omegas: Vec<f64>,
    length: f64,
    /// `φ_i` along each rail and their sum ([`BOTH_RAILS`]):
    /// `phi[table][i * points + k]` at `x = k L / TABLE_INTERVALS`.
    phi: [Vec<f64>; 3],
    /// `N(x_k) R N_p^T` along each rail and their sum:
    /// `residual[table][p * points + k]`; empty without the residual.
    residual: [Vec<f64>; 3],
    /// `N_p Φ`: `probe_phi[p * modes + i]`.
    probe_phi: Vec<f64>,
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
        let points = TABLE_INTERVALS + 1;
        let mut probe_phi = Vec::with_capacity(m * probes.len());
        let mut probe_rows = vec![InterpolationRow::new(); probes.len()];
        for (probe, row) in probes.iter().zip(&mut probe_rows) {
            span.deflection_row(probe.x, probe.y, row)?;
            probe_phi.extend(basis.project(row));
        }
        // Empty without the residual (every row's or none).
        let towards: Vec<_> = basis
            .probe_residuals(&probe_rows.iter().collect::<Vec<_>>())
            .into_iter()
            .filter(|r| !r.is_empty())
            .collect();
        let mut row = InterpolationRow::new();

        let mut phi = [Vec::new(), Vec::new(), Vec::new()];
        let mut residual = [Vec::new(), Vec::new(), Vec::new()];
        let mut band_row = Vec::new();
        for (rail, &y) in rail_y.iter().enumerate() {
            phi[rail] = vec![0.0; m * points];
            residual[rail] = vec![0.0; towards.len() * points];
            for k in 0..points {
                let x = (k as f64 * length / TABLE_INTERVALS as f64).min(length);
                span.deflection_row(x, y, &mut row)?;
                for (i, v) in basis.project(&row).into_iter().enumerate() {
                    phi[rail][i * points + k] = v;
                }
                if !towards.is_empty() {
                    basis.band_row(&row, &mut band_row)?;
                    for (p, r) in towards.iter().enumerate() {
                        residual[rail][p * points + k] =
                            band_row.iter().map(|&(b, v)| v * r[b]).sum();
                    }
                }
            }
        }
        let sum = |t: &[Vec<f64>; 3]| t[0].iter().zip(&t[1]).map(|(l, r)| l + r).collect();
        phi[BOTH_RAILS] = sum(&phi);
        residual[BOTH_RAILS] = sum(&residual);
        static TABLES: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
        Ok(Self {
            id: TABLES.fetch_add(1, std::sync::atomic::Ordering::Relaxed),
            probes: probes.to_vec(),
            spans,
            modes: m,
            omegas: basis.omegas().to_vec(),
            length,
            phi,
            residual,
            probe_phi,
        })
    }

    /// The probes, in the caller's order.
    pub fn probes(&self) -> &[Probe] {
        &self.probes
    }

    /// Whether these tables were made for `probes` on `spans` spans.
    pub fn fits(&self, spans: usize, probes: &[Probe]) -> bool {
        self.spans == spans && self.probes == probes
    }

    /// Memory held, bytes.
    pub fn bytes(&self) -> usize {
        let values: usize = self.phi.iter().chain(&self.residual).map(Vec::len).sum();
        8 * (values + self.probe_phi.len())
    }

    /// Whether the probes carry the residual of the modes left out.
    pub fn has_residual(&self) -> bool {
        !self.residual[0].is_empty()
    }

    /// Circular frequencies of the modes kept, rad/s.
    pub fn omegas(&self) -> &[f64] {
        &self.omegas
    }

    /// Table `table`'s functions (`phi` or `residual`), each resampled at
    /// `j h`, `j = 0..=L / h + 1` (0 past the span's end).
    #[inline(always)]
    fn resampled(&self, values: &[f64], h: f64) -> (Vec<f64>, usize) {
        let points = TABLE_INTERVALS + 1;
        let count = (self.length / h).floor() as usize + 2;
        let scale = TABLE_INTERVALS as f64 / self.length;
        let mut out = vec![0.0; values.len() / points * count];
        for (f, o) in values.chunks_exact(points).zip(out.chunks_exact_mut(count)) {
            for (j, o) in o.iter_mut().enumerate() {
                let u = j as f64 * h * scale;
                if u > TABLE_INTERVALS as f64 {
                    break;
                }
                let k = (u as usize).min(TABLE_INTERVALS - 1);
                let w = u - k as f64;
                *o = (1.0 - w) * f[k] + w * f[k + 1];
            }
        }
        (out, count)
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
    /// `c` and `ω²`, for the acceleration `F - c q' - ω² q`.
    damping: f64,
    stiffness: f64,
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
            damping: c,
            stiffness: omega * omega,
        }
    }
}

/// A downward force moving along one rail line, or along both with the
/// same force on each (a moving-force axle: one table for both).
#[derive(PartialEq)]
struct RailLoad {
    offset: f64,
    /// N on each rail it is on.
    force: f64,
    /// The table: a rail's index, or [`BOTH_RAILS`].
    table: usize,
}

/// The contact points as rail loads, pairing the two rails of an axle.
fn rail_loads(contacts: &[ContactPoint]) -> Vec<RailLoad> {
    let mut loads = Vec::with_capacity(contacts.len());
    let mut i = 0;
    while i < contacts.len() {
        let c = &contacts[i];
        let pair = contacts.get(i + 1).filter(|d| {
            d.offset == c.offset && d.static_force == c.static_force && d.rail != c.rail
        });
        loads.push(RailLoad {
            offset: c.offset,
            force: c.static_force,
            table: if pair.is_some() {
                BOTH_RAILS
            } else {
                c.rail.index()
            },
        });
        i += if pair.is_some() { 2 } else { 1 };
    }
    loads
}

/// One run of moving forces over the deck.
pub struct MovingForces<'a> {
    /// The train's contact points (moving forces: `static_force` only).
    pub contacts: &'a [ContactPoint],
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
/// Its buffers are reused by [`respond_into`] (a sweep's runs are alike).
#[derive(Default)]
pub struct ProbeResponse {
    pub samples: usize,
    /// `displacement[p * samples + n]`, m.
    pub displacement: Vec<f64>,
    /// `q_i` of every span's modes, sample after sample:
    /// `[n * stride + s * padded + i]` ([`modal_layout`]), so that a pass of
    /// [`advance_modes`] stores its lanes of one sample at once.
    modal_displacement: Vec<f64>,
    /// `q_i''`, the same layout.
    modal_acceleration: Vec<f64>,
    /// The probes' displacement and acceleration over one block of
    /// [`respond_blocks`], laid out as [`Block`].
    block: [Vec<f64>; 2],
    /// Those of the last run, which the next run of the train may share.
    loads: LoadHistories,
}

/// Samples in a block of [`respond_blocks`]: a block's modal and probe
/// buffers stay in the core's cache, where a whole history (megabytes on
/// a long train) would not.
pub const BLOCK: usize = 512;

/// Samples `start..start + len` of the response at `probes`:
/// `displacement[p * len + k]` (m) and `acceleration[p * len + k]` (m/s²,
/// the modes up to the band) at sample `start + k`.
pub struct Block<'a> {
    pub start: usize,
    pub len: usize,
    pub probes: &'a [Probe],
    pub displacement: &'a [f64],
    pub acceleration: &'a [f64],
}

/// The recursion's state of [`LANES`] modes between two blocks of samples:
/// `q`, `q'` and the force at the last sample.
#[derive(Clone, Copy, Default)]
struct LaneState {
    u: [f64; LANES],
    v: [f64; LANES],
    f0: [f64; LANES],
}

/// The loads' generalised forces and the probes' quasi-static residual
/// along one crossing, sample by sample. They depend on the tables, the
/// loads, the start and the distance a load travels in one step, `h = v
/// dt`, only: every speed of one train in a sweep (`dt = dx / v`) shares
/// them, and only the recursion and the probes are redone per run.
#[derive(Default)]
struct LoadHistories {
    key: Option<LoadKey>,
    /// Samples held: until every load has left the bridge (zero after).
    samples: usize,
    /// `force[(s * modes + i) * samples + n]`.
    force: Vec<f64>,
    /// `residual[p * samples + n]`; empty without the residual.
    residual: Vec<f64>,
}

/// What [`LoadHistories`] depend on.
struct LoadKey {
    /// [`RailTables::id`].
    tables: u64,
    loads: Vec<RailLoad>,
    start_position: f64,
    h: f64,
}

impl LoadKey {
    /// The same histories, to rounding: `v (dx / v)` is `dx` to an ulp or two.
    fn matches(&self, other: &LoadKey) -> bool {
        self.tables == other.tables
            && self.loads == other.loads
            && self.start_position == other.start_position
            && (self.h - other.h).abs() <= 1e-12 * self.h
    }
}

impl LoadHistories {
    /// The histories of `key` for `run` (whose `h` and start it carries).
    #[inline(always)]
    fn fill(&mut self, tables: &RailTables, run: &MovingForces<'_>, key: LoadKey) {
        let (m, spans, length) = (tables.modes, tables.spans, tables.length);
        let (np, dt, h) = (tables.probes.len(), run.dt, key.h);
        let bridge_length = length * spans as f64;
        let last = key.loads.iter().map(|l| l.offset).fold(0.0, f64::max);
        let samples = ((bridge_length + last - key.start_position) / h)
            .ceil()
            .max(0.0) as usize
            + 2;
        let mut used = [false; 3];
        for l in &key.loads {
            used[l.table] = true;
        }
        let resample = |t: &[Vec<f64>; 3]| -> [(Vec<f64>, usize); 3] {
            std::array::from_fn(|i| {
                if used[i] {
                    tables.resampled(&t[i], h)
                } else {
                    (Vec::new(), 0)
                }
            })
        };
        let (phi, residual) = (resample(&tables.phi), resample(&tables.residual));
        let reset = |v: &mut Vec<f64>, len: usize| {
            v.clear();
            v.resize(len, 0.0);
        };
        self.samples = samples;
        let (force, displacement) = (&mut self.force, &mut self.residual);
        reset(force, spans * m * samples);
        reset(
            displacement,
            if tables.has_residual() {
                np * samples
            } else {
                0
            },
        );
        for load in &key.loads {
            let x_at = |n: usize| key.start_position + run.speed * (n as f64 * dt) - load.offset;
            // The coupled loop's own test of being on the bridge, from the first
            // sample that can pass it.
            let first = ((load.offset - key.start_position) / h).floor() - 1.0;
            let mut n = if first > 0.0 { first as usize } else { 0 };
            while n < samples && x_at(n) < 0.0 {
                n += 1;
            }
            // One span at a time: the samples on it and the load's fixed
            // fraction between two resampled points.
            while n < samples {
                let x = x_at(n);
                if x >= bridge_length {
                    break;
                }
                let s = ((x / length) as usize).min(spans - 1);
                // The samples with x_at < end, from an estimate: x_at rises
                // with n, so the test is true and then false.
                let end = ((s + 1) as f64 * length).min(bridge_length);
                let mut count = (((end - x) / h).ceil().max(0.0) as usize).min(samples - n);
                while count > 0 && x_at(n + count - 1) >= end {
                    count -= 1;
                }
                while n + count < samples && x_at(n + count) < end {
                    count += 1;
                }
                let u = ((x - s as f64 * length) / h).max(0.0);
                let (j, w) = (u as usize, u.fract());
                let (a, b) = (-load.force * (1.0 - w), -load.force * w);
                let add = |out: &mut [f64], f: &[f64]| {
                    let len = out.len().min(f.len().saturating_sub(j + 1));
                    let (l, r) = (&f[j..][..len], &f[j + 1..][..len]);
                    for ((o, l), r) in out[..len].iter_mut().zip(l).zip(r) {
                        *o += a * l + b * r;
                    }
                };
                let (table, points) = (&phi[load.table].0, phi[load.table].1);
                for i in 0..m {
                    add(
                        &mut force[(s * m + i) * samples + n..][..count],
                        &table[i * points..][..points],
                    );
                }
                let (table, points) = (&residual[load.table].0, residual[load.table].1);
                if tables.has_residual() {
                    for (p, probe) in tables.probes.iter().enumerate() {
                        if probe.span == s {
                            add(
                                &mut displacement[p * samples + n..][..count],
                                &table[p * points..][..points],
                            );
                        }
                    }
                }
                n += count;
            }
        }
        self.key = Some(key);
    }
}

impl ProbeResponse {
    /// Every probe's acceleration history counting the modes up to
    /// `band_hz` (EN 1990 A2.4.4.2.1(4)P; the residual stands for modes
    /// above those kept), m/s², into `out` as `displacement` is laid out.
    pub fn accelerations(&self, tables: &RailTables, band_hz: f64, out: &mut Vec<f64>) {
        let (n, np) = (self.samples, tables.probes.len());
        // Every value is written: no zeros first.
        out.resize(np * n, 0.0);
        let band = band_modes(tables, band_hz);
        project(tables, &self.modal_acceleration, band, n, out);
    }
}

/// The response of the tabulated deck to `run` at the tables' probes,
/// into the buffers of `response`: every sample of `displacement` and of
/// the modal histories ([`ProbeResponse::accelerations`]).
pub fn respond_into(
    tables: &RailTables,
    run: &MovingForces<'_>,
    response: &mut ProbeResponse,
) -> Result<(), SolveError> {
    let samples = run.steps + 1;
    pulp::Arch::new().dispatch(Respond {
        tables,
        run,
        response,
        block: samples,
        band_hz: None,
        visit: &mut |_| {},
    })
}

/// [`respond_into`] [`BLOCK`] samples at a time, handing each block of the
/// probes' displacement and acceleration (modes up to `band_hz`) to
/// `visit`: the same values, without a whole history in memory (what a
/// sweep's peaks need). The response's history buffers are left as scratch.
pub fn respond_blocks(
    tables: &RailTables,
    run: &MovingForces<'_>,
    band_hz: f64,
    response: &mut ProbeResponse,
    visit: &mut dyn FnMut(Block<'_>),
) -> Result<(), SolveError> {
    pulp::Arch::new().dispatch(Respond {
        tables,
        run,
        response,
        block: BLOCK,
        band_hz: Some(band_hz),
        visit,
    })
}

/// [`respond_into`] compiled for the machine's widest SIMD: pulp's
/// dispatch calls `with_simd` inside a function with those features, and
/// everything it inlines (not a closure's body) vectorises with them.
struct Respond<'a> {
    tables: &'a RailTables,
    run: &'a MovingForces<'a>,
    response: &'a mut ProbeResponse,
    block: usize,
    band_hz: Option<f64>,
    visit: &'a mut dyn FnMut(Block<'_>),
}

impl pulp::WithSimd for Respond<'_> {
    type Output = Result<(), SolveError>;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> Self::Output {
        respond_inline(self)
    }
}

#[inline(always)]
fn respond_inline(
    Respond {
        tables,
        run,
        response,
        block,
        band_hz,
        visit,
    }: Respond<'_>,
) -> Result<(), SolveError> {
    if run.contacts.iter().any(|c| c.bogie.is_some()) {
        return Err(SolveError::ModelContract(
            "moving-force response of a train with vehicle DOFs".into(),
        ));
    }
    let (m, spans) = (tables.modes, tables.spans);
    let samples = run.steps + 1;
    let np = tables.probes.len();
    let dt = run.dt;
    let key = LoadKey {
        tables: tables.id,
        loads: rail_loads(run.contacts),
        start_position: run.start_position,
        h: run.speed * dt,
    };
    if !response.loads.key.as_ref().is_some_and(|k| k.matches(&key)) {
        response.loads.fill(tables, run, key);
    }
    let band = band_hz.map_or(0, |hz| band_modes(tables, hz));

    // Every value of the buffers is written below: no zeros first.
    response.samples = samples;
    let block = block.clamp(1, samples);
    let (loads, held) = (&response.loads, response.loads.samples.min(samples));
    let (q, a) = (
        &mut response.modal_displacement,
        &mut response.modal_acceleration,
    );
    let (padded, stride) = modal_layout(tables);
    q.resize(stride * block, 0.0);
    a.resize(stride * block, 0.0);
    let [block_displacement, block_acceleration] = &mut response.block;
    // A whole history goes straight to `displacement`; blocks to scratch.
    let displacement = if block == samples {
        &mut response.displacement
    } else {
        block_displacement
    };
    displacement.resize(np * block, 0.0);
    block_acceleration.resize(if band > 0 { np * block } else { 0 }, 0.0);
    let omegas = &tables.omegas;
    let steps: Vec<ExactStep> = omegas
        .iter()
        .map(|&w| ExactStep::new(w, run.damping.coefficient(w), dt))
        .collect();
    let groups = m.div_ceil(LANES);
    let mut states = vec![LaneState::default(); spans * groups];
    for start in (0..samples).step_by(block) {
        let len = block.min(samples - start);
        let (q, a) = (&mut q[..stride * len], &mut a[..stride * len]);
        if run.quasi_static {
            for (row, f) in loads.force.chunks_exact(loads.samples).enumerate() {
                let (s, i) = (row / m, row % m);
                let stiffness = omegas[i] * omegas[i];
                for (k, n) in (start..start + len).enumerate() {
                    q[k * stride + s * padded + i] = if n < held { f[n] / stiffness } else { 0.0 };
                }
            }
            a.fill(0.0);
        } else {
            for s in 0..spans {
                for (g, first) in (0..m).step_by(LANES).enumerate() {
                    let rows = (s * m + first)..(s * m + (first + LANES).min(m));
                    advance_modes(
                        &steps[first..],
                        (&loads.force[..], loads.samples),
                        &mut states[s * groups + g],
                        (q, a),
                        (rows, s * padded + first, stride),
                        start..start + len,
                    );
                }
            }
        }

        // w_p = Σ_i (N_p φ_i) q_i, plus the residual while the loads are on.
        let displacement = &mut displacement[..np * len];
        project(tables, q, m, len, displacement);
        if !loads.residual.is_empty() && start < held {
            let rows = loads.residual.chunks_exact(loads.samples);
            for (w, r) in displacement.chunks_exact_mut(len).zip(rows) {
                for (w, r) in w.iter_mut().zip(&r[start..held]) {
                    *w += r;
                }
            }
        }
        if !all_finite(displacement) {
            return Err(SolveError::Diverged {
                step: run.steps,
                t: run.steps as f64 * dt,
            });
        }
        let acceleration = &mut block_acceleration[..if band > 0 { np * len } else { 0 }];
        if band > 0 {
            project(tables, a, band, len, acceleration);
        }
        visit(Block {
            start,
            len,
            probes: &tables.probes,
            displacement,
            acceleration,
        });
    }
    Ok(())
}

/// How many modes of `tables` are at most `band_hz`: the modes are in
/// ascending order, so the band's are the first.
fn band_modes(tables: &RailTables, band_hz: f64) -> usize {
    tables
        .omegas
        .iter()
        .take_while(|&&w| w / TAU <= band_hz)
        .count()
}

/// `(padded, stride)` of the modal buffers of `tables`: a span's modes
/// padded to whole passes of [`LANES`], and the spans' together.
fn modal_layout(tables: &RailTables) -> (usize, usize) {
    let padded = tables.modes.div_ceil(LANES) * LANES;
    (padded, tables.spans * padded)
}

/// Modes a pass of [`advance_modes`] takes together.
const LANES: usize = 4;

/// Up to [`LANES`] modes over samples `range`, from `state` (from rest at
/// sample 0) and their `steps`: the force history of mode `l` is row
/// `rows.start + l` of `force`, `force[r * held..][..held]`, zero after;
/// its displacement goes to `q[k * stride + column + l]` and its
/// acceleration `F - c q' - ω² q` to `a` (`k` the sample in the block; all
/// [`LANES`] lanes are written, zero past the modes). The recursions are
/// independent and advance side by side, so that they vectorise.
#[inline(always)]
fn advance_modes(
    steps: &[ExactStep],
    (force, held): (&[f64], usize),
    state: &mut LaneState,
    (q, a): (&mut [f64], &mut [f64]),
    (rows, column, stride): (std::ops::Range<usize>, usize, usize),
    range: std::ops::Range<usize>,
) {
    let k = rows.len();
    let lane = |f: &dyn Fn(&ExactStep) -> f64| -> [f64; LANES] {
        std::array::from_fn(|l| steps.get(l).filter(|_| l < k).map_or(0.0, f))
    };
    let (p00, p01) = (lane(&|e| e.phi[0][0]), lane(&|e| e.phi[0][1]));
    let (p10, p11) = (lane(&|e| e.phi[1][0]), lane(&|e| e.phi[1][1]));
    let (g00, g01) = (lane(&|e| e.g0[0]), lane(&|e| e.g0[1]));
    let (g10, g11) = (lane(&|e| e.g1[0]), lane(&|e| e.g1[1]));
    let (c, w2) = (lane(&|e| e.damping), lane(&|e| e.stiffness));
    let f = |l: usize, n: usize| {
        if n < held {
            force[(rows.start + l) * held + n]
        } else {
            0.0
        }
    };
    let LaneState {
        mut u,
        mut v,
        mut f0,
    } = *state;
    let mut first = range.start;
    if first == 0 {
        (u, v, f0) = ([0.0; LANES], [0.0; LANES], [0.0; LANES]);
        for (l, f0) in f0.iter_mut().enumerate().take(k) {
            *f0 = f(l, 0);
        }
        // At rest at t = 0: the force there (if any) accelerates the mode.
        q[column..][..LANES].fill(0.0);
        a[column..][..LANES].copy_from_slice(&f0);
        first = 1;
    }
    for n in first..range.end {
        let mut f1 = [0.0; LANES];
        for (l, f1) in f1.iter_mut().enumerate().take(k) {
            *f1 = f(l, n);
        }
        let mut acceleration = [0.0; LANES];
        for l in 0..LANES {
            let un = p00[l] * u[l] + p01[l] * v[l] + g00[l] * f0[l] + g10[l] * f1[l];
            let vn = p10[l] * u[l] + p11[l] * v[l] + g01[l] * f0[l] + g11[l] * f1[l];
            (u[l], v[l]) = (un, vn);
            acceleration[l] = f1[l] - c[l] * vn - w2[l] * un;
        }
        let at = (n - range.start) * stride + column;
        q[at..][..LANES].copy_from_slice(&u);
        a[at..][..LANES].copy_from_slice(&acceleration);
        f0 = f1;
    }
    *state = LaneState { u, v, f0 };
}

/// `out_p = Σ_{i < modes} (N_p φ_i) x_i` for every probe `p` of `tables`,
/// `x` laid out as `ProbeResponse::modal_displacement`, `out` as its
/// `displacement`: one product per run of probes on one span.
fn project(tables: &RailTables, x: &[f64], modes: usize, samples: usize, out: &mut [f64]) {
    let (m, np) = (tables.modes, tables.probes.len());
    let (padded, stride) = modal_layout(tables);
    let x = MatRef::from_row_major_slice(&x[..samples * stride], samples, stride);
    let phi = MatRef::from_column_major_slice(&tables.probe_phi, m, np);
    let mut start = 0;
    while start < np {
        let s = tables.probes[start].span;
        let len = tables.probes[start..]
            .iter()
            .take_while(|p| p.span == s)
            .count();
        let out = MatMut::from_column_major_slice_mut(
            &mut out[start * samples..][..len * samples],
            samples,
            len,
        );
        matmul(
            out,
            Accum::Replace,
            x.subcols(s * padded, modes),
            phi.subcols(start, len).subrows(0, modes),
            1.0,
            Par::Seq,
        );
        start += len;
    }
    vector_state::clear();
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
        let mut response = super::ProbeResponse::default();
        let tables = moving_force_response(&spec, &bridge, false, &mut response)
            .unwrap()
            .expect("moving forces on a modal deck");
        let n = response.samples;
        assert_eq!(n, out.series[0].t.len());
        let np = tables.probes().len();
        let mut acceleration = Vec::new();
        response.accelerations(&tables, f64::INFINITY, &mut acceleration);
        let worst = |name: &str, fast: &[f64]| {
            (0..np)
                .map(|p| {
                    let slow = column(&out, name, p);
                    let peak = slow.iter().fold(0f64, |m, v| m.max(v.abs()));
                    assert!(peak > 0.0, "{name} at probe {p} is zero");
                    let worst = slow
                        .iter()
                        .zip(&fast[p * n..][..n])
                        .map(|(v, f)| (f - v).abs())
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
    /// 3.5 to 4.5, so nothing else (the tables' interpolation, probes on
    /// both spans, on and off the rail lines, the residual) differs. On the plate the accelerations only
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

    /// The exact step against closed forms over 200 steps, two modes in one
    /// pass, in three blocks: a damped oscillator under a suddenly applied
    /// constant force, and an undamped one under a ramp `F = α t`, `q = α /
    /// ω² (t - sin(ω t) / ω)`, `q'' = α sin(ω t) / ω`; to 1e-10 of the
    /// static deflection.
    #[test]
    fn the_exact_step_reproduces_step_and_ramp_responses() {
        let (omega, dt) = (2.0 * std::f64::consts::PI * 4.0, 0.003);
        let zeta: f64 = 0.05;
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        // Two modes in one pass: a suddenly applied unit force on a damped
        // oscillator, and a ramp `F = alpha t` on an undamped one.
        let steps = [
            super::ExactStep::new(omega, 2.0 * zeta * omega, dt),
            super::ExactStep::new(omega, 0.0, dt),
        ];
        let (samples, alpha) = (201, 3.0);
        let force: Vec<f64> = (0..samples)
            .map(|_| 1.0)
            .chain((0..samples).map(|n| alpha * n as f64 * dt))
            .collect();
        // In blocks of uneven length, each resuming from the last's state.
        let (mut q, mut a) = (vec![0.0; 2 * samples], vec![0.0; 2 * samples]);
        let mut state = super::LaneState::default();
        let stride = super::LANES;
        for range in [0..7, 7..64, 64..samples] {
            let len = range.len();
            let (mut qb, mut ab) = (vec![0.0; stride * len], vec![0.0; stride * len]);
            let block = (&mut qb[..], &mut ab[..]);
            let layout = (0..2, 0, stride);
            let history = (&force[..], samples);
            super::advance_modes(&steps, history, &mut state, block, layout, range.clone());
            for (k, n) in range.enumerate() {
                for row in 0..2 {
                    q[row * samples + n] = qb[k * stride + row];
                    a[row * samples + n] = ab[k * stride + row];
                }
                assert_eq!(qb[k * stride + 2..][..2], [0.0; 2], "lanes past the modes");
            }
        }
        let scale = 1.0 / (omega * omega);
        for n in 1..samples {
            let t = n as f64 * dt;
            let step = (1.0
                - (-zeta * omega * t).exp()
                    * ((wd * t).cos() + zeta / (1.0 - zeta * zeta).sqrt() * (wd * t).sin()))
                * scale;
            assert!(
                (q[n] - step).abs() < 1e-10 * scale,
                "step at {t}: {} against {step}",
                q[n]
            );
            let ramp = alpha * scale * (t - (omega * t).sin() / omega);
            let ramp_acceleration = alpha * (omega * t).sin() / omega;
            assert!(
                (q[samples + n] - ramp).abs() < 1e-10 * alpha * scale,
                "ramp at {t}: {} against {ramp}",
                q[samples + n]
            );
            assert!(
                (a[samples + n] - ramp_acceleration).abs() < 1e-10 * alpha / omega,
                "ramp acceleration at {t}: {} against {ramp_acceleration}",
                a[samples + n]
            );
        }
    }

    /// One train at three speeds through one reused response: the speeds
    /// share their load histories (`LoadHistories`, `h = v dt = dx`), and
    /// each run is a fresh response's to rounding.
    #[test]
    fn a_reused_response_matches_a_fresh_one() {
        let at = |speed: f64| {
            let json = format!(
                r#"{{"bridge": {{"model": "beam", "spans": 2}}, "irregularity": {{"kind": "none"}},
                    "train": {{"kind": "moving_forces", "speed_kmh": {speed}, "axles": [
                        {{"offset": 0, "force": 150000}}, {{"offset": 2.5, "force": 150000}},
                        {{"offset": 17, "force": 200000}}]}},
                    "analysis": {{"solver": "modal", "lead_in": 0, "lead_out": 5, "tail": 0.2}}}}"#
            );
            Spec::parse(json.as_bytes()).expect("test specs are valid")
        };
        let bridge = PreparedBridge::prepare(&at(200.0)).unwrap();
        let mut shared = super::ProbeResponse::default();
        let (mut a, mut b) = (Vec::new(), Vec::new());
        for speed in [200.0, 290.0, 200.0] {
            let spec = at(speed);
            let tables = moving_force_response(&spec, &bridge, false, &mut shared)
                .unwrap()
                .unwrap();
            let mut fresh = super::ProbeResponse::default();
            moving_force_response(&spec, &bridge, false, &mut fresh).unwrap();
            assert_eq!(shared.samples, fresh.samples);
            shared.accelerations(&tables, f64::INFINITY, &mut a);
            fresh.accelerations(&tables, f64::INFINITY, &mut b);
            for (x, y) in [(&shared.displacement, &fresh.displacement), (&a, &b)] {
                let peak = y.iter().fold(0f64, |m, v| m.max(v.abs()));
                let worst = x
                    .iter()
                    .zip(y.iter())
                    .fold(0f64, |m, (x, y)| m.max((x - y).abs()));
                assert!(
                    peak > 0.0 && worst <= 1e-12 * peak,
                    "{speed} km/h: {worst} of {peak}"
                );
            }
        }
    }

    /// The response block by block (`respond_blocks`, several blocks and a
    /// short last one) is the whole history's (`respond_into`) to rounding,
    /// on two spans with the residual, for displacement and acceleration.
    #[test]
    fn blocks_of_the_response_are_the_whole_history() {
        let json = r#"{"bridge": {"model": "beam", "spans": 2}, "irregularity": {"kind": "none"},
            "train": {"kind": "moving_forces", "speed_kmh": 250, "axles": [
                {"offset": 0, "force": 150000}, {"offset": 2.5, "force": 150000},
                {"offset": 17, "force": 200000}]},
            "analysis": {"solver": "modal", "lead_in": 0, "lead_out": 5, "tail": 0.2}}"#;
        let spec = Spec::parse(json.as_bytes()).unwrap();
        let bridge = PreparedBridge::prepare(&spec).unwrap();
        let band = 40.0;
        let mut whole = super::ProbeResponse::default();
        let tables = moving_force_response(&spec, &bridge, false, &mut whole)
            .unwrap()
            .unwrap();
        let n = whole.samples;
        assert!(n > 2 * super::BLOCK && n % super::BLOCK != 0, "{n} samples");
        let mut acceleration = Vec::new();
        whole.accelerations(&tables, band, &mut acceleration);
        let np = tables.probes().len();
        let (mut d, mut a) = (vec![f64::NAN; np * n], vec![f64::NAN; np * n]);
        let mut blocks = super::ProbeResponse::default();
        crate::solver::moving_force_blocks(&spec, &bridge, band, &mut blocks, &mut |b| {
            for p in 0..np {
                d[p * n + b.start..][..b.len]
                    .copy_from_slice(&b.displacement[p * b.len..][..b.len]);
                a[p * n + b.start..][..b.len]
                    .copy_from_slice(&b.acceleration[p * b.len..][..b.len]);
            }
        })
        .unwrap()
        .unwrap();
        assert!(
            d.iter().chain(&a).all(|v| v.is_finite()),
            "every sample in a block"
        );
        for (x, y) in [(&d, &whole.displacement), (&a, &acceleration)] {
            let peak = y.iter().fold(0f64, |m, v| m.max(v.abs()));
            let worst = x
                .iter()
                .zip(y.iter())
                .fold(0f64, |m, (x, y)| m.max((x - y).abs()));
            assert!(peak > 0.0 && worst <= 1e-12 * peak, "{worst} of {peak}");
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
            let mut response = super::ProbeResponse::default();
            moving_force_response(&spec, &bridge, true, &mut response)
                .unwrap()
                .expect("moving forces on a modal deck");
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
