//! A sweep (docs/design-check-api.md): one run of a train at a speed reduced
//! to its peaks ([`run_row`]), and the rows of all runs aggregated into
//! envelopes, resonance speeds, governing runs and the design verdicts
//! ([`aggregate`]). Pure domain: the service decides where runs execute and
//! how rows are stored.

mod filter;
mod runs;

use serde::{Deserialize, Serialize};

use crate::design::{self, Edition};
use crate::model::presets;
use std::f64::consts::TAU;

use crate::solver::moving_load::ProbeResponse;
use crate::solver::output::{Probe, SimulationOutput};
use crate::solver::{
    BridgeCache, Control, SolveError, moving_force_blocks, moving_force_output,
    moving_force_response, simulate_on,
};
use crate::spec::{
    AnalysisSpec, BridgeModelKind, IrregularitySpec, ProbeSpec, Spec, SweepRun, TrainSpec,
};

/// Why `tbis run` refuses a sweep spec: running it as a single crossing
/// would answer another question.
pub const NOT_RUN_BY_THE_CLI: &str = "is a sweep: submit it to the service (`POST /v1/jobs`), or run it in-process with `cargo run --release --example design_check -- SPEC.json`";

pub use filter::low_pass_zero_phase;
pub use runs::{
    RECURSION_RUNS_PER_TASK, RUNS_PER_TASK, RunOutcome, deciding_run, report, run, run_count,
    run_label, runs_per_task, tasks,
};

/// Crawl speed of the static response of [`static_peak`], km/h: the speed
/// parameter `v / (2 n0 L)` of the paper's beam is then 0.005, so the
/// dynamic part is below 1 % of the static.
pub const STATIC_SPEED_KMH: f64 = 5.0;

/// Probe spacing along the rails of a plate deck for the twist, m (half the
/// 3 m base, so both ends of every base are probes).
const TWIST_PROBE_SPACING: f64 = design::TWIST_BASE / 2.0;

/// Probes along a beam span: at `i L / 8`, i = 1..7.
const BEAM_PROBES: usize = 7;

/// The peaks of one run (docs/design-check-api.md, `rows`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepRow {
    pub train: String,
    pub speed_kmh: f64,
    /// Largest `|w|` over the probes, m.
    pub max_deck_displacement: f64,
    /// Largest `|a|` over the probes, the history low-passed at the EN band, m/s².
    pub max_deck_acceleration: f64,
    /// Largest twist over 3 m between the two rails, m; plate decks only.
    pub max_deck_twist: Option<f64>,
    /// m/s²; sprung trains only.
    pub max_carbody_acceleration: Option<f64>,
    /// N; sprung trains only.
    pub min_contact_force: Option<f64>,
    /// `φ'_dyn` of the displacement against the same train's static response.
    pub dynamic_factor: Option<f64>,
}

/// Row quantities by name (the `quantity` of the sweep plot and CSV columns).
pub const QUANTITIES: [&str; 6] = [
    "max_deck_displacement",
    "max_deck_acceleration",
    "max_deck_twist",
    "max_carbody_acceleration",
    "min_contact_force",
    "dynamic_factor",
];

/// What a quantity of [`QUANTITIES`] is called, and its SI unit (empty
/// for the dimensionless dynamic factor).
pub fn quantity_title(name: &str) -> (&'static str, &'static str) {
    match name {
        "max_deck_displacement" => ("Max deck displacement", "m"),
        "max_deck_acceleration" => ("Max deck acceleration", "m/s^2"),
        "max_deck_twist" => ("Max deck twist over 3 m", "m"),
        "max_carbody_acceleration" => ("Max carbody acceleration", "m/s^2"),
        "min_contact_force" => ("Min contact force", "N"),
        _ => ("Dynamic factor φ'dyn", ""),
    }
}

