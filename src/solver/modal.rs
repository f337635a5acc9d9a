//! The modal deck (`analysis.solver: "modal"`): each span's response as the
//! superposition of its lowest `M`-normalised modes `Φ`, `ω_i`, plus the
//! quasi-static contribution of the modes left out.
//!
//! Modal coordinates. `u = Φ q` turns `M u'' + C u' + K u = f` into
//! `q_i'' + c_i q_i' + ω_i² q_i = φ_i^T f`, with `c_i = a + b ω_i²` for
//! Rayleigh damping `C = a M + b K` (diagonal in modal space) or `c_i = 2 ζ
//! ω_i` for the same ratio in every mode (EN 1991-2 Table 6.6). The same
//! Newmark rule per mode gives `q_new = q_0 + h_i φ_i^T f`,
//! `h_i = 1 / (ω_i² + a0 + a1 c_i)`, `q_0 = h_i (p_i + c_i r_i)` from the inertia and damping
//! histories `p, r` of the mode: with every mode kept this is the direct
//! solver exactly (Newmark commutes with the modal transformation).
//!
//! Residual flexibility. The modes left out respond quasi-statically to the
//! wheel loads: their deflection under the wheels is `y_r = N R N^T f`,
//! `R = K^-1 - Φ Ω^-2 Φ^T` on the rail-line DOFs ("the band"; `K^-1` there is
//! computed once per deck), `f` the net wheel loads of this step. It has no
//! mass and no history: it adds to the deflection the primary springs see
//! (not to the velocity the dampers see), so the contact-space system of
//! `coupled.rs` gains `R` beside the modal flexibility `N Φ diag(h) Φ^T N^T`,
//! with no time derivative of the residual anywhere in the loop (a Newmark
//! velocity and acceleration of `y_r`, fed to the wheel masses, grew without
//! bound with few modes). What a wheel's mass and a probe's acceleration
//! do see of it is its convective acceleration: the residual bowl a load
//! carries along at speed `v` accelerates a point it passes by
//! `v² ∂²/∂x² (N_p R N^T) f` (`locate`: a second difference of the load's
//! rows one step's travel apart, on one support of the interpolation). On a
//! plate at the paper's resolution this is what the modes miss near the
//! rail lines as the wheels pass (MODEL.md, Modal superposition). A probe's
//! displacement adds its residual `N_p R N^T f` (`K^-1` on the probe's
//! DOFs); its acceleration is the modes kept plus that convective term,
//! the band the results report.
//!
//! Cost of a step: `O(modes x wheels)` for the modes, and for the residual
//! `O(terms²)` per pair of wheels (`N R N^T` from a block per pair of
//! pieces of the rail tables, `terms` Chebyshev terms per piece, built when
//! a run first meets the pair; `O(row x terms)` or `O(row²)` with a row off
//! the tables) and `O(terms x probes)` per wheel for the probes: no sparse
//! solve and no sparse product.

mod rail_table;

use std::collections::HashMap;
use std::sync::{Arc, Mutex};

use faer::Mat;
use faer::sparse::SparseColMat;

use super::SolveError;
use super::deck::{Band, BoundContact, BoundRow, DeckResponse, flexibility_matrix};
use super::eigen::{DENSE_LIMIT, EigenError, Modes, lowest_modes_factored, modes_through_factored};
use super::linear::{ColumnSolve, SymmetricFactor, dot, symmetric_spmv_add};
use super::mirror::{MirrorBasis, MirrorFactor, span_basis};
use super::newmark::Newmark;
use super::output::RayleighCoefficients;
use crate::model::bridge::{InterpolationRow, SpanModel};
use crate::parallel;
use rail_table::{Curvature, LineProducts, Located, RailPoint, RailRows, ResidualPairs};

/// Which modes of a span are kept.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModeSelection {
    /// The lowest `n` modes.
    Count(usize),
    /// Every mode up to this frequency, Hz (at least the lowest one).
    MaxFrequency(f64),
}

/// Damping of the modes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ModalDamping {
    /// `C = a M + b K`: `c_i = a + b ω_i²` (the same C as `direct`).
    Rayleigh(RayleighCoefficients),
    /// The same damping ratio in every mode: `c_i = 2 ζ ω_i`.
    Uniform(f64),
}

impl ModalDamping {
    /// `c_i = 2 ζ_i ω_i` of a mode at `omega`, 1/s.
    pub fn coefficient(&self, omega: f64) -> f64 {
        match *self {
            ModalDamping::Rayleigh(r) => r.a + r.b * omega * omega,
            ModalDamping::Uniform(zeta) => 2.0 * zeta * omega,
        }
    }
}

