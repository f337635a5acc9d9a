//! Coupled train–bridge integration (MODEL.md, Wheel–rail contact and Time
//! integration; paper Eqs. 6 and 46–60 with half a wheelset per contact point).
//!
//! Per step the effective matrix is
//!
//! ```text
//! [ A_b + U D U^T    -U G E ] [x_b]   [r_b]
//! [ -E^T G U^T        A_v   ] [x_v] = [r_v]
//! ```
//!
//! with `A_b = K_b + a0 M_b + a1 C_b` constant, `A_v` the constant train block, `U` the deflection
//! rows `N_c^T` of the contact points now on the bridge, `D = k + a0 m + a1 c`
//! and `G = k + a1 c` per point, and `E` the bogie-point rows of the train. With
//! `y = U^T x_b` (the deck deflection under the wheels) the system reduces to a
//! dense one in `y` of the size of the active contact set. The bridge enters
//! only through [`DeckResponse`]: `U^T x_b0` (its load-free new deflection
//! under the wheels), its flexibility `U^T A_b^-1 U` between wheels, and
//! `x_b = x_b0 + A_b^-1 U f`; `direct.rs` and `modal.rs` implement it.
//! Nothing is re-assembled and nothing re-factored per step.

use nalgebra::{DMatrix, DVector};

use super::deck::{BoundContact, BoundRow, DeckResponse};
use super::direct::{DirectDeck, DirectOperators};
use super::linear::dot;
use super::mirror::span_basis;
use super::newmark::Newmark;
use super::output::{Probe, RayleighCoefficients};
use super::record::{Recorder, Sample, contact_labels};
use super::{Control, SolveError};
use crate::model::bridge::{InterpolationRow, SpanModel};
use crate::model::train::{ContactPoint, Rail, Train};

/// Rail irregularity at `x` of a rail: `[r, dr/dx, d²r/dx²]` (m, -, 1/m).
pub type RailFunction<'a> = &'a (dyn Fn(Rail, f64) -> [f64; 3] + Sync);

/// Everything the integrator needs, in model terms (SI units).
pub struct Problem<'a> {
    pub span: &'a dyn SpanModel,
    pub spans: usize,
    pub train: &'a Train,
    pub rails: RailFunction<'a>,
    /// Lateral positions of the left and right contact lines, m.
    pub rail_y: [f64; 2],
    /// m/s
    pub speed: f64,
    /// Position of the first axle at t = 0, m.
    pub start_position: f64,
    pub steps: usize,
    pub newmark: Newmark,
    pub rayleigh: RayleighCoefficients,
    pub probes: Vec<Probe>,
    pub every: usize,
}

/// The raw outcome of an integration.
pub struct Response {
    pub recorder: Recorder,
    /// Displacement and velocity of every bridge DOF (span after span) and
    /// every train DOF at the last step.
    pub final_state: FinalState,
}

/// The state at the end of a run.
pub struct FinalState {
    pub bridge_displacement: Vec<f64>,
    pub bridge_velocity: Vec<f64>,
    pub train_displacement: Vec<f64>,
    pub train_velocity: Vec<f64>,
}

/// How many steps pass between two progress callbacks.
const PROGRESS_INTERVAL: usize = 16;

/// Constant data of one contact point.
struct Contact {
    point: ContactPoint,
    /// `k + a0 m + a1 c`
    d: f64,
    /// `k + a1 c`
    g: f64,
    /// `A_v^-1 e^T` on the DOFs `f_start..` (its car's: the rest is zero).
    f: Vec<f64>,
    f_start: usize,
}

/// State of a contact point at the current step.
#[derive(Clone, Copy, Default)]
struct Kinematics {
    r: f64,
    r_dot: f64,
    r_ddot: f64,
    /// Span the point is on, if it is on the bridge.
    span: Option<usize>,
    /// `[x, y]` on that span, m.
    local: [f64; 2],
}

/// Displacement, velocity and acceleration of every DOF: bridge spans one
/// after another, then the train.
struct State {
    u_b: Vec<f64>,
    v_b: Vec<f64>,
    a_b: Vec<f64>,
    u_v: Vec<f64>,
    v_v: Vec<f64>,
    a_v: Vec<f64>,
}

/// Where every contact point is at one instant.
struct ContactSet {
    kinematics: Vec<Kinematics>,
    rows: Vec<InterpolationRow>,
    /// Indices of the points on the bridge.
    active: Vec<usize>,
}