impl SweepRow {
    /// The value of a quantity of [`QUANTITIES`].
    pub fn quantity(&self, name: &str) -> Option<f64> {
        match name {
            "max_deck_displacement" => Some(self.max_deck_displacement),
            "max_deck_acceleration" => Some(self.max_deck_acceleration),
            "max_deck_twist" => self.max_deck_twist,
            "max_carbody_acceleration" => self.max_carbody_acceleration,
            "min_contact_force" => self.min_contact_force,
            "dynamic_factor" => self.dynamic_factor,
            _ => None,
        }
    }
}

/// Whether the governing value of a quantity is its smallest.
fn governed_by_minimum(quantity: &str) -> bool {
    quantity == "min_contact_force"
}

thread_local! {
    /// The buffers of the modal moving-force runs of this thread (a
    /// sweep's runs are alike: reusing them spares the allocator, and the
    /// load histories of a train are shared).
    static RESPONSE: std::cell::RefCell<ProbeResponse> = Default::default();
}

/// The single-run spec of a sweep run with the probes the peaks need: a
/// beam at `i L / 8`; a plate along both rails every 1.5 m (the twist) and
/// across the mid-span (the default probes); every span. Moving forces
/// start with the first axle at the deck (no lead-in).
pub fn run_spec(sweep: &Spec, run: &SweepRun) -> Spec {
    let mut spec = sweep.sweep_run(run.train, run.speed_kmh);
    // Moving forces leave the deck at rest until the first axle arrives:
    // the lead-in changes no peak, only the cost.
    if matches!(spec.train, TrainSpec::MovingForces(_)) {
        spec.analysis.lead_in = 0.0;
    }
    let b = &spec.bridge;
    let mut probes = Vec::new();
    for span in 0..b.spans {
        match b.model {
            BridgeModelKind::Beam => {
                for i in 1..=BEAM_PROBES {
                    let x = b.span_length * i as f64 / (BEAM_PROBES + 1) as f64;
                    probes.push(ProbeSpec {
                        span,
                        x,
                        y: b.width / 2.0,
                    });
                }
            }
            BridgeModelKind::Plate => {
                let n = (b.span_length / TWIST_PROBE_SPACING).floor() as usize;
                for &y in &spec.track.rail_y {
                    for i in 0..=n {
                        let x = (i as f64 * TWIST_PROBE_SPACING).min(b.span_length);
                        probes.push(ProbeSpec { span, x, y });
                    }
                }
                let ny = b.plate.nodes_y;
                for j in 0..ny {
                    let y = b.width * j as f64 / (ny - 1) as f64;
                    probes.push(ProbeSpec {
                        span,
                        x: b.span_length / 2.0,
                        y,
                    });
                }
            }
        }
    }
    spec.outputs.probes = Some(probes);
    spec.outputs.every = 1;
    spec
}

/// Largest `|w|` over the probes of the same train crossing at
/// [`STATIC_SPEED_KMH`] without irregularity, m (the `y_stat` of `φ'_dyn`).
/// Moving forces on a modal deck take the exact static response along the
/// same crossing instead (every mode in equilibrium with the loads).
pub fn static_peak(
    sweep: &Spec,
    run: &SweepRun,
    bridges: &BridgeCache,
    control: &mut dyn FnMut(f64) -> Control,
) -> Result<f64, SolveError> {
    let mut spec = run_spec(sweep, run);
    match &mut spec.train {
        TrainSpec::Sprung(t) => t.speed_kmh = STATIC_SPEED_KMH,
        TrainSpec::MovingForces(t) => t.speed_kmh = STATIC_SPEED_KMH,
    }
    spec.irregularity = IrregularitySpec::None;
    spec.analysis = AnalysisSpec {
        dt: Some(0.1 / (STATIC_SPEED_KMH / 3.6)),
        dx: None,
        tail: 0.0,
        ..spec.analysis
    };
    let (bridge, origin) = bridges.get_or_prepare(&spec)?;
    let modal = RESPONSE.with_borrow_mut(|response| {
        let tables = moving_force_response(&spec, &bridge, true, response)?;
        Ok::<_, SolveError>(tables.map(|_| max_abs(&response.displacement)))
    })?;
    if let Some(peak) = modal {
        return Ok(peak);
    }
    let out = simulate_on(&bridge, origin, &spec, control)?;
    Ok(peak_abs(&out, "bridge_displacement"))
}

