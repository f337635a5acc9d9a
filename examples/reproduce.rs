//! Reproduces the numerical examples of the paper's Section 6 (Figs. 9–18,
//! Tables 3 and 4) and writes `docs/paper-reproduction.md` with the figures
//! under `docs/figures/`.
//!
//!     cargo run --release --example reproduce              # full, ~15 min on 2 cores
//!     cargo run --release --example reproduce -- --quick   # reduced resolution, a few minutes
//!     cargo run --release --example reproduce -- --out DIR # write elsewhere
//!
//! The studies' job specs are the JSON files in `examples/specs/` (each can
//! also be run alone with `tbis run`); Table 3's 36 cases are generated
//! here. Runs go one at a time (the timings of Table 4 are wall times of
//! single runs). A study that fails is reported in the document, it does
//! not stop the program. `--quick` uses 14 × 33 nodes for every plate study,
//! a third of Table 3 and skips the 27 × 65 timing; it writes to
//! `target/reproduce-quick/` unless `--out` says otherwise, so that it never
//! overwrites the committed full reproduction.

use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::rc::Rc;
use std::time::Instant;

use anyhow::{Context, Result, anyhow, bail};
use serde_json::{Value, json};
use tbis::plots::{
    EnvelopeRequest, LinePlot, MapRequest, Size, Trace, Window, acceleration_map, axis_title,
    envelope, line_plot,
};
use tbis::solver::output::{Column, Series, SimulationOutput};
use tbis::solver::{Control, simulate};
use tbis::spec::{Spec, TrainSpec};

/// The study specs, embedded so that the program runs from any directory.
const SPECS: &[(&str, &str)] = &[
    ("plate_wt4.json", include_str!("specs/plate_wt4.json")),
    ("plate_wt5.json", include_str!("specs/plate_wt5.json")),
    ("plate_wt6.json", include_str!("specs/plate_wt6.json")),
    ("plate_wt7.json", include_str!("specs/plate_wt7.json")),
    ("beam_wt4.json", include_str!("specs/beam_wt4.json")),
    ("beam_wt5.json", include_str!("specs/beam_wt5.json")),
    ("beam_wt6.json", include_str!("specs/beam_wt6.json")),
    ("beam_wt7.json", include_str!("specs/beam_wt7.json")),
    ("plate_v250.json", include_str!("specs/plate_v250.json")),
    ("plate_v350.json", include_str!("specs/plate_v350.json")),
    ("plate_cars6.json", include_str!("specs/plate_cars6.json")),
    ("plate_cars8.json", include_str!("specs/plate_cars8.json")),
    ("plate_cars10.json", include_str!("specs/plate_cars10.json")),
    ("plate_spans2.json", include_str!("specs/plate_spans2.json")),
    ("plate_spans3.json", include_str!("specs/plate_spans3.json")),
    ("plate_spans4.json", include_str!("specs/plate_spans4.json")),
    ("beam_e25.json", include_str!("specs/beam_e25.json")),
    ("beam_e50.json", include_str!("specs/beam_e50.json")),
    ("beam_e100.json", include_str!("specs/beam_e100.json")),
    ("plate_8x17.json", include_str!("specs/plate_8x17.json")),
    ("plate_14x33.json", include_str!("specs/plate_14x33.json")),
];

/// Table 3's node densities, `(nodes_y, nodes_x)`, in the paper's column order.
const DENSITIES: [(usize, usize); 6] = [(27, 65), (14, 65), (27, 33), (14, 33), (14, 17), (8, 17)];
/// Table 3's support factors `chi`, its rows.
const CHI: [f64; 6] = [2.0, 2.2, 2.4, 2.6, 2.8, 3.0];
/// The paper's Table 3: displacement at (y, x) = (0, 16) m when the first
/// motor car reaches mid-span, ×10⁻⁴ m; rows `CHI`, columns `DENSITIES`.
const PAPER_TABLE3: [[f64; 6]; 6] = [
    [-1.130, -1.131, -1.130, -1.130, -1.128, -1.125],
    [-1.130, -1.130, -1.127, -1.128, -1.117, -1.116],
    [-1.131, -1.131, -1.128, -1.128, -1.115, -1.114],
    [-1.131, -1.132, -1.129, -1.129, -1.118, -1.116],
    [-1.130, -1.132, -1.129, -1.130, -1.126, -1.123],
    [-1.130, -1.131, -1.130, -1.130, -1.129, -1.127],
];

/// Table 4's cases: label, spec file, the paper's CPU time (s). The paper's
/// table as extracted lists beam node counts 26, 51 and 101 against two
/// times; 25 and 100 elements are the rows with times.
const TABLE4: [(&str, &str, Option<f64>); 6] = [
    ("Beam, 25 elements (26 nodes)", "beam_e25.json", Some(1.101)),
    ("Beam, 50 elements (51 nodes)", "beam_e50.json", None),
    (
        "Beam, 100 elements (101 nodes)",
        "beam_e100.json",
        Some(5.285),
    ),
    ("Plate, 8 × 17 nodes", "plate_8x17.json", Some(116.750)),
    ("Plate, 14 × 33 nodes", "plate_14x33.json", Some(563.506)),
    ("Plate, 27 × 65 nodes", "plate_wt5.json", Some(3216.619)),
];

