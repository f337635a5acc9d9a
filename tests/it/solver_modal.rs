//! The modal solver (issue 9) against the direct one and against the exact
//! modal series of a moving force (Frýba), and the prepared-bridge cache.

use tbis::model::beam::{BeamParameters, BeamSpan};
use tbis::model::bridge::SpanModel;
use tbis::model::train::{MovingAxle, Rail, Train};
use tbis::reference::agreement::{Agreement, agreement, agreement_in_band};
use tbis::reference::moving_force::SimplySupportedBeam;
use tbis::reference::plain_span::PlainSpan;
use tbis::solver::coupled::{Problem, Response, integrate, integrate_on};
use tbis::solver::damping::rayleigh_coefficients;
use tbis::solver::eigen::lowest_circular_frequencies;
use tbis::solver::modal::{ModalBasis, ModalDamping, ModalDeck, ModeSelection};
use tbis::solver::newmark::Newmark;
use tbis::solver::output::{Probe, RayleighCoefficients};
use tbis::solver::{
    BridgeCache, BridgeOrigin, Control, PreparedBridge, SimulationOutput, moving_force_output,
    simulate, simulate_on,
};
use tbis::spec::{Spec, SpecError};

fn rough(rail: Rail, x: f64) -> [f64; 3] {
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

fn beam(elements: usize) -> BeamSpan {
    BeamSpan::new(BeamParameters::rectangular(
        32.0, 13.0, 2.6, 3.451e10, 2650.0, elements,
    ))
}

fn rayleigh(span: &dyn SpanModel, zeta: f64) -> RayleighCoefficients {
    let w = lowest_circular_frequencies(span.stiffness(), span.mass(), 2).unwrap();
    rayleigh_coefficients(zeta, w[0], w[1])
}

fn go(
    mut f: impl FnMut(&mut dyn FnMut(f64) -> Control) -> Result<Response, tbis::solver::SolveError>,
) -> Response {
    f(&mut |_| Control::Continue).unwrap()
}

fn modal_run(problem: &Problem<'_>, selection: ModeSelection, residual: bool) -> Response {
    let basis = ModalBasis::new(problem.span, problem.rail_y, selection, residual).unwrap();
    let mut deck = ModalDeck::new(
        &basis,
        problem.span,
        problem.spans,
        problem.newmark,
        ModalDamping::Rayleigh(problem.rayleigh),
    );
    go(|p| integrate_on(problem, &mut deck, p))
}

#[test]
fn modal_with_every_mode_is_the_direct_solver() {
    // Newmark commutes with the modal transformation and Rayleigh damping is
    // diagonal in modal space: with all 2 (n + 1) - 2 modes the two solvers are
    // the same linear recurrence, so they agree to round-off (sprung cars,
    // rough rails, two spans).
    let span = beam(8);
    let train = Train::sprung(&Train::paper_formation(2), 25.0);
    let rails = |r, x| rough(r, x);
    let problem = Problem {
        span: &span,
        spans: 2,
        train: &train,
        rails: &rails,
        rail_y: [2.5, 4.0],
        speed: 60.0,
        start_position: -20.0,
        steps: 1500,
        newmark: Newmark::average_acceleration(2e-3),
        rayleigh: rayleigh(&span, 0.03),
        probes: (0..2)
            .map(|s| Probe {
                span: s,
                x: 13.0,
                y: 6.5,
            })
            .collect(),
        every: 1,
    };
    let direct = go(|p| integrate(&problem, p)).recorder.finish().0;
    for residual in [false, true] {
        let modal = modal_run(&problem, ModeSelection::Count(span.dofs()), residual)
            .recorder
            .finish()
            .0;
        for (d, m) in direct.iter().zip(&modal) {
            for (cd, cm) in d.columns.iter().zip(&m.columns) {
                let scale = cd.values.iter().fold(0.0f64, |a, v| a.max(v.abs()));
                let worst = cd
                    .values
                    .iter()
                    .zip(&cm.values)
                    .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
                assert!(
                    worst <= 1e-7 * scale,
                    "{} {}: {worst} of {scale} (residual {residual})",
                    d.name,
                    cd.label
                );
            }
        }
    }
}

#[test]
fn modal_moving_force_matches_the_exact_modal_series() {
    // One force over a 32 m beam at 200 km/h, Rayleigh damping. The modal
    // solver with n modes integrates exactly Frýba's n modal equations, so it
    // must match the closed form of n modes (reference/moving_force.rs) up to
    // Newmark's O(dt²) error and the FE modes' error (64 elements: the
    // lowest 5 modes within 1e-5 of (nπ/L)² sqrt(EI/m)).
    let span = beam(64);
    let p = *span.params();
    let exact = SimplySupportedBeam {
        length: p.length,
        flexural_rigidity: p.flexural_rigidity,
        mass_per_length: p.mass_per_length,
    };
    let force = 2.0e5;
    let train = Train::MovingForces {
        axles: vec![MovingAxle { offset: 0.0, force }],
    };
    let speed = 200.0 / 3.6;
    let dt = 2e-4;
    let rayleigh = rayleigh(&span, 0.02);
    let steps = ((p.length + 10.0) / (speed * dt)) as usize;
    let problem = Problem {
        span: &span,
        spans: 1,
        train: &train,
        rails: &|_, _| [0.0; 3],
        rail_y: [6.5, 6.5],
        speed,
        start_position: 0.0,
        steps,
        newmark: Newmark::average_acceleration(dt),
        rayleigh,
        probes: vec![Probe {
            span: 0,
            x: 16.0,
            y: 6.5,
        }],
        every: 1,
    };
    let modes = 5;
    let (series, _, _) = modal_run(&problem, ModeSelection::Count(modes), false)
        .recorder
        .finish();
    let damping = |w: f64| rayleigh.a / (2.0 * w) + rayleigh.b * w / 2.0;
    let (mut worst, mut peak) = (0.0f64, 0.0f64);
    for (k, &w) in series[0].columns[0].values.iter().enumerate() {
        let t = k as f64 * dt;
        let reference = exact.deflection(&[(0.0, force)], speed, 0.0, 16.0, t, modes, damping);
        peak = peak.max(reference.abs());
        worst = worst.max((w - reference).abs());
    }
    assert!(peak > 1e-4, "the force must load the beam ({peak})");
    assert!(
        worst <= 2e-4 * peak,
        "largest deviation {worst} m of {peak} m"
    );
}

#[test]
fn the_residual_flexibility_makes_few_modes_enough() {
    // Probes at and off mid-span on the rail line, moving forces: with the residual
    // the error against direct falls far below the truncation error
    // without it, and both shrink with the mode count.
    let span = beam(32);
    let train = Train::MovingForces {
        axles: vec![
            MovingAxle {
                offset: 0.0,
                force: 1.7e5,
            },
            MovingAxle {
                offset: 2.5,
                force: 1.7e5,
            },
            MovingAxle {
                offset: 17.5,
                force: 1.7e5,
            },
        ],
    };
    let speed = 80.0;
    let dt = 1e-3;
    let problem = Problem {
        span: &span,
        spans: 1,
        train: &train,
        rails: &|_, _| [0.0; 3],
        rail_y: [6.5, 6.5],
        speed,
        start_position: -1.0,
        steps: 700,
        newmark: Newmark::average_acceleration(dt),
        rayleigh: rayleigh(&span, 0.02),
        probes: vec![
            Probe {
                span: 0,
                x: 16.0,
                y: 6.5,
            },
            Probe {
                span: 0,
                x: 9.0,
                y: 6.5,
            },
        ],
        every: 1,
    };
    let direct = go(|p| integrate(&problem, p)).recorder.finish().0;
    let error = |modes: usize, residual: bool| {
        let modal = modal_run(&problem, ModeSelection::Count(modes), residual)
            .recorder
            .finish()
            .0;
        let mut worst = 0.0f64;
        for (cd, cm) in direct[0].columns.iter().zip(&modal[0].columns) {
            let peak = cd.values.iter().fold(0.0f64, |a, v| a.max(v.abs()));
            let diff = cd
                .values
                .iter()
                .zip(&cm.values)
                .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            worst = worst.max(diff / peak);
        }
        worst
    };
    let counts = [1, 2, 3, 5];
    let without: Vec<f64> = counts.iter().map(|&m| error(m, false)).collect();
    let with: Vec<f64> = counts.iter().map(|&m| error(m, true)).collect();
    println!("modes {counts:?}\nwithout residual {without:?}\nwith residual {with:?}");
    for k in 0..counts.len() {
        assert!(with[k] < 0.5 * without[k], "{k}: {with:?} vs {without:?}");
    }
    assert!(with[counts.len() - 1] < 2e-3, "{with:?}");
    assert!(
        without[0] > 5e-3,
        "one mode alone must be visibly short: {without:?}"
    );
}

/// `train` at 80 m/s over one span from just before it, on `rough` rails
/// at `rail_y`, with a probe at mid-span (2 % Rayleigh damping).
fn rough_crossing<'a>(span: &'a dyn SpanModel, train: &'a Train, rail_y: [f64; 2]) -> Problem<'a> {
    Problem {
        span,
        spans: 1,
        train,
        rails: &rough,
        rail_y,
        speed: 80.0,
        start_position: -1.0,
        steps: 1100,
        newmark: Newmark::average_acceleration(1e-3),
        rayleigh: rayleigh(span, 0.02),
        probes: vec![Probe {
            span: 0,
            x: 16.0,
            y: 6.5,
        }],
        every: 1,
    }
}

#[test]
fn under_sprung_cars_the_residual_makes_few_modes_enough() {
    // Two sprung cars on rough rails, modal with 1 to 5 modes against
    // direct, which keeps every DOF: the worst probe displacement relative
    // to its peak and the worst contact force relative to its dynamic part.
    let span = beam(32);
    let train = Train::sprung(&Train::paper_formation(2), 25.0);
    let problem = rough_crossing(&span, &train, [6.5, 6.5]);
    let direct = go(|p| integrate(&problem, p)).recorder.finish().0;
    let columns = |series: &[tbis::solver::output::Series], name: &str| -> Vec<Vec<f64>> {
        let s = series.iter().find(|s| s.name == name).unwrap();
        s.columns.iter().map(|c| c.values.clone()).collect()
    };
    let statics: Vec<f64> = train
        .contact_points()
        .iter()
        .map(|p| p.static_force)
        .collect();
    let error = |modes: usize, residual: bool| {
        let modal = modal_run(&problem, ModeSelection::Count(modes), residual)
            .recorder
            .finish()
            .0;
        let (ud, um) = (
            &columns(&direct, "bridge_displacement")[0],
            &columns(&modal, "bridge_displacement")[0],
        );
        let peak = ud.iter().fold(0.0f64, |a, v| a.max(v.abs()));
        let displacement = ud
            .iter()
            .zip(um)
            .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()))
            / peak;
        let mut force = 0.0f64;
        for ((qd, qm), p) in columns(&direct, "contact_force")
            .iter()
            .zip(&columns(&modal, "contact_force"))
            .zip(&statics)
        {
            let dynamic = qd.iter().fold(0.0f64, |a, v| a.max((v - p).abs()));
            let diff = qd
                .iter()
                .zip(qm)
                .fold(0.0f64, |a, (x, y)| a.max((x - y).abs()));
            force = force.max(diff / dynamic);
        }
        [displacement, force]
    };
    let counts = [1, 2, 3, 5];
    let without: Vec<[f64; 2]> = counts.iter().map(|&m| error(m, false)).collect();
    let with: Vec<[f64; 2]> = counts.iter().map(|&m| error(m, true)).collect();
    println!("modes {counts:?}\nwithout residual {without:?}\nwith residual {with:?}");
    // The deflection under the wheels converges with few modes once the
    // residual is in; the contact forces, set by the dynamics of the modes
    // left out rather than by their static part, are about as far off with
    // and without it, and converge with the mode count.
    for k in 0..counts.len() {
        assert!(
            with[k][0] < 0.1 * without[k][0],
            "{k}: {with:?} vs {without:?}"
        );
        assert!(
            with[k][1] < 1.15 * without[k][1],
            "{k}: {with:?} vs {without:?}"
        );
    }
    let last = counts.len() - 1;
    assert!(with[last][0] < 1e-4 && with[last][1] < 1e-3, "{with:?}");
    assert!(with[last][1] < 0.25 * with[0][1], "{with:?}");
}

