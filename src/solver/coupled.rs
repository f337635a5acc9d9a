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
//! with `A_b = K_b + a0 M_b + a1 C_b` constant (factored once per span, the
//! spans being identical), `A_v` the constant train block, `U` the deflection
//! rows `N_c^T` of the contact points now on the bridge, `D = k + a0 m + a1 c`
//! and `G = k + a1 c` per point, and `E` the bogie-point rows of the train. With
//! `y = U^T x_b` (the deck deflection under the wheels) the system reduces to a
//! dense one in `y` of the size of the active contact set; the response to unit
//! loads on every DOF a rail line touches, `Z = A_b^-1 S`, is computed once, so
//! a step costs two sparse products and one solve per moving span, nothing is
//! re-assembled and nothing re-factored.

use nalgebra::{DMatrix, DVector};

use super::linear::{SymmetricFactor, linear_combination, spmv_add};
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
}

/// The constant operators of one span.
struct SpanOperators {
    factor: SymmetricFactor,
    /// `Z = A_b^-1 S`: column `b` is the response to a unit load on `band[b]`.
    z: faer::Mat<f64>,
    /// Band column of each span DOF (`usize::MAX` outside the band).
    band_index: Vec<usize>,
}

impl SpanOperators {
    fn new(
        problem: &Problem<'_>,
        a_b: &faer::sparse::SparseColMat<usize, f64>,
    ) -> Result<Self, SolveError> {
        let n = problem.span.dofs();
        let factor = SymmetricFactor::new(a_b).map_err(SolveError::Factorization)?;
        let mut band: Vec<usize> = problem
            .rail_y
            .iter()
            .flat_map(|&y| problem.span.line_dofs(y))
            .collect();
        band.sort_unstable();
        band.dedup();
        let mut band_index = vec![usize::MAX; n];
        let mut z = faer::Mat::<f64>::zeros(n, band.len());
        for (b, &dof) in band.iter().enumerate() {
            band_index[dof] = b;
            z[(dof, b)] = 1.0;
        }
        factor.solve_columns_in_place(z.as_mut());
        Ok(Self {
            factor,
            z,
            band_index,
        })
    }

    fn band(&self, dof: usize) -> Result<usize, SolveError> {
        match self.band_index[dof] {
            usize::MAX => Err(SolveError::ModelContract(format!(
                "a contact row touches DOF {dof}, which line_dofs did not list"
            ))),
            b => Ok(b),
        }
    }

    /// `N_i A_b^-1 N_j^T` for two rows on this span.
    fn flexibility(
        &self,
        row_i: &[(usize, f64)],
        row_j: &[(usize, f64)],
    ) -> Result<f64, SolveError> {
        let mut h = 0.0;
        for &(di, vi) in row_i {
            for &(dj, vj) in row_j {
                h += vi * self.z[(di, self.band(dj)?)] * vj;
            }
        }
        Ok(h)
    }
}

fn dot_row(row: &[(usize, f64)], x: &[f64]) -> f64 {
    row.iter().map(|&(dof, v)| v * x[dof]).sum()
}