/// One finished simulation.
struct Run {
    spec: Spec,
    output: SimulationOutput,
    /// Measured wall time of `simulate`, s.
    wall_s: f64,
}

type Outcome = Rc<Result<Run, String>>;

/// Runs with their labels in a comparison.
type Labelled<'a> = [(&'a str, Outcome)];

/// One line of the document's run log.
struct Record {
    label: String,
    source: String,
    result: String,
}

/// Runs studies one at a time, each distinct spec once.
struct Runner {
    quick: bool,
    /// Keyed by the spec document without its name: Fig. 9's plate, the
    /// 300 km/h case and Table 4's 27 × 65 case are one run.
    cache: HashMap<String, Outcome>,
    records: Vec<Record>,
    started: Instant,
}

impl Runner {
    /// The spec file `file` as a JSON document, adjusted for `--quick`.
    fn document(&self, file: &str) -> Result<Value> {
        let text = SPECS
            .iter()
            .find(|(name, _)| *name == file)
            .map(|(_, text)| *text)
            .ok_or_else(|| anyhow!("no spec file {file}"))?;
        let mut doc: Value = serde_json::from_str(text).with_context(|| file.to_string())?;
        if self.quick {
            let bridge = &mut doc["bridge"];
            if bridge["model"] == "plate" && bridge.get("plate").is_none() {
                bridge["plate"] = json!({"nodes_y": 14, "nodes_x": 33});
                let name = doc["name"].as_str().unwrap_or("plate").to_string();
                doc["name"] = json!(format!("{name} (14 x 33)"));
            }
        }
        Ok(doc)
    }

    /// Runs the spec file `file`.
    fn file(&mut self, file: &str) -> Outcome {
        match self.document(file) {
            Ok(doc) => self.run(file, doc),
            Err(e) => Rc::new(Err(format!("{e:#}"))),
        }
    }

    /// Runs one job document (or returns the earlier run of the same spec).
    fn run(&mut self, source: &str, doc: Value) -> Outcome {
        let label = doc["name"].as_str().unwrap_or(source).to_string();
        let mut key = doc.clone();
        if let Some(map) = key.as_object_mut() {
            map.remove("name");
        }
        let key = key.to_string();
        if let Some(outcome) = self.cache.get(&key) {
            return outcome.clone();
        }
        eprint!(
            "[{:>6.1} s] {label} ({source}) ... ",
            self.started.elapsed().as_secs_f64()
        );
        let outcome = Rc::new(simulate_document(&doc));
        let result = match outcome.as_ref() {
            Ok(run) => format!("{} steps, {:.1} s", run.output.results.steps, run.wall_s),
            Err(e) => format!("failed: {e}"),
        };
        eprintln!("{result}");
        self.records.push(Record {
            label,
            source: source.to_string(),
            result,
        });
        self.cache.insert(key, outcome.clone());
        outcome
    }
}

/// Parses and runs one job document; a panic of the solver is a failure too.
fn simulate_document(doc: &Value) -> Result<Run, String> {
    let bytes = doc.to_string().into_bytes();
    let spec = Spec::parse(&bytes).map_err(|e| match e {
        tbis::spec::SpecError::Invalid(problems) => problems
            .iter()
            .map(|p| format!("{}: {}", p.pointer, p.detail))
            .collect::<Vec<_>>()
            .join("; "),
        other => other.to_string(),
    })?;
    let started = Instant::now();
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        simulate(&spec, &mut |_| Control::Continue)
    }));
    let wall_s = started.elapsed().as_secs_f64();
    match result {
        Ok(Ok(output)) => Ok(Run {
            spec,
            output,
            wall_s,
        }),
        Ok(Err(e)) => Err(e.to_string()),
        Err(panic) => Err(format!("the solver panicked: {}", panic_message(&panic))),
    }
}

fn panic_message(panic: &Box<dyn std::any::Any + Send>) -> String {
    panic
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| panic.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "(no message)".into())
}

/// The markdown document being written, and where its figures go.
struct Report {
    md: String,
    figures: PathBuf,
}

impl Report {
    fn line(&mut self, text: impl AsRef<str>) {
        self.md.push_str(text.as_ref());
        self.md.push('\n');
    }

    /// Writes a figure and links it, or says why there is none.
    fn figure(&mut self, file: &str, caption: &str, svg: Result<String>) {
        let written = svg.and_then(|svg| {
            std::fs::write(self.figures.join(file), svg).with_context(|| format!("writing {file}"))
        });
        match written {
            Ok(()) => self.line(format!("![{caption}](figures/{file})\n")),
            Err(e) => self.line(format!("_{caption}: not drawn ({e:#})._\n")),
        }
    }

