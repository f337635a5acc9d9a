//! The direct deck (`analysis.solver: "direct"`): every span DOF integrated
//! by Newmark with the span's effective matrix `A_b = K + a0 M + a1 C`
//! factored once (the spans being identical), and `Z = A_b^-1 S`, the
//! response to unit loads on every DOF a rail line touches, computed once.
//! A step costs one product with `M` and one solve per moving span, then
//! `x_b += Z N^T f` (MODEL.md, Time integration).

use super::SolveError;
use super::deck::{Band, BoundRow, DeckResponse, dot_row};
use super::linear::{Ordering, ProfileFactor, SymmetricLower};
use super::mirror::{MirrorBasis, SYMMETRY_TOLERANCE, symmetry_error};
use super::newmark::Newmark;
use super::output::RayleighCoefficients;
use crate::model::bridge::SpanModel;

/// Fill-reducing ordering of each block's factor (see `Ordering`).
const ORDERING: Ordering = Ordering::Banded;

/// One diagonal block of the span's operators in its mirror basis.
struct Block {
    range: std::ops::Range<usize>,
    factor: ProfileFactor,
    mass: SymmetricLower,
    /// `A_block^-1 e_k` for the block's rail-line coordinates, column-major.
    z: Vec<f64>,
}

/// The factor of `A_b` in the span's mirror basis: one profile Cholesky
/// factor per block.
pub struct SpanFactor<'a> {
    blocks: &'a [Block],
}

impl SpanFactor<'_> {
    /// Overwrites `t` (coordinates in the mirror basis) with `A_b^-1 t`.
    pub fn solve_in_place(&self, t: &mut [f64]) {
        for block in self.blocks {
            block.factor.solve_in_place(&mut t[block.range.clone()]);
        }
    }

    /// Stored values of the factors.
    pub fn len_values(&self) -> usize {
        self.blocks.iter().map(|b| b.factor.len_values()).sum()
    }
}

/// Where a rail-line coordinate's response is stored.
#[derive(Debug, Clone, Copy)]
struct Column {
    block: usize,
    column: usize,
}

/// The constant operators of one span for one step size and damping.
///
/// Everything is held in the span's mirror basis (`mirror.rs`, the
/// identity for a span without one), where `A_b` and `M` are block
/// diagonal: the state, the factors, the mass product and `Z = A_b^-1 S`,
/// the response to unit loads on every coordinate a rail line touches.
pub struct DirectOperators {
    basis: MirrorBasis,
    blocks: Vec<Block>,
    /// The response column of each coordinate (`None` off the rail lines).
    columns: Vec<Option<Column>>,
    band: Band,
    /// `S^T A_b^-1 S` over the rail-line DOFs (row-major, `band.len()` square):
    /// the flexibility between two of them.
    flexibility: Vec<f64>,
    /// `x_b0 = A_b^-1 M (P + q_in_m Q) + q_direct Q` (see `load_free_response`).
    q_in_m: f64,
    q_direct: f64,
}

/// The mirror basis of `span` if it has a mirror that its `K` and `M`
/// keep, else the identity.
fn mirror_basis(span: &dyn SpanModel) -> MirrorBasis {
    span.mirror()
        .filter(|mirror| {
            mirror.len() == span.dofs()
                && symmetry_error(span.stiffness(), mirror) <= SYMMETRY_TOLERANCE
                && symmetry_error(span.mass(), mirror) <= SYMMETRY_TOLERANCE
        })
        .and_then(|mirror| MirrorBasis::new(&mirror))
        .unwrap_or_else(|| MirrorBasis::identity(span.dofs()))
}

