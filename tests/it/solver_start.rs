//! The start of a run (MODEL.md, Time integration): the train in static
//! equilibrium on the rail under its wheels at t = 0, and a summary whose
//! contact values describe the wheels on the bridge. References are built by
//! hand here: static loads from the masses, the car's stiffness from its
//! springs, on-bridge samples from the axle positions.

use nalgebra::{DMatrix, DVector};
use tbis::model::beam::{BeamParameters, BeamSpan};
use tbis::model::train::{CarParameters, GRAVITY, Rail, Train};
use tbis::solver::Control;
use tbis::solver::coupled::{Problem, Response, integrate};
use tbis::solver::newmark::Newmark;
use tbis::solver::output::{Probe, RayleighCoefficients};

type Rails = dyn Fn(Rail, f64) -> [f64; 3] + Sync;

const SMOOTH: &Rails = &|_, _| [0.0; 3];

/// Different harmonic profiles on the two rails, with exact derivatives.
fn harmonic(amplitude: f64) -> impl Fn(Rail, f64) -> [f64; 3] + Sync {
    move |rail, x| {
        let (a, k, phase) = match rail {
            Rail::Left => (amplitude, 2.0 * std::f64::consts::PI / 7.0, 0.3),
            Rail::Right => (0.6 * amplitude, 2.0 * std::f64::consts::PI / 11.0, 1.1),
        };
        let s = k * x + phase;
        [a * s.sin(), a * k * s.cos(), -a * k * k * s.sin()]
    }
}

fn beam(youngs_modulus: f64) -> BeamSpan {
    BeamSpan::new(BeamParameters::rectangular(
        32.0,
        13.0,
        2.6,
        youngs_modulus,
        2650.0,
        8,
    ))
}

const RAYLEIGH: RayleighCoefficients = RayleighCoefficients { a: 0.5, b: 1e-4 };
const SPEED: f64 = 80.0;
const DT: f64 = 2e-3;

fn problem<'a>(
    span: &'a BeamSpan,
    train: &'a Train,
    rails: &'a Rails,
    start: f64,
    steps: usize,
) -> Problem<'a> {
    Problem {
        span,
        spans: 1,
        train,
        rails,
        rail_y: [5.0, 8.0],
        speed: SPEED,
        start_position: start,
        steps,
        newmark: Newmark::average_acceleration(DT),
        rayleigh: RAYLEIGH,
        probes: vec![Probe {
            span: 0,
            x: 16.0,
            y: 6.5,
        }],
        every: 1,
    }
}

fn run(problem: &Problem<'_>) -> Response {
    integrate(problem, &mut |_| Control::Continue).unwrap()
}

/// `P = g (m_c/8 + m_t/4 + m_w/2)` of the car a contact label (`car1 axle2
/// left`) names, in the paper formation of `cars` cars: motor, trailers, motor.
fn static_load(label: &str, cars: usize) -> f64 {
    let car: usize = label
        .strip_prefix("car")
        .and_then(|rest| rest.split(' ').next())
        .and_then(|c| c.parse().ok())
        .unwrap_or_else(|| panic!("label {label:?}"));
    let p = if car > 0 && car + 1 < cars {
        CarParameters::TRAILER
    } else {
        CarParameters::MOTOR
    };
    GRAVITY * (p.m_c / 8.0 + p.m_t / 4.0 + p.m_w / 2.0)
}

#[test]
fn without_irregularity_every_contact_force_starts_at_its_static_load() {
    let span = beam(3.451e10);
    let train = Train::sprung(&Train::paper_formation(3), 25.0);
    let (series, _, _) = run(&problem(&span, &train, SMOOTH, -10.0, 0))
        .recorder
        .finish();
    let forces = &series[3];
    assert_eq!(forces.columns.len(), 3 * 8);
    for column in &forces.columns {
        let p = static_load(&column.label, 3);
        let q = column.values[0];
        assert!(
            (q - p).abs() <= 1e-9 * p,
            "{}: {q} N at t = 0, static load {p} N",
            column.label
        );
    }
}

/// Largest relative deviation of any contact force from its static load, and
/// of any carbody acceleration from zero, over the whole run.
fn deviation_from_rest(response: Response) -> (f64, f64) {
    let (series, _, summary) = response.recorder.finish();
    let mut force: f64 = 0.0;
    for column in &series[3].columns {
        let p = static_load(&column.label, 3);
        for &q in &column.values {
            force = force.max((q - p).abs() / p);
        }
    }
    let acceleration = series[2]
        .columns
        .iter()
        .flat_map(|c| &c.values)
        .fold(0.0_f64, |m, a| m.max(a.abs()));
    assert!(summary.contact_loss.is_none());
    (force, acceleration)
}

