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

use super::deck::{BoundRow, DeckResponse};
use super::direct::{DirectDeck, DirectOperators};
use super::newmark::Newmark;
use super::output::{Probe, RayleighCoefficients};
use super::record::{Recorder, Sample};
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
    /// `A_v^-1 e^T`
    f: Vec<f64>,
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
    u_v: DVector<f64>,
    v_v: DVector<f64>,
    a_v: DVector<f64>,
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
    m_v: DMatrix<f64>,
    c_v: DMatrix<f64>,
    a_v_inv: DMatrix<f64>,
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
    let bound: Vec<BoundRow<'_>> = set
        .active
        .iter()
        .map(|&c| (set.kinematics[c].span.expect("active"), &set.rows[c]))
        .collect();
    deck.bind(&bound)?;
    let positions: Vec<[f64; 2]> = set
        .active
        .iter()
        .map(|&c| set.kinematics[c].local)
        .collect();
    deck.locate(&positions, speed)
}

/// `u_v[z] + lever u_v[phi]` of the bogie point above a contact (0 for a moving force).
fn bogie_dot(p: &ContactPoint, x: &[f64]) -> f64 {
    p.bogie.map_or(0.0, |b| x[b.z_dof] + b.lever * x[b.phi_dof])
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
            .map(|point| Contact {
                d: point.stiffness + nm.a0 * point.wheel_mass + nm.a1 * point.damping,
                g: point.stiffness + nm.a1 * point.damping,
                f: match point.bogie {
                    Some(b) => (0..nv)
                        .map(|i| a_v_inv[(i, b.z_dof)] + b.lever * a_v_inv[(i, b.phi_dof)])
                        .collect(),
                    None => vec![0.0; nv],
                },
                point,
            })
            .collect::<Vec<Contact>>();
        let train_coupling = DMatrix::from_fn(contacts.len(), contacts.len(), |i, j| {
            let (ci, cj) = (&contacts[i], &contacts[j]);
            ci.g * cj.g * bogie_dot(&ci.point, &cj.f)
        });
        let spring_coupling = DMatrix::from_fn(contacts.len(), contacts.len(), |i, j| {
            let (ci, cj) = (&contacts[i], &contacts[j]);
            ci.g * cj.point.stiffness * bogie_dot(&ci.point, &cj.f)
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
            m_v,
            c_v,
            a_v_inv,
            contacts,
            train_coupling,
            spring_coupling,
            probe_rows,
        })
    }

    /// Positions, rail irregularity and deflection rows of every point at `t`.
    fn place(&self, t: f64, set: &mut ContactSet) -> Result<(), SolveError> {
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
                p.span.deflection_row(local, y, &mut set.rows[c])?;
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
        let nv = self.m_v.nrows();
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
            let (_, _, k_v) = self.problem.train.matrices();
            let u = k_v
                .cholesky()
                .ok_or_else(|| SolveError::Factorization("train stiffness matrix".into()))?
                .solve(&spring);
            let a = self
                .m_v
                .clone()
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
            u_v,
            v_v: DVector::zeros(nv),
            a_v,
        })
    }

    /// One Newmark step to the contact positions in `set`: returns the new train
    /// displacement; the new bridge displacement is left in `deck`.
    fn solve_step(
        &self,
        state: &State,
        set: &ContactSet,
        at_rest: &[bool],
        deck: &mut dyn DeckResponse,
    ) -> Result<DVector<f64>, SolveError> {
        let nm = &self.nm;
        deck.predict(at_rest);
        bind_contacts(deck, set, self.problem.speed)?;

        // Train history and forcing (paper Eq. 57) and C_vb (a1 u_b + a4 v_b + a5 a_b),
        // C_vb = -c e^T N.
        let nv = self.m_v.nrows();
        let hist_pv = DVector::from_fn(nv, |i, _| {
            nm.inertia_history(state.u_v[i], state.v_v[i], state.a_v[i])
        });
        let hist_qv = DVector::from_fn(nv, |i, _| {
            nm.damping_history(state.u_v[i], state.v_v[i], state.a_v[i])
        });
        let mut r_v = &self.m_v * &hist_pv + &self.c_v * &hist_qv;
        let active = &set.active;
        let na = active.len();
        let history: Vec<[f64; 3]> = (0..na).map(|i| deck.history(i)).collect();
        let mut on_deck = active.iter().zip(&history).peekable();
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
        let x_v0 = &self.a_v_inv * &r_v;
        if na == 0 {
            deck.apply(&[]);
            return Ok(x_v0);
        }

        // Known loads on the deck under each wheel, t_c (paper Eq. 58 and the
        // wheel-mass and damping history terms), the flexibility H = U^T A_b^-1 U
        // between wheels on the same span, and the quasi-static residual R of a
        // deck that leaves DOFs out (deck.rs).
        let mut load = DVector::zeros(na);
        let mut h = DMatrix::zeros(na, na);
        let mut r = DMatrix::zeros(na, na);
        let mut s_r = DMatrix::zeros(na, na);
        for (i, &c) in active.iter().enumerate() {
            let p = &self.contacts[c].point;
            let k = set.kinematics[c];
            let [p_c, q_c, _] = history[i];
            let qv_c = bogie_dot(p, hist_qv.as_slice());
            load[i] = p.wheel_mass * p_c + p.damping * (q_c - qv_c)
                - (p.static_force
                    + p.wheel_mass * k.r_ddot
                    + p.stiffness * k.r
                    + p.damping * k.r_dot);
            for (j, &d) in active.iter().enumerate().take(i + 1) {
                if set.kinematics[d].span == k.span {
                    let value = deck.flexibility(i, j);
                    h[(i, j)] = value;
                    h[(j, i)] = value;
                    let value = deck.residual_flexibility(i, j);
                    r[(i, j)] = value;
                    r[(j, i)] = value;
                    s_r[(i, j)] = p.wheel_mass * deck.residual_acceleration(i, j);
                    s_r[(j, i)] =
                        self.contacts[d].point.wheel_mass * deck.residual_acceleration(j, i);
                }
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
        let mut d_minus_w = DMatrix::zeros(na, na);
        let mut k_minus_wk = DMatrix::zeros(na, na);
        let mut rhs = load;
        for (i, &c) in active.iter().enumerate() {
            let ci = &self.contacts[c];
            rhs[i] += ci.g * bogie_dot(&ci.point, x_v0.as_slice());
            for (j, &d) in active.iter().enumerate() {
                let coupling = self.train_coupling[(c, d)];
                let spring = self.spring_coupling[(c, d)];
                let k_j = self.contacts[d].point.stiffness;
                d_minus_w[(i, j)] = if i == j { ci.d - coupling } else { -coupling };
                k_minus_wk[(i, j)] = if i == j { k_j - spring } else { -spring };
            }
        }
        let y_0 = DVector::from_fn(na, |i, _| history[i][2]);
        rhs -= &d_minus_w * &y_0;
        let zero = |m: &DMatrix<f64>| m.iter().all(|&v| v == 0.0);
        // Moving forces (no wheel mass, spring or damper): the system is I.
        let net = if zero(&d_minus_w) && zero(&k_minus_wk) && zero(&s_r) {
            rhs
        } else {
            (DMatrix::identity(na, na) + &d_minus_w * &h + &k_minus_wk * &r + &s_r)
                .lu()
                .solve(&rhs)
                .ok_or_else(|| {
                    SolveError::Factorization("contact-space system is singular".into())
                })?
        };
        let y_m = y_0 + &h * &net;
        let y_r = &r * &net;

        // x_v = x_v0 + A_v^-1 E^T (G y_m + K y_r).
        let mut x_v = x_v0;
        for (i, &c) in active.iter().enumerate() {
            let ci = &self.contacts[c];
            let drive = ci.g * y_m[i] + ci.point.stiffness * y_r[i];
            for (xv, f) in x_v.iter_mut().zip(&ci.f) {
                *xv += f * drive;
            }
        }
        let net: Vec<f64> = net.iter().copied().collect();
        deck.apply(&net);
        Ok(x_v)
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
        for i in 0..self.probe_rows.len() {
            [out.probe_u[i], out.probe_a[i]] = deck.probe(i);
        }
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
                + p.stiffness * (w + k.r - bogie_dot(p, state.u_v.as_slice()))
                + p.damping * (w_dot + k.r_dot - bogie_dot(p, state.v_v.as_slice()));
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
        contact_labels(problem.train, &system.contacts),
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

    system.place(0.0, &mut set)?;
    let mut state = system.initial_state(&set)?;
    deck.start(&state.u_b, &state.v_b, &state.a_b)?;
    let probes: Vec<BoundRow<'_>> = system.probe_rows.iter().map(|(s, r)| (*s, r)).collect();
    deck.bind_probes(&probes)?;
    bind_contacts(deck, &set, problem.speed)?;
    system.record(0, &state, &set, deck, &mut out, &mut recorder);
    let nm = problem.newmark;
    for step in 1..=problem.steps {
        system.place(step as f64 * nm.dt, &mut set)?;
        for &c in &set.active {
            at_rest[set.kinematics[c].span.expect("active")] = false;
        }
        let x_v = system.solve_step(&state, &set, &at_rest, deck)?;
        if !(x_v.iter().all(|v| v.is_finite()) && deck.is_finite()) {
            return Err(SolveError::Diverged {
                step,
                t: step as f64 * nm.dt,
            });
        }
        deck.advance(&at_rest);
        for i in 0..x_v.len() {
            nm.advance(
                &mut state.u_v[i],
                &mut state.v_v[i],
                &mut state.a_v[i],
                x_v[i],
            );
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
            train_displacement: state.u_v.as_slice().to_vec(),
            train_velocity: state.v_v.as_slice().to_vec(),
        },
    })
}

/// `car0 axle0 left`, … (openapi.yaml, `ResultsIndex`); `axle0 left` for moving forces.
fn contact_labels(train: &Train, contacts: &[Contact]) -> Vec<String> {
    let mut first_axle_of_car: Vec<Option<usize>> = vec![None; train.car_count()];
    contacts
        .iter()
        .map(|c| {
            let p = &c.point;
            match p.bogie {
                Some(b) => {
                    let first = *first_axle_of_car[b.car].get_or_insert(p.axle);
                    format!("car{} axle{} {}", b.car, p.axle - first, p.rail.label())
                }
                None => format!("axle{} {}", p.axle, p.rail.label()),
            }
        })
        .collect()
}