/// Integrates the coupled system over `problem.steps` steps from rest.
pub fn integrate(
    problem: &Problem<'_>,
    progress: &mut dyn FnMut(f64) -> Control,
) -> Result<Response, SolveError> {
    let nm = problem.newmark;
    let RayleighCoefficients { a: alpha, b: beta } = problem.rayleigh;
    let span = problem.span;
    let ns = span.dofs();
    let length = span.length();
    let bridge_length = length * problem.spans as f64;

    // Bridge: A_b = (1 + a1 b) K + (a0 + a1 a) M.
    let (c1, c2) = (1.0 + nm.a1 * beta, nm.a0 + nm.a1 * alpha);
    let a_b = linear_combination(c1, span.stiffness(), c2, span.mass());
    let (q_in_m, q_direct) = (alpha - beta * c2 / c1, beta / c1);
    let ops = SpanOperators::new(problem, &a_b)?;

    // Train: A_v = K_v + a0 M_v + a1 C_v, dense and small.
    let (m_v, c_v, k_v) = problem.train.matrices();
    let nv = m_v.nrows();
    let a_v = &k_v + &m_v * nm.a0 + &c_v * nm.a1;
    let a_v_inv = if nv > 0 {
        a_v.clone()
            .cholesky()
            .ok_or_else(|| SolveError::Factorization("train effective matrix".into()))?
            .inverse()
    } else {
        DMatrix::zeros(0, 0)
    };
    let contacts: Vec<Contact> = problem
        .train
        .contact_points()
        .into_iter()
        .map(|point| {
            let f = match point.bogie {
                Some(b) => (0..nv)
                    .map(|i| a_v_inv[(i, b.z_dof)] + b.lever * a_v_inv[(i, b.phi_dof)])
                    .collect(),
                None => vec![0.0; nv],
            };
            Contact {
                d: point.stiffness + nm.a0 * point.wheel_mass + nm.a1 * point.damping,
                g: point.stiffness + nm.a1 * point.damping,
                f,
                point,
            }
        })
        .collect();
    let bogie_dot =
        |p: &ContactPoint, x: &[f64]| p.bogie.map_or(0.0, |b| x[b.z_dof] + b.lever * x[b.phi_dof]);
    let bogie_dot_v = |p: &ContactPoint, x: &DVector<f64>| {
        p.bogie.map_or(0.0, |b| x[b.z_dof] + b.lever * x[b.phi_dof])
    };

    // Probe rows.
    let mut probe_rows = Vec::with_capacity(problem.probes.len());
    for probe in &problem.probes {
        let mut row = InterpolationRow::new();
        span.deflection_row(probe.x, probe.y, &mut row)?;
        probe_rows.push((probe.span, row));
    }

    let labels = contact_labels(problem.train, &contacts);
    let mut recorder = Recorder::new(
        problem.every,
        problem.probes.clone(),
        problem.train.car_count(),
        labels,
        contacts.iter().map(|c| c.point.static_force).collect(),
    );

    // State.
    let nb = ns * problem.spans;
    let (mut u_b, mut v_b, mut a_b_state) = (vec![0.0; nb], vec![0.0; nb], vec![0.0; nb]);
    let (mut u_v, mut v_v) = (DVector::zeros(nv), DVector::zeros(nv));
    let mut kin = vec![Kinematics::default(); contacts.len()];
    let mut rows: Vec<InterpolationRow> = vec![InterpolationRow::new(); contacts.len()];
    let mut at_rest = vec![true; problem.spans];

    let speed = problem.speed;
    let place =
        |t: f64, kin: &mut [Kinematics], rows: &mut [InterpolationRow]| -> Result<(), SolveError> {
            let s = problem.start_position + speed * t;
            for (c, contact) in contacts.iter().enumerate() {
                let x = s - contact.point.offset;
                let [r, slope, curvature] = (problem.rails)(contact.point.rail, x);
                let on = (0.0..bridge_length).contains(&x);
                let span_index = on.then(|| ((x / length) as usize).min(problem.spans - 1));
                kin[c] = Kinematics {
                    r,
                    r_dot: speed * slope,
                    r_ddot: speed * speed * curvature,
                    span: span_index,
                };
                rows[c].clear();
                if let Some(si) = span_index {
                    let local = (x - si as f64 * length).clamp(0.0, length);
                    span.deflection_row(
                        local,
                        problem.rail_y[contact.point.rail.index()],
                        &mut rows[c],
                    )?;
                }
            }
            Ok(())
        };

    // Initial state: bridge at rest, train in static equilibrium on a rigid
    // track; its initial acceleration balances the irregularity forcing.
    place(0.0, &mut kin, &mut rows)?;
    let mut a_v_state = DVector::zeros(nv);
    if nv > 0 {
        let mut f = DVector::<f64>::zeros(nv);
        for (contact, k) in contacts.iter().zip(&kin) {
            if let Some(b) = contact.point.bogie {
                let force = contact.point.stiffness * k.r + contact.point.damping * k.r_dot;
                f[b.z_dof] += force;
                f[b.phi_dof] += b.lever * force;
            }
        }
        for i in 0..nv {
            a_v_state[i] = f[i] / m_v[(i, i)];
        }
    }

    let np = problem.probes.len();
    let ncars = problem.train.car_count();
    let mut probe_u = vec![0.0; np];
    let mut probe_a = vec![0.0; np];
    let mut carbody = vec![0.0; ncars];
    let mut forces = vec![0.0; contacts.len()];
    let mut sample = |step: usize,
                      t: f64,
                      u_b: &[f64],
                      v_b: &[f64],
                      a_b: &[f64],
                      u_v: &DVector<f64>,
                      v_v: &DVector<f64>,
                      a_v: &DVector<f64>,
                      kin: &[Kinematics],
                      rows: &[InterpolationRow],
                      recorder: &mut Recorder| {
        for (i, (s, row)) in probe_rows.iter().enumerate() {
            let o = s * ns;
            probe_u[i] = dot_row(row, &u_b[o..o + ns]);
            probe_a[i] = dot_row(row, &a_b[o..o + ns]);
        }
        for (c, value) in carbody.iter_mut().enumerate() {
            *value = a_v[6 * c];
        }
        for (c, contact) in contacts.iter().enumerate() {
            let p = &contact.point;
            let k = kin[c];
            let (w, w_dot, w_ddot) = match k.span {
                Some(s) => {
                    let o = s * ns;
                    (
                        dot_row(&rows[c], &u_b[o..o + ns]),
                        dot_row(&rows[c], &v_b[o..o + ns]),
                        dot_row(&rows[c], &a_b[o..o + ns]),
                    )
                }
                None => (0.0, 0.0, 0.0),
            };
            forces[c] = p.static_force
                + p.wheel_mass * (w_ddot + k.r_ddot)
                + p.stiffness * (w + k.r - bogie_dot_v(p, u_v))
                + p.damping * (w_dot + k.r_dot - bogie_dot_v(p, v_v));
        }
        recorder.push(
            step,
            &Sample {
                t,
                probe_displacement: &probe_u,
                probe_acceleration: &probe_a,
                carbody_acceleration: &carbody,
                contact_force: &forces,
            },
        );
    };
    sample(
        0,
        0.0,
        &u_b,
        &v_b,
        &a_b_state,
        &u_v,
        &v_v,
        &a_v_state,
        &kin,
        &rows,
        &mut recorder,
    );

    // Work arrays.
    let mut hist_p = vec![0.0; nb];
    let mut hist_q = vec![0.0; nb];
    let mut x_b = vec![0.0; nb];
    let mut scratch = vec![0.0; ns];
    let mut band_load = vec![0.0; ops.z.ncols()];
    let mut touched: Vec<usize> = Vec::new();
    let mut active: Vec<usize> = Vec::new();

    for step in 1..=problem.steps {
        let t = step as f64 * nm.dt;
        place(t, &mut kin, &mut rows)?;
        active.clear();
        active.extend((0..contacts.len()).filter(|&c| kin[c].span.is_some()));
        for &c in &active {
            at_rest[kin[c].span.expect("active")] = false;
        }

        // Bridge history terms and the load-free response x_b0 = A_b^-1 r_b0.
        for s in 0..problem.spans {
            let range = s * ns..(s + 1) * ns;
            if at_rest[s] {
                x_b[range].fill(0.0);
                continue;
            }
            for i in range.clone() {
                hist_p[i] = nm.inertia_history(u_b[i], v_b[i], a_b_state[i]);
                hist_q[i] = nm.damping_history(u_b[i], v_b[i], a_b_state[i]);
            }
            // x_b0 = A_b^-1 (M (P + a Q) + b K Q). With A_b = c1 K + c2 M,
            // A_b^-1 K = (I - c2 A_b^-1 M) / c1, so one product with M suffices:
            // x_b0 = A_b^-1 M (P + (a - b c2 / c1) Q) + (b / c1) Q.
            for (i, value) in scratch.iter_mut().enumerate() {
                *value = hist_p[s * ns + i] + q_in_m * hist_q[s * ns + i];
            }
            let out = &mut x_b[range.clone()];
            out.fill(0.0);
            spmv_add(span.mass(), &scratch, 1.0, out);
            ops.factor.solve_in_place(out);
            for (o, q) in out.iter_mut().zip(&hist_q[range]) {
                *o += q_direct * q;
            }
        }

        // Train history and forcing.
        let hist_pv = DVector::from_fn(nv, |i, _| nm.inertia_history(u_v[i], v_v[i], a_v_state[i]));
        let hist_qv = DVector::from_fn(nv, |i, _| nm.damping_history(u_v[i], v_v[i], a_v_state[i]));
        let mut r_v = &m_v * &hist_pv + &c_v * &hist_qv;
        for (c, contact) in contacts.iter().enumerate() {
            if let Some(b) = contact.point.bogie {
                let k = kin[c];
                let mut force = contact.point.stiffness * k.r + contact.point.damping * k.r_dot;
                if let Some(s) = k.span {
                    // C_vb (a1 u_b + a4 v_b + a5 a_b), C_vb = -c e^T N
                    force -=
                        contact.point.damping * dot_row(&rows[c], &hist_q[s * ns..(s + 1) * ns]);
                }
                r_v[b.z_dof] += force;
                r_v[b.phi_dof] += b.lever * force;
            }
        }
        let x_v0 = if nv > 0 {
            &a_v_inv * &r_v
        } else {
            DVector::zeros(0)
        };

        // Contact-space system.
        let na = active.len();
        let mut load = DVector::zeros(na); // t_c: known loads on the deck
        let mut h = DMatrix::zeros(na, na);
        for (i, &c) in active.iter().enumerate() {
            let p = &contacts[c].point;
            let k = kin[c];
            let s = k.span.expect("active");
            let o = s * ns;
            let p_c = dot_row(&rows[c], &hist_p[o..o + ns]);
            let q_c = dot_row(&rows[c], &hist_q[o..o + ns]);
            let qv_c = bogie_dot_v(p, &hist_qv);
            load[i] = p.wheel_mass * p_c + p.damping * (q_c - qv_c)
                - (p.static_force
                    + p.wheel_mass * k.r_ddot
                    + p.stiffness * k.r
                    + p.damping * k.r_dot);
            for (j, &d) in active.iter().enumerate().take(i + 1) {
                if kin[d].span == k.span {
                    let value = ops.flexibility(&rows[c], &rows[d])?;
                    h[(i, j)] = value;
                    h[(j, i)] = value;
                }
            }
        }
        let mut x_v = x_v0.clone();
        if na > 0 {
            let mut rhs = &h * &load;
            let mut g_ex = DVector::zeros(na);
            let mut b = DMatrix::identity(na, na);
            let mut d_minus_w = DMatrix::zeros(na, na);
            for (i, &c) in active.iter().enumerate() {
                let ci = &contacts[c];
                let s = kin[c].span.expect("active");
                rhs[i] += dot_row(&rows[c], &x_b[s * ns..(s + 1) * ns]);
                g_ex[i] = ci.g * bogie_dot_v(&ci.point, &x_v0);
                for (j, &d) in active.iter().enumerate() {
                    let w = ci.g * contacts[d].g * bogie_dot(&ci.point, &contacts[d].f);
                    d_minus_w[(i, j)] = if i == j { ci.d - w } else { -w };
                }
            }
            rhs += &h * &g_ex;
            b += &h * &d_minus_w;
            let y = b.lu().solve(&rhs).ok_or_else(|| {
                SolveError::Factorization("contact-space system is singular".into())
            })?;
            for (i, &c) in active.iter().enumerate() {
                let ci = &contacts[c];
                for (xv, f) in x_v.iter_mut().zip(&ci.f) {
                    *xv += f * ci.g * y[i];
                }
            }
            // x_b = x_b0 + Z N^T (t - z), z = D y - G E x_v.
            for (i, &c) in active.iter().enumerate() {
                let ci = &contacts[c];
                let z = ci.d * y[i] - ci.g * bogie_dot_v(&ci.point, &x_v);
                let net = load[i] - z;
                let s = kin[c].span.expect("active");
                for &(dof, value) in &rows[c] {
                    let b = ops.band(dof)?;
                    if band_load[b] == 0.0 {
                        touched.push(b);
                    }
                    band_load[b] += value * net;
                }
                let last_of_span = active[i + 1..].iter().all(|&d| kin[d].span != Some(s));
                if last_of_span {
                    let out = &mut x_b[s * ns..(s + 1) * ns];
                    for &b in &touched {
                        let column = ops.z.col(b);
                        let w = band_load[b];
                        for (o, zc) in out.iter_mut().zip(column.iter()) {
                            *o += zc * w;
                        }
                        band_load[b] = 0.0;
                    }
                    touched.clear();
                }
            }
        }

        // Advance.
        for s in 0..problem.spans {
            if at_rest[s] {
                continue;
            }
            for i in s * ns..(s + 1) * ns {
                nm.advance(&mut u_b[i], &mut v_b[i], &mut a_b_state[i], x_b[i]);
            }
        }
        for i in 0..nv {
            nm.advance(&mut u_v[i], &mut v_v[i], &mut a_v_state[i], x_v[i]);
        }
        if !x_v.iter().chain(&x_b).all(|v| v.is_finite()) {
            return Err(SolveError::Diverged { step, t });
        }
        sample(
            step,
            t,
            &u_b,
            &v_b,
            &a_b_state,
            &u_v,
            &v_v,
            &a_v_state,
            &kin,
            &rows,
            &mut recorder,
        );

        if step % PROGRESS_INTERVAL == 0 || step == problem.steps {
            if progress(step as f64 / problem.steps as f64) == Control::Stop {
                return Err(SolveError::Cancelled { step });
            }
        }
    }
    Ok(Response {
        recorder,
        final_state: FinalState {
            bridge_displacement: u_b,
            bridge_velocity: v_b,
            train_displacement: u_v.as_slice().to_vec(),
            train_velocity: v_v.as_slice().to_vec(),
        },
    })
}

/// `car0 axle0 left`, … (API.md, Results); `axle0 left` for moving forces.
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
