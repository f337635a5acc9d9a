//! The bridge as the coupled step sees it (MODEL.md, Time integration): the
//! one interface between the contact-space loop (`coupled.rs`) and a deck
//! model, with a direct (`direct.rs`: sparse factor of the span) and a modal
//! (`modal.rs`: modes plus residual flexibility) implementation.
//!
//! A step to new contact positions goes: [`DeckResponse::predict`] (every
//! moving span's Newmark history and its load-free new displacement `x_0`),
//! [`DeckResponse::bind`] (the contact points now on the deck: their rows
//! `N_c` and positions), the dense contact system from
//! [`DeckResponse::history`] and [`DeckResponse::contact_matrices`] (the
//! flexibility and, for a deck that leaves DOFs out, the quasi-static
//! residual and its convective acceleration), [`DeckResponse::apply`] (the
//! new displacement `x = x_0 + A^-1 N^T f`), then [`DeckResponse::advance`].

use super::SolveError;
use crate::model::bridge::InterpolationRow;

/// One point on the deck: its span and deflection row.
pub type BoundRow<'a> = (usize, &'a InterpolationRow);

/// One contact point on the deck for one step.
#[derive(Debug, Clone, Copy)]
pub struct BoundContact<'a> {
    pub span: usize,
    /// `[x, y]` on the span, m.
    pub position: [f64; 2],
    /// Its deflection row; empty for a deck whose [`DeckResponse::needs_rows`]
    /// is false.
    pub row: &'a InterpolationRow,
}

pub trait DeckResponse {
    /// Gives the deck its initial state (displacement and velocity and
    /// acceleration of every span DOF, spans one after another).
    fn start(&mut self, u: &[f64], v: &[f64], a: &[f64]) -> Result<(), SolveError>;
    /// Binds the probes whose displacement and acceleration are recorded.
    fn bind_probes(&mut self, probes: &[BoundRow<'_>]) -> Result<(), SolveError>;
    /// Starts a step: the Newmark history of every span not `at_rest` and its
    /// load-free new displacement (a span at rest stays at rest).
    fn predict(&mut self, at_rest: &[bool]);
    /// Whether [`Self::bind`] needs the contacts' deflection rows (a deck
    /// that tabulates its rail lines does not).
    fn needs_rows(&self) -> bool {
        true
    }
    /// Binds the contact points on the deck for this step, in order (they
    /// move at `speed`, m/s); later calls refer to them by their index in
    /// `contacts`.
    fn bind(&mut self, contacts: &[BoundContact<'_>], speed: f64) -> Result<(), SolveError>;
    /// `[N p, N q, N x_0]` at bound contact `i`: the deck's inertia history
    /// `p = a0 u + a2 v + a3 a`, damping history `q = a1 u + a4 v + a5 a`
    /// and load-free new displacement under the wheel.
    fn history(&self, i: usize) -> [f64; 3];
    /// `N_i A^-1 N_j^T`: the new deflection at bound contact `i` per unit
    /// upward load at bound contact `j` (both on the same span) of the
    /// deck's dynamic DOFs (all of them for `direct`, the modes kept for
    /// `modal`).
    fn flexibility(&self, i: usize, j: usize) -> f64;
    /// The contact-space matrices between the bound contacts (on spans
    /// `spans`), `n x n` row-major, zero between contacts on different spans:
    /// - `h`: [`Self::flexibility`];
    /// - `r`: `N_i R N_j^T`, the quasi-static deflection at `i` per unit
    ///   upward load at `j` of what the dynamic DOFs leave out (the residual
    ///   flexibility of a modal deck's modes left out). It has no mass and no
    ///   velocity: it adds to the deflection under the wheel, not to its
    ///   velocity or acceleration;
    /// - `s`: `v² ∂²/∂x_j² (N_i R N_j^T)`, the acceleration at `i` per unit
    ///   upward load at `j` of the residual deflection that load carries
    ///   along as it moves at `v` (quasi-static: the load's own rate of
    ///   change is neglected).
    ///
    /// `r` and `s` are zero for a deck that keeps every DOF (the default).
    fn contact_matrices(&self, spans: &[usize], h: &mut [f64], r: &mut [f64], s: &mut [f64]) {
        r.fill(0.0);
        s.fill(0.0);
        flexibility_matrix(self, spans, h);
    }
    /// The new displacement under the net upward loads `net[i]` at the bound
    /// contacts: `x = x_0 + A^-1 N^T net` plus the residual `R N^T net`.
    fn apply(&mut self, net: &[f64]);
    /// Whether the new displacement is finite.
    fn is_finite(&self) -> bool;
    /// Newmark update of every span not `at_rest` to the new displacement.
    fn advance(&mut self, at_rest: &[bool]);
    /// `[w, w', w'']` of the deck at bound contact `i` (after `advance`):
    /// `w` with the residual deflection, `w''` with its convective
    /// acceleration, `w'` without.
    fn contact_kinematics(&self, i: usize) -> [f64; 3];
    /// `w` and `w''` at every probe (after `advance`), in the order bound.
    fn probes(&self, w: &mut [f64], w_ddot: &mut [f64]);
    /// Displacement and velocity of every span DOF (spans one after another).
    fn final_state(&self) -> (Vec<f64>, Vec<f64>);
}

/// `h = [flexibility(i, j)]` between the bound contacts, row-major (0
/// between contacts on different spans).
pub fn flexibility_matrix<D: DeckResponse + ?Sized>(deck: &D, spans: &[usize], h: &mut [f64]) {
    let n = spans.len();
    for i in 0..n {
        for j in 0..=i {
            let value = if spans[i] == spans[j] {
                deck.flexibility(i, j)
            } else {
                0.0
            };
            h[i * n + j] = value;
            h[j * n + i] = value;
        }
    }
}

/// `sum of value * x[dof]` over a row.
pub fn dot_row(row: &[(usize, f64)], x: &[f64]) -> f64 {
    row.iter().map(|&(dof, v)| v * x[dof]).sum()
}

/// The rail-line DOFs of a span: every DOF a deflection row on a rail line
/// can touch, sorted, and the band column of each span DOF.
#[derive(Debug, Clone)]
pub struct Band {
    pub dofs: Vec<usize>,
    index: Vec<usize>,
}

impl Band {
    pub fn new(span: &dyn crate::model::bridge::SpanModel, rail_y: [f64; 2]) -> Self {
        let mut dofs: Vec<usize> = rail_y.iter().flat_map(|&y| span.line_dofs(y)).collect();
        dofs.sort_unstable();
        dofs.dedup();
        let mut index = vec![usize::MAX; span.dofs()];
        for (b, &dof) in dofs.iter().enumerate() {
            index[dof] = b;
        }
        Self { dofs, index }
    }

    pub fn len(&self) -> usize {
        self.dofs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.dofs.is_empty()
    }

    /// The band column of `dof`, or an error if no rail line touches it.
    pub fn column(&self, dof: usize) -> Result<usize, SolveError> {
        match self.index.get(dof).copied().unwrap_or(usize::MAX) {
            usize::MAX => Err(SolveError::ModelContract(format!(
                "a contact row touches DOF {dof}, which line_dofs did not list"
            ))),
            b => Ok(b),
        }
    }

    /// A row in band columns.
    pub fn map_row(
        &self,
        row: &InterpolationRow,
        out: &mut Vec<(usize, f64)>,
    ) -> Result<(), SolveError> {
        out.clear();
        for &(dof, v) in row {
            out.push((self.column(dof)?, v));
        }
        Ok(())
    }

    pub fn bytes(&self) -> usize {
        8 * (self.dofs.len() + self.index.len())
    }
}