impl ModeSelection {
    /// The lowest modes of `span` this selection needs, and at least
    /// `min_count` ([`Self::keep`] then picks), with the factor of the
    /// span's `K` when `residual` or the sparse eigensolve (more than
    /// [`DENSE_LIMIT`] DOFs) needs one, so that both share it.
    ///
    /// `basis` is the span's mirror basis ([`span_basis`]). A span with a
    /// mirror (`mirror.rs`) is solved block by block, each on its own
    /// thread: every mode is even or odd, so the lowest modes of the span
    /// are the lowest of the two blocks' lowest, and a block's factor and
    /// solves cost about a quarter of the whole span's.
    pub fn solve(
        &self,
        span: &dyn SpanModel,
        basis: &MirrorBasis,
        min_count: usize,
        residual: bool,
    ) -> Result<(Modes, Option<MirrorFactor>), EigenError> {
        let (k, m) = (span.stiffness(), span.mass());
        if !residual && span.dofs() <= DENSE_LIMIT {
            return Ok((self.solve_matrices(k, m, min_count, None)?, None));
        }
        // Lanczos on the factor where the whole span is too large for the
        // dense path, even in blocks that are not.
        let sparse = span.dofs() > DENSE_LIMIT;
        let not_positive = |_| EigenError::NotPositiveDefinite("stiffness");
        if basis.blocks().len() == 1 {
            let factor = MirrorFactor::new(k, basis.clone()).map_err(not_positive)?;
            let modes = self.solve_matrices(k, m, min_count, sparse.then_some(&factor))?;
            return Ok((modes, Some(factor)));
        }
        let blocks: Vec<usize> = (0..basis.blocks().len()).collect();
        let solved = parallel::map(&blocks, |&b| {
            let (kb, factor) = MirrorFactor::factored_block(basis, b, k).map_err(not_positive)?;
            let mb = basis.diagonal_block(b, &[(1.0, m)]);
            let modes = self.solve_matrices(&kb, &mb, min_count, sparse.then_some(&factor))?;
            Ok((modes, factor))
        })
        .into_iter()
        .collect::<Result<Vec<(Modes, SymmetricFactor)>, EigenError>>()?;
        // Both blocks' modes by increasing frequency, as DOF vectors Q t.
        let mut order: Vec<(f64, usize, usize)> = solved
            .iter()
            .enumerate()
            .flat_map(|(b, (modes, _))| {
                modes
                    .omegas
                    .iter()
                    .enumerate()
                    .map(move |(i, &w)| (w, b, i))
            })
            .collect();
        order.sort_by(|x, y| x.0.total_cmp(&y.0));
        let n = span.dofs();
        let mut shapes = Mat::<f64>::zeros(n, order.len());
        let (mut t, mut x) = (vec![0.0; n], vec![0.0; n]);
        for (c, &(_, b, i)) in order.iter().enumerate() {
            let range = basis.blocks()[b].clone();
            t.fill(0.0);
            for (r, v) in t[range].iter_mut().enumerate() {
                *v = solved[b].0.shapes[(r, i)];
            }
            basis.to_dofs(&t, &mut x);
            for (r, v) in x.iter().enumerate() {
                shapes[(r, c)] = *v;
            }
        }
        let omegas = order.iter().map(|&(w, _, _)| w).collect();
        let factors = solved.into_iter().map(|(_, factor)| factor).collect();
        Ok((
            Modes { omegas, shapes },
            Some(MirrorFactor::from_blocks(basis.clone(), factors)),
        ))
    }

    /// The modes of `K phi = omega^2 M phi` this selection needs and at
    /// least `min_count` (both at most the DOFs): by Lanczos on `factor` of
    /// `K` if given, else densely (or by Lanczos past [`DENSE_LIMIT`]).
    fn solve_matrices(
        &self,
        k: &SparseColMat<usize, f64>,
        m: &SparseColMat<usize, f64>,
        min_count: usize,
        factor: Option<&dyn ColumnSolve>,
    ) -> Result<Modes, EigenError> {
        let n = k.nrows();
        let min_count = min_count.min(n);
        match *self {
            ModeSelection::Count(count) => {
                lowest_modes_factored(k, m, factor, count.clamp(1, n).max(min_count))
            }
            ModeSelection::MaxFrequency(hz) => modes_through_factored(
                k,
                m,
                factor,
                min_count.max(1),
                2.0 * std::f64::consts::PI * hz,
            ),
        }
    }

    /// The modes of `all` (the lowest of a span, increasing) this selection keeps.
    pub fn keep(&self, all: &Modes) -> Modes {
        let keep = match *self {
            ModeSelection::Count(count) => count.clamp(1, all.omegas.len()),
            ModeSelection::MaxFrequency(hz) => {
                let limit = 2.0 * std::f64::consts::PI * hz;
                all.omegas.iter().filter(|&&w| w <= limit).count().max(1)
            }
        };
        Modes {
            omegas: all.omegas[..keep].to_vec(),
            shapes: all.shapes.subcols(0, keep).to_owned(),
        }
    }
}

/// The constant modal data of one span: its modes, their values on the rail
/// lines, and the residual flexibility there.
pub struct ModalBasis {
    modes: Modes,
    band: Band,
    /// `Φ` on the band, row-major: `phi_band[b * m + i]`.
    phi_band: Vec<f64>,
    /// `R = (K^-1 - Φ Ω^-2 Φ^T)` on the band, row-major; `None` without the
    /// residual correction.
    residual: Option<Vec<f64>>,
    /// `K`'s factor, for the residual at probes off the rail lines.
    stiffness: Option<MirrorFactor>,
    /// `r_p` of the probes seen so far, by their deflection row (the same
    /// probes come back run after run); at most [`PROBE_CACHE_ENTRIES`].
    probe_residuals: Mutex<HashMap<ProbeKey, Arc<Vec<f64>>>>,
    /// The residual blocks between pieces that finished runs built: the
    /// next run starts from them (they depend on the deck alone), and runs
    /// at the same time build their own.
    pairs: Mutex<Option<ResidualPairs>>,
    /// The rows along the rail lines (`rail_table.rs`); `None` if they
    /// could not be tabulated, and the rows are then evaluated exactly.
    rails: Option<RailRows>,
}

/// Rows longer than this are tabulated along the rail lines.
const TABULATED_ROW_ENTRIES: usize = 8;

/// How many probes' residual rows a basis keeps (each `8 x band` bytes).
const PROBE_CACHE_ENTRIES: usize = 256;

/// A deflection row, bit for bit.
type ProbeKey = Vec<(usize, u64)>;

impl ModalBasis {
    /// The modes `selection` keeps and, with `residual`, the residual
    /// flexibility of the rest on the rail lines at `rail_y`.
    pub fn new(
        span: &dyn SpanModel,
        rail_y: [f64; 2],
        selection: ModeSelection,
        residual: bool,
    ) -> Result<Self, SolveError> {
        let (all, factor) = selection.solve(span, &span_basis(span), 1, residual)?;
        Self::with_factor(
            span,
            rail_y,
            selection.keep(&all),
            factor.filter(|_| residual),
        )
    }

