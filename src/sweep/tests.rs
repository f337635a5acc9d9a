use super::*;

fn sweep() -> Spec {
    Spec::parse(
        br#"{"bridge": {"model": "beam", "damping_ratio": 0.01},
             "irregularity": {"kind": "none"},
             "sweep": {"trains": [{"kind": "preset", "name": "HSLM-A1"},
                                  {"kind": "preset", "name": "ICE3"}],
                       "speeds_kmh": [200, 250, 300]},
             "design": {"line_speed_kmh": 250, "track": "ballasted"}}"#,
    )
    .unwrap()
}

fn row(train: &str, v: f64, w: f64, a: f64, carbody: Option<f64>) -> SweepRow {
    SweepRow {
        train: train.to_owned(),
        speed_kmh: v,
        max_deck_displacement: w,
        max_deck_acceleration: a,
        max_deck_twist: None,
        max_carbody_acceleration: carbody,
        min_contact_force: carbody.map(|c| 1e5 - 1e4 * c),
        dynamic_factor: Some(w * 10.0),
    }
}

#[test]
fn aggregation_takes_envelopes_governing_runs_resonances_and_verdicts() {
    let rows = vec![
        row("ICE3", 300.0, 0.002, 1.0, Some(0.5)),
        row("HSLM-A1", 200.0, 0.003, 0.8, None),
        row("HSLM-A1", 250.0, 0.004, 4.2, None),
        row("HSLM-A1", 300.0, 0.0035, 2.0, None),
        row("ICE3", 200.0, 0.001, 0.3, Some(0.2)),
        row("ICE3", 250.0, 0.0015, 0.6, Some(2.4)),
    ];
    let report = aggregate(&sweep(), rows, 4.0);
    // Rows in run order: train-major, then speed.
    let order: Vec<(&str, f64)> = report
        .rows
        .iter()
        .map(|r| (r.train.as_str(), r.speed_kmh))
        .collect();
    assert_eq!(order[0], ("HSLM-A1", 200.0));
    assert_eq!(order[5], ("ICE3", 300.0));
    assert_eq!(report.envelope.len(), 3);
    assert_eq!(report.envelope[1].max_deck_acceleration, Some(4.2));
    assert_eq!(report.envelope[2].max_deck_displacement, Some(0.0035));
    assert_eq!(report.envelope[1].min_contact_force, Some(1e5 - 2.4e4));
    assert_eq!(report.envelope[0].max_carbody_acceleration, Some(0.2));
    // n0 D / i = 4 x 18 x 3.6 = 259.2 km/h for i = 1 only inside [200, 300].
    assert_eq!(report.resonances.len(), 1);
    assert!((report.resonances[0].speed_kmh - 259.2).abs() < 1e-9);
    let g = &report.governing["max_deck_acceleration"];
    assert_eq!(
        (g.train.as_str(), g.speed_kmh, g.value),
        ("HSLM-A1", 250.0, 4.2)
    );
    assert_eq!(report.governing["min_contact_force"].speed_kmh, 250.0);
    let check = |name: &str| report.checks.iter().find(|c| c.check == name).unwrap();
    let acc = check("deck_acceleration");
    assert_eq!(
        (acc.value, acc.limit, acc.passed, acc.confirmed),
        (4.2, 3.5, false, true)
    );
    let carbody = check("carbody_acceleration");
    assert_eq!(
        (carbody.value, carbody.limit, carbody.passed),
        (2.4, 2.0, false)
    );
    assert!(!carbody.confirmed);
    // Prestressed concrete (the default), L = 32 m: 1.0 %; a sprung train in
    // the set, so no additional damping.
    let damping = check("damping");
    assert_eq!((damping.limit, damping.passed), (0.01, true));
    // No twist on a beam.
    assert!(report.checks.iter().all(|c| c.check != "deck_twist"));
}