    fn agreement(&mut self, text: &str) {
        self.line(format!("> **Agreement with the paper:** {text}\n"));
    }
}

/// The successful run of an outcome, or the reason there is none.
fn ok(outcome: &Outcome) -> Result<&Run> {
    outcome.as_ref().as_ref().map_err(|e| anyhow!("{e}"))
}

fn series<'a>(run: &'a Run, name: &str) -> Result<&'a Series> {
    run.output
        .series
        .iter()
        .find(|s| s.name == name)
        .ok_or_else(|| anyhow!("the run has no series {name}"))
}

/// The probe column of `span` nearest to mid-span and to `y`.
fn probe_column<'a>(run: &'a Run, series: &'a Series, span: usize, y: f64) -> Result<&'a Column> {
    let mid = run.spec.bridge.span_length / 2.0;
    series
        .columns
        .iter()
        .filter_map(|c| c.probe.filter(|p| p.span == span).map(|p| (c, p)))
        .min_by(|(_, a), (_, b)| {
            let da = ((a.x - mid).abs(), (a.y - y).abs());
            let db = ((b.x - mid).abs(), (b.y - y).abs());
            da.partial_cmp(&db).unwrap_or(std::cmp::Ordering::Equal)
        })
        .map(|(c, _)| c)
        .ok_or_else(|| anyhow!("no probe on span {span} in {}", series.name))
}

/// The mid-span probes of span 0 at whole metres across the width (every
/// other node line of the paper's 27-node grid: enough to read the spread,
/// half the ink).
fn width_columns<'a>(run: &'a Run, series: &'a Series) -> Vec<&'a Column> {
    let mid = run.spec.bridge.span_length / 2.0;
    series
        .columns
        .iter()
        .filter(|c| {
            c.probe.is_some_and(|p| {
                p.span == 0 && (p.x - mid).abs() < 1e-9 && (p.y - p.y.round()).abs() < 1e-9
            })
        })
        .collect()
}

fn trace<'a>(
    label: impl Into<String>,
    t: &'a [f64],
    column: &'a Column,
    dashed: bool,
) -> Trace<'a> {
    Trace {
        label: label.into(),
        t,
        values: &column.values,
        dashed,
    }
}

fn plot(title: &str, series_name: &str, unit: &str, traces: Vec<Trace<'_>>) -> Result<String> {
    Ok(line_plot(&LinePlot {
        title: title.to_string(),
        y_title: axis_title(series_name, unit),
        traces,
        window: Window::ALL,
        size: Size::default(),
    })?)
}

/// `value` in units of 10⁻⁴ m with three decimals, as the paper's Table 3.
fn e4(value: f64) -> String {
    format!("{:.3}", value * 1e4)
}

fn main() {
    let mut quick = false;
    let mut out: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(arg) = args.next() {
        match arg.as_str() {
            "--quick" => quick = true,
            "--out" => out = args.next().map(PathBuf::from),
            other => {
                eprintln!("unknown argument {other}; usage: reproduce [--quick] [--out DIR]");
                std::process::exit(2);
            }
        }
    }
    let out = out.unwrap_or_else(|| {
        PathBuf::from(if quick {
            "target/reproduce-quick"
        } else {
            "docs"
        })
    });
    if let Err(e) = reproduce(quick, &out) {
        eprintln!("error: {e:#}");
        std::process::exit(1);
    }
}

fn reproduce(quick: bool, out: &Path) -> Result<()> {
    let figures = out.join("figures");
    std::fs::create_dir_all(&figures).with_context(|| format!("creating {}", figures.display()))?;
    // The solver's own panics are caught and reported; keep their messages
    // to one line in the progress log.
    std::panic::set_hook(Box::new(|info| eprint!("(panic: {info}) ")));

    let load_at_start = load_average();
    let mut runner = Runner {
        quick,
        cache: HashMap::new(),
        records: Vec::new(),
        started: Instant::now(),
    };
    let mut report = Report {
        md: String::new(),
        figures,
    };
    let mut body = Report {
        md: String::new(),
        figures: report.figures.clone(),
    };

    width_thickness_studies(&mut runner, &mut body);
    parameter_studies(&mut runner, &mut body);
    table3(&mut runner, &mut body);
    table4(&mut runner, &mut body);

    let total = runner.started.elapsed().as_secs_f64();
    let load = (load_at_start, load_average());
    header(&mut report, quick, total, runner.records.len(), load);
    report.md.push_str(&body.md);
    run_log(&mut report, &runner.records);
    let path = out.join("paper-reproduction.md");
    std::fs::write(&path, &report.md).with_context(|| format!("writing {}", path.display()))?;
    eprintln!("wrote {} in {total:.0} s", path.display());
    Ok(())
}

/// The one-minute load average (Linux), to read the timings against: the
/// machine may be shared with other work.
fn load_average() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/loadavg").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

