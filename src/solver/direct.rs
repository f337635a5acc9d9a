//! The direct deck (`analysis.solver: "direct"`): every span DOF integrated
//! by Newmark with the span's effective matrix `A_b = K + a0 M + a1 C`
//! factored once (the spans being identical), and `Z = A_b^-1 S`, the
//! response to unit loads on every DOF a rail line touches, computed once.
//! A step costs one product with `M` and one solve per moving span, then
//! `x_b += Z N^T f` (MODEL.md, Time integration).

use super::SolveError;
use super::deck::{Band, BoundContact, BoundRow, DeckResponse, dot_row};
use super::linear::{Ordering, SymmetricFactor, linear_combination, symmetric_spmv_add};
use super::newmark::Newmark;
use super::output::RayleighCoefficients;
use crate::model::bridge::{InterpolationRow, SpanModel};

/// Fill-reducing ordering of the span factor (see `Ordering`).
const ORDERING: Ordering = Ordering::Banded;

/// The constant operators of one span for one step size and damping.
pub struct DirectOperators {
    factor: SymmetricFactor,
    /// `Z = A_b^-1 S`: column `b` is the response to a unit load on `band.dofs[b]`.
    z: faer::Mat<f64>,
    band: Band,
    /// `x_b0 = A_b^-1 M (P + q_in_m Q) + q_direct Q` (see `load_free_response`).
    q_in_m: f64,
    q_direct: f64,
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
        let a_b = linear_combination(c1, span.stiffness(), c2, span.mass());
        let factor = SymmetricFactor::new(&a_b, ORDERING).map_err(SolveError::Factorization)?;
        let band = Band::new(span, rail_y);
        let mut z = faer::Mat::<f64>::zeros(span.dofs(), band.len());
        for (b, &dof) in band.dofs.iter().enumerate() {
            z[(dof, b)] = 1.0;
        }
        factor.solve_columns_in_place(z.as_mut());
        Ok(Self {
            factor,
            z,
            band,
            q_in_m: alpha - beta * c2 / c1,
            q_direct: beta / c1,
        })
    }

    /// The factor of `A_b` (one solve of it is the floor of a direct step).
    pub fn factor(&self) -> &SymmetricFactor {
        &self.factor
    }

    /// Memory held, bytes (the factor's values and `Z`).
    pub fn bytes(&self) -> usize {
        8 * (self.factor.len_values() + self.z.nrows() * self.z.ncols()) + self.band.bytes()
    }
}

/// A contact point bound for one step.
struct Bound {
    span: usize,
    row: InterpolationRow,
}

/// The state of every span DOF over one run.
pub struct DirectDeck<'a> {
    ops: &'a DirectOperators,
    mass: &'a faer::sparse::SparseColMat<usize, f64>,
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
    band_load: Vec<f64>,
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
            mass: span.mass(),
            nm,
            ns,
            u: vec![0.0; nb],
            v: vec![0.0; nb],
            a: vec![0.0; nb],
            hist_p: vec![0.0; nb],
            hist_q: vec![0.0; nb],
            x: vec![0.0; nb],
            scratch: vec![0.0; ns],
            band_load: vec![0.0; ops.band.len()],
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
        symmetric_spmv_add(self.mass, &self.scratch, 1.0, out);
        self.ops.factor.solve_in_place(out);
        for (o, q) in out.iter_mut().zip(&self.hist_q[range]) {
            *o += self.ops.q_direct * q;
        }
    }

    fn bind_rows(&self, rows: &[BoundRow<'_>], out: &mut Vec<Bound>) -> Result<(), SolveError> {
        out.clear();
        for &(span, row) in rows {
            out.push(Bound {
                span,
                row: row.clone(),
            });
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
        self.u.copy_from_slice(u);
        self.v.copy_from_slice(v);
        self.a.copy_from_slice(a);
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
        for &(_, row) in &contacts {
            for &(dof, _) in row {
                self.ops.band.column(dof)?;
            }
        }
        let mut bound = std::mem::take(&mut self.bound);
        self.bind_rows(&contacts, &mut bound)?;
        self.bound = bound;
        Ok(())
    }

    fn history(&self, i: usize) -> [f64; 3] {
        let b = &self.bound[i];
        let range = self.span_range(b.span);
        [
            dot_row(&b.row, &self.hist_p[range.clone()]),
            dot_row(&b.row, &self.hist_q[range.clone()]),
            dot_row(&b.row, &self.x[range]),
        ]
    }

    fn flexibility(&self, i: usize, j: usize) -> f64 {
        let band = &self.ops.band;
        let mut h = 0.0;
        for &(di, vi) in &self.bound[i].row {
            for &(dj, vj) in &self.bound[j].row {
                let column = band.column(dj).expect("checked by bind");
                h += vi * self.ops.z[(di, column)] * vj;
            }
        }
        h
    }

    /// `x_b = x_b0 + Z N^T net`, span by span.
    fn apply(&mut self, net: &[f64]) {
        for (i, &net_i) in net.iter().enumerate().take(self.bound.len()) {
            let span = self.bound[i].span;
            for &(dof, value) in &self.bound[i].row {
                let b = self.ops.band.column(dof).expect("checked by bind");
                if self.band_load[b] == 0.0 {
                    self.touched.push(b);
                }
                self.band_load[b] += value * net_i;
            }
            if self.bound[i + 1..].iter().all(|d| d.span != span) {
                let range = self.span_range(span);
                let out = &mut self.x[range];
                for &b in &self.touched {
                    let load_b = self.band_load[b];
                    for (o, z) in out.iter_mut().zip(self.ops.z.col(b).iter()) {
                        *o += z * load_b;
                    }
                    self.band_load[b] = 0.0;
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
            dot_row(&b.row, &self.u[range.clone()]),
            dot_row(&b.row, &self.v[range.clone()]),
            dot_row(&b.row, &self.a[range]),
        ]
    }

    fn probe(&self, k: usize) -> [f64; 2] {
        let p = &self.probes[k];
        let range = self.span_range(p.span);
        [
            dot_row(&p.row, &self.u[range.clone()]),
            dot_row(&p.row, &self.a[range]),
        ]
    }

    fn final_state(&self) -> (Vec<f64>, Vec<f64>) {
        (self.u.clone(), self.v.clone())
    }
}