/// The constant operators of a run and the contact points' constants.
struct CoupledSystem<'a> {
    problem: &'a Problem<'a>,
    nm: Newmark,
    /// DOFs of one span.
    ns: usize,
    /// Train DOFs.
    nv: usize,
    m_v: RowBlocks,
    c_v: RowBlocks,
    a_v_inv: RowBlocks,
    contacts: Vec<Contact>,
    /// `W = G E A_v^-1 E^T G` over all contact points: how the train couples
    /// two wheels, constant for the run.
    train_coupling: DMatrix<f64>,
    /// `W_k = G E A_v^-1 E^T K`: the same through the primary spring alone
    /// (what a quasi-static residual deflection drives).
    spring_coupling: DMatrix<f64>,
    probe_rows: Vec<(usize, InterpolationRow)>,
}

/// Binds the contact points of `set` now on the bridge to `deck`.
fn bind_contacts(
    deck: &mut dyn DeckResponse,
    set: &ContactSet,
    speed: f64,
) -> Result<(), SolveError> {
    let bound: Vec<BoundContact<'_>> = set
        .active
        .iter()
        .map(|&c| BoundContact {
            span: set.kinematics[c].span.expect("active"),
            position: set.kinematics[c].local,
            row: &set.rows[c],
        })
        .collect();
    deck.bind(&bound, speed)
}

/// A dense matrix stored with the first and last non-zero column of each
/// row: the train's matrices are block diagonal by car, so a product costs
/// the blocks only (the same sums as the full product).
struct RowBlocks {
    values: Vec<f64>,
    n: usize,
    ranges: Vec<(usize, usize)>,
}

impl RowBlocks {
    fn new(m: &DMatrix<f64>) -> Self {
        let n = m.ncols();
        let values: Vec<f64> = (0..m.nrows())
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .map(|(i, j)| m[(i, j)])
            .collect();
        let ranges = values
            .chunks(n.max(1))
            .take(m.nrows())
            .map(|row| {
                let lo = row.iter().position(|&v| v != 0.0).unwrap_or(0);
                let hi = row.iter().rposition(|&v| v != 0.0).map_or(lo, |h| h + 1);
                (lo, hi)
            })
            .collect();
        Self { values, n, ranges }
    }

    /// `out += A x`.
    fn mul_add(&self, x: &[f64], out: &mut [f64]) {
        for (i, (o, &(lo, hi))) in out.iter_mut().zip(&self.ranges).enumerate() {
            *o += dot(&self.values[i * self.n + lo..i * self.n + hi], &x[lo..hi]);
        }
    }
}

/// Solves `A x = b` in place (`a` row-major `n x n`, overwritten by its LU
/// factors with partial pivoting; `b` by `x`); false if a pivot is zero.
fn lu_solve_in_place(a: &mut [f64], n: usize, pivots: &mut Vec<usize>, b: &mut [f64]) -> bool {
    pivots.clear();
    for k in 0..n {
        let p = (k..n)
            .max_by(|&i, &j| a[i * n + k].abs().total_cmp(&a[j * n + k].abs()))
            .expect("k < n");
        if a[p * n + k] == 0.0 {
            return false;
        }
        pivots.push(p);
        if p != k {
            for j in 0..n {
                a.swap(k * n + j, p * n + j);
            }
            b.swap(k, p);
        }
        let pivot = a[k * n + k];
        for i in k + 1..n {
            let l = a[i * n + k] / pivot;
            if l != 0.0 {
                a[i * n + k] = l;
                for j in k + 1..n {
                    a[i * n + j] -= l * a[k * n + j];
                }
                b[i] -= l * b[k];
            } else {
                a[i * n + k] = 0.0;
            }
        }
    }
    for k in (0..n).rev() {
        let s: f64 = (k + 1..n).map(|j| a[k * n + j] * b[j]).sum();
        b[k] = (b[k] - s) / a[k * n + k];
    }
    true
}

