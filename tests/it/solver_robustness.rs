//! What the service relies on: progress reported, cancellation prompt, and no
//! panic or non-finite number from any spec that validates.

use proptest::prelude::*;
use tbis::solver::{Control, SolveError, simulate};
use tbis::spec::Spec;

const SMALL_BEAM: &str = r#"{"bridge": {"model": "beam", "beam": {"elements_per_span": 16}},
    "train": {"cars": 2}, "analysis": {"dx": 0.2, "lead_in": 20, "lead_out": 20}}"#;

#[test]
fn progress_rises_to_one_and_stop_cancels_within_a_few_steps() {
    let spec = Spec::parse(SMALL_BEAM.as_bytes()).unwrap();
    let steps = spec.time_grid().steps;
    let mut seen = Vec::new();
    simulate(&spec, &mut |f| {
        seen.push(f);
        Control::Continue
    })
    .unwrap();
    assert!(
        seen.windows(2).all(|w| w[0] < w[1]),
        "progress must increase"
    );
    assert_eq!(seen.last().copied(), Some(1.0));
    assert!(
        seen.len() >= steps / 32,
        "{} callbacks for {steps} steps",
        seen.len()
    );

    let err = simulate(&spec, &mut |f| {
        if f >= 0.5 {
            Control::Stop
        } else {
            Control::Continue
        }
    })
    .unwrap_err();
    match err {
        SolveError::Cancelled { step } => assert!(
            step.abs_diff(steps / 2) <= 32,
            "stopped at {step} of {steps}"
        ),
        other => panic!("expected a cancellation, got {other}"),
    }
}

fn spec_strategy() -> impl Strategy<Value = String> {
    (
        prop_oneof![Just("beam"), Just("plate")],
        1usize..=3,
        prop_oneof![
            Just(r#"{"kind": "none"}"#.to_string()),
            (0u64..1000).prop_map(|s| format!(r#"{{"seed": {s}, "rails": "independent", "bands": 50}}"#)),
            (1e-4..5e-3f64, 2.0..60.0f64).prop_map(|(a, l)| format!(
                r#"{{"kind": "harmonic", "amplitude": {a}, "wavelength": {l}}}"#
            )),
        ],
        prop_oneof![
            (1usize..=4, 20.0..450.0f64).prop_map(|(n, v)| format!(r#"{{"cars": {n}, "speed_kmh": {v}}}"#)),
            (1e3..3e5f64, 20.0..450.0f64).prop_map(|(f, v)| format!(
                r#"{{"kind": "moving_forces", "speed_kmh": {v}, "axles": [{{"offset": 0, "force": {f}}}, {{"offset": 2.5, "force": {f}}}]}}"#
            )),
        ],
        0.0..0.2f64,
        (0.0..13.0f64, 0.0..13.0f64),
    )
        .prop_map(|(model, spans, irregularity, train, zeta, (y1, y2))| {
            format!(
                r#"{{"bridge": {{"model": "{model}", "spans": {spans}, "span_length": 12, "damping_ratio": {zeta},
                     "beam": {{"elements_per_span": 8}}, "plate": {{"nodes_x": 9, "nodes_y": 5}}}},
                    "track": {{"rail_y": [{y1}, {y2}]}},
                    "train": {train}, "irregularity": {irregularity},
                    "analysis": {{"dx": 0.5, "lead_in": 5, "lead_out": 5}}}}"#
            )
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, ..ProptestConfig::default() })]

    #[test]
    fn any_valid_spec_runs_to_finite_results(json in spec_strategy()) {
        let spec = match Spec::parse(json.as_bytes()) {
            Ok(spec) => spec,
            Err(e) => return Err(TestCaseError::reject(format!("{e:?}"))),
        };
        let out = simulate(&spec, &mut |_| Control::Continue).map_err(|e| TestCaseError::fail(format!("{e}: {json}")))?;
        for series in &out.series {
            for column in &series.columns {
                prop_assert!(column.values.iter().all(|v| v.is_finite()), "{} {}: {json}", series.name, column.label);
            }
        }
        let s = &out.results.summary;
        prop_assert!(s.min_bridge_displacement.is_finite() && s.max_unloading_ratio.is_finite());
        prop_assert!(out.results.frequencies_hz.iter().all(|f| f.is_finite() && *f > 0.0));
    }
}
