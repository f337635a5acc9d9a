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
//! wheel loads: their displacement on the rail-line DOFs ("the band") is
//! `u_r = R g`, `R = K^-1 - Φ Ω^-2 Φ^T` restricted to the band and `g` the
//! band loads of this step (`K^-1` on the band is computed once per deck).
//! `u_r` carries no mass or damping of its own, but it is a displacement
//! the wheels ride on, so its velocity and acceleration are those Newmark's
//! rule gives a displacement history (`u_r` is advanced like a DOF): the
//! wheel's inertia and the primary damper see the whole deflection under
//! them, as in the direct solver. The new deflection under the wheels is then
//! `y = N Φ q_0 + (N Φ diag(h) Φ^T N^T + N R N^T) f`, the same contact-space
//! system as `direct` with this flexibility. A probe's displacement adds its
//! own residual `N_p R g` (with `K^-1` on the probe's DOFs); its acceleration
//! is that of the modes kept (the band reported in the results).
//!
//! Known limit: with sprung cars (wheel masses on the deck) the residual's
//! Newmark acceleration, fed back through the wheel inertia, grows at the
//! paper's step sizes when few modes are kept (tests/it/solver_modal.rs shows
//! it on moving forces, where it converges as intended). `PreparedBridge`
//! therefore builds modal decks without it until the residual's kinematics
//! are treated quasi-statically (issue 9 follow-up).
//!
//! Cost of a step: `O(modes x wheels)` for the modes, and the residual's
//! `O(band x row)` per wheel: no sparse solve and no sparse product.

use faer::Mat;