/// Buffers of one step, reused from step to step.
#[derive(Default)]
struct StepWork {
    hist_pv: Vec<f64>,
    hist_qv: Vec<f64>,
    r_v: Vec<f64>,
    /// The new train displacement.
    x_v: Vec<f64>,
    /// `[N p, N q, N x_0]` of each contact on the deck.
    history: Vec<[f64; 3]>,
    /// `na x na` row-major: `H`, `R`, `M S`, `D - W`, `K - W_k` and the system.
    h: Vec<f64>,
    r: Vec<f64>,
    s_r: Vec<f64>,
    d_minus_w: Vec<f64>,
    k_minus_wk: Vec<f64>,
    system: Vec<f64>,
    pivots: Vec<usize>,
    /// The right-hand side, then the net upward loads.
    rhs: Vec<f64>,
    y_m: Vec<f64>,
    y_r: Vec<f64>,
    spans: Vec<usize>,
}

impl StepWork {
    fn new(nv: usize) -> Self {
        Self {
            hist_pv: vec![0.0; nv],
            hist_qv: vec![0.0; nv],
            r_v: vec![0.0; nv],
            x_v: vec![0.0; nv],
            ..Self::default()
        }
    }

    /// Sizes the contact-space buffers for `na` contacts on the deck.
    fn resize(&mut self, na: usize) {
        for m in [
            &mut self.h,
            &mut self.r,
            &mut self.s_r,
            &mut self.d_minus_w,
            &mut self.k_minus_wk,
            &mut self.system,
        ] {
            m.clear();
            m.resize(na * na, 0.0);
        }
        for v in [&mut self.rhs, &mut self.y_m, &mut self.y_r] {
            v.clear();
            v.resize(na, 0.0);
        }
    }
}

/// `u_v[z] + lever u_v[phi]` of the bogie point above a contact (0 for a moving force).
fn bogie_dot(p: &ContactPoint, x: &[f64]) -> f64 {
    p.bogie.map_or(0.0, |b| x[b.z_dof] + b.lever * x[b.phi_dof])
}

impl Contact {
    /// [`bogie_dot`] of `p` with this contact's `A_v^-1 e^T`.
    fn bogie_dot_f(&self, p: &ContactPoint) -> f64 {
        let at = |dof: usize| {
            dof.checked_sub(self.f_start)
                .and_then(|k| self.f.get(k))
                .copied()
                .unwrap_or(0.0)
        };
        p.bogie
            .map_or(0.0, |b| at(b.z_dof) + b.lever * at(b.phi_dof))
    }
}

impl<'a> CoupledSystem<'a> {
    fn new(problem: &'a Problem<'a>) -> Result<Self, SolveError> {
        let nm = problem.newmark;
        let span = problem.span;

        // Train: A_v = K_v + a0 M_v + a1 C_v, dense and small.
        let (m_v, c_v, k_v) = problem.train.matrices();
        let nv = m_v.nrows();
        let a_v_inv = if nv > 0 {
            (&k_v + &m_v * nm.a0 + &c_v * nm.a1)
                .cholesky()
                .ok_or_else(|| SolveError::Factorization("train effective matrix".into()))?
                .inverse()
        } else {
            DMatrix::zeros(0, 0)
        };
        let contacts = problem
            .train
            .contact_points()
            .into_iter()
            .map(|point| {
                let f: Vec<f64> = match point.bogie {
                    Some(b) => (0..nv)
                        .map(|i| a_v_inv[(i, b.z_dof)] + b.lever * a_v_inv[(i, b.phi_dof)])
                        .collect(),
                    None => vec![0.0; nv],
                };
                let f_start = f.iter().position(|&v| v != 0.0).unwrap_or(nv);
                let f_end = f.iter().rposition(|&v| v != 0.0).map_or(f_start, |e| e + 1);
                Contact {
                    d: point.stiffness + nm.a0 * point.wheel_mass + nm.a1 * point.damping,
                    g: point.stiffness + nm.a1 * point.damping,
                    f: f[f_start..f_end].to_vec(),
                    f_start,
                    point,
                }
            })
            .collect::<Vec<Contact>>();
        let train_coupling = DMatrix::from_fn(contacts.len(), contacts.len(), |i, j| {
            let (ci, cj) = (&contacts[i], &contacts[j]);
            ci.g * cj.g * cj.bogie_dot_f(&ci.point)
        });
        let spring_coupling = DMatrix::from_fn(contacts.len(), contacts.len(), |i, j| {
            let (ci, cj) = (&contacts[i], &contacts[j]);
            ci.g * cj.point.stiffness * cj.bogie_dot_f(&ci.point)
        });
        let mut probe_rows = Vec::with_capacity(problem.probes.len());
        for probe in &problem.probes {
            let mut row = InterpolationRow::new();
            span.deflection_row(probe.x, probe.y, &mut row)?;
            probe_rows.push((probe.span, row));
        }
        Ok(Self {
            problem,
            nm,
            ns: span.dofs(),
            nv,
            m_v: RowBlocks::new(&m_v),
            c_v: RowBlocks::new(&c_v),
            a_v_inv: RowBlocks::new(&a_v_inv),
            contacts,
            train_coupling,
            spring_coupling,
            probe_rows,
        })
    }

