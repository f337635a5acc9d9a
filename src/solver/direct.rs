//! The direct deck (`analysis.solver: "direct"`): every span DOF integrated
//! by Newmark with the span's effective matrix `A_b = K + a0 M + a1 C`
//! factored once (the spans being identical), and `Z = A_b^-1 S`, the
//! response to unit loads on every DOF a rail line touches, computed once.
//! A step costs one product with `M` and one solve per moving span, then
//! `x_b += Z N^T f` (MODEL.md, Time integration).

use super::SolveError;
use super::deck::{Band, BoundContact, BoundRow, DeckResponse, dot_row};
use super::linear::{Ordering, ProfileFactor, SymmetricLower};
use super::mirror::{MirrorBasis, Place, TouchedCoordinates};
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

/// The constant operators of one span for one step size and damping.
///
/// Everything is held in the span's mirror basis (`mirror.rs`, the
/// identity for a span without one), where `A_b` and `M` are block
/// diagonal: the state, the factors, the mass product and `Z = A_b^-1 S`,
/// the response to unit loads on every coordinate a rail line touches.
pub struct DirectOperators {
    basis: MirrorBasis,
    blocks: Vec<Block>,
    /// The block and `Z` column of each coordinate's response (`None` off
    /// the rail lines).
    columns: Vec<Option<Place>>,
    band: Band,
    /// `S^T A_b^-1 S` over the rail-line DOFs (row-major, `band.len()` square):
    /// the flexibility between two of them.
    flexibility: Vec<f64>,
    /// `x_b0 = A_b^-1 M (P + q_in_m Q) + q_direct Q` (see `load_free_response`).
    q_in_m: f64,
    q_direct: f64,
}

