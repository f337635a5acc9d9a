//! The coupled solver on beam bridges against closed forms (MODEL.md; issue
//! "The numerical core"). Each test states its reference and tolerance.

use tbis::model::beam::{BeamParameters, BeamSpan};
use tbis::model::bridge::SpanModel;
use tbis::model::train::{MovingAxle, Rail, Train};
use tbis::solver::Control;
use tbis::solver::coupled::{Problem, Response, integrate};
use tbis::solver::damping::rayleigh_coefficients;
use tbis::solver::eigen::lowest_circular_frequencies;
use tbis::solver::linear::symmetric_spmv_add;
use tbis::solver::newmark::Newmark;
use tbis::solver::output::{Probe, RayleighCoefficients};

const SMOOTH: &(dyn Fn(Rail, f64) -> [f64; 3] + Sync) = &|_, _| [0.0; 3];

fn paper_beam(elements: usize) -> BeamSpan {
    BeamSpan::new(BeamParameters::rectangular(
        32.0, 13.0, 2.6, 3.451e10, 2650.0, elements,
    ))
}

fn rayleigh(span: &BeamSpan, zeta: f64) -> RayleighCoefficients {
    let w = lowest_circular_frequencies(span.stiffness(), span.mass(), 2).unwrap();
    rayleigh_coefficients(zeta, w[0], w[1])
}

fn run(problem: &Problem<'_>) -> Response {
    integrate(problem, &mut |_| Control::Continue).unwrap()
}

/// Mid-span deflection of a simply supported beam under a point load `f`
/// (down) at `a`: `-f a (3 L^2 - 4 a^2) / (48 EI)` for `a <= L/2`, mirrored.
fn midspan_influence(a: f64, f: f64, length: f64, ei: f64) -> f64 {
    if !(0.0..=length).contains(&a) {
        return 0.0;
    }
    let a = a.min(length - a);
    -f * a * (3.0 * length * length - 4.0 * a * a) / (48.0 * ei)
}

#[test]
fn crawling_sprung_train_follows_the_static_influence_line() {
    // Four paper cars at 3.6 km/h over a 32 m span. At this speed the bridge and the
    // cars respond quasi-statically, so mid-span deflection must equal the sum of the
    // axle loads (car weights split over 4 axles) times the influence line:
    // this checks gravity (the weight is carried by moving static forces) and that
    // the suspension and wheel masses add no spurious static load.
    let span = paper_beam(16);
    let p = *span.params();
    let train = Train::sprung(&Train::paper_formation(4), 25.0);
    let speed = 1.0;
    let lead = 2.0;
    let dt = 0.02;
    let steps = ((2.0 * lead + p.length + train.axle_span()) / (speed * dt)) as usize;
    let problem = Problem {
        span: &span,
        spans: 1,
        train: &train,
        rails: SMOOTH,
        rail_y: [2.5, 4.0],
        speed,
        start_position: -lead,
        steps,
        newmark: Newmark::average_acceleration(dt),
        rayleigh: rayleigh(&span, 0.05),
        probes: vec![Probe {
            span: 0,
            x: 16.0,
            y: 6.5,
        }],
        every: 1,
    };
    let (series, _, summary) = run(&problem).recorder.finish();
    let points = train.contact_points();
    let displacement = &series[0].columns[0].values;
    let mut peak: f64 = 0.0;
    let mut worst: f64 = 0.0;
    for (k, &w) in displacement.iter().enumerate() {
        let s = -lead + speed * k as f64 * dt;
        let exact: f64 = points
            .iter()
            .map(|c| midspan_influence(s - c.offset, c.static_force, p.length, p.flexural_rigidity))
            .sum();
        peak = peak.max(exact.abs());
        worst = worst.max((w - exact).abs());
    }
    assert!(peak > 1e-4, "peak static deflection {peak}");
    assert!(
        worst < 2e-3 * peak,
        "largest deviation {worst} m against a peak of {peak} m"
    );
    // Contact forces stay at their static values within 0.5 %.
    let p_static = points
        .iter()
        .map(|c| c.static_force)
        .fold(f64::INFINITY, f64::min);
    assert!((summary.min_contact_force - p_static).abs() < 5e-3 * p_static);
}

fn moving_force_problem<'a>(
    span: &'a BeamSpan,
    train: &'a Train,
    dt: f64,
    steps: usize,
    zeta: f64,
) -> Problem<'a> {
    Problem {
        span,
        spans: 1,
        train,
        rails: SMOOTH,
        rail_y: [6.5, 6.5],
        speed: 80.0,
        start_position: 0.0,
        steps,
        newmark: Newmark::average_acceleration(dt),
        rayleigh: rayleigh(span, zeta),
        probes: vec![Probe {
            span: 0,
            x: 16.0,
            y: 6.5,
        }],
        every: 1,
    }
}

#[test]
fn undamped_free_vibration_after_a_moving_force_conserves_energy() {
    // Once the force has left the span (t > L / v = 0.4 s) the beam vibrates freely;
    // the average-acceleration rule conserves E = (v'Mv + u'Ku)/2 of a linear
    // undamped system exactly, so two run lengths must give the same energy.
    let span = paper_beam(16);
    let train = Train::MovingForces {
        axles: vec![MovingAxle {
            offset: 0.0,
            force: 2.0e5,
        }],
    };
    let energy = |steps: usize| {
        let r = run(&moving_force_problem(&span, &train, 1e-3, steps, 0.0));
        let s = r.final_state;
        let mut ku = vec![0.0; span.dofs()];
        let mut mv = vec![0.0; span.dofs()];
        symmetric_spmv_add(span.stiffness(), &s.bridge_displacement, 1.0, &mut ku);
        symmetric_spmv_add(span.mass(), &s.bridge_velocity, 1.0, &mut mv);
        let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
        0.5 * (dot(&ku, &s.bridge_displacement) + dot(&mv, &s.bridge_velocity))
    };
    let (e1, e2) = (energy(500), energy(3000));
    assert!(e1 > 0.0);
    assert!(((e2 - e1) / e1).abs() < 1e-10, "energy {e1} J then {e2} J");
}

#[test]
fn moving_force_response_converges_at_second_order_in_the_time_step() {
    // Same mesh, dt halved three times: the differences between successive
    // solutions at t = 0.3 s must shrink by 4 each time (order 2 within 0.15).
    let span = paper_beam(16);
    let train = Train::MovingForces {
        axles: vec![MovingAxle {
            offset: 0.0,
            force: 2.0e5,
        }],
    };
    let at = |dt: f64| {
        let steps = (0.3 / dt).round() as usize;
        let (series, _, _) = run(&moving_force_problem(&span, &train, dt, steps, 0.05))
            .recorder
            .finish();
        *series[0].columns[0].values.last().unwrap()
    };
    let values: Vec<f64> = [2e-3, 1e-3, 5e-4, 2.5e-4, 1.25e-4, 6.25e-5]
        .iter()
        .map(|&dt| at(dt))
        .collect();
    let diffs: Vec<f64> = values.windows(2).map(|w| (w[0] - w[1]).abs()).collect();
    for pair in diffs.windows(2) {
        let order = (pair[0] / pair[1]).log2();
        assert!(
            (order - 2.0).abs() < 0.15,
            "observed order {order}, values {values:?}"
        );
    }
}