    /// The basis of `modes` (the lowest of the span, increasing) and the
    /// residual flexibility of the rest on the rail lines from `stiffness`,
    /// the factor of the span's `K` (the one the eigensolve used); `None`
    /// leaves the residual out. `K^-1` on the band is [`MirrorFactor::inverse_block`].
    pub fn with_factor(
        span: &dyn SpanModel,
        rail_y: [f64; 2],
        modes: Modes,
        stiffness: Option<MirrorFactor>,
    ) -> Result<Self, SolveError> {
        let band = Band::new(span, rail_y);
        let nm = modes.omegas.len();
        let phi_band: Vec<f64> = band
            .dofs
            .iter()
            .flat_map(|&dof| (0..nm).map(move |i| (dof, i)))
            .map(|(dof, i)| modes.shapes[(dof, i)])
            .collect();
        let residual = stiffness.as_ref().map(|factor| {
            let nb = band.len();
            let inverse = factor.inverse_block(&band.dofs);
            // R = K^-1 - Φ Ω^-2 Φ^T on the band, one triangle and its mirror.
            let scaled: Vec<f64> = phi_band
                .chunks_exact(nm.max(1))
                .flat_map(|row| row.iter().zip(&modes.omegas).map(|(p, w)| p / (w * w)))
                .collect();
            let mut r = vec![0.0; nb * nb];
            for bi in 0..nb {
                let scaled_i = &scaled[bi * nm..(bi + 1) * nm];
                for bj in bi..nb {
                    let value =
                        inverse[(bi, bj)] - dot(scaled_i, &phi_band[bj * nm..(bj + 1) * nm]);
                    r[bi * nb + bj] = value;
                    r[bj * nb + bi] = value;
                }
            }
            r
        });
        // A beam's rows (4 entries) are cheaper to evaluate than to look up.
        let mut row = InterpolationRow::new();
        span.deflection_row(span.length() / 2.0, rail_y[0], &mut row)?;
        let rails = (row.len() > TABULATED_ROW_ENTRIES)
            .then(|| RailRows::new(span, rail_y, &band, &phi_band, nm, residual.as_deref()).ok())
            .flatten();
        Ok(Self {
            modes,
            band,
            phi_band,
            residual,
            stiffness,
            probe_residuals: Mutex::default(),
            pairs: Mutex::default(),
            rails,
        })
    }

    /// Circular frequencies of the modes kept, rad/s, increasing.
    pub fn omegas(&self) -> &[f64] {
        &self.modes.omegas
    }

    /// Whether the residual flexibility of the modes left out is included.
    pub fn has_residual(&self) -> bool {
        self.residual.is_some()
    }

    /// Memory held, bytes.
    pub fn bytes(&self) -> usize {
        let shapes = self.modes.shapes.nrows() * self.modes.shapes.ncols();
        let residual = self.residual.as_ref().map_or(0, Vec::len);
        let factor = self.stiffness.as_ref().map_or(0, |f| f.len_values());
        let probes = if self.has_residual() {
            PROBE_CACHE_ENTRIES * self.band.len()
        } else {
            0
        };
        let pairs = match &self.rails {
            Some(rails) if self.has_residual() => rails.most_pair_values(),
            _ => 0,
        };
        8 * (shapes
            + self.phi_band.len()
            + residual
            + factor
            + self.modes.omegas.len()
            + probes
            + pairs)
            + self.band.bytes()
            + self.rails.as_ref().map_or(0, RailRows::bytes)
    }

    fn modes(&self) -> usize {
        self.modes.omegas.len()
    }

    /// The residual blocks a finished run left, else new ones (`None`
    /// without rail tables or residual).
    fn lend_pairs(&self) -> Option<ResidualPairs> {
        let kept = self.pairs.lock().unwrap_or_else(|e| e.into_inner()).take();
        kept.or_else(|| {
            self.rails
                .as_ref()
                .filter(|_| self.has_residual())
                .and_then(ResidualPairs::new)
        })
    }

    /// Keeps a finished run's blocks for the next run, unless those kept
    /// already hold more.
    fn keep_pairs(&self, pairs: ResidualPairs) {
        let mut kept = self.pairs.lock().unwrap_or_else(|e| e.into_inner());
        if kept.as_ref().is_none_or(|k| k.values() < pairs.values()) {
            *kept = Some(pairs);
        }
    }

    /// `r_p = (K^-1 N_p^T)_band - Φ_band Ω^-2 (N_p Φ)^T` of each probe row
    /// (`N_p R_full g = r_p . g` for loads `g` on the band), empty without
    /// the residual. One solve with several right-hand sides for the rows
    /// not seen before.
    pub fn probe_residuals(&self, rows: &[&InterpolationRow]) -> Vec<Arc<Vec<f64>>> {
        let Some(factor) = &self.stiffness else {
            return vec![Arc::default(); rows.len()];
        };
        let key = |row: &InterpolationRow| -> ProbeKey {
            row.iter().map(|&(d, v)| (d, v.to_bits())).collect()
        };
        let mut cache = self
            .probe_residuals
            .lock()
            .unwrap_or_else(|e| e.into_inner());
        let mut missing: Vec<&InterpolationRow> = Vec::new();
        for &row in rows {
            if !cache.contains_key(&key(row)) && !missing.contains(&row) {
                missing.push(row);
            }
        }
        if !missing.is_empty() {
            let n = self.modes.shapes.nrows();
            let m = self.modes();
            let w = self.omegas();
            let mut x = Mat::<f64>::zeros(n, missing.len());
            for (k, row) in missing.iter().enumerate() {
                for &(d, v) in row.iter() {
                    x[(d, k)] += v;
                }
            }
            factor.solve_columns_in_place(x.as_mut());
            if cache.len() + missing.len() > PROBE_CACHE_ENTRIES {
                cache.clear();
            }
            for (k, row) in missing.iter().enumerate() {
                let phi = self.project(row);
                let residual: Vec<f64> = self
                    .band
                    .dofs
                    .iter()
                    .enumerate()
                    .map(|(b, &dof)| {
                        let modal: f64 = (0..m)
                            .map(|i| self.phi_band[b * m + i] * phi[i] / (w[i] * w[i]))
                            .sum();
                        x[(dof, k)] - modal
                    })
                    .collect();
                cache.insert(key(row), Arc::new(residual));
            }
        }
        rows.iter()
            .map(|&row| cache.get(&key(row)).cloned().unwrap_or_default())
            .collect()
    }