/// One sweep run reduced to its row (without `dynamic_factor`, which needs
/// the train's [`static_peak`]: see [`report`]), and the first frequency
/// of the span, Hz.
pub fn run_row(
    sweep: &Spec,
    run: &SweepRun,
    bridges: &BridgeCache,
    control: &mut dyn FnMut(f64) -> Control,
) -> Result<(SweepRow, f64), SolveError> {
    let spec = run_spec(sweep, run);
    let (bridge, origin) = bridges.get_or_prepare(&spec)?;
    let n0 = bridge.omegas().first().map_or(0.0, |w| w / TAU);
    let band = acceleration_band(sweep, bridge.omegas());
    let plate = spec.bridge.model == BridgeModelKind::Plate;
    let mut peaks = Peaks {
        displacement: 0.0,
        acceleration: 0.0,
        twist: plate.then_some(0.0),
        carbody: None,
        min_contact_force: None,
    };
    // The twist lengths' probes, found on the first block (every block
    // has the same probes).
    let mut twist_lengths = None;
    let modal = RESPONSE.with_borrow_mut(|response| {
        moving_force_blocks(&spec, &bridge, band, response, &mut |b| {
            peaks.displacement = peaks.displacement.max(max_abs(b.displacement));
            peaks.acceleration = peaks.acceleration.max(max_abs(b.acceleration));
            if let Some(twist) = &mut peaks.twist {
                let columns = twist_lengths.get_or_insert_with(|| twist_columns(&spec, b.probes));
                let twist_here = max_twist_at(columns, b.len, |k, p| b.displacement[p * b.len + k]);
                *twist = twist.max(twist_here);
            }
        })
    })?;
    let modal = modal.map(|_| peaks);
    let row = match modal {
        Some(peaks) => peaks,
        None => {
            let out = simulate_on(&bridge, origin, &spec, control)?;
            peaks_of(&spec, &out, band)
        }
    };
    Ok((row.into_row(run), n0))
}

/// The deciding run with every output, as the job's results: from the modal
/// recursion when its row came from there (so that its histories are the
/// row's, accelerations in the EN band), else from the coupled loop.
pub fn deciding_output(
    sweep: &Spec,
    run: &SweepRun,
    bridges: &BridgeCache,
    control: &mut dyn FnMut(f64) -> Control,
) -> Result<SimulationOutput, SolveError> {
    let spec = run_spec(sweep, run);
    let (bridge, origin) = bridges.get_or_prepare(&spec)?;
    let band = acceleration_band(sweep, bridge.omegas());
    match moving_force_output(&bridge, origin, &spec, band, control)? {
        Some(out) => Ok(out),
        None => simulate_on(&bridge, origin, &spec, control),
    }
}

/// The EN band of the deck acceleration (EN 1990 A2.4.4.2.1(4)P) in the
/// sweep's edition, from the span's lowest circular frequencies, Hz; the
/// third stands in for f3.
fn acceleration_band(sweep: &Spec, omegas: &[f64]) -> f64 {
    let edition = sweep.design.map_or(Edition::default(), |d| d.edition);
    let f1 = omegas.first().map_or(0.0, |w| w / TAU);
    let f3 = omegas.get(2).map_or(f1, |w| w / TAU);
    design::acceleration_band(edition, f1, f3).value
}

/// A run's peaks, before they become a [`SweepRow`].
struct Peaks {
    displacement: f64,
    acceleration: f64,
    twist: Option<f64>,
    carbody: Option<f64>,
    min_contact_force: Option<f64>,
}

impl Peaks {
    fn into_row(self, run: &SweepRun) -> SweepRow {
        SweepRow {
            train: run.label.clone(),
            speed_kmh: run.speed_kmh,
            max_deck_displacement: self.displacement,
            max_deck_acceleration: self.acceleration,
            max_deck_twist: self.twist,
            max_carbody_acceleration: self.carbody,
            min_contact_force: self.min_contact_force,
            dynamic_factor: None,
        }
    }
}