#[test]
fn on_a_smooth_track_that_never_moves_the_train_stays_at_rest() {
    let train = Train::sprung(&Train::paper_formation(3), 25.0);
    // The train ends 10 m short of the bridge: a rigid track.
    let span = beam(3.451e10);
    let steps = (200.0 / (SPEED * DT)) as usize;
    let response = run(&problem(&span, &train, SMOOTH, -210.0, steps));
    let (force, acceleration) = deviation_from_rest(response);
    assert!(
        force <= 1e-9,
        "contact force off its static load by {force}"
    );
    assert!(acceleration <= 1e-9, "carbody acceleration {acceleration}");

    // Over a bridge 10^6 times stiffer than concrete: its static deflection
    // under the 1.6 MN train is about 2e-9 m, so (k_p / 2) w / P is about 2e-8
    // (1e-6 leaves room for the wheel masses entering the span).
    let span = beam(3.451e16);
    let steps = ((2.0 * 32.0 + train.axle_span()) / (SPEED * DT)) as usize;
    let response = run(&problem(&span, &train, SMOOTH, -32.0, steps));
    let (force, acceleration) = deviation_from_rest(response);
    assert!(
        force <= 1e-6,
        "contact force off its static load by {force}"
    );
    assert!(
        acceleration <= 1e-7,
        "carbody acceleration {acceleration} m/s²"
    );
}

/// `K_v` of one car from its springs: secondary springs between the carbody
/// points at `±l_c` and the bogie centres, primary springs `k_p / 2` between
/// each bogie's points at `±l_t` and the fixed wheels (one per rail), over
/// `[z_c, phi_c, z_t1, phi_t1, z_t2, phi_t2]`, nose-up pitch positive.
fn car_stiffness(p: &CarParameters) -> DMatrix<f64> {
    let mut k = DMatrix::<f64>::zeros(6, 6);
    let mut spring = |s: [f64; 6], stiffness: f64| {
        let s = DVector::from_row_slice(&s);
        k += &s * s.transpose() * stiffness;
    };
    spring([1.0, p.l_c, -1.0, 0.0, 0.0, 0.0], p.k_s);
    spring([1.0, -p.l_c, 0.0, 0.0, -1.0, 0.0], p.k_s);
    for bogie in 0..2 {
        for lever in [p.l_t, -p.l_t] {
            let mut s = [0.0; 6];
            s[2 + 2 * bogie] = 1.0;
            s[3 + 2 * bogie] = lever;
            for _rail in 0..2 {
                spring(s, p.k_p / 2.0);
            }
        }
    }
    k
}

#[test]
fn on_a_harmonic_rail_the_train_starts_in_its_static_equilibrium() {
    let p = CarParameters::MOTOR;
    let train = Train::sprung(&[p], 25.0);
    let span = beam(3.451e10);
    let start = -20.0;
    let amplitude = 3e-3;
    let rails = harmonic(amplitude);
    let response = run(&problem(&span, &train, &rails, start, 0));
    let u = DVector::from_column_slice(&response.final_state.train_displacement);

    // Static equilibrium by hand: K_v u = sum over wheels of (k_p/2) r e, with
    // the axles at 0, 2 l_t, 2 l_c, 2 l_c + 2 l_t behind the front one.
    let mut rhs = DVector::<f64>::zeros(6);
    let mut wheels = Vec::new();
    for (bogie, ahead) in [(0, 0.0), (1, 2.0 * p.l_c)] {
        for (lever, behind) in [(p.l_t, 0.0), (-p.l_t, 2.0 * p.l_t)] {
            for rail in [Rail::Left, Rail::Right] {
                let [r, slope, curvature] = rails(rail, start - ahead - behind);
                rhs[2 + 2 * bogie] += p.k_p / 2.0 * r;
                rhs[3 + 2 * bogie] += p.k_p / 2.0 * r * lever;
                wheels.push((bogie, lever, rail, r, slope, curvature));
            }
        }
    }
    let expected = car_stiffness(&p).lu().solve(&rhs).unwrap();
    let scale = expected.amax();
    assert!(
        scale > 0.3 * amplitude,
        "the rail must lift the car ({scale} m)"
    );
    let worst = (&u - &expected).amax();
    assert!(
        worst <= 1e-9 * scale,
        "initial displacement {u} against the static solution {expected}"
    );

    // The wheels follow the rail with the bodies at rest: at t = 0 each contact
    // force is P + (m_w/2) v² r'' + (k_p/2) (r - z_t - lever phi_t) + (c_p/2) v r'.
    let (series, _, _) = response.recorder.finish();
    let forces = &series[3];
    let static_force = GRAVITY * (p.m_c / 8.0 + p.m_t / 4.0 + p.m_w / 2.0);
    for (bogie, lever, rail, r, slope, curvature) in wheels {
        let label = format!(
            "car0 axle{} {}",
            2 * bogie + usize::from(lever < 0.0),
            rail.label()
        );
        let column = forces
            .columns
            .iter()
            .find(|c| c.label == label)
            .unwrap_or_else(|| panic!("no column {label}"));
        let bogie_point = expected[2 + 2 * bogie] + lever * expected[3 + 2 * bogie];
        let exact = static_force
            + p.m_w / 2.0 * SPEED * SPEED * curvature
            + p.k_p / 2.0 * (r - bogie_point)
            + p.c_p / 2.0 * SPEED * slope;
        let q = column.values[0];
        assert!(
            (q - exact).abs() <= 1e-9 * static_force,
            "{label}: {q} N at t = 0, by hand {exact} N"
        );
    }
    // The carbody hangs on the secondary springs only: no force, no acceleration.
    assert!(series[2].columns[0].values[0].abs() <= 1e-12);
}