fn header(
    report: &mut Report,
    quick: bool,
    total_s: f64,
    runs: usize,
    load: (Option<f64>, Option<f64>),
) {
    report.line("# Reproduction of the paper's numerical examples (Section 6)\n");
    report.line(
        "Generated by `cargo run --release --example reproduce`; do not edit by hand \
         (the prose is in `examples/reproduce.rs`, module `prose`).\n",
    );
    if quick {
        report.line(
            "**Quick run (`--quick`)**: every plate study at 14 × 33 nodes instead of 27 × 65, \
             Table 3 reduced, the 27 × 65 timing skipped. Not the reproduction of record.\n",
        );
    }
    let date = chrono::Utc::now().format("%Y-%m-%d %H:%M UTC");
    report.line(format!(
        "Run on {date}: {runs} distinct simulations, one at a time, in **{total_s:.0} s** of wall time \
         ({:.1} min).\n",
        total_s / 60.0
    ));
    let cores = std::thread::available_parallelism().map_or(0, |n| n.get());
    let show = |l: Option<f64>| l.map_or("unknown".into(), |l| format!("{l:.1}"));
    report.line(format!(
        "Machine: {cores} cores; one-minute load average {} at the start and {} at the end \
         (a load above 1 means the runs shared the processor with other work, which inflates \
         the wall times below).\n",
        show(load.0),
        show(load.1)
    ));
    report.line(
        "The job specs are `examples/specs/*.json` (only what differs from the paper's defaults \
         is written; `tbis run examples/specs/plate_wt5.json` runs one). Probes: the plate's \
         default probes are its mid-span line across the width; where one curve per run is \
         drawn it is the mid-span probe at y = 0 m, the loaded edge (the train runs on \
         0–6.5 m, rails at y = 2.5 and 4.0 m), the point of the paper's Table 3.\n",
    );
    report.line("## Summary of agreement\n");
    report.agreement(prose::SUMMARY);
}

