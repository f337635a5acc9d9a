//! Wall time of the paper's cases (its Table 4) in a release build.
//!
//!     cargo bench --bench paper_cases            # every case
//!     cargo bench --bench paper_cases -- beam    # cases whose name contains "beam"
//!     cargo bench --bench paper_cases -- ratios  # issue 9's rows, as ratios to B,
//!                                                 # and one run of a beam sweep
//!
//! Prints the median over repeated runs (a benchmark, not a test: nothing here
//! fails on a time) and the process's peak resident memory after each case.
//!
//! Then the design-check sweeps (issue 10): HSLM-A1..A10 at 145..420 km/h in
//! 5 km/h steps (560 runs, plus one static crawl per train) on the modal
//! solver, from submit to the `succeeded` event of the job's event stream,
//! over HTTP on a server with 2 workers and a fresh SQLite file, as a ratio
//! to the direct beam paper case `B` (measured between the sweeps, in the
//! same run); the median of several sweeps, each on a fresh server:
//!
//!     cargo bench --bench paper_cases -- sweep          # both sweeps
//!     cargo bench --bench paper_cases -- "sweep beam"

use std::time::Instant;

use tbis::app::Server;
use tbis::config::ServeConfig;
use tbis::solver::SolveError;
use tbis::solver::coupled::integrate_on;
use tbis::solver::deck::{BoundContact, BoundRow, DeckResponse};
use tbis::solver::prepared::Operators;
use tbis::solver::simulation::with_problem;
use tbis::solver::{BridgeCache, BridgeOrigin, Control, PreparedBridge, simulate, simulate_on};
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

// ---- design-check sweeps (issue 10) ----

/// A sweep case: its spec, the target as a multiple of `B`, and how many
/// times it is timed (each on a fresh server and database).
struct SweepCase {
    name: &'static str,
    spec: &'static str,
    target_b: f64,
    repeats: usize,
}

const HSLM_SWEEP: &str = r#""sweep": {"trains": [
    {"kind": "preset", "name": "HSLM-A1"}, {"kind": "preset", "name": "HSLM-A2"},
    {"kind": "preset", "name": "HSLM-A3"}, {"kind": "preset", "name": "HSLM-A4"},
    {"kind": "preset", "name": "HSLM-A5"}, {"kind": "preset", "name": "HSLM-A6"},
    {"kind": "preset", "name": "HSLM-A7"}, {"kind": "preset", "name": "HSLM-A8"},
    {"kind": "preset", "name": "HSLM-A9"}, {"kind": "preset", "name": "HSLM-A10"}],
    "speeds_kmh": {"from": 145, "to": 420, "step": 5}}"#;

fn sweep_cases() -> Vec<(SweepCase, String)> {
    [
        SweepCase {
            name: "sweep beam HSLM-A (560 runs)",
            spec: r#""bridge": {"model": "beam", "damping_model": "modal"}"#,
            target_b: 3.0,
            repeats: 7,
        },
        SweepCase {
            name: "sweep plate 27 x 65 HSLM-A (560 runs)",
            spec: r#""bridge": {"model": "plate", "damping_model": "modal"}"#,
            target_b: 50.0,
            repeats: 3,
        },
    ]
    .into_iter()
    .map(|c| {
        let json = format!(
            r#"{{{}, "irregularity": {{"kind": "none"}}, {HSLM_SWEEP},
                "analysis": {{"solver": "modal"}},
                "design": {{"line_speed_kmh": 350}}}}"#,
            c.spec
        );
        (c, json)
    })
    .collect()
}