    /// `N Φ`: the modes kept where a deflection row of the span interpolates.
    pub fn project(&self, row: &InterpolationRow) -> Vec<f64> {
        (0..self.modes())
            .map(|i| {
                row.iter()
                    .map(|&(d, v)| v * self.modes.shapes[(d, i)])
                    .sum()
            })
            .collect()
    }

    /// A deflection row on a rail line in band columns.
    pub fn band_row(
        &self,
        row: &InterpolationRow,
        out: &mut Vec<(usize, f64)>,
    ) -> Result<(), SolveError> {
        self.band.map_row(row, out)
    }

    /// `N Φ` of a row on the band (`row` in band columns).
    fn project_band(&self, row: &[(usize, f64)], out: &mut Vec<f64>) {
        let m = self.modes();
        out.clear();
        out.resize(m, 0.0);
        for &(b, v) in row {
            for (o, p) in out.iter_mut().zip(&self.phi_band[b * m..(b + 1) * m]) {
                *o += v * p;
            }
        }
    }
}

/// A contact point bound for one step: its span, row in band columns and `N Φ`.
#[derive(Default, Clone)]
struct Bound {
    span: usize,
    /// Empty for a tabulated contact until [`ModalDeck::fill_rows`].
    row: Vec<(usize, f64)>,
    phi: Vec<f64>,
    /// `v² ∂²N/∂x²` on the row's columns, in its order (a second difference
    /// over one step's travel; empty where there is none): with `R`, the
    /// convective acceleration of the residual bowl this contact's load
    /// carries along.
    curvature: Vec<f64>,
    /// Where the contact is in the rail tables (rail line, point) and its
    /// Chebyshev values there; `None` if bound exactly.
    at: Option<(usize, Located)>,
    t: Vec<f64>,
    /// A tabulated contact's curvature: its Chebyshev weights on the
    /// contact's piece where one interpolant gives it, else its stencil
    /// points and their weights (both empty without a curvature).
    curvature_t: Vec<f64>,
    curvature_points: Vec<(Located, f64)>,
}

impl Bound {
    /// Where the contact is in the rail tables, with its curvature.
    fn rail_point(&self) -> Option<RailPoint<'_>> {
        let (line, at) = self.at?;
        Some(RailPoint {
            line,
            at,
            t: &self.t,
            curvature: Curvature::of(&self.curvature_t, &self.curvature_points),
        })
    }
}

/// A run of consecutive probes on one span: their `N_p Φ` side by side
/// and, with the residual, their `r_p` (`N_p R_full g = r_p . g` for loads
/// `g` on the band), those against the rows along each rail line
/// ([`LineProducts`], empty without rail tables), and the step's residual at
/// each.
struct ProbeGroup {
    span: usize,
    /// The first probe's number; the members follow it.
    first: usize,
    /// `N_p Φ` of member `p` in `phi[i * members + p]` (mode `i`).
    phi: Vec<f64>,
    residuals: Vec<Arc<Vec<f64>>>,
    lines: Vec<LineProducts>,
    /// `r_p . N^T net` and `r_p . curvature^T net` of the step's loads on
    /// the span, per member (zero without the residual).
    values: [Vec<f64>; 2],
}

/// The modal state of every span over one run, and the quasi-static
/// residual under the contact points of the current step.
pub struct ModalDeck<'a> {
    basis: &'a ModalBasis,
    span: &'a dyn SpanModel,
    nm: Newmark,
    spans: usize,
    /// `1 / (ω_i² + a0 + a1 c_i)`
    h: Vec<f64>,
    /// `c_i`
    c: Vec<f64>,
    // Modal state, `spans x modes`.
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    hist_p: Vec<f64>,
    hist_q: Vec<f64>,
    q0: Vec<f64>,
    q_new: Vec<f64>,
    bound: Vec<Bound>,
    n_bound: usize,
    /// Per bound contact, the first at the same point of the deck: itself,
    /// unless the span is [`SpanModel::uniform_across`] and the contact
    /// before it is at the same `x` (an axle's other wheel on a beam). A
    /// twin is bound and paired as copies of its first.
    first: Vec<usize>,
    /// `N_i R N_j^T` between the bound contacts on one span, `n_bound²`
    /// row-major (empty without the residual).
    residual_c: Vec<f64>,
    /// The net upward loads of the step at the bound contacts.
    net: Vec<f64>,
    /// The residual deflection `N_i R N^T net` under each bound contact.
    y_r: Vec<f64>,
    /// `v² ∂²/∂x_j² N_i R N_j^T` between the bound contacts on one span,
    /// `n_bound²` row-major (empty without the residual).
    convective: Vec<f64>,
    /// The residual's convective acceleration under each bound contact.
    a_r: Vec<f64>,
    /// Scratch: exact rows, Chebyshev values, a partial product.
    rows: [Vec<(usize, f64)>; 5],
    exact: InterpolationRow,
    t: Vec<f64>,
    acc: Vec<f64>,
    probe_groups: Vec<ProbeGroup>,
    /// The residual between tabulated contacts (with rail tables and `R`).
    pairs: Option<ResidualPairs>,
}