impl DirectOperators {
    /// Factors `A_b = c1 K + c2 M` with `C = a M + b K` and computes `Z`.
    pub fn new(
        span: &dyn SpanModel,
        rail_y: [f64; 2],
        newmark: Newmark,
        rayleigh: RayleighCoefficients,
    ) -> Result<Self, SolveError> {
        let RayleighCoefficients { a: alpha, b: beta } = rayleigh;
        let (c1, c2) = (1.0 + newmark.a1 * beta, newmark.a0 + newmark.a1 * alpha);
        let basis = mirror_basis(span);
        let band = Band::new(span, rail_y);
        // The coordinates the rail-line DOFs touch, by block.
        let mut columns: Vec<Option<Column>> = vec![None; span.dofs()];
        let mut touched: Vec<Vec<usize>> = vec![Vec::new(); basis.blocks().len()];
        for &dof in &band.dofs {
            for (k, _) in basis.dof_terms(dof) {
                if columns[k].is_none() {
                    let block = basis
                        .blocks()
                        .iter()
                        .position(|r| r.contains(&k))
                        .expect("every coordinate is in a block");
                    columns[k] = Some(Column {
                        block,
                        column: touched[block].len(),
                    });
                    touched[block].push(k);
                }
            }
        }
        let mut blocks = Vec::with_capacity(basis.blocks().len());
        let (k, m) = (span.stiffness(), span.mass());
        for (((range, a), mass), coordinates) in basis
            .blocks()
            .iter()
            .zip(basis.diagonal_blocks(&[(c1, k), (c2, m)]))
            .zip(basis.diagonal_blocks(&[(1.0, m)]))
            .zip(&touched)
        {
            let factor = ProfileFactor::new(&a, ORDERING).map_err(SolveError::Factorization)?;
            let local: Vec<usize> = coordinates.iter().map(|&k| k - range.start).collect();
            let mut z = vec![0.0; range.len() * coordinates.len()];
            factor.unit_responses(&local, &mut z);
            blocks.push(Block {
                range: range.clone(),
                factor,
                mass: SymmetricLower::new(&mass),
                z,
            });
        }
        let response = |k: usize, l: usize| -> f64 {
            let c = columns[l].expect("a rail-line coordinate");
            let block = &blocks[c.block];
            if block.range.contains(&k) {
                block.z[c.column * block.range.len() + k - block.range.start]
            } else {
                0.0
            }
        };
        let nb = band.len();
        let mut flexibility = vec![0.0; nb * nb];
        for (i, &di) in band.dofs.iter().enumerate() {
            for (j, &dj) in band.dofs.iter().enumerate() {
                flexibility[i * nb + j] = basis
                    .dof_terms(di)
                    .flat_map(|(k, qk)| basis.dof_terms(dj).map(move |(l, ql)| (k, qk, l, ql)))
                    .map(|(k, qk, l, ql)| qk * response(k, l) * ql)
                    .sum();
            }
        }
        Ok(Self {
            basis,
            blocks,
            columns,
            band,
            flexibility,
            q_in_m: alpha - beta * c2 / c1,
            q_direct: beta / c1,
        })
    }

    /// The factor of `A_b` (one solve of it is the floor of a direct step).
    pub fn factor(&self) -> SpanFactor<'_> {
        SpanFactor {
            blocks: &self.blocks,
        }
    }

    /// Whether the span's mirror symmetry split the operators.
    pub fn is_split(&self) -> bool {
        self.blocks.len() > 1
    }

    /// Memory held, bytes (the factors, the mass blocks, `Z` and the flexibility).
    pub fn bytes(&self) -> usize {
        let blocks: usize = self
            .blocks
            .iter()
            .map(|b| b.factor.len_values() + b.z.len() + 2 * b.mass.len_values())
            .sum();
        8 * (blocks + self.flexibility.len() + 6 * self.columns.len()) + self.band.bytes()
    }
}

/// A contact point bound for one step: its row over the mirror basis'
/// coordinates and over the rail-line DOFs.
struct Bound {
    span: usize,
    coordinates: Vec<(usize, f64)>,
    band: Vec<(usize, f64)>,
}

/// The state of every span DOF over one run, in the mirror basis.
pub struct DirectDeck<'a> {
    ops: &'a DirectOperators,
    nm: Newmark,
    /// DOFs of one span.
    ns: usize,
    u: Vec<f64>,
    v: Vec<f64>,
    a: Vec<f64>,
    hist_p: Vec<f64>,
    hist_q: Vec<f64>,
    x: Vec<f64>,
    scratch: Vec<f64>,
    /// Net load on each coordinate of the span being applied.
    load: Vec<f64>,
    touched: Vec<usize>,
    bound: Vec<Bound>,
    probes: Vec<Bound>,
}

