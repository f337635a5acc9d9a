//! `tbis run SPEC --out DIR` as a user runs it: the built binary on a coarse
//! beam and a coarse plate, with moving forces and with sprung cars. Every
//! run exits 0 and writes every CSV, an SVG for each series with data, and
//! one line on stderr for each plot it skips.

use std::path::Path;
use std::process::Command;

use serde_json::{Value, json};

const SERIES: [&str; 4] = [
    "bridge_displacement",
    "bridge_acceleration",
    "carbody_acceleration",
    "contact_force",
];

fn bridge(model: &str) -> Value {
    match model {
        "beam" => json!({"model": "beam", "beam": {"elements_per_span": 8}}),
        _ => json!({"model": "plate", "plate": {"nodes_x": 9, "nodes_y": 5}}),
    }
}

fn train(kind: &str) -> Value {
    match kind {
        "sprung" => json!({"cars": 2}),
        _ => json!({
            "kind": "moving_forces",
            "speed_kmh": 300,
            "axles": [{"offset": 0, "force": 170000}, {"offset": 3, "force": 170000}]
        }),
    }
}

/// Runs the binary on `spec` in a fresh directory: (exit code, stderr, out dir).
fn run(spec: &Value, dir: &Path) -> (Option<i32>, String) {
    let spec_path = dir.join("spec.json");
    std::fs::write(&spec_path, spec.to_string()).unwrap();
    let output = Command::new(env!("CARGO_BIN_EXE_tbis"))
        .arg("run")
        .arg(&spec_path)
        .arg("--out")
        .arg(dir.join("out"))
        .env_remove("RUST_LOG")
        .output()
        .expect("the tbis binary runs");
    let stdout = String::from_utf8(output.stdout).unwrap();
    let results: Value = serde_json::from_str(&stdout)
        .unwrap_or_else(|e| panic!("stdout is the results index ({e}): {stdout}"));
    assert!(results["summary"]["min_contact_force"].is_number());
    (
        output.status.code(),
        String::from_utf8(output.stderr).unwrap(),
    )
}

fn svg_is_well_formed(path: &Path) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("{path:?}: {e}"));
    assert!(doc.root_element().has_tag_name("svg"), "{path:?}");
}

#[test]
fn run_with_out_writes_every_file_for_every_bridge_and_train() {
    for model in ["beam", "plate"] {
        for kind in ["sprung", "moving_forces"] {
            let case = format!("{model} with {kind}");
            let dir = tempfile::tempdir().unwrap();
            let spec = json!({
                "name": case,
                "bridge": bridge(model),
                "irregularity": {"kind": "none"},
                "train": train(kind),
                "analysis": {"dx": 0.5, "lead_in": 5, "lead_out": 5}
            });
            let (code, stderr) = run(&spec, dir.path());
            assert_eq!(code, Some(0), "{case}: {stderr}");
            let out = dir.path().join("out");

            let results: Value =
                serde_json::from_slice(&std::fs::read(out.join("results.json")).unwrap()).unwrap();
            let steps = results["steps"].as_u64().unwrap() as usize;
            let every = results["every"].as_u64().unwrap() as usize;
            let rows = steps / every + 1;
            let envelopes: Value =
                serde_json::from_slice(&std::fs::read(out.join("envelopes.json")).unwrap())
                    .unwrap();
            assert!(
                envelopes["probes"]
                    .as_array()
                    .is_some_and(|p| !p.is_empty())
            );

            for name in SERIES {
                let csv = std::fs::read_to_string(out.join(format!("{name}.csv")))
                    .unwrap_or_else(|e| panic!("{case}: {name}.csv: {e}"));
                let lines: Vec<&str> = csv.lines().collect();
                assert_eq!(lines.len(), rows + 1, "{case}: {name}.csv");
                let columns = lines[0].split(',').count() - 1;
                let empty = name == "carbody_acceleration" && kind == "moving_forces";
                assert_eq!(
                    columns == 0,
                    empty,
                    "{case}: {name}.csv header {}",
                    lines[0]
                );
                let svg = out.join(format!("{name}.svg"));
                if empty {
                    assert!(!svg.exists(), "{case}: {name}.svg");
                } else {
                    svg_is_well_formed(&svg);
                }
            }
            svg_is_well_formed(&out.join("envelope.svg"));
            let map = out.join("acceleration_map.svg");
            if model == "plate" {
                svg_is_well_formed(&map);
            } else {
                assert!(!map.exists(), "{case}");
            }

            // One line per skipped plot, naming the file.
            let skipped: Vec<&str> = stderr
                .lines()
                .filter(|l| l.starts_with("skipped "))
                .collect();
            let mut expected = Vec::new();
            if kind == "moving_forces" {
                expected.push("skipped carbody_acceleration.svg");
            }
            if model == "beam" {
                expected.push("skipped acceleration_map.svg");
            }
            assert_eq!(skipped.len(), expected.len(), "{case}: {stderr}");
            for (line, start) in skipped.iter().zip(&expected) {
                assert!(line.starts_with(start), "{case}: {line}");
            }
        }
    }
}
