//! The solver under HSLM-A trains against the exact modal moving-force
//! solution of a simply supported beam (`reference::moving_force`): at the
//! first resonance `v = n0 D`, off resonance, and a case whose acceleration
//! peak comes in the free vibration after the train has left.

use tbis::reference::moving_force::{ResponsePeaks, SimplySupportedBeam};
use tbis::solver::damping::modal_damping_ratio;
use tbis::solver::{Control, SimulationOutput, simulate};
use tbis::spec::Spec;

/// Modes of the reference (mid-span: the odd ones count; Rayleigh damping
/// makes those above 20 negligible).
const MODES: usize = 20;

struct Case {
    spec: Spec,
    out: SimulationOutput,
    beam: SimplySupportedBeam,
}

fn run(preset: &str, speed_kmh: f64, damping: f64, tail: f64) -> Case {
    let json = format!(
        r#"{{
        "bridge": {{"model": "beam", "damping_ratio": {damping}}},
        "train": {{"kind": "preset", "name": "{preset}", "speed_kmh": {speed_kmh}}},
        "irregularity": {{"kind": "none"}},
        "analysis": {{"lead_in": 0, "lead_out": 0, "tail": {tail}}},
        "outputs": {{"every": 2}}
    }}"#
    );
    let spec = Spec::parse(json.as_bytes()).expect("test specs are valid");
    let out = simulate(&spec, &mut |_| Control::Continue).expect("test runs succeed");
    let b = &spec.bridge;
    let h = b.thickness.unwrap();
    let beam = SimplySupportedBeam {
        length: b.span_length,
        flexural_rigidity: b.youngs_modulus * b.width * h.powi(3) / 12.0,
        mass_per_length: b.density * b.width * h,
    };
    Case { spec, out, beam }
}

impl Case {
    fn forces(&self) -> Vec<(f64, f64)> {
        let tbis::model::train::Train::MovingForces { axles } = self.spec.train() else {
            panic!("presets here are moving forces");
        };
        axles.iter().map(|a| (a.offset, a.force)).collect()
    }

    /// The reference's peaks at mid-span over the solver's kept times up to `until`.
    fn reference(&self, until: f64) -> ResponsePeaks {
        let rayleigh = self.out.results.rayleigh;
        let times = self.out.series[0].t.iter().copied().filter(|&t| t <= until);
        self.beam.peaks(
            &self.forces(),
            self.spec.speed(),
            0.0,
            self.beam.length / 2.0,
            times,
            MODES,
            |omega| modal_damping_ratio(rayleigh, omega),
        )
    }

    /// The solver's peaks at mid-span over the same kept times.
    fn solver(&self) -> (f64, f64) {
        let peak = |name: &str| {
            let s = self.out.series.iter().find(|s| s.name == name).unwrap();
            s.columns[0].values.iter().fold(0f64, |m, v| m.max(v.abs()))
        };
        (peak("bridge_displacement"), peak("bridge_acceleration"))
    }

    /// First frequency of the beam, Hz.
    fn n0(&self) -> f64 {
        self.beam.circular_frequency(1) / (2.0 * std::f64::consts::PI)
    }
}

fn assert_within(what: &str, got: f64, exact: f64, tolerance: f64) {
    let error = (got - exact).abs() / exact;
    assert!(
        error < tolerance,
        "{what}: {got} against {exact} ({:.3} %)",
        100.0 * error
    );
}

/// Paper beam (32 m, n0 = 4.16 Hz), 2 % Rayleigh damping (modes 1 and 2).
/// Tolerance 1 % on both peaks (time step and FE discretisation).
fn check_against_reference(preset: &str, speed_kmh: f64) -> (f64, f64) {
    let case = run(preset, speed_kmh, 0.02, 1.0);
    let exact = case.reference(f64::INFINITY);
    let (w, a) = case.solver();
    assert_within(
        &format!("{preset} at {speed_kmh} km/h: displacement"),
        w,
        exact.displacement,
        0.01,
    );
    assert_within(
        &format!("{preset} at {speed_kmh} km/h: acceleration"),
        a,
        exact.acceleration,
        0.01,
    );
    (exact.displacement, exact.acceleration)
}