/// Figs. 9–12: plate against beam at W_t = 4, 5, 6, 7.
fn width_thickness_studies(runner: &mut Runner, r: &mut Report) {
    let wts = [4, 5, 6, 7];
    let plates: Vec<Outcome> = wts
        .iter()
        .map(|wt| runner.file(&format!("plate_wt{wt}.json")))
        .collect();
    let beams: Vec<Outcome> = wts
        .iter()
        .map(|wt| runner.file(&format!("beam_wt{wt}.json")))
        .collect();

    r.line("## Fig. 9: mid-span displacement, plate and beam, W_t = 5\n");
    r.line(
        "The paper: the plate's mid-span displacement grows in magnitude towards the loaded \
         side of the deck; plate and beam follow the same trend (bending down while the train \
         is on the span, free vibration decaying after it leaves) but differ clearly in value.\n",
    );
    let fig9 = displacement_across_width(&plates[1], &beams[1], 5);
    r.figure(
        "fig09_displacement_wt5.svg",
        "Fig. 9: mid-span vertical displacement, plate (y = 0..13 m) and beam, W_t = 5",
        fig9,
    );
    peaks_table(r, &[("plate", &plates[1]), ("beam", &beams[1])]);
    r.agreement(prose::FIG9);

    r.line("## Fig. 10: mid-span displacement for W_t = 4, 5, 6, 7\n");
    r.line(
        "The paper: the displacement grows with W_t, more for the beam than for the plate; \
         the beam's free vibration is much larger; the plate shows the spread across the width \
         (its minimum and maximum over the section enclose the other lines).\n",
    );
    for (k, wt) in wts.iter().enumerate() {
        let svg = displacement_across_width(&plates[k], &beams[k], *wt);
        r.figure(
            &format!("fig10_displacement_wt{wt}.svg"),
            &format!("Fig. 10, W_t = {wt}: mid-span vertical displacement, plate and beam"),
            svg,
        );
        let env = ok(&plates[k]).and_then(|run| {
            let name = format!("plate W_t = {wt}");
            envelope(&run.output.envelopes, &EnvelopeRequest::new(&name))
                .map_err(anyhow::Error::from)
        });
        r.figure(
            &format!("fig10_envelope_wt{wt}.svg"),
            &format!(
                "Fig. 10, W_t = {wt}: envelopes of the plate's mid-span response across the width"
            ),
            env,
        );
    }
    let labelled: Vec<(String, &Outcome)> = wts
        .iter()
        .zip(&plates)
        .map(|(wt, o)| (format!("plate W_t = {wt}"), o))
        .chain(
            wts.iter()
                .zip(&beams)
                .map(|(wt, o)| (format!("beam W_t = {wt}"), o)),
        )
        .collect();
    let refs: Vec<(&str, &Outcome)> = labelled.iter().map(|(l, o)| (l.as_str(), *o)).collect();
    peaks_table(r, &refs);
    r.agreement(prose::FIG10);

    r.line("## Fig. 11: mid-span acceleration across the width\n");
    r.line(
        "The paper: the plate shows a clear difference between the loaded and the unloaded \
         side, with the largest accelerations under the wheels (peaks of about 0.5 m/s²); the \
         acceleration grows with W_t for both models, and the beam's peak is smaller than the \
         plate's.\n",
    );
    for (k, wt) in wts.iter().enumerate() {
        let map = ok(&plates[k]).and_then(|run| {
            let name = format!("plate W_t = {wt}");
            let s = series(run, "bridge_acceleration")?;
            acceleration_map(s, &MapRequest::new(&name)).map_err(anyhow::Error::from)
        });
        r.figure(
            &format!("fig11_acceleration_map_wt{wt}.svg"),
            &format!("Fig. 11, W_t = {wt}: plate mid-span acceleration, width × time"),
            map,
        );
    }
    let beam_acc = (|| {
        let runs: Vec<&Run> = beams.iter().map(ok).collect::<Result<_>>()?;
        let mut traces = Vec::new();
        for (run, wt) in runs.iter().zip(wts) {
            let s = series(run, "bridge_acceleration")?;
            traces.push(trace(
                format!("beam W_t = {wt}"),
                &s.t,
                probe_column(run, s, 0, 0.0)?,
                false,
            ));
        }
        plot(
            "Fig. 11: beam mid-span vertical acceleration",
            "bridge_acceleration",
            "m/s^2",
            traces,
        )
    })();
    r.figure(
        "fig11_beam_acceleration.svg",
        "Fig. 11 (right): beam mid-span vertical acceleration for W_t = 4..7",
        beam_acc,
    );
    r.agreement(prose::FIG11);

    r.line("## Fig. 12: carbody acceleration of the first motor car\n");
    r.line(
        "The paper: nearly the same for both models, with slight differences while the train \
         is on the bridge as W_t changes: the carbody responds mostly to the rail irregularity, \
         which is the same in both models.\n",
    );
    for (k, wt) in wts.iter().enumerate() {
        let svg = (|| {
            let (plate, beam) = (ok(&plates[k])?, ok(&beams[k])?);
            let (ps, bs) = (
                series(plate, "carbody_acceleration")?,
                series(beam, "carbody_acceleration")?,
            );
            let first =
                |s: &'_ Series| s.columns.first().cloned().ok_or_else(|| anyhow!("no cars"));
            let (pc, bc) = (first(ps)?, first(bs)?);
            let traces = vec![
                Trace {
                    label: "plate".into(),
                    t: &ps.t,
                    values: &pc.values,
                    dashed: false,
                },
                Trace {
                    label: "beam".into(),
                    t: &bs.t,
                    values: &bc.values,
                    dashed: true,
                },
            ];
            plot(
                &format!("Fig. 12, W_t = {wt}: carbody vertical acceleration, first car"),
                "carbody_acceleration",
                "m/s^2",
                traces,
            )
        })();
        r.figure(
            &format!("fig12_carbody_wt{wt}.svg"),
            &format!("Fig. 12, W_t = {wt}: carbody acceleration of the first motor car"),
            svg,
        );
    }
    r.agreement(prose::FIG12);
}

/// Plate mid-span probes at whole metres across the width, the beam dashed.
fn displacement_across_width(plate: &Outcome, beam: &Outcome, wt: u32) -> Result<String> {
    let (plate, beam) = (ok(plate)?, ok(beam)?);
    let ps = series(plate, "bridge_displacement")?;
    let bs = series(beam, "bridge_displacement")?;
    let mut traces = vec![trace("beam", &bs.t, probe_column(beam, bs, 0, 0.0)?, true)];
    for column in width_columns(plate, ps) {
        let y = column.probe.map_or(0.0, |p| p.y);
        traces.push(trace(format!("plate y = {y} m"), &ps.t, column, false));
    }
    plot(
        &format!("Mid-span vertical displacement, W_t = {wt}"),
        "bridge_displacement",
        &ps.unit,
        traces,
    )
}

/// Peak values of some runs: the summary's extremes.
fn peaks_table(r: &mut Report, runs: &[(&str, &Outcome)]) {
    r.line("| run | min displacement (m) | max abs. bridge acceleration (m/s²) | max abs. carbody acceleration (m/s²) |");
    r.line("|---|---|---|---|");
    for (label, outcome) in runs {
        match ok(outcome) {
            Ok(run) => {
                let s = &run.output.results.summary;
                r.line(format!(
                    "| {label} | {:.4e} | {:.3} | {} |",
                    s.min_bridge_displacement,
                    s.max_abs_bridge_acceleration,
                    s.max_abs_carbody_acceleration
                        .map_or("–".into(), |a| format!("{a:.3}"))
                ));
            }
            Err(e) => r.line(format!("| {label} | failed: {e} | | |")),
        }
    }
    r.line("");
}