#[test]
fn an_axles_two_wheels_on_a_beam_are_one_point_of_the_deck() {
    // The deck copies the second wheel's row and pairs from the first's: the
    // histories must be those of binding and pairing every wheel, to the bit,
    // on rails rough in different ways.
    let train = Train::sprung(&Train::paper_formation(2), 25.0);
    let run = |span: &dyn SpanModel| {
        let problem = rough_crossing(span, &train, [5.0, 8.0]);
        modal_run(&problem, ModeSelection::Count(3), true)
            .recorder
            .finish()
            .0
    };
    let beam = beam(32);
    let (twins, each) = (run(&beam), run(&PlainSpan(&beam)));
    assert!(beam.uniform_across() && !PlainSpan(&beam).uniform_across());
    assert_eq!(twins.len(), each.len());
    for (a, b) in twins.iter().zip(&each) {
        for (x, y) in a.columns.iter().zip(&b.columns) {
            assert_eq!(x.values, y.values, "{} {}", a.name, x.label);
        }
    }
}

#[test]
fn a_long_sprung_run_on_few_modes_and_the_residual_stays_bounded() {
    // One mode and the residual of all the others under four sprung cars,
    // then 3 s of free vibration: the run ends (a residual whose Newmark
    // acceleration fed the wheel masses grew without bound here), its
    // crossing matches direct, and the deck's vibration decays after the
    // train has left (5 % damping at 4 Hz: e^-3.9 in 3 s).
    let json = |solver: &str| {
        format!(
            r#"{{"bridge": {{"model": "plate", "plate": {{"nodes_x": 17, "nodes_y": 8}}}},
                "train": {{"cars": 4}},
                "analysis": {{"lead_in": 5, "lead_out": 5, "tail": 3, "solver": "{solver}", {}}}}}"#,
            if solver == "modal" {
                r#""modal": {"modes": 1}"#
            } else {
                r#""dx": 0.05"#
            }
        )
    };
    let (_, direct) = run_spec(&json("direct"));
    let (_, modal) = run_spec(&json("modal"));
    let displacement = |out: &SimulationOutput| {
        out.series
            .iter()
            .find(|s| s.name == "bridge_displacement")
            .unwrap()
            .columns
            .iter()
            .map(|c| c.values.clone())
            .collect::<Vec<_>>()
    };
    let tail = (1.0 / modal.results.dt) as usize;
    let (mut peak, mut last_second, mut peak_direct) = (0.0f64, 0.0f64, 0.0f64);
    for (m, d) in displacement(&modal).iter().zip(&displacement(&direct)) {
        peak = peak.max(m.iter().fold(0.0, |a, v| a.max(v.abs())));
        peak_direct = peak_direct.max(d.iter().fold(0.0, |a, v| a.max(v.abs())));
        last_second = last_second.max(m[m.len() - tail..].iter().fold(0.0, |a, v| a.max(v.abs())));
    }
    assert!(
        (peak - peak_direct).abs() <= 1e-2 * peak_direct,
        "{peak} vs {peak_direct}"
    );
    assert!(last_second < 0.1 * peak, "{last_second} of {peak}");
    let s = &modal.results.summary;
    assert!(s.max_contact_force_whole_run.is_finite() && s.min_contact_force_whole_run > 0.0);
}