impl<'a> ModalDeck<'a> {
    pub fn new(
        basis: &'a ModalBasis,
        span: &'a dyn SpanModel,
        spans: usize,
        nm: Newmark,
        damping: ModalDamping,
    ) -> Self {
        let c: Vec<f64> = basis
            .omegas()
            .iter()
            .map(|&w| damping.coefficient(w))
            .collect();
        let h = basis
            .omegas()
            .iter()
            .zip(&c)
            .map(|(&w, &c)| 1.0 / (w * w + nm.a0 + nm.a1 * c))
            .collect();
        let sm = spans * basis.modes();
        Self {
            basis,
            span,
            nm,
            spans,
            h,
            c,
            q: vec![0.0; sm],
            qd: vec![0.0; sm],
            qdd: vec![0.0; sm],
            hist_p: vec![0.0; sm],
            hist_q: vec![0.0; sm],
            q0: vec![0.0; sm],
            q_new: vec![0.0; sm],
            bound: Vec::new(),
            n_bound: 0,
            first: Vec::new(),
            residual_c: Vec::new(),
            net: Vec::new(),
            y_r: Vec::new(),
            convective: Vec::new(),
            a_r: Vec::new(),
            rows: Default::default(),
            exact: InterpolationRow::new(),
            t: Vec::new(),
            acc: Vec::new(),
            probe_groups: Vec::new(),
            pairs: basis.lend_pairs(),
        }
    }

    fn modes(&self, s: usize) -> std::ops::Range<usize> {
        let m = self.basis.modes();
        s * m..(s + 1) * m
    }

    /// Binds contact `i` at `[x, y]` from the basis's rail tables: its row,
    /// `N Φ` and curvature (the same second difference as
    /// [`Self::bind_exact`]); false where the table leaves `x` or a
    /// stencil point to exact evaluation.
    fn bind_tabulated(&mut self, i: usize, [x, y]: [f64; 2], step: f64, scale: f64) -> bool {
        let Some(tables) = &self.basis.rails else {
            return false;
        };
        let Some(index) = tables.index(y) else {
            return false;
        };
        let line = tables.line(index);
        // A contact moves by a step's travel: mostly on its last piece.
        let located = match self.bound[i].at {
            Some((last, near)) if last == index => line.locate_near(near, x),
            _ => line.locate(x),
        };
        let Some(at) = located else {
            return false;
        };
        let length = self.span.length();
        // Stencil points x + k step, k = -2..=2, usable if on the span and on
        // the support of x.
        let mut points = [None; 5];
        for (k, point) in points.iter_mut().enumerate() {
            let shifted = x + (k as f64 - 2.0) * step;
            if k == 2 {
                *point = Some(Some(at));
            } else if (0.0..=length).contains(&shifted) {
                match line.locate_near(at, shifted) {
                    Some(p) => *point = Some(line.same_support(p, at).then_some(p)),
                    None if self.basis.residual.is_some() => return false,
                    None => {}
                }
            } else {
                *point = Some(None);
            }
        }
        let b = &mut self.bound[i];
        line.basis(at, &mut b.t);
        line.phi(at, &b.t, &mut b.phi);
        b.at = Some((index, at));
        // The rows themselves only if a partner needs them (`fill_rows`).
        b.row.clear();
        b.curvature.clear();
        b.curvature_t.clear();
        b.curvature_points.clear();
        if self.basis.residual.is_none() {
            return true;
        }
        for stencil in STENCILS {
            let [Some(p0), Some(p1), Some(p2)] = stencil.map(|k| points[k].flatten()) else {
                continue;
            };
            let found = [p0, p1, p2];
            if found.iter().all(|&p| line.same_piece(p, at)) {
                // One interpolant: the difference of its Chebyshev values.
                b.curvature_t.resize(b.t.len(), 0.0);
                for ((&p, k), w) in found.iter().zip(stencil).zip(SECOND_DIFFERENCE) {
                    // Point 2 is `x`, whose values `b.t` holds.
                    let values = if k == 2 {
                        &b.t
                    } else {
                        line.basis(p, &mut self.t);
                        &self.t
                    };
                    for (o, v) in b.curvature_t.iter_mut().zip(values) {
                        *o += scale * w * v;
                    }
                }
            } else {
                b.curvature_points.extend(
                    found
                        .iter()
                        .zip(SECOND_DIFFERENCE)
                        .map(|(&p, w)| (p, scale * w)),
                );
            }
            break;
        }
        true
    }

    /// The row and curvature row of tabulated contact `i` in band columns
    /// (an exactly bound partner's residual runs over them).
    fn fill_rows(&mut self, i: usize) {
        let b = &mut self.bound[i];
        let (Some((index, at)), Some(tables)) = (b.at, &self.basis.rails) else {
            return;
        };
        let line = tables.line(index);
        line.row(at, &b.t, &mut b.row);
        b.curvature.clear();
        if !b.curvature_t.is_empty() {
            line.row(at, &b.curvature_t, &mut self.rows[0]);
            b.curvature.extend(self.rows[0].iter().map(|&(_, v)| v));
        } else if !b.curvature_points.is_empty() {
            b.curvature.resize(b.row.len(), 0.0);
            for &(p, w) in &b.curvature_points {
                line.basis(p, &mut self.t);
                line.row(p, &self.t, &mut self.rows[0]);
                for (o, &(_, v)) in b.curvature.iter_mut().zip(&self.rows[0]) {
                    *o += w * v;
                }
            }
        }
    }