/// The peaks of a finished run, its accelerations low-passed at `band` Hz.
fn peaks_of(spec: &Spec, out: &SimulationOutput, band: f64) -> Peaks {
    let acceleration = series(out, "bridge_acceleration").map_or(0.0, |s| {
        s.columns
            .iter()
            .map(|c| {
                max_abs(&low_pass_zero_phase(
                    &c.values,
                    out.results.dt * out.results.every as f64,
                    band,
                ))
            })
            .fold(0.0, f64::max)
    });
    let sprung = matches!(spec.train, TrainSpec::Sprung(_));
    let s = &out.results.summary;
    let twist = || {
        let Some(d) = series(out, "bridge_displacement") else {
            return 0.0;
        };
        let probes: Vec<Probe> = d
            .columns
            .iter()
            .map(|c| {
                c.probe.unwrap_or(Probe {
                    span: usize::MAX,
                    x: f64::NAN,
                    y: f64::NAN,
                })
            })
            .collect();
        max_twist(spec, &probes, d.t.len(), |n, p| d.columns[p].values[n])
    };
    Peaks {
        displacement: peak_abs(out, "bridge_displacement"),
        acceleration,
        twist: (spec.bridge.model == BridgeModelKind::Plate).then(twist),
        carbody: if sprung {
            s.max_abs_carbody_acceleration
        } else {
            None
        },
        min_contact_force: sprung.then_some(s.min_contact_force),
    }
}

/// `max |v|` (the values are finite).
fn max_abs(values: &[f64]) -> f64 {
    pulp::Arch::new().dispatch(MaxAbs(values))
}

/// [`max_abs`] in the machine's widest SIMD (see `moving_load::Respond`),
/// 16 lanes at a time so that no chain of dependent maxima sets its pace.
struct MaxAbs<'a>(&'a [f64]);

impl pulp::WithSimd for MaxAbs<'_> {
    type Output = f64;

    #[inline(always)]
    fn with_simd<S: pulp::Simd>(self, _: S) -> f64 {
        let mut lanes = [0f64; 16];
        let mut chunks = self.0.chunks_exact(16);
        for chunk in &mut chunks {
            for (l, v) in lanes.iter_mut().zip(chunk) {
                // Not f64::max: its NaN rule costs two instructions a lane.
                let v = v.abs();
                *l = if v > *l { v } else { *l };
            }
        }
        let tail = chunks.remainder().iter().fold(0f64, |m, v| m.max(v.abs()));
        lanes.into_iter().fold(tail, f64::max)
    }
}

fn series<'a>(out: &'a SimulationOutput, name: &str) -> Option<&'a crate::solver::output::Series> {
    out.series.iter().find(|s| s.name == name)
}

fn peak_abs(out: &SimulationOutput, name: &str) -> f64 {
    series(out, name).map_or(0.0, |s| {
        s.columns
            .iter()
            .map(|c| max_abs(&c.values))
            .fold(0.0, f64::max)
    })
}

/// Largest `|(w_L - w_R)(x + 3) - (w_L - w_R)(x)|` over the samples and
/// the rail probes of every span (EN 1990 A2.4.4.2.2: twist over a 3 m
/// length); `value(n, p)` the displacement of probe `p` at sample `n`.
fn max_twist(
    spec: &Spec,
    probes: &[Probe],
    samples: usize,
    value: impl Fn(usize, usize) -> f64,
) -> f64 {
    max_twist_at(&twist_columns(spec, probes), samples, value)
}