fn run_spec(json: &str) -> (Spec, SimulationOutput) {
    let spec = Spec::parse(json.as_bytes()).unwrap();
    let out = simulate(&spec, &mut |_| Control::Continue).unwrap();
    (spec, out)
}

/// Modal against direct on the same spec (issue 9's measures): as they are,
/// and with accelerations and contact forces within the modal band.
fn compare(json: &str) -> (Agreement, Agreement) {
    let (spec, direct) = run_spec(json);
    let mut modal_spec: serde_json::Value = serde_json::from_str(json).unwrap();
    modal_spec["analysis"]["solver"] = "modal".into();
    let (_, modal) = run_spec(&modal_spec.to_string());
    let statics: Vec<f64> = spec
        .train()
        .contact_points()
        .iter()
        .map(|p| p.static_force)
        .collect();
    let m = modal.results.modal.as_ref().unwrap();
    assert!(m.residual_flexibility);
    let raw = agreement(&modal, &direct, &statics);
    let in_band = agreement_in_band(&modal, &direct, &statics, m.acceleration_band_hz);
    println!(
        "{json}\n  {} modes up to {:.1} Hz: {raw:?}\n  in band: {in_band:?}",
        m.modes, m.acceleration_band_hz
    );
    (raw, in_band)
}

/// Issue 9's tolerances: displacements and carbody accelerations as they
/// are, deck accelerations and contact forces within the modal band.
fn assert_within_issue_tolerances((raw, in_band): (Agreement, Agreement)) {
    assert!(raw.displacement <= 5e-3, "{raw:?}");
    assert!(raw.carbody_acceleration_peak <= 1e-2, "{raw:?}");
    assert!(in_band.bridge_acceleration_peak <= 2e-2, "{in_band:?}");
    assert!(in_band.contact_force <= 1e-2, "{in_band:?}");
}