    /// Positions, rail irregularity and (if `rows`) deflection rows of every
    /// point at `t`.
    fn place(&self, t: f64, set: &mut ContactSet, rows: bool) -> Result<(), SolveError> {
        let p = self.problem;
        let length = p.span.length();
        let bridge_length = length * p.spans as f64;
        let front = p.start_position + p.speed * t;
        set.active.clear();
        for (c, contact) in self.contacts.iter().enumerate() {
            let x = front - contact.point.offset;
            let [r, slope, curvature] = (p.rails)(contact.point.rail, x);
            let span = (0.0..bridge_length)
                .contains(&x)
                .then(|| ((x / length) as usize).min(p.spans - 1));
            let y = p.rail_y[contact.point.rail.index()];
            let local = span.map_or(0.0, |s| (x - s as f64 * length).clamp(0.0, length));
            set.kinematics[c] = Kinematics {
                r,
                r_dot: p.speed * slope,
                r_ddot: p.speed * p.speed * curvature,
                span,
                local: [local, y],
            };
            set.rows[c].clear();
            if span.is_some() {
                if rows {
                    p.span.deflection_row(local, y, &mut set.rows[c])?;
                }
                set.active.push(c);
            }
        }
        Ok(())
    }

    /// Bridge at rest and undeformed; train in static equilibrium on the rail
    /// as it lies under its wheels at `t = 0` (MODEL.md, Time integration):
    /// `K_v u = E^T diag(k) r` (`K_v` holds the primary springs to the contact
    /// points), no body or bogie velocity, and the acceleration from the
    /// equation of motion, `M_v a = E^T diag(c) r_dot` (the spring forces
    /// balance). Contact points on the undeformed bridge see the same rail.
    fn initial_state(&self, set: &ContactSet) -> Result<State, SolveError> {
        let nb = self.ns * self.problem.spans;
        let nv = self.nv;
        let mut spring = DVector::<f64>::zeros(nv);
        let mut damper = DVector::<f64>::zeros(nv);
        for (contact, k) in self.contacts.iter().zip(&set.kinematics) {
            if let Some(b) = contact.point.bogie {
                let (f_k, f_c) = (
                    contact.point.stiffness * k.r,
                    contact.point.damping * k.r_dot,
                );
                spring[b.z_dof] += f_k;
                spring[b.phi_dof] += b.lever * f_k;
                damper[b.z_dof] += f_c;
                damper[b.phi_dof] += b.lever * f_c;
            }
        }
        let (u_v, a_v) = if nv > 0 {
            let (m_v, _, k_v) = self.problem.train.matrices();
            let u = k_v
                .cholesky()
                .ok_or_else(|| SolveError::Factorization("train stiffness matrix".into()))?
                .solve(&spring);
            let a = m_v
                .cholesky()
                .ok_or_else(|| SolveError::Factorization("train mass matrix".into()))?
                .solve(&damper);
            (u, a)
        } else {
            (spring, damper)
        };
        Ok(State {
            u_b: vec![0.0; nb],
            v_b: vec![0.0; nb],
            a_b: vec![0.0; nb],
            u_v: u_v.as_slice().to_vec(),
            v_v: vec![0.0; nv],
            a_v: a_v.as_slice().to_vec(),
        })
    }