impl<'a> DirectDeck<'a> {
    pub fn new(
        ops: &'a DirectOperators,
        span: &'a dyn SpanModel,
        spans: usize,
        nm: Newmark,
    ) -> Self {
        let ns = span.dofs();
        let nb = ns * spans;
        Self {
            ops,
            nm,
            ns,
            u: vec![0.0; nb],
            v: vec![0.0; nb],
            a: vec![0.0; nb],
            hist_p: vec![0.0; nb],
            hist_q: vec![0.0; nb],
            x: vec![0.0; nb],
            scratch: vec![0.0; ns],
            load: vec![0.0; ns],
            touched: Vec::new(),
            bound: Vec::new(),
            probes: Vec::new(),
        }
    }

    fn span_range(&self, s: usize) -> std::ops::Range<usize> {
        s * self.ns..(s + 1) * self.ns
    }

    /// `x_b0 = A_b^-1 (M (P + a Q) + b K Q)` of one moving span: the new
    /// displacement the span's own history asks for without any wheel.
    /// With `A_b = c1 K + c2 M`, `A_b^-1 K = (I - c2 A_b^-1 M) / c1`, so one
    /// product with M suffices: `A_b^-1 M (P + (a - b c2/c1) Q) + (b/c1) Q`.
    fn load_free_response(&mut self, s: usize) {
        let range = self.span_range(s);
        for (i, value) in range.clone().zip(self.scratch.iter_mut()) {
            *value = self.hist_p[i] + self.ops.q_in_m * self.hist_q[i];
        }
        let out = &mut self.x[range.clone()];
        out.fill(0.0);
        for block in &self.ops.blocks {
            let r = block.range.clone();
            block
                .mass
                .mul_add(&self.scratch[r.clone()], &mut out[r.clone()]);
            block.factor.solve_in_place(&mut out[r]);
        }
        for (o, q) in out.iter_mut().zip(&self.hist_q[range]) {
            *o += self.ops.q_direct * q;
        }
    }

    fn bind_rows(&self, rows: &[BoundRow<'_>], out: &mut Vec<Bound>) -> Result<(), SolveError> {
        out.resize_with(rows.len(), || Bound {
            span: 0,
            coordinates: Vec::new(),
            band: Vec::new(),
        });
        for (&(span, row), bound) in rows.iter().zip(out.iter_mut()) {
            bound.span = span;
            self.ops.basis.map_row(row, &mut bound.coordinates);
            bound.band.clear();
        }
        Ok(())
    }
}

impl DeckResponse for DirectDeck<'_> {
    fn start(&mut self, u: &[f64], v: &[f64], a: &[f64]) -> Result<(), SolveError> {
        if u.len() != self.u.len() || v.len() != self.u.len() || a.len() != self.u.len() {
            return Err(SolveError::ModelContract(
                "initial bridge state of the wrong size".into(),
            ));
        }
        let ns = self.ns;
        let basis = &self.ops.basis;
        for (from, to) in [(u, &mut self.u), (v, &mut self.v), (a, &mut self.a)] {
            for (f, t) in from.chunks_exact(ns).zip(to.chunks_exact_mut(ns)) {
                basis.to_coordinates(f, t);
            }
        }
        Ok(())
    }

