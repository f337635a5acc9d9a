//! The contact-space solver against a naive one: the full coupled matrices of
//! paper Eq. (6) (Eqs. 46–60 with half a wheelset per contact point, MODEL.md)
//! assembled densely and solved afresh every step. Same Newmark rule, so the two
//! must agree to round-off on a small two-span case with sprung cars, a rough
//! track and both rails.

use nalgebra::{DMatrix, DVector};
use tbis::model::beam::{BeamParameters, BeamSpan};
use tbis::model::bridge::SpanModel;
use tbis::model::train::{Rail, Train};
use tbis::solver::Control;
use tbis::solver::coupled::{Problem, integrate};
use tbis::solver::newmark::Newmark;
use tbis::solver::output::{Probe, RayleighCoefficients};

fn rough(rail: Rail, x: f64) -> [f64; 3] {
    // Different smooth profiles on the two rails, with exact derivatives.
    let (a, k) = match rail {
        Rail::Left => (2e-3, 0.7),
        Rail::Right => (1e-3, 1.3),
    };
    [
        a * (k * x).sin(),
        a * k * (k * x).cos(),
        -a * k * k * (k * x).sin(),
    ]
}

#[test]
fn contact_space_solver_matches_a_dense_reassembled_solver() {
    let span = BeamSpan::new(BeamParameters::rectangular(
        12.0, 13.0, 1.2, 3.451e10, 2650.0, 6,
    ));
    let spans = 2;
    let train = Train::sprung(&Train::paper_formation(2), 25.0);
    let rayleigh = RayleighCoefficients { a: 0.8, b: 2e-4 };
    let (speed, dt, start) = (40.0, 2e-3, -30.0);
    let steps = 1200;
    let nm = Newmark::average_acceleration(dt);
    let probes: Vec<Probe> = (0..spans)
        .map(|s| Probe {
            span: s,
            x: 5.0,
            y: 3.0,
        })
        .collect();
    let rails = |r, x| rough(r, x);
    let problem = Problem {
        span: &span,
        spans,
        train: &train,
        rails: &rails,
        rail_y: [2.5, 4.0],
        speed,
        start_position: start,
        steps,
        newmark: nm,
        rayleigh,
        probes: probes.clone(),
        every: 1,
    };
    let (series, _, _) = integrate(&problem, &mut |_| Control::Continue)
        .unwrap()
        .recorder
        .finish();

    // Naive: global DOFs [train (nv), span 0 (ns), span 1 (ns)].
    let ns = span.dofs();
    let (m_v, c_v, k_v) = train.matrices();
    let nv = m_v.nrows();
    let n = nv + spans * ns;
    let (kb, mb) = (span.stiffness().to_dense(), span.mass().to_dense());
    let mut m0 = DMatrix::<f64>::zeros(n, n);
    let mut c0 = DMatrix::<f64>::zeros(n, n);
    let mut k0 = DMatrix::<f64>::zeros(n, n);
    m0.view_mut((0, 0), (nv, nv)).copy_from(&m_v);
    c0.view_mut((0, 0), (nv, nv)).copy_from(&c_v);
    k0.view_mut((0, 0), (nv, nv)).copy_from(&k_v);
    for s in 0..spans {
        let o = nv + s * ns;
        for i in 0..ns {
            for j in 0..ns {
                m0[(o + i, o + j)] = mb[(i, j)];
                k0[(o + i, o + j)] = kb[(i, j)];
                c0[(o + i, o + j)] = rayleigh.a * mb[(i, j)] + rayleigh.b * kb[(i, j)];
            }
        }
    }
    let points = train.contact_points();
    let bridge_length = spans as f64 * span.length();
    let assemble = |t: f64| {
        let (mut m, mut c, mut k) = (m0.clone(), c0.clone(), k0.clone());
        let mut f = DVector::<f64>::zeros(n);
        for p in &points {
            let x = start + speed * t - p.offset;
            let [r, slope, curv] = rough(p.rail, x);
            let (r_dot, r_ddot) = (speed * slope, speed * speed * curv);
            let b = p.bogie.unwrap();
            let mut e = DVector::<f64>::zeros(n);
            e[b.z_dof] = 1.0;
            e[b.phi_dof] = b.lever;
            let mut nrow = DVector::<f64>::zeros(n);
            if (0.0..bridge_length).contains(&x) {
                let s = ((x / span.length()) as usize).min(spans - 1);
                let mut row = Vec::new();
                span.deflection_row(
                    x - s as f64 * span.length(),
                    [2.5, 4.0][p.rail.index()],
                    &mut row,
                )
                .unwrap();
                for (dof, v) in row {
                    nrow[nv + s * ns + dof] = v;
                }
            }
            // Primary spring/damper between the bogie point e.u and the wheel N.u + r.
            let rel = &nrow - &e;
            k += &rel * rel.transpose() * p.stiffness - &e * e.transpose() * p.stiffness;
            c += &rel * rel.transpose() * p.damping - &e * e.transpose() * p.damping;
            m += &nrow * nrow.transpose() * p.wheel_mass;
            // Irregularity forcing and weight, paper Eqs. (57)-(58).
            f += &e * (p.stiffness * r + p.damping * r_dot);
            f -= &nrow
                * (p.static_force + p.wheel_mass * r_ddot + p.stiffness * r + p.damping * r_dot);
        }
        (m, c, k, f)
    };
    // Initial state (MODEL.md, Time integration): the bridge at rest and
    // undeformed, the train at rest in static equilibrium on the rail under its
    // wheels, K_vv u_v = sum of k r e (the spring part of the forcing), and the
    // acceleration from the equation of motion, M a = f - K u. The train starts
    // off the bridge, so the bridge rows carry no load.
    let (m, _, k, f) = assemble(0.0);
    let mut f_spring = DVector::<f64>::zeros(nv);
    for p in &points {
        let b = p.bogie.unwrap();
        let [r, _, _] = rough(p.rail, start - p.offset);
        f_spring[b.z_dof] += p.stiffness * r;
        f_spring[b.phi_dof] += p.stiffness * r * b.lever;
    }
    let k_vv = k.view((0, 0), (nv, nv)).clone_owned();
    let u_v = k_vv.clone().lu().solve(&f_spring).unwrap();
    let mut u = DVector::<f64>::zeros(n);
    u.rows_mut(0, nv).copy_from(&u_v);
    let mut v = DVector::<f64>::zeros(n);
    let residual = f.rows(0, nv) - &k_vv * &u_v;
    let a_v = m
        .view((0, 0), (nv, nv))
        .clone_owned()
        .lu()
        .solve(&residual)
        .unwrap();
    let mut a = DVector::<f64>::zeros(n);
    a.rows_mut(0, nv).copy_from(&a_v);
    assert!(
        u_v.amax() > 1e-4,
        "the rough rail must lift the train at t = 0"
    );
    let mut worst: f64 = 0.0;
    let mut peak: f64 = 0.0;
    for step in 1..=steps {
        let t = step as f64 * dt;
        let (m, c, k, f) = assemble(t);
        let keff = &k + &m * nm.a0 + &c * nm.a1;
        let hist_m = &u * nm.a0 + &v * nm.a2 + &a * nm.a3;
        let hist_c = &u * nm.a1 + &v * nm.a4 + &a * nm.a5;
        let rhs = f + &m * hist_m + &c * hist_c;
        let u1 = keff.lu().solve(&rhs).unwrap();
        let a1 = (&u1 - &u) * nm.a0 - &v * nm.a2 - &a * nm.a3;
        v += (&a * (1.0 - nm.gamma) + &a1 * nm.gamma) * dt;
        a = a1;
        u = u1;
        for (pi, probe) in probes.iter().enumerate() {
            let mut row = Vec::new();
            span.deflection_row(probe.x, probe.y, &mut row).unwrap();
            let w: f64 = row
                .iter()
                .map(|&(d, val)| val * u[nv + probe.span * ns + d])
                .sum();
            let ours = series[0].columns[pi].values[step];
            peak = peak.max(w.abs());
            worst = worst.max((w - ours).abs());
        }
        // Carbody acceleration of both cars.
        for car in 0..2 {
            let ours = series[2].columns[car].values[step];
            assert!(
                (ours - a[6 * car]).abs() <= 1e-7 * (1.0 + a[6 * car].abs()),
                "step {step} car {car}"
            );
        }
    }
    assert!(peak > 1e-5, "the train must load both spans ({peak})");
    assert!(
        worst <= 1e-9 * peak,
        "largest deviation {worst} m, peak {peak} m"
    );
}
