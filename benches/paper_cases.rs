//! Wall time of the paper's cases (its Table 4) in a release build.
//!
//!     cargo bench --bench paper_cases            # every case
//!     cargo bench --bench paper_cases -- beam    # cases whose name contains "beam"
//!
//! Prints the median over repeated runs (a benchmark, not a test: nothing here
//! fails on a time) and the process's peak resident memory after each case.

use std::time::Instant;

use tbis::solver::{Control, simulate};
use tbis::spec::Spec;

struct Case {
    name: &'static str,
    spec: &'static str,
    repeats: usize,
    /// The paper's Table 4 time for the same discretisation, s.
    paper_s: Option<f64>,
}

const CASES: &[Case] = &[
    Case {
        name: "beam 25 elements",
        spec: r#"{"bridge":{"model":"beam","beam":{"elements_per_span":25}}}"#,
        repeats: 11,
        paper_s: Some(1.101),
    },
    Case {
        name: "beam 50 elements",
        spec: r#"{"bridge":{"model":"beam","beam":{"elements_per_span":50}}}"#,
        repeats: 11,
        paper_s: None,
    },
    Case {
        name: "beam 64 elements (paper case)",
        spec: r#"{"bridge":{"model":"beam"}}"#,
        repeats: 11,
        paper_s: None,
    },
    Case {
        name: "beam 100 elements",
        spec: r#"{"bridge":{"model":"beam","beam":{"elements_per_span":100}}}"#,
        repeats: 11,
        paper_s: Some(5.285),
    },
    Case {
        name: "plate 8 x 17",
        spec: r#"{"bridge":{"model":"plate","plate":{"nodes_y":8,"nodes_x":17}}}"#,
        repeats: 5,
        paper_s: Some(116.750),
    },
    Case {
        name: "plate 14 x 33",
        spec: r#"{"bridge":{"model":"plate","plate":{"nodes_y":14,"nodes_x":33}}}"#,
        repeats: 3,
        paper_s: Some(563.506),
    },
    Case {
        name: "plate 27 x 65 (paper case)",
        spec: r#"{"bridge":{"model":"plate"}}"#,
        repeats: 3,
        paper_s: Some(3216.619),
    },
];

fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    // `cargo bench` passes `--bench`; `cargo test --all-targets` does not, and
    // then only the specs are checked, so the test command never runs the cases.
    if !args.iter().any(|a| a == "--bench") {
        for case in CASES {
            Spec::parse(case.spec.as_bytes()).expect("benchmark specs are valid");
        }
        println!(
            "{} benchmark specs parse; run them with `cargo bench`",
            CASES.len()
        );
        return;
    }
    let filter: Vec<String> = args.into_iter().filter(|a| !a.starts_with('-')).collect();
    println!("| case | steps | median wall (s) | min | max | paper (s) | peak RSS (MiB) |");
    println!("|---|---|---|---|---|---|---|");
    for case in CASES {
        if !filter.is_empty() && !filter.iter().any(|f| case.name.contains(f.as_str())) {
            continue;
        }
        let spec = Spec::parse(case.spec.as_bytes()).expect("benchmark specs are valid");
        let mut times = Vec::with_capacity(case.repeats);
        let mut steps = 0;
        for _ in 0..case.repeats {
            let started = Instant::now();
            let out = simulate(&spec, &mut |_| Control::Continue).expect("benchmark cases run");
            times.push(started.elapsed().as_secs_f64());
            steps = out.results.steps;
        }
        times.sort_by(f64::total_cmp);
        let median = times[times.len() / 2];
        println!(
            "| {} | {} | {:.3} | {:.3} | {:.3} | {} | {} |",
            case.name,
            steps,
            median,
            times[0],
            times[times.len() - 1],
            case.paper_s.map_or("-".into(), |s| format!("{s:.1}")),
            peak_rss_mib().map_or("-".into(), |m| format!("{m:.0}")),
        );
    }
}