    /// One Newmark step to the contact positions in `set`: leaves the new
    /// train displacement in `work.x_v` and the new bridge displacement in
    /// `deck`. Allocates nothing once `work` has grown to the contact count.
    fn solve_step(
        &self,
        state: &State,
        set: &ContactSet,
        at_rest: &[bool],
        deck: &mut dyn DeckResponse,
        work: &mut StepWork,
    ) -> Result<(), SolveError> {
        let nm = &self.nm;
        deck.predict(at_rest);
        bind_contacts(deck, set, self.problem.speed)?;

        // Train history and forcing (paper Eq. 57) and C_vb (a1 u_b + a4 v_b + a5 a_b),
        // C_vb = -c e^T N.
        let nv = self.nv;
        for i in 0..nv {
            let (u, v, a) = (state.u_v[i], state.v_v[i], state.a_v[i]);
            work.hist_pv[i] = nm.inertia_history(u, v, a);
            work.hist_qv[i] = nm.damping_history(u, v, a);
        }
        let r_v = &mut work.r_v;
        r_v.fill(0.0);
        self.m_v.mul_add(&work.hist_pv, r_v);
        self.c_v.mul_add(&work.hist_qv, r_v);
        let active = &set.active;
        let na = active.len();
        work.history.clear();
        work.history.extend((0..na).map(|i| deck.history(i)));
        let mut on_deck = active.iter().zip(&work.history).peekable();
        for (c, contact) in self.contacts.iter().enumerate() {
            let deck_history = match on_deck.peek() {
                Some(&(&a, h)) if a == c => {
                    on_deck.next();
                    Some(h)
                }
                _ => None,
            };
            if let Some(b) = contact.point.bogie {
                let k = set.kinematics[c];
                let mut force = contact.point.stiffness * k.r + contact.point.damping * k.r_dot;
                if let Some(h) = deck_history {
                    force -= contact.point.damping * h[1];
                }
                r_v[b.z_dof] += force;
                r_v[b.phi_dof] += b.lever * force;
            }
        }
        let x_v = &mut work.x_v;
        x_v.fill(0.0);
        self.a_v_inv.mul_add(r_v, x_v);
        if na == 0 {
            deck.apply(&[]);
            return Ok(());
        }

        // Known loads on the deck under each wheel, t_c (paper Eq. 58 and the
        // wheel-mass and damping history terms), the flexibility H = U^T A_b^-1 U
        // between wheels on the same span, and the quasi-static residual R of a
        // deck that leaves DOFs out (deck.rs).
        let w = &mut *work;
        w.resize(na);
        w.spans.clear();
        w.spans.extend(
            active
                .iter()
                .map(|&c| set.kinematics[c].span.expect("active")),
        );
        deck.contact_matrices(&w.spans, &mut w.h, &mut w.r, &mut w.s_r);
        for (i, &c) in active.iter().enumerate() {
            let p = &self.contacts[c].point;
            let k = set.kinematics[c];
            let [p_c, q_c, _] = w.history[i];
            let qv_c = bogie_dot(p, &w.hist_qv);
            w.rhs[i] = p.wheel_mass * p_c + p.damping * (q_c - qv_c)
                - (p.static_force
                    + p.wheel_mass * k.r_ddot
                    + p.stiffness * k.r
                    + p.damping * k.r_dot);
            for value in &mut w.s_r[i * na..(i + 1) * na] {
                *value *= p.wheel_mass;
            }
        }

        // The deck deflection under the wheels is y = y_m + y_r: y_m = y_0 + H f
        // of the dynamic DOFs, under the wheel mass and the primary damper and
        // spring, and y_r = R f, under the spring only; the wheel mass also
        // feels the residual's convective acceleration S f. With x_v = x_v0 +
        // A_v^-1 E^T (G y_m + K y_r) the net upward loads are
        // f = t + G E x_v0 - (D - W) y_m - (K - W_k) y_r - M S f,
        // W = G E A_v^-1 E^T G, W_k = G E A_v^-1 E^T K, M the wheel masses, so
        // (I + (D - W) H + (K - W_k) R + M S) f = t + G E x_v0 - (D - W) y_0.
        let mut coupled = false;
        for (i, &c) in active.iter().enumerate() {
            let ci = &self.contacts[c];
            w.rhs[i] += ci.g * bogie_dot(&ci.point, &w.x_v);
            for (j, &d) in active.iter().enumerate() {
                let coupling = self.train_coupling[(c, d)];
                let spring = self.spring_coupling[(c, d)];
                let k_j = self.contacts[d].point.stiffness;
                let dw = if i == j { ci.d - coupling } else { -coupling };
                let kw = if i == j { k_j - spring } else { -spring };
                w.d_minus_w[i * na + j] = dw;
                w.k_minus_wk[i * na + j] = kw;
                coupled |= dw != 0.0 || kw != 0.0;
            }
        }
        for i in 0..na {
            let row = &w.d_minus_w[i * na..(i + 1) * na];
            w.rhs[i] -= row
                .iter()
                .zip(&w.history)
                .map(|(a, h)| a * h[2])
                .sum::<f64>();
        }
        coupled |= w.s_r.iter().any(|&v| v != 0.0);
        // Moving forces (no wheel mass, spring or damper): the system is I.
        if coupled {
            let sys = &mut w.system;
            sys.fill(0.0);
            for i in 0..na {
                sys[i * na + i] = 1.0;
                let row = &mut sys[i * na..(i + 1) * na];
                for k in 0..na {
                    let (dw, kw) = (w.d_minus_w[i * na + k], w.k_minus_wk[i * na + k]);
                    if dw != 0.0 {
                        for (o, h) in row.iter_mut().zip(&w.h[k * na..(k + 1) * na]) {
                            *o += dw * h;
                        }
                    }
                    if kw != 0.0 {
                        for (o, r) in row.iter_mut().zip(&w.r[k * na..(k + 1) * na]) {
                            *o += kw * r;
                        }
                    }
                }
                for (o, s) in row.iter_mut().zip(&w.s_r[i * na..(i + 1) * na]) {
                    *o += s;
                }
            }
            if !lu_solve_in_place(sys, na, &mut w.pivots, &mut w.rhs) {
                return Err(SolveError::Factorization(
                    "contact-space system is singular".into(),
                ));
            }
        }
        // w.rhs now holds the net upward loads f.
        for i in 0..na {
            let (h_row, r_row) = (&w.h[i * na..(i + 1) * na], &w.r[i * na..(i + 1) * na]);
            w.y_m[i] = w.history[i][2] + h_row.iter().zip(&w.rhs).map(|(h, f)| h * f).sum::<f64>();
            w.y_r[i] = r_row.iter().zip(&w.rhs).map(|(r, f)| r * f).sum::<f64>();
        }

        // x_v = x_v0 + A_v^-1 E^T (G y_m + K y_r).
        for (i, &c) in active.iter().enumerate() {
            let ci = &self.contacts[c];
            let drive = ci.g * w.y_m[i] + ci.point.stiffness * w.y_r[i];
            for (xv, f) in w.x_v[ci.f_start..].iter_mut().zip(&ci.f) {
                *xv += f * drive;
            }
        }
        deck.apply(&w.rhs[..na]);
        Ok(())
    }