const COARSE: &str = r#""analysis": {"dx": 0.1, "lead_in": 5, "lead_out": 5, "solver": "direct"}"#;

#[test]
fn modal_agrees_with_direct_on_a_beam() {
    for spans in [1, 3] {
        for train in [
            r#"{"cars": 2}"#,
            r#"{"kind": "moving_forces", "axles": [{"offset": 0, "force": 170000},
                {"offset": 3, "force": 170000}, {"offset": 18, "force": 170000}]}"#,
        ] {
            let (raw, in_band) = compare(&format!(
                r#"{{"bridge": {{"model": "beam", "spans": {spans}, "beam": {{"elements_per_span": 32}}}},
                    "train": {train}, {COARSE}}}"#
            ));
            // On a beam the measures are met without the band as well.
            assert_within_issue_tolerances((raw, raw));
            assert_within_issue_tolerances((raw, in_band));
        }
    }
}

#[test]
fn modal_agrees_with_direct_on_a_plate() {
    // The default 100 Hz band (12 modes) with the residual. As they are, the
    // deck accelerations and contact forces differ by tens of percent and a
    // few percent: direct's own content near the Nyquist frequency, which
    // moves that much when dt is halved (MODEL.md, Modal superposition).
    // Within the band the issue's tolerances hold at the paper's resolution
    // (examples/modal_agreement.rs: 0.6 % and 0.7 %). On this coarse 17 x 8
    // grid the wheel load's jump from one RPIM support to the next is larger,
    // and direct's in-band response to it, which the quasi-static residual
    // does not have, makes the band's acceleration peak 2.2 % off over 3
    // spans and 6.2 % under two lone moving forces.
    let plate = r#""model": "plate", "plate": {"nodes_x": 17, "nodes_y": 8}"#;
    assert_within_issue_tolerances(compare(&format!(
        r#"{{"bridge": {{{plate}}}, "train": {{"cars": 2}}, {COARSE}}}"#
    )));
    let coarse = |json: String, acceleration: f64| {
        let (raw, in_band) = compare(&json);
        assert!(
            in_band.bridge_acceleration_peak <= acceleration,
            "{in_band:?}"
        );
        assert!(
            raw.bridge_acceleration_peak > 0.2,
            "the out-of-band content: {raw:?}"
        );
        assert_within_issue_tolerances((
            raw,
            Agreement {
                bridge_acceleration_peak: 0.0,
                ..in_band
            },
        ));
    };
    coarse(
        format!(r#"{{"bridge": {{{plate}, "spans": 3}}, "train": {{"cars": 2}}, {COARSE}}}"#),
        2.5e-2,
    );
    coarse(
        format!(
            r#"{{"bridge": {{{plate}}},
                "train": {{"kind": "moving_forces", "axles": [{{"offset": 0, "force": 170000}},
                    {{"offset": 3, "force": 170000}}]}}, {COARSE}}}"#
        ),
        7e-2,
    );
}

/// A probe's histories do not depend on the other probes or on their
/// order: probes on two spans of a plate, interleaved, against each probe
/// recorded alone (the deck groups consecutive probes of one span).
#[test]
fn a_probe_records_the_same_whatever_the_other_probes() {
    let probes = [
        [1.0, 8.0, 3.0],
        [0.0, 10.0, 2.5],
        [1.0, 16.0, 6.0],
        [0.0, 4.0, 7.0],
    ];
    let run = |probes: &[[f64; 3]]| {
        let probes: Vec<String> = probes
            .iter()
            .map(|[s, x, y]| format!(r#"{{"span": {s}, "x": {x}, "y": {y}}}"#))
            .collect();
        run_spec(&format!(
            r#"{{"bridge": {{"model": "plate", "plate": {{"nodes_x": 17, "nodes_y": 8}}, "spans": 2}},
                "train": {{"cars": 1}}, "outputs": {{"probes": [{}]}},
                "analysis": {{"dx": 0.1, "lead_in": 5, "lead_out": 5, "solver": "modal"}}}}"#,
            probes.join(", ")
        ))
        .1
    };
    let column = |out: &SimulationOutput, name: &str, k: usize| -> Vec<f64> {
        let series = out.series.iter().find(|s| s.name == name).unwrap();
        series.columns[k].values.clone()
    };
    let together = run(&probes);
    assert!(together.results.modal.is_some());
    for (k, probe) in probes.iter().enumerate() {
        let alone = run(&[*probe]);
        for name in ["bridge_displacement", "bridge_acceleration"] {
            let (a, b) = (column(&together, name, k), column(&alone, name, 0));
            let peak = b.iter().fold(0.0f64, |m, v| m.max(v.abs()));
            assert!(peak > 0.0, "{name} at {probe:?}");
            let worst = a
                .iter()
                .zip(&b)
                .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
            assert!(
                worst <= 1e-12 * peak,
                "{name} at {probe:?}: {worst} of {peak}"
            );
        }
    }
}