use super::SolveError;
use super::deck::{Band, BoundRow, DeckResponse, dot_row};
use super::eigen::{EigenError, Modes, lowest_modes, modes_through};
use super::linear::{Ordering, SymmetricFactor, symmetric_spmv_add};
use super::newmark::Newmark;
use super::output::RayleighCoefficients;
use crate::model::bridge::SpanModel;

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
    /// `min_count` (one eigensolve; [`Self::keep`] then picks).
    pub fn solve(&self, span: &dyn SpanModel, min_count: usize) -> Result<Modes, EigenError> {
        let n = span.dofs();
        let (k, m) = (span.stiffness(), span.mass());
        match *self {
            ModeSelection::Count(count) => lowest_modes(k, m, count.clamp(1, n).max(min_count)),
            ModeSelection::MaxFrequency(hz) => {
                modes_through(k, m, min_count.max(1), 2.0 * std::f64::consts::PI * hz)
            }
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
    stiffness: Option<SymmetricFactor>,
}

impl ModalBasis {
    /// The modes `selection` keeps and, with `residual`, the residual
    /// flexibility of the rest on the rail lines at `rail_y`.
    pub fn new(
        span: &dyn SpanModel,
        rail_y: [f64; 2],
        selection: ModeSelection,
        residual: bool,
    ) -> Result<Self, SolveError> {
        let modes = selection.keep(&selection.solve(span, 1)?);
        Self::with_modes(span, rail_y, modes, residual)
    }

    /// The basis of `modes` (the lowest of the span, increasing) and, with
    /// `residual`, the residual flexibility of the rest on the rail lines.
    pub fn with_modes(
        span: &dyn SpanModel,
        rail_y: [f64; 2],
        modes: Modes,
        residual: bool,
    ) -> Result<Self, SolveError> {
        let n = span.dofs();
        let k = span.stiffness();
        let band = Band::new(span, rail_y);
        let nm = modes.omegas.len();
        let phi_band: Vec<f64> = band
            .dofs
            .iter()
            .flat_map(|&dof| (0..nm).map(move |i| (dof, i)))
            .map(|(dof, i)| modes.shapes[(dof, i)])
            .collect();
        let (residual, stiffness) = if residual {
            let factor = SymmetricFactor::new(k, Ordering::ReverseCuthillMckee)
                .map_err(|_| EigenError::NotPositiveDefinite("stiffness"))?;
            let nb = band.len();
            let mut z = Mat::<f64>::zeros(n, nb);
            for (b, &dof) in band.dofs.iter().enumerate() {
                z[(dof, b)] = 1.0;
            }
            factor.solve_columns_in_place(z.as_mut());
            let mut r = vec![0.0; nb * nb];
            for (bi, &di) in band.dofs.iter().enumerate() {
                for bj in 0..nb {
                    let modal: f64 = (0..nm)
                        .map(|i| {
                            phi_band[bi * nm + i] * phi_band[bj * nm + i]
                                / (modes.omegas[i] * modes.omegas[i])
                        })
                        .sum();
                    r[bi * nb + bj] = z[(di, bj)] - modal;
                }
            }
            (Some(r), Some(factor))
        } else {
            (None, None)
        };
        Ok(Self {
            modes,
            band,
            phi_band,
            residual,
            stiffness,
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
        8 * (shapes + self.phi_band.len() + residual + factor + self.modes.omegas.len())
            + self.band.bytes()
    }

    fn modes(&self) -> usize {
        self.modes.omegas.len()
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
#[derive(Default)]
struct Bound {
    span: usize,
    row: Vec<(usize, f64)>,
    phi: Vec<f64>,
}

/// A probe: `N_p Φ` and, with the residual, `r_p` with `N_p R_full g = r_p . g`.
struct ProbeRow {
    span: usize,
    phi: Vec<f64>,
    residual: Vec<f64>,
}

/// The modal and residual state of every span over one run.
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
    // Residual state on the band, `spans x band`.
    ur: Vec<f64>,
    vr: Vec<f64>,
    ar: Vec<f64>,
    hist_pr: Vec<f64>,
    hist_qr: Vec<f64>,
    ur_new: Vec<f64>,
    /// Band loads of the step, `spans x band`.
    load: Vec<f64>,
    touched: Vec<usize>,
    bound: Vec<Bound>,
    n_bound: usize,
    probes: Vec<ProbeRow>,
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
        let sb = if basis.has_residual() {
            spans * basis.band.len()
        } else {
            0
        };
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
            ur: vec![0.0; sb],
            vr: vec![0.0; sb],
            ar: vec![0.0; sb],
            hist_pr: vec![0.0; sb],
            hist_qr: vec![0.0; sb],
            ur_new: vec![0.0; sb],
            load: vec![0.0; sb],
            touched: Vec::new(),
            bound: Vec::new(),
            n_bound: 0,
            probes: Vec::new(),
        }
    }

    fn modes(&self, s: usize) -> std::ops::Range<usize> {
        let m = self.basis.modes();
        s * m..(s + 1) * m
    }

    fn band(&self, s: usize) -> std::ops::Range<usize> {
        let nb = self.basis.band.len();
        s * nb..(s + 1) * nb
    }

    fn residual_on(&self, b: &Bound, x: &[f64]) -> f64 {
        if self.basis.has_residual() {
            dot_row(&b.row, &x[self.band(b.span)])
        } else {
            0.0
        }
    }
}

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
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
        let shapes = &self.basis.modes.shapes;
        let m = self.basis.modes();
        let ns = self.span.dofs();
        self.probes.clear();
        for &(span, row) in probes {
            let phi: Vec<f64> = (0..m)
                .map(|i| row.iter().map(|&(d, v)| v * shapes[(d, i)]).sum())
                .collect();
            let residual = match &self.basis.stiffness {
                Some(factor) => {
                    // r_p = (K^-1 N_p^T)_band - Φ_band Ω^-2 (N_p Φ)^T.
                    let mut x = vec![0.0; ns];
                    for &(d, v) in row {
                        x[d] += v;
                    }
                    factor.solve_in_place(&mut x);
                    let w = self.basis.omegas();
                    self.basis
                        .band
                        .dofs
                        .iter()
                        .enumerate()
                        .map(|(b, &dof)| {
                            let modal: f64 = (0..m)
                                .map(|i| self.basis.phi_band[b * m + i] * phi[i] / (w[i] * w[i]))
                                .sum();
                            x[dof] - modal
                        })
                        .collect()
                }
                None => Vec::new(),
            };
            self.probes.push(ProbeRow {
                span,
                phi,
                residual,
            });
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
            if self.basis.has_residual() {
                for k in self.band(s) {
                    let (u, v, a) = (self.ur[k], self.vr[k], self.ar[k]);
                    self.hist_pr[k] = nm.inertia_history(u, v, a);
                    self.hist_qr[k] = nm.damping_history(u, v, a);
                }
            }
        }
    }

    fn bind(&mut self, contacts: &[BoundRow<'_>]) -> Result<(), SolveError> {
        if self.bound.len() < contacts.len() {
            self.bound.resize_with(contacts.len(), Bound::default);
        }
        for (b, &(span, row)) in self.bound.iter_mut().zip(contacts) {
            b.span = span;
            self.basis.band.map_row(row, &mut b.row)?;
            self.basis.project_band(&b.row, &mut b.phi);
        }
        self.n_bound = contacts.len();
        Ok(())
    }

    fn history(&self, i: usize) -> [f64; 3] {
        let b = &self.bound[i];
        let modes = self.modes(b.span);
        [
            dot(&b.phi, &self.hist_p[modes.clone()]) + self.residual_on(b, &self.hist_pr),
            dot(&b.phi, &self.hist_q[modes.clone()]) + self.residual_on(b, &self.hist_qr),
            dot(&b.phi, &self.q0[modes]),
        ]
    }

    fn flexibility(&self, i: usize, j: usize) -> f64 {
        let (bi, bj) = (&self.bound[i], &self.bound[j]);
        let modal: f64 = bi
            .phi
            .iter()
            .zip(&bj.phi)
            .zip(&self.h)
            .map(|((p, q), h)| p * h * q)
            .sum();
        let residual = match &self.basis.residual {
            Some(r) => {
                let nb = self.basis.band.len();
                let mut sum = 0.0;
                for &(ci, vi) in &bi.row {
                    let line = &r[ci * nb..(ci + 1) * nb];
                    sum += vi * bj.row.iter().map(|&(cj, vj)| line[cj] * vj).sum::<f64>();
                }
                sum
            }
            None => 0.0,
        };
        modal + residual
    }

    fn apply(&mut self, net: &[f64]) {
        let m = self.basis.modes();
        let nb = self.basis.band.len();
        // Spans without a wheel keep the load-free response.
        self.q_new.copy_from_slice(&self.q0);
        self.ur_new.fill(0.0);
        self.load.fill(0.0);
        for (i, &f) in net.iter().enumerate().take(self.n_bound) {
            let b = &self.bound[i];
            let s = b.span;
            for (k, (&p, &h)) in b.phi.iter().zip(&self.h).enumerate() {
                self.q_new[s * m + k] += h * p * f;
            }
            if self.basis.has_residual() {
                for &(c, v) in &b.row {
                    let k = s * nb + c;
                    if self.load[k] == 0.0 {
                        self.touched.push(k);
                    }
                    self.load[k] += v * f;
                }
            }
        }
        if let Some(r) = &self.basis.residual {
            for &k in &self.touched {
                let (s, c) = (k / nb, k % nb);
                let g = self.load[k];
                // R is symmetric: column c is row c.
                let out = &mut self.ur_new[s * nb..(s + 1) * nb];
                for (o, rv) in out.iter_mut().zip(&r[c * nb..(c + 1) * nb]) {
                    *o += rv * g;
                }
            }
            self.touched.clear();
        }
    }

    fn is_finite(&self) -> bool {
        self.q_new.iter().chain(&self.ur_new).all(|v| v.is_finite())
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
            if self.basis.has_residual() {
                for k in self.band(s) {
                    nm.advance(
                        &mut self.ur[k],
                        &mut self.vr[k],
                        &mut self.ar[k],
                        self.ur_new[k],
                    );
                }
            }
        }
    }

    fn contact_kinematics(&self, i: usize) -> [f64; 3] {
        let b = &self.bound[i];
        let modes = self.modes(b.span);
        [
            dot(&b.phi, &self.q[modes.clone()]) + self.residual_on(b, &self.ur),
            dot(&b.phi, &self.qd[modes.clone()]) + self.residual_on(b, &self.vr),
            dot(&b.phi, &self.qdd[modes]) + self.residual_on(b, &self.ar),
        ]
    }

    fn probe(&self, k: usize) -> [f64; 2] {
        let p = &self.probes[k];
        let modes = self.modes(p.span);
        let residual = if p.residual.is_empty() {
            0.0
        } else {
            dot(&p.residual, &self.load[self.band(p.span)])
        };
        [
            dot(&p.phi, &self.q[modes.clone()]) + residual,
            dot(&p.phi, &self.qdd[modes]),
        ]
    }

    /// `Φ q` plus the residual on the band DOFs.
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
            if self.basis.has_residual() {
                let nb = self.basis.band.len();
                for (b, &dof) in self.basis.band.dofs.iter().enumerate() {
                    u[s * ns + dof] += self.ur[s * nb + b];
                    v[s * ns + dof] += self.vr[s * nb + b];
                }
            }
        }
        (u, v)
    }
}