/// Figs. 13–18: speed, number of cars, number of spans (plate, W_t = 5).
fn parameter_studies(runner: &mut Runner, r: &mut Report) {
    let speeds = [
        ("250 km/h", runner.file("plate_v250.json")),
        ("300 km/h", runner.file("plate_wt5.json")),
        ("350 km/h", runner.file("plate_v350.json")),
    ];
    let cars = [
        ("6 cars", runner.file("plate_cars6.json")),
        ("8 cars", runner.file("plate_cars8.json")),
        ("10 cars", runner.file("plate_cars10.json")),
    ];
    let spans = [
        ("2 spans", runner.file("plate_spans2.json")),
        ("3 spans", runner.file("plate_spans3.json")),
        ("4 spans", runner.file("plate_spans4.json")),
    ];
    let studies: [(&str, &str, &Labelled, &str, &str); 3] = [
        (
            "Figs. 13 and 14: train speed",
            "The paper: the fluctuation of the bridge response grows gradually with speed.",
            &speeds,
            "train speed",
            prose::SPEED,
        ),
        (
            "Figs. 15 and 16: number of cars",
            "The paper: the number of response peaks grows with the number of cars.",
            &cars,
            "number of cars",
            prose::CARS,
        ),
        (
            "Figs. 17 and 18: number of spans (14 × 33 nodes per span)",
            "The paper: the mid-span response of the last span rises slightly with the number \
             of spans, since the train has been excited by more bridge before it reaches it.",
            &spans,
            "number of spans",
            prose::SPANS,
        ),
    ];
    let figure_numbers = [(13, 14), (15, 16), (17, 18)];
    for ((heading, paper, runs, tag, agreement), (fd, fa)) in
        studies.into_iter().zip(figure_numbers)
    {
        r.line(format!("## {heading}\n"));
        r.line(format!("{paper}\n"));
        for (fig, name, unit, what) in [
            (fd, "bridge_displacement", "m", "displacement"),
            (fa, "bridge_acceleration", "m/s^2", "acceleration"),
        ] {
            let svg = (|| {
                let mut traces = Vec::new();
                for (label, outcome) in runs {
                    let run = ok(outcome)?;
                    let s = series(run, name)?;
                    // The last span (Figs. 17-18); span 0 of a one-span bridge.
                    let span = run.spec.bridge.spans.saturating_sub(1);
                    traces.push(trace(*label, &s.t, probe_column(run, s, span, 0.0)?, false));
                }
                plot(
                    &format!("Fig. {fig}: mid-span vertical {what} (y = 0) by {tag}"),
                    name,
                    unit,
                    traces,
                )
            })();
            r.figure(
                &format!(
                    "fig{fig}_{what}_{}.svg",
                    tag.rsplit(' ').next().unwrap_or(tag)
                ),
                &format!(
                    "Fig. {fig}: mid-span vertical {what} of the last span at y = 0, by {tag}"
                ),
                svg,
            );
        }
        let refs: Vec<(&str, &Outcome)> = runs.iter().map(|(l, o)| (*l, o)).collect();
        peaks_table(r, &refs);
        r.agreement(agreement);
    }
}

/// Table 3: displacement at (y, x) = (0, 16) m when the first axle reaches
/// mid-span, for six node densities and six support factors.
fn table3(runner: &mut Runner, r: &mut Report) {
    let (densities, chis): (Vec<usize>, Vec<usize>) = if runner.quick {
        (vec![3, 4, 5], vec![0, 2, 5])
    } else {
        ((0..6).collect(), (0..6).collect())
    };
    let mut ours: [[Option<Result<f64, String>>; 6]; 6] = Default::default();
    for &j in &densities {
        let (ny, nx) = DENSITIES[j];
        for &i in &chis {
            let chi = CHI[i];
            let doc = table3_document(ny, nx, chi);
            let outcome = runner.run("generated", doc);
            ours[i][j] = Some(ok(&outcome).map_err(|e| e.to_string()).and_then(|run| {
                displacement_at_mid_span_arrival(run).map_err(|e| format!("{e:#}"))
            }));
        }
    }

    r.line("## Table 3: convergence with node density and support factor χ\n");
    r.line(
        "Vertical displacement at (y, x) = (0, 16) m, ×10⁻⁴ m, when the first motor car reaches \
         mid-span, read here as the first axle at x = 16 m, t = (lead_in + 16 m) / v, at the \
         nearest stored sample. Each cell: ours / the paper's. The paper: the displacement \
         converges as nodes are added, to about −1.13 × 10⁻⁴ m, for every χ in 2–3 at 27 × 65 \
         nodes; χ = 3 converges fastest. (These runs keep one probe and stop when the last axle \
         leaves the span: the response at the instant read cannot depend on what follows.)\n",
    );
    let mut head = String::from("| χ |");
    let mut rule = String::from("|---|");
    for &j in &densities {
        let (ny, nx) = DENSITIES[j];
        write!(head, " {ny} × {nx} |").expect("writing to a String");
        rule.push_str("---|");
    }
    r.line(head);
    r.line(rule);
    let mut failures = Vec::new();
    for &i in &chis {
        let mut row = format!("| {:.1} |", CHI[i]);
        for &j in &densities {
            let paper = format!("{:.3}", PAPER_TABLE3[i][j]);
            let cell = match &ours[i][j] {
                Some(Ok(v)) => format!(" {} / {paper} |", e4(*v)),
                Some(Err(e)) => {
                    failures.push(format!("χ = {:.1}, {:?}: {e}", CHI[i], DENSITIES[j]));
                    format!(" failed / {paper} |")
                }
                None => format!(" – / {paper} |"),
            };
            row.push_str(&cell);
        }
        r.line(row);
    }
    r.line("");
    if !failures.is_empty() {
        r.line(format!("Failed cases: {}.\n", failures.join("; ")));
    }
    r.agreement(prose::TABLE3);
}