    /// Binds contact `i` at `[x, y]` from exact rows (`row`, or evaluated
    /// here if empty): its curvature is a second difference of its rows one
    /// step's travel apart (central, else forward, else backward: the rows
    /// must share the support of the row at `x`, since an interpolation is
    /// not smooth where its node set changes; none at all leaves the
    /// contact without convective acceleration).
    fn bind_exact(
        &mut self,
        i: usize,
        [x, y]: [f64; 2],
        row: &InterpolationRow,
        step: f64,
        scale: f64,
    ) -> Result<(), SolveError> {
        let band = &self.basis.band;
        let b = &mut self.bound[i];
        b.at = None;
        if row.is_empty() {
            self.span.deflection_row(x, y, &mut self.exact)?;
            band.map_row(&self.exact, &mut b.row)?;
        } else {
            band.map_row(row, &mut b.row)?;
        }
        self.basis.project_band(&b.row, &mut b.phi);
        b.curvature.clear();
        b.curvature_t.clear();
        b.curvature_points.clear();
        if self.basis.residual.is_none() {
            return Ok(());
        }
        let length = self.span.length();
        self.rows[2].clone_from(&b.row);
        let same = |a: &[(usize, f64)], b: &[(usize, f64)]| {
            a.len() == b.len() && a.iter().zip(b).all(|(p, q)| p.0 == q.0)
        };
        let mut usable = [None; 5];
        usable[2] = Some(true);
        for stencil in STENCILS {
            let mut ok = true;
            for &k in &stencil {
                if !ok {
                    break;
                }
                if usable[k].is_none() {
                    let at = x + (k as f64 - 2.0) * step;
                    usable[k] = Some(if (0.0..=length).contains(&at) {
                        self.span.deflection_row(at, y, &mut self.exact)?;
                        band.map_row(&self.exact, &mut self.rows[k])?;
                        same(&self.rows[k], &self.rows[2])
                    } else {
                        false
                    });
                }
                ok = usable[k] == Some(true);
            }
            if ok {
                b.curvature.resize(b.row.len(), 0.0);
                for (&k, w) in stencil.iter().zip(SECOND_DIFFERENCE) {
                    for (o, &(_, v)) in b.curvature.iter_mut().zip(&self.rows[k]) {
                        *o += scale * w * v;
                    }
                }
                break;
            }
        }
        Ok(())
    }

    /// `[N_i R N_j^T, N_i R c_j^T, N_j R c_i^T]` from the blocks per pair
    /// of pieces, if both contacts come from the rail tables (`slot`
    /// numbers the pair for [`ResidualPairs::pair`]).
    fn tabulated_pair(&mut self, i: usize, j: usize, slot: usize) -> Option<[f64; 3]> {
        let tables = self.basis.rails.as_ref()?;
        let pairs = self.pairs.as_mut()?;
        let (a, b) = (self.bound[i].rail_point()?, self.bound[j].rail_point()?);
        Some(pairs.pair(tables, slot, a, b))
    }

    /// `acc = N_i R` on the columns of contact `j` (`R` is symmetric), from
    /// the rail tables if `i` is tabulated.
    fn residual_on_row(&mut self, r: &[f64], i: usize, j: usize) {
        let (bi, bj) = (&self.bound[i], &self.bound[j]);
        let tabulated = bi.at.is_some_and(|(line, at)| {
            let tables = self.basis.rails.as_ref().expect("bound from a table");
            tables
                .line(line)
                .residual(at, &bi.t, &bj.row, &mut self.acc)
        });
        if !tabulated {
            let nb = self.basis.band.len();
            self.acc.clear();
            self.acc.resize(bj.row.len(), 0.0);
            for &(a, va) in &bi.row {
                let r_a = &r[a * nb..(a + 1) * nb];
                for (o, &(col, _)) in self.acc.iter_mut().zip(&bj.row) {
                    *o += va * r_a[col];
                }
            }
        }
    }
}

/// Central, forward and backward second differences: indices of `x + k
/// step` for `k = -2..=2`.
const STENCILS: [[usize; 3]; 3] = [[1, 2, 3], [2, 3, 4], [0, 1, 2]];
const SECOND_DIFFERENCE: [f64; 3] = [1.0, -2.0, 1.0];

impl Drop for ModalDeck<'_> {
    fn drop(&mut self) {
        if let Some(pairs) = self.pairs.take() {
            self.basis.keep_pairs(pairs);
        }
    }
}