/// The recursion's output (`moving_force_output`, a sweep's deciding run)
/// against the coupled loop's on the same modal deck: the same series,
/// columns and times, and histories that agree within Newmark's error,
/// which falls as `dt²` (the recursion integrates each mode exactly).
#[test]
fn the_recursion_records_what_the_coupled_loop_records() {
    let spec_at = |dx: f64| {
        Spec::parse(
            format!(
                r#"{{"bridge": {{"model": "beam", "spans": 2, "beam": {{"elements_per_span": 32}}}},
                    "train": {{"kind": "moving_forces", "axles": [{{"offset": 0, "force": 170000}},
                        {{"offset": 3, "force": 170000}}, {{"offset": 18, "force": 170000}}]}},
                    "analysis": {{"dx": {dx}, "lead_in": 0, "solver": "modal"}}}}"#
            )
            .as_bytes(),
        )
        .unwrap()
    };
    let statics = [85_000.0; 6];
    let differences = |residual: bool| -> Vec<Agreement> {
        [0.2, 0.1]
            .into_iter()
            .map(|dx| {
                let spec = spec_at(dx);
                let bridge = PreparedBridge::prepare_with(&spec, residual).unwrap();
                let go = &mut |_| Control::Continue;
                let looped = simulate_on(&bridge, BridgeOrigin::Built, &spec, go).unwrap();
                let recursion =
                    moving_force_output(&bridge, BridgeOrigin::Reused, &spec, f64::INFINITY, go)
                        .unwrap()
                        .expect("moving forces on a modal deck");
                assert_eq!(recursion.series.len(), looped.series.len());
                for (a, b) in recursion.series.iter().zip(&looped.series) {
                    assert_eq!(a.name, b.name);
                    assert_eq!(a.t, b.t, "{}", a.name);
                    let labels = |s: &tbis::solver::output::Series| -> Vec<String> {
                        s.columns.iter().map(|c| c.label.clone()).collect()
                    };
                    assert_eq!(labels(a), labels(b), "{}", a.name);
                }
                let (r, l) = (&recursion.results, &looped.results);
                assert_eq!(r.modal, l.modal, "every mode kept counts");
                assert_eq!(r.summary.min_contact_force, l.summary.min_contact_force);
                assert_eq!(
                    recursion.envelopes.probes.len(),
                    looped.envelopes.probes.len()
                );
                let agree = agreement(&recursion, &looped, &statics);
                assert_eq!(agree.contact_force, 0.0, "{agree:?}");
                agree
            })
            .collect()
    };
    let [coarse, fine] = differences(false)[..] else {
        unreachable!()
    };
    println!("modes only, dx 0.2: {coarse:?}\n            dx 0.1: {fine:?}");
    assert!(fine.displacement <= 2e-4, "{fine:?}");
    assert!(fine.bridge_acceleration_peak <= 1e-4, "{fine:?}");
    let rate = coarse.displacement / fine.displacement;
    assert!((3.5..=4.5).contains(&rate), "halving dx: {rate}");
    // With the residual the loop's probe accelerations add its convective
    // part, which the recursion's modes leave out: about 1 % at both dx.
    let [coarse, fine] = differences(true)[..] else {
        unreachable!()
    };
    println!("residual,   dx 0.2: {coarse:?}\n            dx 0.1: {fine:?}");
    assert!(fine.displacement <= 2e-4, "{fine:?}");
    assert!(coarse.bridge_acceleration_peak <= 2e-2, "{coarse:?}");
    assert!(fine.bridge_acceleration_peak <= 2e-2, "{fine:?}");

    // Below the highest mode the band counts fewer modes, and says so.
    let spec = spec_at(0.2);
    let bridge = PreparedBridge::prepare(&spec).unwrap();
    let frequencies = bridge
        .omegas()
        .iter()
        .map(|w| w / std::f64::consts::TAU)
        .collect::<Vec<_>>();
    let band = 0.5 * (frequencies[1] + frequencies[2]);
    let banded = moving_force_output(&bridge, BridgeOrigin::Built, &spec, band, &mut |_| {
        Control::Continue
    })
    .unwrap()
    .unwrap();
    let m = banded.results.modal.unwrap();
    assert_eq!(m.acceleration_band_hz, frequencies[1]);
}

