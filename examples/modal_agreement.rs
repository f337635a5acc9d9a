//! Modal against direct at the paper's resolution (issue 9's agreement
//! table): the paper's beam and plate cases (4 sprung cars, German
//! irregularity), a moving-force train with the same axle loads on each, and
//! the sprung cases on 3 spans. Bridge accelerations and contact forces are
//! compared as they are and within the modal run's acceleration band (both
//! runs low-passed there: `agreement_in_band`).
//!
//!     cargo run --release --example modal_agreement

use tbis::reference::agreement::{agreement, agreement_in_band};
use tbis::solver::{Control, simulate};
use tbis::spec::Spec;

fn run(json: &str) -> (Spec, tbis::solver::SimulationOutput) {
    let spec = Spec::parse(json.as_bytes()).expect("valid spec");
    let out = simulate(&spec, &mut |_| Control::Continue).expect("runs");
    (spec, out)
}

/// The paper train's axles as moving forces (both wheels of an axle summed).
fn moving_forces() -> String {
    let spec = Spec::parse(br#"{"bridge":{"model":"beam"}}"#).expect("valid");
    let points = spec.train().contact_points();
    let mut axles: Vec<(f64, f64)> = Vec::new();
    for p in points {
        match axles.iter_mut().find(|(o, _)| (*o - p.offset).abs() < 1e-9) {
            Some(axle) => axle.1 += p.static_force,
            None => axles.push((p.offset, p.static_force)),
        }
    }
    let list: Vec<String> = axles
        .iter()
        .map(|(o, f)| format!(r#"{{"offset": {o}, "force": {f}}}"#))
        .collect();
    format!(
        r#"{{"kind": "moving_forces", "axles": [{}]}}"#,
        list.join(", ")
    )
}

fn main() {
    let forces = moving_forces();
    let cases = [
        (
            "beam, 4 cars, German",
            r#"{"bridge":{"model":"beam"}}"#.to_string(),
        ),
        (
            "beam, moving forces",
            format!(r#"{{"bridge":{{"model":"beam"}},"train":{forces}}}"#),
        ),
        (
            "beam, 3 spans, 4 cars",
            r#"{"bridge":{"model":"beam","spans":3}}"#.to_string(),
        ),
        (
            "plate, 4 cars, German",
            r#"{"bridge":{"model":"plate"}}"#.to_string(),
        ),
        (
            "plate, moving forces",
            format!(r#"{{"bridge":{{"model":"plate"}},"train":{forces}}}"#),
        ),
        (
            "plate, 3 spans, 4 cars",
            r#"{"bridge":{"model":"plate","spans":3}}"#.to_string(),
        ),
    ];
    println!(
        "| case | modes (band Hz) | displacement / peak | bridge acc. peak | in band | carbody acc. peak | contact force / dynamic part | in band | direct s | modal s |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for (name, json) in cases {
        let started = std::time::Instant::now();
        let (spec, direct) = run(&json);
        let direct_s = started.elapsed().as_secs_f64();
        let mut modal: serde_json::Value = serde_json::from_str(&json).expect("json");
        modal["analysis"] = serde_json::json!({"solver": "modal"});
        let started = std::time::Instant::now();
        let (_, modal) = run(&modal.to_string());
        let modal_s = started.elapsed().as_secs_f64();
        let statics: Vec<f64> = spec
            .train()
            .contact_points()
            .iter()
            .map(|p| p.static_force)
            .collect();
        let a = agreement(&modal, &direct, &statics);
        let m = modal.results.modal.as_ref().expect("modal results");
        let b = agreement_in_band(&modal, &direct, &statics, m.acceleration_band_hz);
        println!(
            "| {name} | {} ({:.0}) | {:.3} % | {:.2} % | {:.2} % | {:.2} % | {:.2} % | {:.2} % | {direct_s:.1} | {modal_s:.1} |",
            m.modes,
            m.acceleration_band_hz,
            100.0 * a.displacement,
            100.0 * a.bridge_acceleration_peak,
            100.0 * b.bridge_acceleration_peak,
            100.0 * a.carbody_acceleration_peak,
            100.0 * a.contact_force,
            100.0 * b.contact_force,
        );
    }
}