impl DeckResponse for ModalDeck<'_> {
    /// `q = Φ^T M u` per span; the residual state starts at rest.
    fn start(&mut self, u: &[f64], v: &[f64], a: &[f64]) -> Result<(), SolveError> {
        let ns = self.span.dofs();
        if u.len() != ns * self.spans || v.len() != u.len() || a.len() != u.len() {
            return Err(SolveError::ModelContract(
                "initial bridge state of the wrong size".into(),
            ));
        }
        self.q.fill(0.0);
        self.qd.fill(0.0);
        self.qdd.fill(0.0);
        if [u, v, a].iter().all(|x| x.iter().all(|&x| x == 0.0)) {
            // A deck at rest (every run starts so): q = 0 without the products.
            return Ok(());
        }
        let shapes = &self.basis.modes.shapes;
        let mut mx = vec![0.0; ns];
        for s in 0..self.spans {
            let range = s * ns..(s + 1) * ns;
            for (x, out) in [(u, &mut self.q), (v, &mut self.qd), (a, &mut self.qdd)] {
                mx.fill(0.0);
                symmetric_spmv_add(self.span.mass(), &x[range.clone()], 1.0, &mut mx);
                let m = shapes.ncols();
                for i in 0..m {
                    out[s * m + i] = (0..ns).map(|r| shapes[(r, i)] * mx[r]).sum();
                }
            }
        }
        Ok(())
    }

    fn bind_probes(&mut self, probes: &[BoundRow<'_>]) -> Result<(), SolveError> {
        let rows: Vec<&InterpolationRow> = probes.iter().map(|&(_, row)| row).collect();
        let residuals = self.basis.probe_residuals(&rows);
        let m = self.basis.modes();
        self.probe_groups.clear();
        let mut first = 0;
        for run in probes.chunk_by(|a, b| a.0 == b.0) {
            let members = run.len();
            let mut phi = vec![0.0; m * members];
            for (p, &(_, row)) in run.iter().enumerate() {
                for (i, v) in self.basis.project(row).into_iter().enumerate() {
                    phi[i * members + p] = v;
                }
            }
            // `probe_residuals` gives every row its `r_p`, or none of them.
            let mut residuals = residuals[first..first + members].to_vec();
            if residuals.iter().any(|r| r.is_empty()) {
                residuals.clear();
            }
            let vectors: Vec<&[f64]> = residuals.iter().map(|r| r.as_slice()).collect();
            let lines = match &self.basis.rails {
                Some(tables) if !vectors.is_empty() => tables
                    .lines()
                    .iter()
                    .map(|l| l.products(&vectors))
                    .collect(),
                _ => Vec::new(),
            };
            self.probe_groups.push(ProbeGroup {
                span: run[0].0,
                first,
                phi,
                residuals,
                lines,
                values: [vec![0.0; members], vec![0.0; members]],
            });
            first += members;
        }
        Ok(())
    }

    fn predict(&mut self, at_rest: &[bool]) {
        let nm = self.nm;
        for (s, &resting) in at_rest.iter().enumerate() {
            if resting {
                continue;
            }
            for (i, k) in self.modes(s).enumerate() {
                let (u, v, a) = (self.q[k], self.qd[k], self.qdd[k]);
                self.hist_p[k] = nm.inertia_history(u, v, a);
                self.hist_q[k] = nm.damping_history(u, v, a);
                self.q0[k] = self.h[i] * (self.hist_p[k] + self.c[i] * self.hist_q[k]);
            }
        }
    }

    /// With rail tables, the rows are looked up there.
    fn needs_rows(&self) -> bool {
        self.basis.rails.is_none()
    }

    /// Binds each contact (from the rail tables, else exactly), then computes
    /// `N_i R N_j^T` and `N_i R curvature_j^T` between the contacts on one span.
    fn bind(&mut self, contacts: &[BoundContact<'_>], speed: f64) -> Result<(), SolveError> {
        let n = contacts.len();
        if self.bound.len() < n {
            self.bound.resize_with(n, Bound::default);
        }
        let step = speed * self.nm.dt;
        let scale = speed * speed / (step * step);
        self.first.clear();
        let uniform = self.span.uniform_across();
        for (i, c) in contacts.iter().enumerate() {
            if i > 0 && uniform {
                let before = &contacts[i - 1];
                if before.span == c.span && before.position[0] == c.position[0] {
                    let first = self.first[i - 1];
                    self.first.push(first);
                    let (bound, twin) = self.bound.split_at_mut(i);
                    twin[0].clone_from(&bound[first]);
                    continue;
                }
            }
            self.first.push(i);
            self.bound[i].span = c.span;
            if !self.bind_tabulated(i, c.position, step, scale) {
                self.bind_exact(i, c.position, c.row, step, scale)?;
            }
        }
        self.n_bound = n;
        for v in [&mut self.net, &mut self.y_r, &mut self.a_r] {
            v.clear();
            v.resize(n, 0.0);
        }
        self.residual_c.clear();
        self.convective.clear();
        let basis = self.basis;
        let Some(r) = &basis.residual else {
            return Ok(());
        };
        self.residual_c.resize(n * n, 0.0);
        self.convective.resize(n * n, 0.0);
        if self.pairs.is_none() || self.bound[..n].iter().any(|b| b.at.is_none()) {
            for i in 0..n {
                self.fill_rows(i);
            }
        }
        for i in 0..n {
            for j in 0..=i {
                if self.bound[i].span != self.bound[j].span {
                    continue;
                }
                // A pair with a twin in it is the pair of their firsts
                // (filled in an earlier row, or earlier in this one: a
                // first comes before its twins).
                let (a, b) = (self.first[i], self.first[j]);
                if (a, b) != (i, j) {
                    self.residual_c[i * n + j] = self.residual_c[a * n + b];
                    self.residual_c[j * n + i] = self.residual_c[a * n + b];
                    self.convective[i * n + j] = self.convective[a * n + b];
                    self.convective[j * n + i] = self.convective[b * n + a];
                    continue;
                }
                if let Some([value, ij, ji]) = self.tabulated_pair(i, j, i * n + j) {
                    self.residual_c[i * n + j] = value;
                    self.residual_c[j * n + i] = value;
                    self.convective[i * n + j] = ij;
                    self.convective[j * n + i] = ji;
                    continue;
                }
                self.residual_on_row(r, i, j);
                let bj = &self.bound[j];
                let value: f64 = self.acc.iter().zip(&bj.row).map(|(a, b)| a * b.1).sum();
                self.residual_c[i * n + j] = value;
                self.residual_c[j * n + i] = value;
                self.convective[i * n + j] = dot(&self.acc, &bj.curvature);
                if j != i {
                    self.residual_on_row(r, j, i);
                    self.convective[j * n + i] = dot(&self.acc, &self.bound[i].curvature);
                }
            }
        }
        Ok(())
    }

    /// The modes' histories and load-free deflection: the residual has no
    /// history (it is quasi-static).
    fn history(&self, i: usize) -> [f64; 3] {
        let b = &self.bound[i];
        let modes = self.modes(b.span);
        [
            dot(&b.phi, &self.hist_p[modes.clone()]),
            dot(&b.phi, &self.hist_q[modes.clone()]),
            dot(&b.phi, &self.q0[modes]),
        ]
    }

    /// The modes kept: `N_i Φ diag(h) Φ^T N_j^T`.
    fn flexibility(&self, i: usize, j: usize) -> f64 {
        let (bi, bj) = (&self.bound[i], &self.bound[j]);
        bi.phi
            .iter()
            .zip(&bj.phi)
            .zip(&self.h)
            .map(|((p, q), h)| p * h * q)
            .sum()
    }

    /// The modes' flexibility, the residual `N_i R N_j^T` and its
    /// convective acceleration (computed by `bind`).
    fn contact_matrices(&self, spans: &[usize], h: &mut [f64], r: &mut [f64], s: &mut [f64]) {
        let n = spans.len();
        flexibility_matrix(self, spans, h);
        for (out, table) in [(r, &self.residual_c), (s, &self.convective)] {
            if table.is_empty() {
                out.fill(0.0);
            } else {
                out.copy_from_slice(&table[..n * n]);
            }
        }
    }

    fn apply(&mut self, net: &[f64]) {
        let m = self.basis.modes();
        let n = self.n_bound;
        // Spans without a wheel keep the load-free response.
        self.q_new.copy_from_slice(&self.q0);
        for (i, &f) in net.iter().enumerate().take(n) {
            let b = &self.bound[i];
            let s = b.span;
            for (k, (&p, &h)) in b.phi.iter().zip(&self.h).enumerate() {
                self.q_new[s * m + k] += h * p * f;
            }
        }
        self.net[..net.len().min(n)].copy_from_slice(&net[..net.len().min(n)]);
        // A twin's rows are its first's.
        for (table, out) in [
            (&self.residual_c, &mut self.y_r),
            (&self.convective, &mut self.a_r),
        ] {
            if table.is_empty() {
                continue;
            }
            for (i, &first) in self.first.iter().enumerate() {
                out[i] = if first == i {
                    dot(&table[i * n..(i + 1) * n], &self.net[..n])
                } else {
                    out[first]
                };
            }
        }
        // The probes' residual `r_p . N^T net` and `r_p . curvature^T net`:
        // from the rail tables' products where the contact is tabulated,
        // else over its row.
        for g in &mut self.probe_groups {
            g.values.iter_mut().for_each(|v| v.fill(0.0));
        }
        for (b, &f) in self.bound[..n].iter().zip(&self.net) {
            for g in self.probe_groups.iter_mut() {
                if g.span != b.span || g.residuals.is_empty() {
                    continue;
                }
                let [u, a] = &mut g.values;
                // With rail tables every group has its products on each line.
                if let Some(((line, at), tables)) = b.at.zip(self.basis.rails.as_ref()) {
                    let products = &g.lines[line];
                    products.add(at, &b.t, f, u);
                    products.add(at, &b.curvature_t, f, a);
                    for &(p, w) in &b.curvature_points {
                        tables.line(line).basis(p, &mut self.t);
                        products.add(p, &self.t, f * w, a);
                    }
                    continue;
                }
                for (slot, r) in g.residuals.iter().enumerate() {
                    u[slot] += f * b.row.iter().map(|&(c, v)| r[c] * v).sum::<f64>();
                    let curvature = b.row.iter().zip(&b.curvature);
                    a[slot] += f * curvature.map(|(&(c, _), v)| r[c] * v).sum::<f64>();
                }
            }
        }
    }

    fn is_finite(&self) -> bool {
        self.q_new
            .iter()
            .chain(&self.y_r)
            .chain(&self.a_r)
            .all(|v| v.is_finite())
    }

    fn advance(&mut self, at_rest: &[bool]) {
        let nm = self.nm;
        for s in (0..self.spans).filter(|&s| !at_rest[s]) {
            for k in self.modes(s) {
                nm.advance(
                    &mut self.q[k],
                    &mut self.qd[k],
                    &mut self.qdd[k],
                    self.q_new[k],
                );
            }
        }
    }

    /// The residual adds to the deflection only.
    fn contact_kinematics(&self, i: usize) -> [f64; 3] {
        let b = &self.bound[i];
        let modes = self.modes(b.span);
        [
            dot(&b.phi, &self.q[modes.clone()]) + self.y_r[i],
            dot(&b.phi, &self.qd[modes.clone()]),
            dot(&b.phi, &self.qdd[modes]) + self.a_r[i],
        ]
    }

    /// The displacement adds the residual `r_p . N^T net` of the loads on
    /// the probe's span; the acceleration that of the modes kept and the
    /// residual's convective acceleration.
    fn probes(&self, w: &mut [f64], w_ddot: &mut [f64]) {
        for g in &self.probe_groups {
            let members = g.values[0].len();
            let range = g.first..g.first + members;
            let (w, w_ddot) = (&mut w[range.clone()], &mut w_ddot[range]);
            w.copy_from_slice(&g.values[0]);
            w_ddot.copy_from_slice(&g.values[1]);
            let modes = self.modes(g.span);
            let states = self.q[modes.clone()].iter().zip(&self.qdd[modes]);
            for ((&q, &qdd), phi) in states.zip(g.phi.chunks_exact(members)) {
                for ((w, w_ddot), &p) in w.iter_mut().zip(w_ddot.iter_mut()).zip(phi) {
                    *w += p * q;
                    *w_ddot += p * qdd;
                }
            }
        }
    }

    /// `Φ q` plus the residual displacement `R N^T net` of the last loads on
    /// the band DOFs (it has no velocity).
    fn final_state(&self) -> (Vec<f64>, Vec<f64>) {
        let ns = self.span.dofs();
        let shapes = &self.basis.modes.shapes;
        let m = self.basis.modes();
        let mut u = vec![0.0; ns * self.spans];
        let mut v = vec![0.0; ns * self.spans];
        for s in 0..self.spans {
            for r in 0..ns {
                for i in 0..m {
                    u[s * ns + r] += shapes[(r, i)] * self.q[s * m + i];
                    v[s * ns + r] += shapes[(r, i)] * self.qd[s * m + i];
                }
            }
        }
        if let Some(r) = &self.basis.residual {
            let nb = self.basis.band.len();
            let mut tabulated = Vec::new();
            for (b, &f) in self.bound[..self.n_bound].iter().zip(&self.net) {
                let row = match b.at.zip(self.basis.rails.as_ref()) {
                    Some(((line, at), tables)) => {
                        tables.line(line).row(at, &b.t, &mut tabulated);
                        &tabulated
                    }
                    None => &b.row,
                };
                // R is symmetric: column c is row c.
                for &(c, value) in row {
                    for (&dof, rv) in self.basis.band.dofs.iter().zip(&r[c * nb..(c + 1) * nb]) {
                        u[b.span * ns + dof] += rv * value * f;
                    }
                }
            }
        }
        (u, v)
    }
}
