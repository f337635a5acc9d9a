//! Runs a sweep / design-check spec in this process, on every core, and
//! prints its report as `GET /v1/jobs/{id}/sweep` gives it (rows, envelope,
//! resonances, governing, checks). No server, no store: for docs and checks.
//!
//!     cargo run --release --example design_check -- examples/specs/design_hslm_beam.json

use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::time::Instant;

use tbis::solver::{BridgeCache, Control};
use tbis::spec::Spec;
use tbis::sweep;

fn main() {
    let path = std::env::args()
        .nth(1)
        .expect("usage: design_check SPEC.json");
    let bytes = std::fs::read(&path).expect("readable spec");
    let spec = Spec::parse(&bytes).unwrap_or_else(|e| panic!("{path}: {e:?}"));
    let runs = sweep::run_count(&spec);
    let bridges = BridgeCache::new(512 << 20);
    let started = Instant::now();
    let outcomes = Mutex::new(Vec::new());
    let next = AtomicUsize::new(0);
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    std::thread::scope(|s| {
        for _ in 0..threads {
            s.spawn(|| {
                loop {
                    let index = next.fetch_add(1, Ordering::Relaxed);
                    if index >= runs {
                        break;
                    }
                    let outcome = sweep::run(&spec, index, &bridges, &mut |_| Control::Continue)
                        .expect("sweep run");
                    outcomes.lock().expect("no panics").push(outcome);
                }
            });
        }
    });
    let report = sweep::report(&spec, outcomes.into_inner().expect("no panics"));
    eprintln!(
        "{runs} runs (static crawls included) in {:.1} s on {threads} threads",
        started.elapsed().as_secs_f64()
    );
    println!(
        "{}",
        serde_json::to_string_pretty(&report).expect("serialisable")
    );
}