    /// Records the state at `step`: probes, carbody accelerations and the
    /// wheel–rail contact forces `Q = P + m (w'' + r'') + k (w + r - z_b) + c (w' + r' - z_b')`.
    fn record(
        &self,
        step: usize,
        state: &State,
        set: &ContactSet,
        deck: &dyn DeckResponse,
        out: &mut Outputs,
        recorder: &mut Recorder,
    ) {
        deck.probes(&mut out.probe_u, &mut out.probe_a);
        let mut on_deck = set.active.iter().enumerate().peekable();
        for (c, value) in out.carbody.iter_mut().enumerate() {
            *value = state.a_v[6 * c];
        }
        for (c, contact) in self.contacts.iter().enumerate() {
            let p = &contact.point;
            let k = set.kinematics[c];
            let (w, w_dot, w_ddot) = match on_deck.peek() {
                Some(&(i, &a)) if a == c && k.span.is_some() => {
                    on_deck.next();
                    let [w, w_dot, w_ddot] = deck.contact_kinematics(i);
                    (w, w_dot, w_ddot)
                }
                _ => (0.0, 0.0, 0.0),
            };
            out.on_bridge[c] = k.span.is_some();
            out.forces[c] = p.static_force
                + p.wheel_mass * (w_ddot + k.r_ddot)
                + p.stiffness * (w + k.r - bogie_dot(p, &state.u_v))
                + p.damping * (w_dot + k.r_dot - bogie_dot(p, &state.v_v));
        }
        recorder.push(
            step,
            &Sample {
                t: step as f64 * self.nm.dt,
                probe_displacement: &out.probe_u,
                probe_acceleration: &out.probe_a,
                carbody_acceleration: &out.carbody,
                contact_force: &out.forces,
                contact_on_bridge: &out.on_bridge,
            },
        );
    }
}