impl DirectOperators {
    /// Factors `A_b = c1 K + c2 M` with `C = a M + b K` and computes `Z`,
    /// in `basis`, the span's mirror basis (`mirror::span_basis`).
    pub fn new(
        span: &dyn SpanModel,
        basis: MirrorBasis,
        rail_y: [f64; 2],
        newmark: Newmark,
        rayleigh: RayleighCoefficients,
    ) -> Result<Self, SolveError> {
        let RayleighCoefficients { a: alpha, b: beta } = rayleigh;
        let (c1, c2) = (1.0 + newmark.a1 * beta, newmark.a0 + newmark.a1 * alpha);
        let band = Band::new(span, rail_y);
        // The coordinates the rail-line DOFs touch, by block.
        let TouchedCoordinates {
            by_block: touched,
            place: columns,
        } = basis.touched_coordinates(&band.dofs);
        let (k, m) = (span.stiffness(), span.mass());
        let blocks = (0..basis.blocks().len())
            .map(|b| {
                let range = basis.blocks()[b].clone();
                let a = basis.diagonal_block(b, &[(c1, k), (c2, m)]);
                let mass = basis.diagonal_block(b, &[(1.0, m)]);
                let factor = ProfileFactor::new(&a, ORDERING).map_err(SolveError::Factorization)?;
                let local: Vec<usize> = touched[b].iter().map(|&k| k - range.start).collect();
                let mut z = vec![0.0; range.len() * local.len()];
                factor.unit_responses(&local, &mut z);
                Ok(Block {
                    range,
                    factor,
                    mass: SymmetricLower::new(&mass),
                    z,
                })
            })
            .collect::<Result<Vec<Block>, SolveError>>()?;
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

/// `out += sum load z_column` over `(column, load)` of the column-major `z`
/// (`out.len()` rows), four columns per pass over `out`.
fn add_columns(out: &mut [f64], z: &[f64], columns: &[(usize, f64)]) {
    pulp::Arch::new().dispatch(AddColumns { out, z, columns });
}

/// [`add_columns`] compiled for the machine's widest SIMD (see
/// `linear::Solve`: a closure's body would be compiled for the baseline).
struct AddColumns<'a> {
    out: &'a mut [f64],
    z: &'a [f64],
    columns: &'a [(usize, f64)],
}

impl pulp::WithSimd for AddColumns<'_> {
    type Output = ();

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) {
        let AddColumns { out, z, columns } = self;
        let rows = out.len();
        let column = |c: usize| &z[c * rows..(c + 1) * rows];
        let mut quads = columns.chunks_exact(4);
        for q in &mut quads {
            let (z0, z1, z2, z3) = (
                column(q[0].0),
                column(q[1].0),
                column(q[2].0),
                column(q[3].0),
            );
            let (l0, l1, l2, l3) = (q[0].1, q[1].1, q[2].1, q[3].1);
            for ((((o, a), b), c), d) in out.iter_mut().zip(z0).zip(z1).zip(z2).zip(z3) {
                *o += (l0 * a + l1 * b) + (l2 * c + l3 * d);
            }
        }
        for &(c, load) in quads.remainder() {
            for (o, z) in out.iter_mut().zip(column(c)) {
                *o += load * z;
            }
        }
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
    /// `(column, load)` of one block's touched coordinates.
    columns: Vec<(usize, f64)>,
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
            columns: Vec::new(),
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

    fn bind(&mut self, contacts: &[BoundContact<'_>], _speed: f64) -> Result<(), SolveError> {
        let contacts: Vec<BoundRow<'_>> = contacts.iter().map(|c| (c.span, c.row)).collect();
        let mut bound = std::mem::take(&mut self.bound);
        self.bind_rows(&contacts, &mut bound)?;
        for (b, &(_, row)) in bound.iter_mut().zip(&contacts) {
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
                // Coordinates in order: each block's columns are then read in
                // memory order. A coordinate whose load summed to 0 on the way
                // was listed again.
                self.touched.sort_unstable();
                self.touched.dedup();
                for (b, block) in self.ops.blocks.iter().enumerate() {
                    self.columns.clear();
                    for &k in &self.touched {
                        let c = self.ops.columns[k].expect("a rail-line coordinate");
                        if c.block == b {
                            self.columns.push((c.column, self.load[k]));
                        }
                    }
                    add_columns(&mut out[block.range.clone()], &block.z, &self.columns);
                }
                for &k in &self.touched {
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

    fn probes(&self, w: &mut [f64], w_ddot: &mut [f64]) {
        for ((p, w), w_ddot) in self.probes.iter().zip(w).zip(w_ddot) {
            let range = self.span_range(p.span);
            *w = dot_row(&p.coordinates, &self.u[range.clone()]);
            *w_ddot = dot_row(&p.coordinates, &self.a[range]);
        }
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::bridge::InterpolationRow;
    use crate::model::plate::{PlateParameters, PlateSpan};
    use crate::reference::plain_span::PlainSpan;
    use crate::solver::mirror::span_basis;
    use faer::linalg::solvers::Solve;

    fn relative(a: f64, b: f64, scale: f64) -> f64 {
        (a - b).abs() / scale
    }

    /// The split deck and the unsplit one, stepped side by side from rest
    /// under the same wheel loads on off-centre rails, agree to 1e-10 of
    /// each quantity's peak (histories, flexibilities, deflection, velocity
    /// and acceleration under the wheels, the probe, the final state); the
    /// unsplit factor agrees with a dense LU of `A_b` (the independent
    /// reference).
    #[test]
    fn the_split_deck_steps_like_the_full_one() {
        let plate = PlateSpan::new(PlateParameters {
            nodes_x: 13,
            nodes_y: 9,
            ..PlateParameters::paper()
        })
        .unwrap();
        // Without its mirror the solver keeps the identity basis.
        let full_span = PlainSpan(&plate);
        let nm = Newmark::average_acceleration(2e-3);
        let rayleigh = RayleighCoefficients { a: 0.3, b: 2e-5 };
        let rails = [2.5, 4.0];
        let split = DirectOperators::new(&plate, span_basis(&plate), rails, nm, rayleigh).unwrap();
        let full =
            DirectOperators::new(&full_span, span_basis(&full_span), rails, nm, rayleigh).unwrap();
        assert!(split.is_split() && !full.is_split());
        assert!(2 * split.factor().len_values() < 3 * full.factor().len_values() / 2);

        let n = plate.dofs();
        let (c1, c2) = (1.0 + nm.a1 * rayleigh.b, nm.a0 + nm.a1 * rayleigh.a);
        let a_b = super::super::linear::linear_combination(c1, plate.stiffness(), c2, plate.mass());
        let b: Vec<f64> = (0..n).map(|i| (0.3 * i as f64).cos()).collect();
        let dense = a_b
            .to_dense()
            .partial_piv_lu()
            .solve(faer::Mat::from_fn(n, 1, |i, _| b[i]));
        let mut x = b.clone();
        full.factor().solve_in_place(&mut x);
        let scale = (0..n).fold(0.0f64, |m, i| m.max(dense[(i, 0)].abs()));
        assert!((0..n).all(|i| relative(x[i], dense[(i, 0)], scale) < 1e-10));

        let mut decks = [
            DirectDeck::new(&split, &plate, 1, nm),
            DirectDeck::new(&full, &full_span, 1, nm),
        ];
        // From rest, as a run starts; the state still goes through `start`.
        let rest = vec![0.0; n];
        let mut probe = InterpolationRow::new();
        plate.deflection_row(16.0, 6.5, &mut probe).unwrap();
        for deck in &mut decks {
            deck.start(&rest, &rest, &rest).unwrap();
            deck.bind_probes(&[(0, &probe)]).unwrap();
        }
        let mut rows = vec![InterpolationRow::new(); 4];
        let mut histories: [Vec<Vec<f64>>; 2] = [Vec::new(), Vec::new()];
        for step in 0..30 {
            let x = 3.0 + 0.8 * step as f64;
            let at = [(0.0, 2.5), (0.0, 4.0), (2.5, 2.5), (2.5, 4.0)];
            for (row, (dx, y)) in rows.iter_mut().zip(at) {
                plate.deflection_row(x + dx, y, row).unwrap();
            }
            let bound: Vec<BoundContact<'_>> = rows
                .iter()
                .zip(at)
                .map(|(row, (dx, y))| BoundContact {
                    span: 0,
                    position: [x + dx, y],
                    row,
                })
                .collect();
            let net: Vec<f64> = (0..4)
                .map(|i| -7e4 * (1.0 + 0.1 * (i + step) as f64))
                .collect();
            for (deck, history) in decks.iter_mut().zip(&mut histories) {
                deck.predict(&[false]);
                deck.bind(&bound, 1.0).unwrap();
                let mut out = Vec::new();
                for i in 0..4 {
                    out.extend(deck.history(i));
                    out.extend((0..4).map(|j| deck.flexibility(i, j)));
                }
                deck.apply(&net);
                deck.advance(&[false]);
                for i in 0..4 {
                    out.extend(deck.contact_kinematics(i));
                }
                let mut probe = [[0.0]; 2];
                let [w, w_ddot] = &mut probe;
                deck.probes(w, w_ddot);
                out.extend(probe.map(|[v]| v));
                history.push(out);
            }
        }
        // Each quantity within 1e-10 of its peak over the run.
        let quantities = histories[1][0].len();
        for k in 0..quantities {
            let peak = histories[1].iter().fold(0.0f64, |m, h| m.max(h[k].abs()));
            for (step, (s, f)) in histories[0].iter().zip(&histories[1]).enumerate() {
                assert!(
                    relative(s[k], f[k], peak) <= 1e-10,
                    "step {step}, quantity {k}: split {:e}, full {:e}",
                    s[k],
                    f[k]
                );
            }
        }
        let (us, vs) = decks[0].final_state();
        let (uf, vf) = decks[1].final_state();
        let scale = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(
            us.iter()
                .zip(&uf)
                .all(|(s, f)| relative(*s, *f, scale(&uf)) < 1e-10)
        );
        assert!(
            vs.iter()
                .zip(&vf)
                .all(|(s, f)| relative(*s, *f, scale(&vf)) < 1e-10)
        );
    }
}