/// One case of Table 3. Only the one probe is kept, and the run stops when
/// the last axle leaves the span (`lead_out` 0): the response at the
/// instant read is causal, so what comes after it cannot change it.
fn table3_document(ny: usize, nx: usize, chi: f64) -> Value {
    json!({
        "name": format!("Table 3: {ny} x {nx}, chi = {chi:.1}"),
        "bridge": {
            "model": "plate",
            "width_thickness_ratio": 5.0,
            "plate": {"nodes_y": ny, "nodes_x": nx, "support_factor": chi}
        },
        "analysis": {"lead_out": 0.0},
        "outputs": {"probes": [{"span": 0, "x": 16.0, "y": 0.0}]}
    })
}

/// The displacement of the probe at (span 0, x = 16, y = 0) at
/// t = (lead_in + 16) / v, from the nearest kept sample.
fn displacement_at_mid_span_arrival(run: &Run) -> Result<f64> {
    let speed_kmh = match &run.spec.train {
        TrainSpec::Sprung(train) => train.speed_kmh,
        TrainSpec::MovingForces(train) => train.speed_kmh,
    };
    let t_read = (run.spec.analysis.lead_in + 16.0) / (speed_kmh / 3.6);
    let s = series(run, "bridge_displacement")?;
    let column = probe_column(run, s, 0, 0.0)?;
    let k = s.t.partition_point(|&t| t < t_read);
    let nearest = [k.saturating_sub(1), k.min(s.t.len().saturating_sub(1))]
        .into_iter()
        .min_by(|&a, &b| (s.t[a] - t_read).abs().total_cmp(&(s.t[b] - t_read).abs()))
        .filter(|_| !s.t.is_empty())
        .ok_or_else(|| anyhow!("the run stored no samples"))?;
    if (s.t[nearest] - t_read).abs() > 0.01 {
        bail!(
            "no sample near t = {t_read:.4} s (nearest {:.4} s)",
            s.t[nearest]
        );
    }
    Ok(column.values[nearest])
}

/// Table 4: wall times of the paper's timing cases.
fn table4(runner: &mut Runner, r: &mut Report) {
    r.line("## Table 4: computation time\n");
    r.line(
        "The paper's CPU times (their machine, their code) next to our wall times on this \
         2-core machine, one run at a time, release build: the phases from `results.timing` \
         and the measured wall time of the whole `simulate` call. The paper: the plate costs \
         far more than the beam (about 3,200 s at 27 × 65 nodes against 5 s for the beam), \
         which it judges acceptable.\n",
    );
    r.line("| case | steps | assembly (s) | eigen (s) | integration (s) | wall (s) | paper (s) |");
    r.line("|---|---|---|---|---|---|---|");
    for (label, file, paper) in TABLE4 {
        let paper = paper.map_or("–".into(), |p| format!("{p:.3}"));
        if runner.quick && file == "plate_wt5.json" {
            r.line(format!("| {label} | skipped (--quick) | | | | | {paper} |"));
            continue;
        }
        let outcome = runner.file(file);
        match ok(&outcome) {
            Ok(run) => {
                let t = run.output.results.timing;
                r.line(format!(
                    "| {label} | {} | {:.3} | {:.3} | {:.3} | {:.3} | {paper} |",
                    run.output.results.steps, t.assembly_s, t.eigen_s, t.integration_s, run.wall_s
                ));
            }
            Err(e) => r.line(format!("| {label} | failed: {e} | | | | | {paper} |")),
        }
    }
    r.line("");
    r.agreement(prose::TABLE4);
}