/// Buffers of one recorded sample.
struct Outputs {
    probe_u: Vec<f64>,
    probe_a: Vec<f64>,
    carbody: Vec<f64>,
    forces: Vec<f64>,
    on_bridge: Vec<bool>,
}

/// Integrates the coupled system over `problem.steps` steps from the initial
/// state of MODEL.md, Time integration (see `CoupledSystem::initial_state`),
/// with the direct deck (the span's effective matrix factored for this run).
pub fn integrate(
    problem: &Problem<'_>,
    progress: &mut dyn FnMut(f64) -> Control,
) -> Result<Response, SolveError> {
    let ops = DirectOperators::new(
        problem.span,
        span_basis(problem.span),
        problem.rail_y,
        problem.newmark,
        problem.rayleigh,
    )?;
    let mut deck = DirectDeck::new(&ops, problem.span, problem.spans, problem.newmark);
    integrate_on(problem, &mut deck, progress)
}

/// Integrates the coupled system over `problem.steps` steps from the initial
/// state of `CoupledSystem::initial_state` on `deck` (whose damping is its
/// own; `problem.rayleigh` is not read here).
pub fn integrate_on(
    problem: &Problem<'_>,
    deck: &mut dyn DeckResponse,
    progress: &mut dyn FnMut(f64) -> Control,
) -> Result<Response, SolveError> {
    let system = CoupledSystem::new(problem)?;
    let n_contacts = system.contacts.len();
    let mut recorder = Recorder::new(
        problem.every,
        problem.probes.clone(),
        problem.train.car_count(),
        contact_labels(problem.train, system.contacts.iter().map(|c| &c.point)),
        system
            .contacts
            .iter()
            .map(|c| c.point.static_force)
            .collect(),
    );
    recorder.reserve(problem.steps);
    let mut set = ContactSet {
        kinematics: vec![Kinematics::default(); n_contacts],
        rows: vec![InterpolationRow::new(); n_contacts],
        active: Vec::with_capacity(n_contacts),
    };
    let mut out = Outputs {
        probe_u: vec![0.0; problem.probes.len()],
        probe_a: vec![0.0; problem.probes.len()],
        carbody: vec![0.0; problem.train.car_count()],
        forces: vec![0.0; n_contacts],
        on_bridge: vec![false; n_contacts],
    };
    // A span no wheel has reached yet stays exactly at rest: skip its solves.
    let mut at_rest = vec![true; problem.spans];
    let mut work = StepWork::new(system.nv);

    let rows = deck.needs_rows();
    system.place(0.0, &mut set, rows)?;
    let mut state = system.initial_state(&set)?;
    deck.start(&state.u_b, &state.v_b, &state.a_b)?;
    let probes: Vec<BoundRow<'_>> = system.probe_rows.iter().map(|(s, r)| (*s, r)).collect();
    deck.bind_probes(&probes)?;
    bind_contacts(deck, &set, problem.speed)?;
    system.record(0, &state, &set, deck, &mut out, &mut recorder);
    let nm = problem.newmark;
    for step in 1..=problem.steps {
        system.place(step as f64 * nm.dt, &mut set, rows)?;
        for &c in &set.active {
            at_rest[set.kinematics[c].span.expect("active")] = false;
        }
        system.solve_step(&state, &set, &at_rest, deck, &mut work)?;
        let x_v = &work.x_v;
        if !(x_v.iter().all(|v| v.is_finite()) && deck.is_finite()) {
            return Err(SolveError::Diverged {
                step,
                t: step as f64 * nm.dt,
            });
        }
        deck.advance(&at_rest);
        for (((u, v), a), &x) in state
            .u_v
            .iter_mut()
            .zip(&mut state.v_v)
            .zip(&mut state.a_v)
            .zip(x_v)
        {
            nm.advance(u, v, a, x);
        }
        system.record(step, &state, &set, deck, &mut out, &mut recorder);
        if (step % PROGRESS_INTERVAL == 0 || step == problem.steps)
            && progress(step as f64 / problem.steps as f64) == Control::Stop
        {
            return Err(SolveError::Cancelled { step });
        }
    }
    let (bridge_displacement, bridge_velocity) = deck.final_state();
    Ok(Response {
        recorder,
        final_state: FinalState {
            bridge_displacement,
            bridge_velocity,
            train_displacement: state.u_v,
            train_velocity: state.v_v,
        },
    })
}