#[test]
fn modal_damping_needs_the_modal_solver() {
    let err =
        Spec::parse(br#"{"bridge": {"model": "beam", "damping_model": "modal"}}"#).unwrap_err();
    let SpecError::Invalid(problems) = err else {
        panic!("{err:?}")
    };
    assert_eq!(problems.len(), 1, "{problems:?}");
    assert_eq!(problems[0].pointer, "/bridge/damping_model");
    Spec::parse(br#"{"bridge": {"model": "beam", "damping_model": "modal"}, "analysis": {"solver": "modal"}}"#).unwrap();
    let err = Spec::parse(br#"{"bridge": {"model": "beam"}, "analysis": {"modal": {"modes": 3, "max_frequency_hz": 40}}}"#).unwrap_err();
    let SpecError::Invalid(problems) = err else {
        panic!("{err:?}")
    };
    assert_eq!(problems[0].pointer, "/analysis/modal/modes");
}

#[test]
fn uniform_modal_damping_gives_every_mode_the_same_ratio() {
    // Rayleigh damping is fitted to give mode 1 exactly `damping_ratio`
    // (damping.rs), so with one mode kept the two damping models are the same
    // equation and must give the same run; with more modes they differ.
    let json = |model: &str| {
        format!(
            r#"{{"bridge": {{"model": "beam", "damping_model": "{model}", "beam": {{"elements_per_span": 16}}}},
               "train": {{"kind": "moving_forces", "axles": [{{"offset": 0, "force": 170000}}]}},
               "analysis": {{"dx": 0.2, "lead_in": 0, "lead_out": 0, "tail": 1, "solver": "modal", "modal": {{"modes": 1}}}}}}"#
        )
    };
    let (_, rayleigh) = run_spec(&json("rayleigh"));
    let (_, uniform) = run_spec(&json("modal"));
    let a = &rayleigh.series[0].columns[0].values;
    let b = &uniform.series[0].columns[0].values;
    let peak = a.iter().fold(0.0f64, |m, v| m.max(v.abs()));
    let diff = a
        .iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
    assert!(diff <= 1e-9 * peak, "{diff} of {peak}");
    assert_eq!(uniform.results.modal.as_ref().unwrap().modes, 1);
}

#[test]
fn the_cache_reuses_a_deck_and_tells_decks_apart() {
    let spec = |json: &str| Spec::parse(json.as_bytes()).unwrap();
    let a = spec(
        r#"{"bridge": {"model": "beam", "beam": {"elements_per_span": 8}}, "analysis": {"solver": "modal"}}"#,
    );
    let faster = spec(
        r#"{"bridge": {"model": "beam", "beam": {"elements_per_span": 8}}, "train": {"speed_kmh": 200}, "analysis": {"solver": "modal"}}"#,
    );
    let stiffer = spec(
        r#"{"bridge": {"model": "beam", "youngs_modulus": 4e10, "beam": {"elements_per_span": 8}}, "analysis": {"solver": "modal"}}"#,
    );
    let direct = spec(r#"{"bridge": {"model": "beam", "beam": {"elements_per_span": 8}}}"#);
    let direct_faster = spec(
        r#"{"bridge": {"model": "beam", "beam": {"elements_per_span": 8}}, "train": {"speed_kmh": 200}}"#,
    );
    assert_eq!(
        PreparedBridge::key(&a),
        PreparedBridge::key(&faster),
        "modes do not depend on dt"
    );
    assert_ne!(PreparedBridge::key(&a), PreparedBridge::key(&stiffer));
    assert_ne!(
        PreparedBridge::key(&direct),
        PreparedBridge::key(&direct_faster),
        "the factor depends on dt"
    );
    assert_ne!(PreparedBridge::key(&a), PreparedBridge::key(&direct));

    let cache = BridgeCache::new(1 << 30);
    let (first, origin) = cache.get_or_prepare(&a).unwrap();
    assert_eq!(origin, BridgeOrigin::Built);
    let (second, origin) = cache.get_or_prepare(&faster).unwrap();
    assert_eq!(origin, BridgeOrigin::Reused);
    assert!(std::sync::Arc::ptr_eq(&first, &second));
    let (_, origin) = cache.get_or_prepare(&stiffer).unwrap();
    assert_eq!(origin, BridgeOrigin::Built);
    assert_eq!(cache.len(), 2);

    // A reused bridge gives the same results as a fresh one.
    let out = simulate_on(&second, BridgeOrigin::Reused, &faster, &mut |_| {
        Control::Continue
    })
    .unwrap();
    let fresh = simulate(&faster, &mut |_| Control::Continue).unwrap();
    assert_eq!(out.series, fresh.series);
    assert_eq!(out.results.timing.bridge, BridgeOrigin::Reused);
    assert_eq!(out.results.timing.assembly_s, 0.0);
    // And refuses a spec it was not built for.
    assert!(
        simulate_on(&second, BridgeOrigin::Reused, &stiffer, &mut |_| {
            Control::Continue
        })
        .is_err()
    );
}

/// A plate deck keeps the residual blocks between pieces of its rail
/// lines that one run built for the next: a second train, which meets
/// other pairs of pieces, gives the same histories on it as on a deck of
/// its own.
#[test]
fn a_plate_deck_lends_its_residual_blocks_to_the_next_train() {
    let spec = |train: &str| {
        Spec::parse(
            format!(
                r#"{{"bridge": {{"model": "plate", "plate": {{"nodes_x": 17, "nodes_y": 8}}}},
                "train": {train}, {COARSE}}}"#
            )
            .replace(r#""solver": "direct""#, r#""solver": "modal""#)
            .as_bytes(),
        )
        .unwrap()
    };
    let first = spec(r#"{"cars": 2}"#);
    let second = spec(r#"{"cars": 3, "car_length": 21.5, "speed_kmh": 250}"#);
    let deck = PreparedBridge::prepare(&first).unwrap();
    let run = |spec: &Spec| {
        simulate_on(&deck, BridgeOrigin::Reused, spec, &mut |_| {
            Control::Continue
        })
        .unwrap()
    };
    run(&first);
    let lent = run(&second);
    let own = simulate(&second, &mut |_| Control::Continue).unwrap();
    assert!(lent.series.iter().all(|s| !s.t.is_empty()));
    // Bit for bit (not printed: the histories are long).
    assert!(lent.series == own.series, "the histories differ");
    assert!(lent.envelopes == own.envelopes, "the envelopes differ");
}

#[test]
fn the_cache_bound_evicts() {
    let spec = |e: f64| {
        Spec::parse(format!(r#"{{"bridge": {{"model": "beam", "youngs_modulus": {e}, "beam": {{"elements_per_span": 8}}}}, "analysis": {{"solver": "modal"}}}}"#).as_bytes()).unwrap()
    };
    let one = PreparedBridge::prepare(&spec(3e10)).unwrap().bytes() as u64;
    // Room for two bridges, not three.
    let cache = BridgeCache::new(2 * one + one / 2);
    for e in [3e10, 3.1e10, 3.2e10] {
        assert_eq!(
            cache.get_or_prepare(&spec(e)).unwrap().1,
            BridgeOrigin::Built
        );
    }
    assert!(cache.len() <= 2, "{} bridges", cache.len());
    assert!(cache.bytes() <= 2 * one + one / 2);
}

/// The residual's contact-space products on a plate (its rows from the rail
/// tables) against the same products from exact RPIM rows and `K^-1` by a
/// sparse solve: `N_i R N_j^T` and `N_i R c_j^T`, `c_j = v² (N(x + h) - 2
/// N(x) + N(x - h)) / h²` the curvature the contact's load carries along at
/// speed `v` (`h` its travel in a step), `R = K^-1 - Φ Ω^-2 Φ^T`; then the
/// residual at probes under loads at those contacts, the same way.
#[test]
fn the_residual_between_contacts_is_that_of_exact_rows() {
    use tbis::model::bridge::InterpolationRow;
    use tbis::solver::deck::{BoundContact, DeckResponse};
    use tbis::solver::linear::{Ordering, SymmetricFactor};

    let spec =
        Spec::parse(br#"{"bridge":{"model":"plate","plate":{"nodes_y":9,"nodes_x":17}}}"#).unwrap();
    let span = tbis::solver::simulation::span_model(&spec).unwrap();
    let [y0, y1] = spec.track.rail_y;
    let basis = ModalBasis::new(span.as_ref(), [y0, y1], ModeSelection::Count(8), true).unwrap();
    let (speed, dt) = (20.0, 5e-4);
    let mut deck = ModalDeck::new(
        &basis,
        span.as_ref(),
        1,
        Newmark::new(0.25, 0.5, dt),
        ModalDamping::Uniform(0.01),
    );
    // Contacts on both rails, one axle's two at one x, each inside one
    // support window (the windows change 0.8 m either side of the 2 m node
    // lines); bound in three orders (the first meets each pair in one
    // orientation or the other; the next two look its values up, in both).
    let at = [[10.0, y0], [12.5, y0], [12.5, y1], [16.0, y1], [20.3, y1]];
    let n = at.len();
    let row = |x: f64, y: f64| {
        let mut row = InterpolationRow::new();
        span.deflection_row(x, y, &mut row).unwrap();
        row
    };
    let step = speed * dt;
    let rows: Vec<InterpolationRow> = at.iter().map(|&[x, y]| row(x, y)).collect();
    let curvatures: Vec<Vec<(usize, f64)>> = at
        .iter()
        .map(|&[x, y]| {
            let mut c: Vec<(usize, f64)> = Vec::new();
            for (k, w) in [(-1.0, 1.0), (0.0, -2.0), (1.0, 1.0)] {
                c.extend(
                    row(x + k * step, y)
                        .iter()
                        .map(|&(d, v)| (d, w * v * speed * speed / (step * step))),
                );
            }
            c
        })
        .collect();
    let factor = SymmetricFactor::new(span.stiffness(), Ordering::Amd).unwrap();
    let w = basis.omegas();
    // N_a R b^T for rows a, b over the span's DOFs.
    let residual = |a: &InterpolationRow, b: &[(usize, f64)]| {
        let mut x = vec![0.0; span.dofs()];
        for &(d, v) in b {
            x[d] += v;
        }
        factor.solve_in_place(&mut x);
        let full: f64 = a.iter().map(|&(d, v)| v * x[d]).sum();
        let (pa, pb) = (basis.project(a), basis.project(&b.to_vec()));
        let modal: f64 = (0..w.len()).map(|m| pa[m] * pb[m] / (w[m] * w[m])).sum();
        full - modal
    };
    let empty = InterpolationRow::new();
    for order in [
        vec![2, 0, 4, 1, 3],
        vec![4, 3, 2, 1, 0],
        vec![0, 1, 2, 3, 4],
    ] {
        let contacts: Vec<BoundContact<'_>> = order
            .iter()
            .map(|&k| BoundContact {
                span: 0,
                position: at[k],
                row: &empty,
            })
            .collect();
        deck.bind(&contacts, speed).unwrap();
        let (mut h, mut r, mut s) = (vec![0.0; n * n], vec![0.0; n * n], vec![0.0; n * n]);
        deck.contact_matrices(&vec![0; n], &mut h, &mut r, &mut s);
        let mut pairs = Worst::default();
        for (i, &a) in order.iter().enumerate() {
            for (j, &b) in order.iter().enumerate() {
                pairs.add(
                    [r[i * n + j], s[i * n + j]],
                    [
                        residual(&rows[a], &rows[b]),
                        residual(&rows[a], &curvatures[b]),
                    ],
                );
            }
        }
        pairs.check([1e-8, 1e-5], ["N R N^T", "N R c^T"]);
    }

    // Probes at mid-span across the width and one off it: under loads `f`
    // at the contacts (the modes at rest), a probe's displacement is the
    // residual `sum N_p R N_j^T f_j` and its acceleration `sum N_p R c_j^T f_j`.
    let probe_at = [
        [16.0, 0.0],
        [16.0, y0],
        [16.0, 4.5],
        [16.0, 13.0],
        [9.5, 7.0],
    ];
    let probe_rows: Vec<InterpolationRow> = probe_at.iter().map(|&[x, y]| row(x, y)).collect();
    let bound: Vec<(usize, &InterpolationRow)> = probe_rows.iter().map(|r| (0, r)).collect();
    deck.bind_probes(&bound).unwrap();
    let f = [1.0e5, -2.0e4, 5.0e4, 7.0e4, 3.0e4];
    deck.apply(&f);
    let mut at_probes = [vec![0.0; probe_rows.len()], vec![0.0; probe_rows.len()]];
    let [probe_w, probe_a] = &mut at_probes;
    deck.probes(probe_w, probe_a);
    let mut probes = Worst::default();
    for (k, p) in probe_rows.iter().enumerate() {
        let loaded =
            |to: &[Vec<(usize, f64)>]| -> f64 { (0..n).map(|j| f[j] * residual(p, &to[j])).sum() };
        probes.add(
            [at_probes[0][k], at_probes[1][k]],
            [loaded(&rows), loaded(&curvatures)],
        );
    }
    probes.check([1e-8, 1e-5], ["probe u", "probe a"]);
}

/// The largest differences between two quantities and their references,
/// and the largest references.
#[derive(Default)]
struct Worst {
    difference: [f64; 2],
    scale: [f64; 2],
}

impl Worst {
    fn add(&mut self, got: [f64; 2], want: [f64; 2]) {
        for k in 0..2 {
            self.difference[k] = self.difference[k].max((got[k] - want[k]).abs());
            self.scale[k] = self.scale[k].max(want[k].abs());
        }
    }

    /// Each difference within `tolerance` of its (nonzero) scale.
    fn check(&self, tolerance: [f64; 2], what: [&str; 2]) {
        for k in 0..2 {
            assert!(
                self.scale[k] > 0.0 && self.difference[k] <= tolerance[k] * self.scale[k],
                "{}: {} of {}",
                what[k],
                self.difference[k],
                self.scale[k]
            );
        }
    }
}

/// The eigensolve of a mirrored span, block by block, against the whole
/// span's Lanczos on its own factor (`eigen::modes_through`): the same
/// modes up to 90 Hz on the paper's plate (each block over 800 DOFs, so
/// sparse too), and on a 9 x 7 plate (dense blocks, a self-mirrored
/// centre row) every one of its lowest 20, by count.
#[test]
fn a_mirrored_span_has_the_modes_of_the_whole_span() {
    use tbis::model::plate::{PlateParameters, PlateSpan};
    use tbis::solver::eigen::{dense_modes, modes_through};
    use tbis::solver::mirror::span_basis;
    let check = |span: &PlateSpan, selection: ModeSelection, whole: tbis::solver::eigen::Modes| {
        let (modes, factor) = selection.solve(span, &span_basis(span), 6, true).unwrap();
        assert!(factor.is_some());
        let modes = selection.keep(&modes);
        let whole = selection.keep(&whole);
        assert_eq!(modes.omegas.len(), whole.omegas.len());
        let (k, m) = (span.stiffness(), span.mass());
        for (i, (&w, &w_whole)) in modes.omegas.iter().zip(&whole.omegas).enumerate() {
            assert!(
                (w - w_whole).abs() < 1e-9 * w_whole,
                "mode {i}: {w} against {w_whole}"
            );
            // K phi = w^2 M phi, phi^T M phi = 1 and, the frequencies being
            // distinct, the same shape up to sign: |phi^T M phi_whole| = 1.
            let phi: Vec<f64> = (0..span.dofs()).map(|r| modes.shapes[(r, i)]).collect();
            let other: Vec<f64> = (0..span.dofs()).map(|r| whole.shapes[(r, i)]).collect();
            let (kphi, mphi) = (apply(k, &phi), apply(m, &phi));
            // The backward error (`eigen.rs`): a plain ratio to |K phi| is
            // ~1e-7 for accurate modes of this ill-conditioned K.
            let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
            let r: Vec<f64> = kphi.iter().zip(&mphi).map(|(a, b)| a - w * w * b).collect();
            let backward =
                dot(&r, &r).sqrt() / ((norm_1(k) + w * w * norm_1(m)) * dot(&phi, &phi).sqrt());
            assert!(backward < 1e-10, "mode {i}: backward error {backward:e}");
            assert!((dot(&phi, &mphi) - 1.0).abs() < 1e-10);
            assert!(
                (dot(&other, &mphi).abs() - 1.0).abs() < 1e-7,
                "mode {i} shape"
            );
        }
    };
    let paper = PlateSpan::new(PlateParameters::paper()).unwrap();
    let limit = ModeSelection::MaxFrequency(90.0);
    let whole = modes_through(
        paper.stiffness(),
        paper.mass(),
        6,
        2.0 * std::f64::consts::PI * 90.0,
    );
    check(&paper, limit, whole.unwrap());

    let small = PlateSpan::new(PlateParameters {
        nodes_x: 9,
        nodes_y: 7,
        ..PlateParameters::paper()
    })
    .unwrap();
    let whole = dense_modes(&small.stiffness().to_dense(), &small.mass().to_dense(), 20);
    check(&small, ModeSelection::Count(20), whole.unwrap());
}

/// Largest absolute column sum.
fn norm_1(a: &faer::sparse::SparseColMat<usize, f64>) -> f64 {
    let a = a.as_ref();
    (0..a.ncols())
        .map(|j| a.val()[a.col_range(j)].iter().map(|v| v.abs()).sum::<f64>())
        .fold(0.0, f64::max)
}

/// `A x` of a sparse matrix in full storage.
fn apply(a: &faer::sparse::SparseColMat<usize, f64>, x: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; a.nrows()];
    let a = a.as_ref();
    for (j, &xj) in x.iter().enumerate() {
        let range = a.col_range(j);
        for (&i, &v) in a.row_idx()[range.clone()].iter().zip(&a.val()[range]) {
            out[i] += v * xj;
        }
    }
    out
}
