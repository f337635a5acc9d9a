//! `simulate` (the whole path from a job document) against closed forms:
//! Frýba's moving-force series and a car's steady-state frequency response.

use tbis::model::irregularity::Harmonic;
use tbis::model::train::CAR_DOFS;
use tbis::reference::car_response::HarmonicResponse;
use tbis::reference::moving_force::SimplySupportedBeam;
use tbis::solver::damping::modal_damping_ratio;
use tbis::solver::{Control, SimulationOutput, simulate};
use tbis::spec::Spec;

fn run(json: &str) -> (Spec, SimulationOutput) {
    let spec = Spec::parse(json.as_bytes()).expect("test specs are valid");
    let out = simulate(&spec, &mut |_| Control::Continue).expect("test runs succeed");
    (spec, out)
}

#[test]
fn moving_axle_forces_on_a_beam_match_frybas_modal_solution() {
    // Three axles of 170 kN at 300 km/h over the paper's 32 m beam (64 elements,
    // Rayleigh damping 5 %). Reference: the exact modal series of a simply
    // supported Euler-Bernoulli beam, 30 modes, each with the modal damping
    // ratio the same Rayleigh coefficients give. Tolerance: 1e-4 of the peak
    // over the whole displacement history (observed 1.4e-5: time step and FE).
    let (spec, out) = run(r#"{
        "bridge": {"model": "beam"},
        "train": {"kind": "moving_forces", "speed_kmh": 300,
                  "axles": [{"offset": 0, "force": 170000}, {"offset": 3, "force": 170000},
                            {"offset": 11, "force": 170000}]},
        "irregularity": {"kind": "none"},
        "analysis": {"lead_in": 0, "lead_out": 30}
    }"#);
    let b = &spec.bridge;
    let h = b.thickness.unwrap();
    let beam = SimplySupportedBeam {
        length: b.span_length,
        flexural_rigidity: b.youngs_modulus * b.width * h.powi(3) / 12.0,
        mass_per_length: b.density * b.width * h,
    };
    let forces = [(0.0, 170000.0), (3.0, 170000.0), (11.0, 170000.0)];
    let rayleigh = out.results.rayleigh;
    let series = &out.series[0];
    let w = &series.columns[0].values;
    let mut peak: f64 = 0.0;
    let mut worst: f64 = 0.0;
    for (k, &t) in series.t.iter().enumerate() {
        let exact = beam.deflection(&forces, spec.speed(), 0.0, 16.0, t, 30, |omega| {
            modal_damping_ratio(rayleigh, omega)
        });
        peak = peak.max(exact.abs());
        worst = worst.max((w[k] - exact).abs());
    }
    assert!(peak > 3e-4, "peak {peak}");
    assert!(
        worst < 1e-4 * peak,
        "largest deviation {worst} m against a peak of {peak} m"
    );
}

#[test]
fn one_car_on_a_rigid_track_reaches_its_steady_state_frequency_response() {
    // A motor car at 108 km/h over a 2 mm, 20 m harmonic rail, long before the
    // bridge: after the start transient has decayed (t > 5 s) the carbody
    // acceleration must follow Re(U e^{i w t}) of (K - w^2 M + i w C) U = F,
    // the car's own matrices in the frequency domain. Tolerance 0.1 % of the
    // amplitude (observed 4.5e-4: Newmark's phase error at w dt = 0.016).
    let (spec, out) = run(r#"{
        "bridge": {"model": "beam", "beam": {"elements_per_span": 8}},
        "train": {"cars": 1, "speed_kmh": 108},
        "irregularity": {"kind": "harmonic", "amplitude": 0.002, "wavelength": 20, "phase": 0.3},
        "analysis": {"lead_in": 300, "lead_out": 0}
    }"#);
    let train = spec.train();
    let harmonic = Harmonic {
        amplitude: 0.002,
        wavelength: 20.0,
        phase: 0.3,
    };
    let reference = HarmonicResponse::new(&train, &harmonic, spec.speed(), -300.0).unwrap();
    let series = &out.series[2];
    assert_eq!(series.name, "carbody_acceleration");
    let mut amplitude: f64 = 0.0;
    let mut worst: f64 = 0.0;
    for (k, &t) in series.t.iter().enumerate() {
        if !(5.0..9.0).contains(&t) {
            continue;
        }
        let exact = reference.acceleration(0, t);
        amplitude = amplitude.max(exact.abs());
        worst = worst.max((series.columns[0].values[k] - exact).abs());
    }
    assert!(amplitude > 0.05, "amplitude {amplitude} m/s^2");
    assert!(
        worst < 1e-3 * amplitude,
        "largest deviation {worst} against {amplitude} m/s^2"
    );
    assert_eq!(train.dofs(), CAR_DOFS);
}