fn run_log(r: &mut Report, records: &[Record]) {
    r.line("## Runs\n");
    r.line("| run | spec | result |");
    r.line("|---|---|---|");
    for record in records {
        r.line(format!(
            "| {} | `{}` | {} |",
            record.label,
            record.source,
            record.result.replace('|', "\\|")
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_study_spec_is_a_valid_job() {
        for (file, text) in SPECS {
            if let Err(e) = Spec::parse(text.as_bytes()) {
                panic!("{file}: {e:?}");
            }
        }
    }

    #[test]
    fn table3_cases_are_valid_jobs() {
        for (ny, nx) in DENSITIES {
            for chi in CHI {
                let doc = table3_document(ny, nx, chi).to_string();
                if let Err(e) = Spec::parse(doc.as_bytes()) {
                    panic!("{ny} x {nx}, chi = {chi}: {e:?}");
                }
            }
        }
    }
}

/// The account of agreement, written from a full run and the closed-form
/// checks of the test suite (numbers quoted are from `docs/paper-reproduction.md`
/// and the tests named).
mod prose {
    pub const SUMMARY: &str = "tbis reproduces every qualitative finding of Section 6: the plate deflects most on the \
        loaded side, both models follow the same trend, displacement and acceleration grow with W_t and with speed, \
        the carbody hardly notices the bridge model, more cars give more peaks, and RPIM converges with nodes for \
        every chi in 2-3 with chi = 3 fastest. The absolute displacements of Table 3 are 3.64 times the paper's in \
        every one of its 36 cells (to 0.5 %), which points at a difference of load or scale in the paper rather than of \
        discretisation. The evidence for our numbers is in the test suite: natural frequencies of this deck within \
        0.04 % (bending) and 0.11 % (torsion) of the exact Levy-type Mindlin solution at 27 x 65 nodes \
        (`tests/it/plate.rs`); a moving force within 1.4e-5 of Fryba's series and a crawling train within 1.1e-3 of the \
        static influence line (`tests/solver_*.rs`); the contact-space solver equal to a solver that re-assembles the \
        full coupled matrices every step (`tests/it/solver_naive.rs`); plate/beam under a line load 1.010, inside the \
        bracket shear and Poisson effects predict (`tests/it/plate_coupled.rs`). Where we follow MODEL.md rather than \
        the printed paper (half a wheelset per contact point, the Omega_c^2 factor of the spectrum, which makes our \
        irregularity 0.82 of the printed formula's in amplitude), the responses differ from the paper's model by \
        construction.";
    pub const FIG9: &str = "Same shapes as the paper's Fig. 9: bending while the train is on the span, then decaying \
        free vibration. The plate's loaded edge (y = 0) goes 14 % deeper than the beam (-7.41e-4 against -6.51e-4 m); \
        averaged over the width the plate deflects within 1 % of the beam (the static line-load test: 1.010).";
    pub const FIG10: &str = "As in the paper, the displacement grows with W_t for both models, and faster for the \
        beam: from W_t = 4 to 7 the beam's minimum grows 6.3 times, the plate's 5.9 times. The plate's spread across \
        the width is the envelope plot of each W_t.";
    pub const FIG11: &str = "As in the paper: the loaded side of the plate carries the largest accelerations, under \
        the wheel lines, and the beam's peak is below the plate's for every W_t (0.06-0.33 against 0.12-0.44 m/s^2). \
        The paper's peaks of about 0.5 m/s^2 are of the same order as ours at W_t = 7.";
    pub const FIG12: &str = "As in the paper: the first car's carbody acceleration is nearly the same over plate and \
        beam (peaks 0.246-0.254 m/s^2 for every W_t and both models): the rail irregularity drives it.";
    pub const SPEED: &str = "As in the paper, the bridge's fluctuation grows with speed: peak acceleration 0.13, 0.18 \
        and 0.32 m/s^2 at 250, 300 and 350 km/h.";
    pub const CARS: &str = "As in the paper, more cars give more response peaks; the peak values themselves are set by \
        the leading cars and do not change (the table is over the whole run).";
    pub const SPANS: &str = "The table gives peaks over all spans; the last span's curves are in the figures. With \
        unconnected spans the last span differs only through the state the train arrives in, so the rise the paper \
        reports is small in ours too; it is not quantified here.";
    pub const TABLE3: &str = "The pattern matches the paper closely: within each chi the coarse grids give the \
        smallest magnitudes, chi = 2.4-2.6 converges slowest and chi = 3.0 fastest, and all chi agree at 27 x 65 \
        within 0.2 %. The magnitude is 3.64 times the paper's in every cell. At this instant two axles of the motor \
        car (131 kN each) are on the span, at 16 and 13.5 m: beam theory alone gives 2.7e-4 m of static mid-span \
        deflection for them, so -1.13e-4 m cannot be the loaded-edge deflection of this 2.6 m deck under these axle \
        loads; the paper's MATLAB model must differ in load or scale (which we cannot trace from the text).";
    pub const TABLE4: &str = "Wall times on this 2-core machine are two to three orders of magnitude below the \
        paper's CPU times for the plate (the 27 x 65 case: 3,217 s in the paper, under 30 s here) and one to two for \
        the beam. The solver factors each span once and handles the moving wheels in a contact-space system, so a \
        step costs one sparse product and one solve; `cargo bench --bench paper_cases` measures the same cases.";
}