    fn bind_probes(&mut self, probes: &[BoundRow<'_>]) -> Result<(), SolveError> {
        let mut out = Vec::new();
        self.bind_rows(probes, &mut out)?;
        self.probes = out;
        Ok(())
    }

    fn predict(&mut self, at_rest: &[bool]) {
        let nm = self.nm;
        for (s, &resting) in at_rest.iter().enumerate() {
            let range = self.span_range(s);
            if resting {
                self.x[range].fill(0.0);
                continue;
            }
            for i in range {
                self.hist_p[i] = nm.inertia_history(self.u[i], self.v[i], self.a[i]);
                self.hist_q[i] = nm.damping_history(self.u[i], self.v[i], self.a[i]);
            }
            self.load_free_response(s);
        }
    }

    fn bind(&mut self, contacts: &[BoundRow<'_>]) -> Result<(), SolveError> {
        let mut bound = std::mem::take(&mut self.bound);
        self.bind_rows(contacts, &mut bound)?;
        for (b, &(_, row)) in bound.iter_mut().zip(contacts) {
            self.ops.band.map_row(row, &mut b.band)?;
        }
        self.bound = bound;
        Ok(())
    }

    fn history(&self, i: usize) -> [f64; 3] {
        let b = &self.bound[i];
        let range = self.span_range(b.span);
        [
            dot_row(&b.coordinates, &self.hist_p[range.clone()]),
            dot_row(&b.coordinates, &self.hist_q[range.clone()]),
            dot_row(&b.coordinates, &self.x[range]),
        ]
    }

    fn flexibility(&self, i: usize, j: usize) -> f64 {
        let nb = self.ops.band.len();
        let f = &self.ops.flexibility;
        let mut h = 0.0;
        for &(bi, vi) in &self.bound[i].band {
            let row = &f[bi * nb..(bi + 1) * nb];
            for &(bj, vj) in &self.bound[j].band {
                h += vi * row[bj] * vj;
            }
        }
        h
    }

    /// `x_b = x_b0 + Z N^T net`, span by span.
    fn apply(&mut self, net: &[f64]) {
        for (i, &net_i) in net.iter().enumerate().take(self.bound.len()) {
            let span = self.bound[i].span;
            for &(k, value) in &self.bound[i].coordinates {
                if self.load[k] == 0.0 {
                    self.touched.push(k);
                }
                self.load[k] += value * net_i;
            }
            if self.bound[i + 1..].iter().all(|d| d.span != span) {
                let range = self.span_range(span);
                let out = &mut self.x[range];
                for &k in &self.touched {
                    let load_k = self.load[k];
                    let c = self.ops.columns[k].expect("a rail-line coordinate");
                    let block = &self.ops.blocks[c.block];
                    let rows = block.range.len();
                    let z = &block.z[c.column * rows..(c.column + 1) * rows];
                    for (o, z) in out[block.range.clone()].iter_mut().zip(z) {
                        *o += z * load_k;
                    }
                    self.load[k] = 0.0;
                }
                self.touched.clear();
            }
        }
    }

    fn is_finite(&self) -> bool {
        self.x.iter().all(|v| v.is_finite())
    }

    fn advance(&mut self, at_rest: &[bool]) {
        let nm = self.nm;
        for s in (0..at_rest.len()).filter(|&s| !at_rest[s]) {
            for i in self.span_range(s) {
                nm.advance(&mut self.u[i], &mut self.v[i], &mut self.a[i], self.x[i]);
            }
        }
    }

    fn contact_kinematics(&self, i: usize) -> [f64; 3] {
        let b = &self.bound[i];
        let range = self.span_range(b.span);
        [
            dot_row(&b.coordinates, &self.u[range.clone()]),
            dot_row(&b.coordinates, &self.v[range.clone()]),
            dot_row(&b.coordinates, &self.a[range]),
        ]
    }

    fn probe(&self, k: usize) -> [f64; 2] {
        let p = &self.probes[k];
        let range = self.span_range(p.span);
        [
            dot_row(&p.coordinates, &self.u[range.clone()]),
            dot_row(&p.coordinates, &self.a[range]),
        ]
    }

    fn final_state(&self) -> (Vec<f64>, Vec<f64>) {
        let ns = self.ns;
        let basis = &self.ops.basis;
        let mut u = vec![0.0; self.u.len()];
        let mut v = vec![0.0; self.v.len()];
        for (from, to) in [(&self.u, &mut u), (&self.v, &mut v)] {
            for (f, t) in from.chunks_exact(ns).zip(to.chunks_exact_mut(ns)) {
                basis.to_dofs(f, t);
            }
        }
        (u, v)
    }
}