/// The probes of each 3 m twist length: `[a, b, c, d]` the left and right
/// rail at its start, then at its end, by their index in `probes`.
fn twist_columns(spec: &Spec, probes: &[Probe]) -> Vec<[usize; 4]> {
    let [left, right] = spec.track.rail_y;
    let column = |span: usize, x: f64, y: f64| {
        probes
            .iter()
            .position(|p| p.span == span && (p.x - x).abs() < 1e-9 && (p.y - y).abs() < 1e-9)
    };
    let n = (spec.bridge.span_length / TWIST_PROBE_SPACING).floor() as usize;
    (0..spec.bridge.spans)
        .flat_map(|span| (0..n.saturating_sub(1)).map(move |i| (span, i)))
        .filter_map(|(span, i)| {
            let (x0, x1) = (
                i as f64 * TWIST_PROBE_SPACING,
                (i + 2) as f64 * TWIST_PROBE_SPACING,
            );
            Some([
                column(span, x0, left)?,
                column(span, x0, right)?,
                column(span, x1, left)?,
                column(span, x1, right)?,
            ])
        })
        .collect()
}

/// [`max_twist`] over the lengths of [`twist_columns`].
fn max_twist_at(
    columns: &[[usize; 4]],
    samples: usize,
    value: impl Fn(usize, usize) -> f64,
) -> f64 {
    let mut worst: f64 = 0.0;
    for &[a, b, c, d] in columns {
        for k in 0..samples {
            let twist = (value(k, c) - value(k, d)) - (value(k, a) - value(k, b));
            worst = worst.max(twist.abs());
        }
    }
    worst
}

/// The envelope over trains at one speed.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EnvelopeRow {
    pub speed_kmh: f64,
    pub max_deck_displacement: Option<f64>,
    pub max_deck_acceleration: Option<f64>,
    pub max_deck_twist: Option<f64>,
    pub max_carbody_acceleration: Option<f64>,
    pub min_contact_force: Option<f64>,
    pub dynamic_factor: Option<f64>,
}

impl EnvelopeRow {
    /// The value of a quantity of [`QUANTITIES`].
    pub fn quantity(&self, name: &str) -> Option<f64> {
        match name {
            "max_deck_displacement" => self.max_deck_displacement,
            "max_deck_acceleration" => self.max_deck_acceleration,
            "max_deck_twist" => self.max_deck_twist,
            "max_carbody_acceleration" => self.max_carbody_acceleration,
            "min_contact_force" => self.min_contact_force,
            "dynamic_factor" => self.dynamic_factor,
            _ => None,
        }
    }
}

/// A resonance speed `v_i = n0 D / i` of an HSLM train inside the range.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Resonance {
    pub train: String,
    pub i: usize,
    pub speed_kmh: f64,
}

/// The run that governs a quantity.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Governing {
    pub train: String,
    pub speed_kmh: f64,
    pub value: f64,
}

/// One verdict (docs/design-check-api.md, `checks`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Check {
    pub check: &'static str,
    /// The row quantity the check compares (none for `damping`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quantity: Option<&'static str>,
    pub value: f64,
    pub limit: f64,
    pub passed: bool,
    pub train: Option<String>,
    pub speed_kmh: Option<f64>,
    pub clause: &'static str,
    pub confirmed: bool,
}

/// What the design rules say of the deck besides the verdicts
/// (docs/design-check-api.md, `design`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignSummary {
    /// The span's first frequency, Hz.
    pub n0_hz: f64,
    pub dynamic_analysis: DynamicAnalysisVerdict,
    /// `φ''` for the span as the determinant length and the line speed.
    pub irregularity_allowance: design::Ruled<f64>,
    /// `1 + φ'_dyn + φ''/2` at the largest `φ'_dyn` of the sweep; none
    /// before a dynamic factor is known.
    pub dynamic_enhancement: Option<RuleAtRun>,
    /// The comfort level the largest carbody acceleration reaches; sprung
    /// trains only.
    pub comfort: Option<RuleAtRun>,
}

/// [`design::dynamic_analysis`] with the Fig. 6.10 limits it used.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DynamicAnalysisVerdict {
    pub required: bool,
    pub reason: design::DynamicAnalysis,
    /// `(lower, upper)` limits of `n0`, Hz; none outside 4–100 m.
    pub n0_limits_hz: Option<(f64, f64)>,
    pub clause: &'static str,
    pub confirmed: bool,
}

/// A rule applied to the peak of its governing run.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RuleAtRun {
    /// The comfort level reached; comfort only.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub level: Option<design::Comfort>,
    pub value: f64,
    pub train: String,
    pub speed_kmh: f64,
    pub clause: &'static str,
    pub confirmed: bool,
}