#[test]
fn hslm_a1_and_a10_at_and_off_the_first_resonance_match_the_modal_solution() {
    let probe = run("HSLM-A1", 200.0, 0.02, 0.0);
    let n0 = probe.n0();
    assert!((n0 - 4.16).abs() < 0.01, "n0 = {n0}");
    for (preset, coach) in [("HSLM-A1", 18.0), ("HSLM-A10", 27.0)] {
        let resonance = n0 * coach * 3.6;
        let (_, at) = check_against_reference(preset, resonance);
        let (_, off) = check_against_reference(preset, 0.8 * resonance);
        // The resonance is what it says: the acceleration peaks there.
        assert!(at > 2.0 * off, "{preset}: {at} at resonance, {off} off it");
    }
}

#[test]
fn hslm_a5_at_334_kmh_peaks_after_the_train_has_left_and_truncation_misses_it() {
    // 1 % damping (Rayleigh: exactly 1 % in modes 1 and 2), a 3 s record of
    // free vibration. docs/DESIGN-CHECKS.md: a record ending 2/f_max after
    // the last axle leaves gives 0.318 instead of 0.360 m/s^2 here.
    let case = run("HSLM-A5", 334.0, 0.01, 3.0);
    let exact = case.reference(f64::INFINITY);
    let (_, a) = case.solver();
    assert_within(
        "HSLM-A5 at 334 km/h: acceleration",
        a,
        exact.acceleration,
        0.01,
    );
    let left = (case.beam.length + case.spec.train().axle_span()) / case.spec.speed();
    assert!(
        exact.acceleration_time > left,
        "the peak at {} s comes before the last axle leaves at {left} s",
        exact.acceleration_time
    );
    let truncated = case.reference(left + 2.0 / 30.0);
    assert!(
        truncated.acceleration < 0.95 * exact.acceleration,
        "truncated {} against {}",
        truncated.acceleration,
        exact.acceleration
    );
}

/// A design-check sweep run (moving forces on the modal beam: the modal
/// recursion of `solver::moving_load`) against the exact modal solution.
/// The row's displacement is the largest over its probes at `i L / 8`
/// (reference: 7 modes, the rest below 1e-4 of the static part); its
/// acceleration counts the modes up to the EN band, here the lowest three
/// (f3 = 37 Hz). HSLM-A1 at its first resonance and HSLM-A10 off it, 1 %
/// modal damping: within 1 %.
#[test]
fn sweep_runs_on_the_modal_beam_match_the_modal_solution() {
    use tbis::solver::BridgeCache;
    use tbis::sweep::{RunOutcome, run_spec};
    let beam = run("HSLM-A1", 200.0, 0.02, 0.0).beam;
    let n0 = beam.circular_frequency(1) / (2.0 * std::f64::consts::PI);
    for (preset, speed_kmh) in [("HSLM-A1", n0 * 18.0 * 3.6), ("HSLM-A10", 250.0)] {
        let json = format!(
            r#"{{"bridge": {{"model": "beam", "damping_model": "modal", "damping_ratio": 0.01}},
                "analysis": {{"solver": "modal"}}, "irregularity": {{"kind": "none"}},
                "sweep": {{"trains": [{{"kind": "preset", "name": "{preset}"}}],
                           "speeds_kmh": [{speed_kmh}]}}}}"#
        );
        let sweep = Spec::parse(json.as_bytes()).expect("test specs are valid");
        let bridges = BridgeCache::new(1 << 30);
        let Ok(RunOutcome::Dynamic { row, .. }) =
            tbis::sweep::run(&sweep, 0, &bridges, &mut |_| Control::Continue)
        else {
            panic!("the first index of a sweep is a dynamic run");
        };
        let spec = run_spec(&sweep, &sweep.sweep_runs()[0]);
        let grid = spec.time_grid();
        let tbis::model::train::Train::MovingForces { axles } = spec.train() else {
            panic!("HSLM presets are moving forces");
        };
        let forces: Vec<(f64, f64)> = axles.iter().map(|a| (a.offset, a.force)).collect();
        let times = || (0..=grid.steps).map(|n| n as f64 * grid.dt);
        let (mut w, mut a) = (0f64, 0f64);
        for i in 1..8 {
            let x = beam.length * i as f64 / 8.0;
            let peaks = |modes| {
                let start = grid.start_position;
                beam.peaks(&forces, grid.speed, start, x, times(), modes, |_| 0.01)
            };
            w = w.max(peaks(7).displacement);
            a = a.max(peaks(3).acceleration);
        }
        let at = format!("{preset} at {speed_kmh:.1} km/h");
        assert_within(
            &format!("{at}: displacement"),
            row.max_deck_displacement,
            w,
            0.01,
        );
        assert_within(
            &format!("{at}: acceleration"),
            row.max_deck_acceleration,
            a,
            0.01,
        );
    }
}