#[test]
fn contact_extremes_and_unloading_describe_the_wheels_on_the_bridge() {
    // A rough rail (the start used to jolt every wheel here, before the
    // bridge) and the train crossing the span from 40 m before it.
    let span = beam(3.451e10);
    let train = Train::sprung(&Train::paper_formation(2), 25.0);
    let rails = harmonic(2e-3);
    let start = -40.0;
    let steps = ((40.0 + 32.0 + train.axle_span() + 20.0) / (SPEED * DT)) as usize;
    let (series, envelopes, summary) = run(&problem(&span, &train, &rails, start, steps))
        .recorder
        .finish();

    // The on-bridge samples from the axle positions, independently of the solver.
    let offsets = train.axle_offsets();
    let forces = &series[3];
    let (mut min, mut max, mut unloading) = (f64::INFINITY, f64::NEG_INFINITY, f64::NEG_INFINITY);
    let (mut run_min, mut run_unloading) = (f64::INFINITY, f64::NEG_INFINITY);
    for column in &forces.columns {
        let axle: usize = column.label.split(' ').nth(1).unwrap()[4..]
            .parse()
            .unwrap();
        let car: usize = column.label[3..4].parse().unwrap();
        let offset = offsets[4 * car + axle];
        let p = static_load(&column.label, 2);
        for (k, (&t, &q)) in forces.t.iter().zip(&column.values).enumerate() {
            assert_eq!(t, k as f64 * DT);
            run_min = run_min.min(q);
            run_unloading = run_unloading.max((p - q) / p);
            if (0.0..32.0).contains(&(start + SPEED * t - offset)) {
                min = min.min(q);
                max = max.max(q);
                unloading = unloading.max((p - q) / p);
            }
        }
    }
    assert!(min.is_finite() && run_min < min, "{run_min} {min}");
    assert_eq!(summary.min_contact_force, min);
    assert_eq!(summary.max_contact_force, max);
    assert_eq!(summary.max_unloading_ratio, unloading);
    assert_eq!(envelopes.contact.min_force, min);
    assert_eq!(envelopes.contact.max_unloading_ratio, unloading);
    assert_eq!(summary.min_contact_force_whole_run, run_min);
    assert_eq!(summary.max_unloading_ratio_whole_run, run_unloading);
    assert!(summary.contact_loss.is_none());
}

#[test]
fn wheel_lift_off_is_flagged_with_the_first_contact_and_time() {
    // A 3 cm rail wave of 7 m at 80 m/s (11 Hz): the wheels cannot follow it
    // and leave the rail, before the bridge.
    let span = beam(3.451e10);
    let train = Train::sprung(&Train::paper_formation(2), 25.0);
    let rails = harmonic(3e-2);
    let steps = (60.0 / (SPEED * DT)) as usize;
    let (series, _, summary) = run(&problem(&span, &train, &rails, -80.0, steps))
        .recorder
        .finish();
    let forces = &series[3];
    let mut first: Option<(usize, &str)> = None;
    let mut steps_lost = 0;
    let mut contacts_lost = 0;
    for column in &forces.columns {
        if column.values.iter().any(|&q| q <= 0.0) {
            contacts_lost += 1;
        }
    }
    for k in 0..forces.t.len() {
        let lost: Vec<&str> = forces
            .columns
            .iter()
            .filter(|c| c.values[k] <= 0.0)
            .map(|c| c.label.as_str())
            .collect();
        if let Some(&label) = lost.first() {
            steps_lost += 1;
            first.get_or_insert((k, label));
        }
    }
    let (k, label) = first.expect("a 3 cm wave at 80 m/s must lift a wheel");
    let loss = summary.contact_loss.expect("lift-off is flagged");
    assert_eq!(loss.first_t, forces.t[k]);
    assert_eq!(loss.first_contact, label);
    assert!(!loss.first_on_bridge);
    assert_eq!(loss.steps, steps_lost);
    assert_eq!(loss.contacts, contacts_lost);
    assert!(summary.min_contact_force_whole_run <= 0.0);
}