#[test]
fn the_design_summary_applies_figs_6_9_and_6_10_annex_c_and_the_comfort_levels() {
    let rows = || {
        vec![
            row("HSLM-A1", 250.0, 0.004, 1.0, None),
            row("ICE3", 200.0, 0.001, 0.3, Some(1.2)),
            row("ICE3", 250.0, 0.0015, 0.6, Some(2.4)),
        ]
    };
    let report = aggregate(&sweep(), rows(), 4.0);
    let d = report.design.expect("a design check has a summary");
    assert_eq!(d.n0_hz, 4.0);
    // Line speed 250 km/h > 200: required whatever n0 (Fig. 6.9).
    assert!(d.dynamic_analysis.required);
    assert_eq!(
        d.dynamic_analysis.reason,
        design::DynamicAnalysis::RequiredBySpeed
    );
    // Fig. 6.10 at L = 32 m, by hand: 23.58 x 32^-0.592 = 3.030 Hz,
    // 94.76 x 32^-0.748 = 7.092 Hz.
    let (lower, upper) = d.dynamic_analysis.n0_limits_hz.unwrap();
    assert!(
        (lower - 3.030).abs() < 1e-3 && (upper - 7.092).abs() < 1e-3,
        "{lower} {upper}"
    );
    // Annex C, L_phi = 32 m, n0 = 4 Hz, v = 69.4 m/s (a = 1):
    // (56 e^-10.24 + 50 x 0.6 x e^-2.56) / 100 = (0.00200 + 2.31914) / 100.
    let phi = d.irregularity_allowance.value;
    assert!((phi - 0.023211).abs() < 1e-6, "{phi}");
    // 1 + phi'_dyn + phi''/2 at the largest phi'_dyn (0.004 x 10).
    let e = d.dynamic_enhancement.unwrap();
    assert!((e.value - (1.04 + phi / 2.0)).abs() < 1e-12);
    assert_eq!((e.train.as_str(), e.speed_kmh), ("HSLM-A1", 250.0));
    // 2.4 m/s^2 is above the acceptable 2.0 (Table A2.9).
    let c = d.comfort.unwrap();
    assert_eq!(
        (c.level, c.value, c.speed_kmh),
        (Some(design::Comfort::Insufficient), 2.4, 250.0)
    );

    // Up to 200 km/h, n0 decides: inside [3.03, 7.09] Hz not required, above
    // it required.
    let mut slow = sweep();
    slow.design.as_mut().unwrap().line_speed_kmh = 160.0;
    let verdict = |n0: f64| {
        aggregate(&slow, rows(), n0)
            .design
            .unwrap()
            .dynamic_analysis
    };
    assert!(!verdict(4.0).required);
    assert_eq!(verdict(4.0).reason, design::DynamicAnalysis::NotRequired);
    assert_eq!(
        verdict(7.2).reason,
        design::DynamicAnalysis::RequiredByFrequency
    );
    assert_eq!(
        verdict(2.9).reason,
        design::DynamicAnalysis::RequiredByFrequency
    );

    // No summary before a run has given n0, nor without `design`.
    assert!(aggregate(&sweep(), Vec::new(), 0.0).design.is_none());
    let mut plain = sweep();
    plain.design = None;
    assert!(aggregate(&plain, rows(), 4.0).design.is_none());
}

#[test]
fn a_partial_sweep_aggregates_what_is_there() {
    let report = aggregate(&sweep(), vec![row("ICE3", 250.0, 0.001, 0.2, None)], 4.0);
    assert_eq!(report.envelope.len(), 1);
    assert_eq!(report.governing["max_deck_acceleration"].train, "ICE3");
    assert!(
        report
            .checks
            .iter()
            .find(|c| c.check == "deck_acceleration")
            .unwrap()
            .passed
    );
}

#[test]
fn run_specs_carry_the_probes_the_peaks_need() {
    let spec = sweep();
    let runs = spec.sweep_runs();
    let run = run_spec(&spec, &runs[1]);
    assert_eq!(run.outputs.probes.as_ref().unwrap().len(), BEAM_PROBES);
    assert_eq!(run.train.speed_kmh(), 250.0);
    let plate = Spec::parse(
        br#"{"bridge": {"model": "plate", "plate": {"nodes_x": 13, "nodes_y": 5}},
             "sweep": {"trains": [{"kind": "preset", "name": "HSLM-A1"}], "speeds_kmh": [300]}}"#,
    )
    .unwrap();
    let run = run_spec(&plate, &plate.sweep_runs()[0]);
    // 32 m / 1.5 m: x = 0, 1.5, ..., 31.5 on both rails, then 5 across mid-span.
    assert_eq!(run.outputs.probes.as_ref().unwrap().len(), 2 * 22 + 5);
    assert_eq!(run.clone().validated().unwrap(), run);
}

#[test]
fn the_example_design_specs_are_valid_sweeps() {
    for (name, json, runs) in [
        (
            "design_hslm_beam",
            include_str!("../../examples/specs/design_hslm_beam.json"),
            450,
        ),
        (
            "design_hslm_plate",
            include_str!("../../examples/specs/design_hslm_plate.json"),
            450,
        ),
        (
            "design_real_trains",
            include_str!("../../examples/specs/design_real_trains.json"),
            88,
        ),
        (
            "design_fails_acceleration",
            include_str!("../../examples/specs/design_fails_acceleration.json"),
            66,
        ),
    ] {
        let spec = Spec::parse(json.as_bytes()).unwrap_or_else(|e| panic!("{name}: {e:?}"));
        assert_eq!(spec.sweep_runs().len(), runs, "{name}");
        assert!(spec.design.is_some(), "{name}");
    }
}

#[test]
fn runs_are_the_trains_at_every_speed_then_one_static_crawl_per_train() {
    let s = sweep();
    assert_eq!(run_count(&s), 2 * 3 + 2);
    assert_eq!(RUNS_PER_TASK, 8);
    assert_eq!(tasks(&s), vec![(0..8)], "eight runs are one task");
    let runs = s.sweep_runs();
    assert_eq!(runs.len(), s.sweep_run_count());
    for run in &runs {
        assert_eq!(s.sweep_run_at(run.index).as_ref(), Some(run));
    }
    assert_eq!(s.sweep_run_at(runs.len()), None);
    let labels: Vec<String> = (0..9).map(|i| run_label(&s, i)).collect();
    assert_eq!(
        labels,
        [
            "HSLM-A1 at 200 km/h",
            "HSLM-A1 at 250 km/h",
            "HSLM-A1 at 300 km/h",
            "ICE3 at 200 km/h",
            "ICE3 at 250 km/h",
            "ICE3 at 300 km/h",
            "the static crawl of HSLM-A1",
            "the static crawl of ICE3",
            "run 8",
        ]
    );
}
