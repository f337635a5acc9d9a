//! A sweep as independent runs that workers can take in any order: every
//! train at every speed (indices `0..N`, the order of
//! [`Spec::sweep_runs`]), then one static crawl per train (`N..N + T`,
//! the `y_stat` of `φ'_dyn`). Runs are grouped into tasks of
//! [`runs_per_task`] consecutive indices; each run's [`RunOutcome`] is
//! stored as it finishes, and [`report`] builds the sweep's report from
//! whichever outcomes exist.

use std::ops::Range;

use serde::{Deserialize, Serialize};

use super::{SweepReport, SweepRow, aggregate, run_row, static_peak};
use crate::design::{self, Edition};
use crate::solver::{BridgeCache, Control, SolveError};
use crate::spec::{SolverKind, Spec, SweepRun, TrainSpec};

/// Runs a task holds: small enough that two workers share even a
/// one-train sweep, large enough that claims are rare next to the runs.
pub const RUNS_PER_TASK: usize = 8;

/// Runs a task holds when every run takes the modal recursion (moving
/// forces on a modal deck): 0.2 to 2 ms a run, against about 1 ms of
/// store round trips to claim, check and end a task.
pub const RECURSION_RUNS_PER_TASK: usize = 32;

/// The runs of a task of `sweep`.
pub fn runs_per_task(sweep: &Spec) -> usize {
    let recursion = sweep.analysis.solver == SolverKind::Modal
        && sweep.sweep.as_ref().is_some_and(|s| {
            s.trains
                .iter()
                .all(|t| matches!(t.train, TrainSpec::MovingForces(_)))
        });
    if recursion {
        RECURSION_RUNS_PER_TASK
    } else {
        RUNS_PER_TASK
    }
}

/// What one run of a sweep found.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum RunOutcome {
    /// A sweep run's peaks (its `dynamic_factor` is filled in by
    /// [`report`]) and the first frequency of the span, Hz.
    Dynamic { row: SweepRow, n0: f64 },
    /// The largest static displacement of train `train`, m.
    Static { train: usize, peak: f64 },
}

/// Sweep runs and static crawls of a sweep job.
pub fn run_count(sweep: &Spec) -> usize {
    sweep.sweep_run_count() + sweep.sweep.as_ref().map_or(0, |s| s.trains.len())
}

/// The tasks of a sweep job: consecutive index ranges covering
/// `0..run_count`.
pub fn tasks(sweep: &Spec) -> Vec<Range<usize>> {
    let (n, size) = (run_count(sweep), runs_per_task(sweep));
    (0..n)
        .step_by(size)
        .map(|start| start..(start + size).min(n))
        .collect()
}

/// What index `index` of a sweep is: a sweep run, or the static crawl of
/// a train (given by its first run); `None` past the last.
enum Indexed {
    Dynamic(SweepRun),
    Static(SweepRun),
}

fn indexed(sweep: &Spec, index: usize) -> Option<Indexed> {
    let dynamic = sweep.sweep_run_count();
    if index < dynamic {
        return sweep.sweep_run_at(index).map(Indexed::Dynamic);
    }
    // A train's static crawl is described by its first run.
    let speeds = dynamic.checked_div(sweep.sweep.as_ref()?.trains.len())?;
    sweep
        .sweep_run_at((index - dynamic) * speeds)
        .map(Indexed::Static)
}

/// Runs index `index` of the sweep on a bridge from `bridges`.
pub fn run(
    sweep: &Spec,
    index: usize,
    bridges: &BridgeCache,
    control: &mut dyn FnMut(f64) -> Control,
) -> Result<RunOutcome, SolveError> {
    match indexed(sweep, index) {
        Some(Indexed::Dynamic(run)) => {
            let (row, n0) = run_row(sweep, &run, bridges, control)?;
            Ok(RunOutcome::Dynamic { row, n0 })
        }
        Some(Indexed::Static(first)) => {
            let peak = static_peak(sweep, &first, bridges, control)?;
            Ok(RunOutcome::Static {
                train: first.train,
                peak,
            })
        }
        None => Err(SolveError::ModelContract(format!(
            "run {index} is not one of the {} runs of this sweep",
            run_count(sweep)
        ))),
    }
}

/// Index `index` of the sweep for people: "HSLM-A3 at 300 km/h", or "the
/// static crawl of HSLM-A3".
pub fn run_label(sweep: &Spec, index: usize) -> String {
    match indexed(sweep, index) {
        Some(Indexed::Dynamic(r)) => format!("{} at {} km/h", r.label, r.speed_kmh),
        Some(Indexed::Static(r)) => format!("the static crawl of {}", r.label),
        None => format!("run {index}"),
    }
}

/// The report of the outcomes stored so far: the rows with their dynamic
/// factors (where the train's static crawl is done), envelopes, resonances,
/// governing runs and verdicts.
pub fn report(sweep: &Spec, outcomes: impl IntoIterator<Item = RunOutcome>) -> SweepReport {
    let edition = sweep.design.map_or(Edition::default(), |d| d.edition);
    let runs = sweep.sweep_runs();
    let mut statics = std::collections::HashMap::new();
    let mut rows = Vec::new();
    let mut n0 = 0.0;
    for outcome in outcomes {
        match outcome {
            RunOutcome::Dynamic { row, n0: f } => {
                n0 = f;
                rows.push(row);
            }
            RunOutcome::Static { train, peak } => {
                statics.insert(train, peak);
            }
        }
    }
    for row in &mut rows {
        let train = runs
            .iter()
            .find(|r| r.label == row.train && r.speed_kmh == row.speed_kmh)
            .map(|r| r.train);
        row.dynamic_factor = train
            .and_then(|t| statics.get(&t))
            .and_then(|&st| design::dynamic_factor(edition, row.max_deck_displacement, st))
            .map(|r| r.value);
    }
    aggregate(sweep, rows, n0)
}

/// The run whose full time histories a finished sweep keeps: the one that
/// governs the first failed check, else the deck acceleration's, else the
/// first check's with a run. `None` for a sweep without such checks.
pub fn deciding_run(sweep: &Spec, report: &SweepReport) -> Option<(&'static str, SweepRun)> {
    let with_run = || report.checks.iter().filter(|c| c.train.is_some());
    let check = with_run()
        .find(|c| !c.passed)
        .or_else(|| with_run().find(|c| c.check == "deck_acceleration"))
        .or_else(|| with_run().next());
    let (name, train, speed) = match check {
        Some(c) => (c.check, c.train.as_deref()?, c.speed_kmh?),
        // Without a design, the largest deck acceleration decides.
        None => {
            let g = report.governing.get("max_deck_acceleration")?;
            ("max_deck_acceleration", g.train.as_str(), g.speed_kmh)
        }
    };
    sweep
        .sweep_runs()
        .into_iter()
        .find(|r| r.label == train && r.speed_kmh == speed)
        .map(|r| (name, r))
}