/// Everything `GET /v1/jobs/{id}/sweep` shows but the progress.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SweepReport {
    pub rows: Vec<SweepRow>,
    pub envelope: Vec<EnvelopeRow>,
    pub resonances: Vec<Resonance>,
    pub governing: std::collections::BTreeMap<&'static str, Governing>,
    pub checks: Vec<Check>,
    /// With `design`, once a run has given `n0`.
    pub design: Option<DesignSummary>,
}

/// Aggregates the rows of a sweep (any order; those not yet finished are
/// simply absent); `n0` the first frequency of the span, Hz.
pub fn aggregate(sweep: &Spec, mut rows: Vec<SweepRow>, n0: f64) -> SweepReport {
    let runs = sweep.sweep_runs();
    let order = |r: &SweepRow| {
        runs.iter()
            .position(|x| x.label == r.train && x.speed_kmh == r.speed_kmh)
            .unwrap_or(usize::MAX)
    };
    rows.sort_by_key(order);

    let mut speeds: Vec<f64> = rows.iter().map(|r| r.speed_kmh).collect();
    speeds.sort_by(f64::total_cmp);
    speeds.dedup();
    let envelope = speeds
        .iter()
        .map(|&v| {
            let at: Vec<&SweepRow> = rows.iter().filter(|r| r.speed_kmh == v).collect();
            let pick = |q: &str| {
                let values = at.iter().filter_map(|r| r.quantity(q));
                if governed_by_minimum(q) {
                    values.reduce(f64::min)
                } else {
                    values.reduce(f64::max)
                }
            };
            EnvelopeRow {
                speed_kmh: v,
                max_deck_displacement: pick("max_deck_displacement"),
                max_deck_acceleration: pick("max_deck_acceleration"),
                max_deck_twist: pick("max_deck_twist"),
                max_carbody_acceleration: pick("max_carbody_acceleration"),
                min_contact_force: pick("min_contact_force"),
                dynamic_factor: pick("dynamic_factor"),
            }
        })
        .collect();

    let all_speeds = sweep.sweep_speeds();
    let (lo, hi) = all_speeds
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), &v| {
            (l.min(v), h.max(v))
        });
    let mut labels: Vec<String> = runs.iter().map(|r| r.label.clone()).collect();
    labels.dedup();
    let resonances = labels
        .iter()
        .filter_map(|label| presets::hslm_coach_length(label).map(|d| (label, d)))
        .flat_map(|(label, d)| {
            (1..=4).filter_map(move |i| {
                let v = n0 * d / i as f64 * 3.6;
                (v >= lo && v <= hi).then(|| Resonance {
                    train: label.clone(),
                    i,
                    speed_kmh: v,
                })
            })
        })
        .collect();

    let mut governing = std::collections::BTreeMap::new();
    for q in QUANTITIES {
        let best = rows
            .iter()
            .filter_map(|r| r.quantity(q).map(|v| (r, v)))
            .reduce(|a, b| {
                let better = if governed_by_minimum(q) {
                    b.1 < a.1
                } else {
                    b.1 > a.1
                };
                if better { b } else { a }
            });
        if let Some((r, value)) = best {
            governing.insert(
                q,
                Governing {
                    train: r.train.clone(),
                    speed_kmh: r.speed_kmh,
                    value,
                },
            );
        }
    }

    let checks = checks(sweep, &governing);
    let design = design_summary(sweep, &governing, n0);
    SweepReport {
        rows,
        envelope,
        resonances,
        governing,
        checks,
        design,
    }
}