/// Wall times of `runs` runs of the direct beam paper case, s.
fn paper_beam_times(runs: usize) -> Vec<f64> {
    let spec = Spec::parse(br#"{"bridge":{"model":"beam"}}"#).expect("valid");
    (0..runs)
        .map(|_| {
            let started = Instant::now();
            simulate(&spec, &mut |_| Control::Continue).expect("runs");
            started.elapsed().as_secs_f64()
        })
        .collect()
}

fn median_of(mut times: Vec<f64>) -> f64 {
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

/// Each repeat of a sweep follows three runs of `B`, so that `B` and the
/// sweep see the machine alike (shared machines drift by tens of per cent
/// within minutes); the ratio is median to median.
fn run_sweeps(filter: &[String]) {
    let selected: Vec<(SweepCase, String)> = sweep_cases()
        .into_iter()
        .filter(|(c, _)| filter.iter().any(|f| c.name.contains(f.as_str())))
        .collect();
    if selected.is_empty() {
        return;
    }
    paper_beam_times(3);
    println!();
    println!(
        "| sweep | runs | median wall (s) | min | max | B (s) | median / B | target | peak RSS (MiB) |"
    );
    println!("|---|---|---|---|---|---|---|---|---|");
    let runtime = tokio::runtime::Runtime::new().expect("a runtime");
    for (case, json) in selected {
        let mut runs = 0;
        let mut b = Vec::new();
        let walls: Vec<f64> = (0..case.repeats)
            .map(|_| {
                b.extend(paper_beam_times(3));
                let (n, wall) = runtime.block_on(sweep_over_http(&json));
                runs = n;
                wall
            })
            .collect();
        let (min, max) = walls.iter().fold((f64::INFINITY, 0.0f64), |(lo, hi), &w| {
            (lo.min(w), hi.max(w))
        });
        let (median, b) = (median_of(walls), median_of(b));
        println!(
            "| {} | {runs} | {median:.3} | {min:.3} | {max:.3} | {b:.3} | {:.1} | <= {} B | {} |",
            case.name,
            median / b,
            case.target_b,
            peak_rss_mib().map_or("-".into(), |m| format!("{m:.0}")),
        );
    }
}

/// Submits a sweep to a fresh server (2 workers, SQLite) and follows its
/// event stream until it has succeeded: its run count and the wall time, s.
async fn sweep_over_http(json: &str) -> (u64, f64) {
    let dir = tempfile::tempdir().expect("a temp dir");
    let url = format!("sqlite://{}", dir.path().join("bench.db").display());
    let mut config = ServeConfig::new("127.0.0.1:0".parse().expect("an address"), url);
    config.queue.poll_interval_ms = 100;
    let server = Server::start(&config).await.expect("the server starts");
    let base = format!("http://{}", server.local_addr());
    let client = reqwest::Client::new();
    let started = Instant::now();
    let job: serde_json::Value = client
        .post(format!("{base}/v1/jobs"))
        .header("content-type", "application/json")
        .body(json.to_owned())
        .send()
        .await
        .expect("submitted")
        .json()
        .await
        .expect("a job");
    let id = job["id"].as_str().expect("an id").to_owned();
    let runs = job["sweep"]["runs"].as_u64().expect("a sweep");
    // The stream's `status` event comes as the job ends (in this process),
    // without a client reading the job over and over on the same 2 cores.
    let mut events = client
        .get(format!("{base}/v1/jobs/{id}/events"))
        .send()
        .await
        .expect("the event stream");
    let mut text = String::new();
    while let Some(chunk) = events.chunk().await.expect("the stream reads") {
        text.push_str(std::str::from_utf8(&chunk).expect("UTF-8 events"));
        if let Some(at) = text.find("event: status")
            && text[at..].contains("\n\n")
        {
            assert!(
                text[at..].contains(r#""status":"succeeded""#),
                "the sweep ended {text}"
            );
            break;
        }
    }
    let wall = started.elapsed().as_secs_f64();
    server.shutdown().await.expect("a clean shutdown");
    (runs, wall)
}

// ---- end of the design-check sweeps ----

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
        for (_, json) in sweep_cases() {
            Spec::parse(json.as_bytes()).expect("benchmark sweeps are valid");
        }
        println!(
            "{} benchmark specs parse; run them with `cargo bench`",
            CASES.len()
        );
        return;
    }
    let filter: Vec<String> = args.into_iter().filter(|a| !a.starts_with('-')).collect();
    if filter.iter().any(|f| f == "ratios") {
        ratios();
        return;
    }
    // A sweep is run only when asked for by name (they take minutes), and then alone.
    let cases = if filter.iter().any(|f| f.contains("sweep")) {
        &[]
    } else {
        CASES
    };
    if !cases.is_empty() {
        println!("| case | steps | median wall (s) | min | max | paper (s) | peak RSS (MiB) |");
        println!("|---|---|---|---|---|---|---|");
    }
    for case in cases {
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
    run_sweeps(&filter);
}

/// Median wall time of `repeats` calls, s.
fn median(repeats: usize, mut f: impl FnMut()) -> f64 {
    let mut times: Vec<f64> = (0..repeats)
        .map(|_| {
            let started = Instant::now();
            f();
            started.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    times[times.len() / 2]
}

fn run(spec: &Spec) {
    simulate(spec, &mut |_| Control::Continue).expect("benchmark cases run");
}

/// Issue 9's rows, each as a ratio to `B`, the direct paper beam case, in
/// one process. Every run of a row sits between two runs of `B` and is
/// divided by their mean, and a row's ratio is the median of those: the
/// machine's speed drifts by tens of per cent within minutes, and a ratio to
/// the `B` of the same minute does not see that drift. The modal plate rows
/// run first so that the peak resident memory printed after them is theirs
/// (`B`'s runs before them hold far less).
fn ratios() {
    let parse = |s: &str| Spec::parse(s.as_bytes()).expect("benchmark specs are valid");
    let plate_modal = parse(r#"{"bridge":{"model":"plate"},"analysis":{"solver":"modal"}}"#);
    let plate_direct = parse(r#"{"bridge":{"model":"plate"}}"#);
    let beam_modal = parse(r#"{"bridge":{"model":"beam"},"analysis":{"solver":"modal"}}"#);

    let mut b_times = Vec::new();
    let built = paired(5, &mut b_times, || run(&plate_modal));
    let prepared = PreparedBridge::prepare(&plate_modal).expect("prepares");
    let mut reuse = || {
        simulate_on(&prepared, BridgeOrigin::Reused, &plate_modal, &mut |_| {
            Control::Continue
        })
        .expect("runs");
    };
    // The first run on a prepared deck still solves for its probes'
    // residual rows and builds the residual blocks of the pairs of pieces
    // its wheels meet, which the deck keeps for the runs after it (as a
    // cached deck keeps them for the next job): the row is those later runs.
    reuse();
    let reused = paired(5, &mut b_times, &mut reuse);
    let modal_rss = peak_rss_mib();
    let plate_shared = paired(5, &mut b_times, || shared_work(&prepared, &plate_modal));
    let beam = paired(11, &mut b_times, || run(&beam_modal));
    let beam_bridge = PreparedBridge::prepare(&beam_modal).expect("prepares");
    let beam_shared = paired(11, &mut b_times, || shared_work(&beam_bridge, &beam_modal));
    // One run of a design-check sweep on the paper's beam: HSLM-A1 at
    // 300 km/h, modal, on the prepared bridge (and tables) the sweep reuses;
    // each timed sample is `SWEEP_RUNS` runs.
    let sweep = parse(
        r#"{"bridge":{"model":"beam"},"analysis":{"solver":"modal"},
            "irregularity":{"kind":"none"},
            "sweep":{"trains":[{"kind":"preset","name":"HSLM-A1"}],"speeds_kmh":[300]}}"#,
    );
    let bridges = BridgeCache::new(1 << 30);
    let sweep_run = || {
        tbis::sweep::run(&sweep, 0, &bridges, &mut |_| Control::Continue).expect("runs");
    };
    sweep_run();
    const SWEEP_RUNS: usize = 20;
    let sweep_runs = paired(11, &mut b_times, || {
        (0..SWEEP_RUNS).for_each(|_| sweep_run())
    });
    let per_sweep_run = Row {
        wall: sweep_runs.wall / SWEEP_RUNS as f64,
        ratio: sweep_runs.ratio / SWEEP_RUNS as f64,
    };
    let mut integration = Vec::new();
    let direct = paired(3, &mut b_times, || {
        let out = simulate(&plate_direct, &mut |_| Control::Continue).expect("runs");
        integration.push(out.results.timing.integration_s);
    });
    let integration = median_of(integration);
    // The floor of a direct step: one triangular solve pair of the same factor.
    let bridge = PreparedBridge::prepare(&plate_direct).expect("prepares");
    let Operators::Direct(ops) = bridge.operators() else {
        unreachable!("a direct spec")
    };
    // A fresh right-hand side each time: solved again and again, it would
    // shrink into subnormal numbers, which are slow.
    let mut x = vec![1.0; bridge.span().dofs()];
    let solve = median(5, || {
        for _ in 0..20 {
            x.fill(1.0);
            ops.factor().solve_in_place(&mut x);
        }
    }) / 20.0;
    let grid = plate_direct.time_grid();
    let moving_steps =
        grid.steps - (plate_direct.analysis.lead_in / (grid.speed * grid.dt)).floor() as usize;

    let (b_min, b_max) = b_times
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), &t| {
            (lo.min(t), hi.max(t))
        });
    let runs = b_times.len();
    let b = median_of(b_times);
    println!(
        "B = direct beam paper case = {b:.3} s (median of {runs} runs, {b_min:.3} to {b_max:.3}); \
         a row's ratio is the median over its runs of (run / mean of the B runs either side)\n"
    );
    println!("| row | wall (s, median) | ratio to B | target |");
    println!("|---|---|---|---|");
    for (row, r, target) in [
        ("plate modal, deck built", built, "<= 5 B"),
        ("plate modal, deck reused", reused, "<= 1 B"),
        ("beam modal", beam, "<= 0.3 B"),
        ("plate direct", direct, "<= 120 B"),
        (
            "one sweep run: beam modal, HSLM-A1 at 300 km/h, bridge reused",
            per_sweep_run,
            "<= 0.005 B",
        ),
    ] {
        println!("| {row} | {:.4} | {:.3} B | {target} |", r.wall, r.ratio);
    }
    println!(
        "\nwhat every run of the same train does whatever its deck (the rail table and the \
         coupled loop over a rigid deck, recorded): beam {:.3} B, plate {:.3} B; a run's \
         ratio is at least this plus its deck's own work",
        beam_shared.ratio, plate_shared.ratio
    );
    // What a deck adds to a run, against what the direct beam deck adds to
    // `B`: the deck's share of a row, free of the work no deck can save.
    let direct_deck = 1.0 - beam_shared.ratio;
    println!(
        "a deck's own work (its row less its rigid-deck line) per unit of the direct beam \
         deck's ({direct_deck:.3} B): beam modal {:.2}, plate modal deck reused {:.2}",
        (beam.ratio - beam_shared.ratio) / direct_deck,
        (reused.ratio - plate_shared.ratio) / direct_deck
    );
    println!(
        "\nplate direct: integration {integration:.3} s (median) over {moving_steps} moving \
         steps; one solve pair {:.3} ms; integration / (steps x solve) = {:.2}",
        solve * 1e3,
        integration / (moving_steps as f64 * solve)
    );
    println!(
        "peak RSS after the modal plate rows: {} MiB (target <= 150)",
        modal_rss.map_or("-".into(), |m| format!("{m:.0}"))
    );
    vector_state_cost(&plate_direct);
}

/// A deck that does not move: the contact points ride the rails as on
/// firm ground, so a run over it costs what every coupled run of the same
/// spec costs whatever its deck (the train, the rail irregularity under the
/// wheels, the recording).
struct RigidDeck {
    dofs: usize,
}

impl DeckResponse for RigidDeck {
    fn start(&mut self, _: &[f64], _: &[f64], _: &[f64]) -> Result<(), SolveError> {
        Ok(())
    }
    fn bind_probes(&mut self, _: &[BoundRow<'_>]) -> Result<(), SolveError> {
        Ok(())
    }
    fn predict(&mut self, _: &[bool]) {}
    fn needs_rows(&self) -> bool {
        false
    }
    fn bind(&mut self, _: &[BoundContact<'_>], _: f64) -> Result<(), SolveError> {
        Ok(())
    }
    fn history(&self, _: usize) -> [f64; 3] {
        [0.0; 3]
    }
    fn flexibility(&self, _: usize, _: usize) -> f64 {
        0.0
    }
    fn apply(&mut self, _: &[f64]) {}
    fn is_finite(&self) -> bool {
        true
    }
    fn advance(&mut self, _: &[bool]) {}
    fn contact_kinematics(&self, _: usize) -> [f64; 3] {
        [0.0; 3]
    }
    fn probes(&self, w: &mut [f64], w_ddot: &mut [f64]) {
        w.fill(0.0);
        w_ddot.fill(0.0);
    }
    fn final_state(&self) -> (Vec<f64>, Vec<f64>) {
        (vec![0.0; self.dofs], vec![0.0; self.dofs])
    }
}

/// One run of `spec`'s train over a [`RigidDeck`] in place of `bridge`'s
/// deck, with the rail table and the recording as `simulate_on` makes them.
fn shared_work(bridge: &PreparedBridge, spec: &Spec) {
    with_problem(bridge, spec, |problem| {
        let mut deck = RigidDeck {
            dofs: problem.span.dofs() * problem.spans,
        };
        let response = integrate_on(problem, &mut deck, &mut |_| Control::Continue)?;
        std::hint::black_box(response.recorder.finish());
        Ok(())
    })
    .expect("runs");
}

/// A row's median wall time and its median ratio to `B`.
#[derive(Clone, Copy)]
struct Row {
    wall: f64,
    ratio: f64,
}

/// `repeats` runs of `f`, each between two runs of `B` (a row's first `B`
/// is the last of the row before it) and divided by their mean; every `B`
/// is added to `b_times`.
fn paired(repeats: usize, b_times: &mut Vec<f64>, mut f: impl FnMut()) -> Row {
    if b_times.is_empty() {
        b_times.extend(paper_beam_times(1));
    }
    let (mut walls, mut ratios) = (Vec::new(), Vec::new());
    for _ in 0..repeats {
        let before = *b_times.last().expect("a B run");
        let started = Instant::now();
        f();
        let wall = started.elapsed().as_secs_f64();
        let after = paper_beam_times(1)[0];
        b_times.push(after);
        walls.push(wall);
        ratios.push(wall / (0.5 * (before + after)));
    }
    Row {
        wall: median_of(walls),
        ratio: median_of(ratios),
    }
}

/// One RPIM deflection row of the paper plate after a 64 x 64 faer
/// product, without and with `vector_state::clear` (see its module).
fn vector_state_cost(plate: &Spec) {
    let span = tbis::solver::simulation::span_model(plate).expect("the paper plate");
    let y = plate.track.rail_y[0];
    let a = faer::Mat::<f64>::from_fn(64, 64, |i, j| (i + j) as f64);
    let mut row = Vec::new();
    let mut per_row = |clear: bool| {
        median(5, || {
            std::hint::black_box(&a * &a);
            if clear {
                tbis::solver::vector_state::clear();
            }
            for k in 0..2000 {
                let x = span.length() * (k as f64 + 0.5) / 2000.0;
                span.deflection_row(x, y, &mut row).expect("on the deck");
            }
        }) / 2000.0
    };
    let (dirty, clean) = (per_row(false), per_row(true));
    println!(
        "one plate deflection row after a faer product: {:.2} us, {:.2} us after \
         vector_state::clear ({:.1}x)",
        dirty * 1e6,
        clean * 1e6,
        dirty / clean
    );
}
