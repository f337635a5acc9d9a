//! Runs a sweep / design-check spec in this process, on every core, and
//! prints the report of `GET /v1/jobs/{id}/sweep` as JSON (rows, envelope,
//! resonances, governing, checks). No server, no store: for docs and checks.
//!
//!     cargo run --release --example design_check -- examples/specs/design_hslm_beam.json

use std::sync::Mutex;
use std::time::Instant;

use tbis::solver::Control;
use tbis::spec::Spec;
use tbis::sweep::{aggregate, run_row, static_peak};

fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: design_check SPEC.json");
    let bytes = std::fs::read(&path).expect("readable spec");
    let spec = Spec::parse(&bytes).unwrap_or_else(|e| panic!("{path}: {e:?}"));
    let runs = spec.sweep_runs();
    let started = Instant::now();
    let trains = spec.sweep.as_ref().map_or(0, |s| s.trains.len());
    let statics: Vec<f64> = (0..trains)
        .map(|t| {
            let run = runs.iter().find(|r| r.train == t).expect("a run per train");
            static_peak(&spec, run, &mut |_| Control::Continue).expect("static run")
        })
        .collect();
    let rows = Mutex::new(Vec::new());
    let n0 = Mutex::new(0.0);
    let next = std::sync::atomic::AtomicUsize::new(0);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    let Some(run) = runs.get(i) else { break };
                    let (row, out) = run_row(&spec, run, Some(statics[run.train]), &mut |_| {
                        Control::Continue
                    })
                    .expect("sweep run");
                    *n0.lock().unwrap() = out.results.frequencies_hz[0];
                    rows.lock().unwrap().push(row);
                }
            });
        }
    });
    let n0 = *n0.lock().unwrap();
    let report = aggregate(&spec, rows.into_inner().unwrap(), n0);
    eprintln!(
        "{} runs in {:.1} s on {threads} threads; n0 = {n0:.3} Hz",
        runs.len(),
        started.elapsed().as_secs_f64()
    );
    println!(
        "{}",
        serde_json::to_string_pretty(&report).expect("serialisable")
    );
}