/// The rules of a design check that are no verdict on a peak: whether a
/// dynamic analysis is required, `φ''` and the dynamic enhancement, the
/// comfort level (none without `design`, or before `n0` is known).
fn design_summary(
    sweep: &Spec,
    governing: &std::collections::BTreeMap<&'static str, Governing>,
    n0: f64,
) -> Option<DesignSummary> {
    let d = sweep.design?;
    if n0 <= 0.0 {
        return None;
    }
    let e = d.edition;
    // A simply supported span's determinant length is the span
    // (EN 1991-2:2003 Table 6.2, case 5.1).
    let span = sweep.bridge.span_length;
    let analysis = design::dynamic_analysis(e, d.line_speed_kmh, span, n0);
    let allowance = design::irregularity_allowance(e, span, n0, d.line_speed_kmh / 3.6);
    let dynamic_enhancement = governing.get("dynamic_factor").map(|g| {
        let factor = design::dynamic_enhancement(e, g.value, allowance.value);
        RuleAtRun {
            level: None,
            value: factor.value,
            train: g.train.clone(),
            speed_kmh: g.speed_kmh,
            clause: factor.clause,
            confirmed: factor.confirmed && allowance.confirmed,
        }
    });
    let comfort = governing.get("max_carbody_acceleration").map(|g| {
        let level = design::comfort(e, g.value);
        RuleAtRun {
            level: Some(level.value),
            value: g.value,
            train: g.train.clone(),
            speed_kmh: g.speed_kmh,
            clause: level.clause,
            confirmed: level.confirmed,
        }
    });
    Some(DesignSummary {
        n0_hz: n0,
        dynamic_analysis: DynamicAnalysisVerdict {
            required: analysis.value != design::DynamicAnalysis::NotRequired,
            reason: analysis.value,
            n0_limits_hz: design::frequency_limits(e, span).map(|l| l.value),
            clause: analysis.clause,
            confirmed: analysis.confirmed,
        },
        irregularity_allowance: allowance,
        dynamic_enhancement,
        comfort,
    })
}

/// The verdicts of a design check (none without `design`).
fn checks(
    sweep: &Spec,
    governing: &std::collections::BTreeMap<&'static str, Governing>,
) -> Vec<Check> {
    let Some(d) = sweep.design else {
        return Vec::new();
    };
    let e = d.edition;
    let mut out = Vec::new();
    let mut against = |check: &'static str, quantity: &'static str, rule: design::Ruled<f64>| {
        if let Some(g) = governing.get(quantity) {
            out.push(Check {
                check,
                quantity: Some(quantity),
                value: g.value,
                limit: rule.value,
                passed: g.value <= rule.value,
                train: Some(g.train.clone()),
                speed_kmh: Some(g.speed_kmh),
                clause: rule.clause,
                confirmed: rule.confirmed,
            });
        }
    };
    against(
        "deck_acceleration",
        "max_deck_acceleration",
        design::deck_acceleration_limit(e, d.track),
    );
    against(
        "deck_twist",
        "max_deck_twist",
        design::twist_limit(e, d.line_speed_kmh),
    );
    let comfort = design::comfort_levels(e);
    against(
        "carbody_acceleration",
        "max_carbody_acceleration",
        design::Ruled {
            value: comfort.value[2].1,
            clause: comfort.clause,
            confirmed: comfort.confirmed,
        },
    );
    // The damping the runs used may not exceed the standard's lower bound
    // (plus the additional damping of short spans under moving forces).
    let span = sweep.bridge.span_length;
    let table = design::damping_lower_bound(e, d.bridge_type, span);
    let moving = sweep.sweep.as_ref().is_some_and(|s| {
        s.trains
            .iter()
            .all(|t| matches!(t.train, TrainSpec::MovingForces(_)))
    });
    let extra = design::additional_damping(e, span);
    let limit = table.value + if moving { extra.value } else { 0.0 };
    let value = sweep.bridge.damping_ratio;
    out.push(Check {
        check: "damping",
        quantity: None,
        value,
        limit,
        passed: value <= limit + 1e-12,
        train: None,
        speed_kmh: None,
        clause: if moving && extra.value > 0.0 {
            "EN 1991-2:2003 6.4.6.3.1, Table 6.6 and Eq. (6.13)"
        } else {
            table.clause
        },
        confirmed: table.confirmed && !(moving && extra.value > 0.0),
    });
    out
}

#[cfg(test)]
mod tests;
