//! Sweeps and design checks in the job document (docs/design-check-api.md):
//! `sweep` runs every train of a list at every speed of a list; `design`
//! gives the inputs of the EN 1991-2 / EN 1990 verdicts and the default
//! speeds; `{"kind": "preset"}` trains are expanded where they are read
//! (`de.rs`), so the spec as run lists their axles or cars.
//!
//! A sweep job's spec has no top-level `train` (each run takes its train
//! from `sweep.trains` and its speed from `sweep.speeds_kmh`), and keeps
//! `analysis.dx` rather than `dt`, since `dt = dx / v` differs per speed.
//! Each run is an ordinary single-run spec ([`Spec::sweep_run`]), validated
//! like one; size limits count every run.

use serde::ser::{SerializeMap, Serializer};
use serde::{Deserialize, Serialize};

use super::validate::{Checker, Problem, SpecError};
use super::{
    AxleSpec, CarSpec, CarType, CarsSpec, DEFAULT_DX, MovingForcesSpec, Spec, SprungTrainSpec,
    TrainSpec,
};
use crate::design::{self, BridgeType, Edition, TrackType};
use crate::model::presets::{Preset, PresetTrain};

/// Most trains of one sweep.
pub const MAX_SWEEP_TRAINS: usize = 30;
/// Most speeds of one sweep.
pub const MAX_SWEEP_SPEEDS: usize = 400;
/// Most runs of one sweep (trains x speeds).
pub const MAX_SWEEP_RUNS: usize = 2_000;
/// Most `bridge DOFs * steps` summed over the runs of a sweep: 50 times the
/// one-run bound (`MAX_BRIDGE_WORK`); an HSLM-A sweep of the paper's plate
/// (560 runs) is about 3e10.
pub const MAX_SWEEP_WORK: f64 = 1e11;

/// `sweep`: every train at every speed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepSpec {
    pub trains: Vec<SweepTrain>,
    /// km/h. Absent: the design check's default range (`design`).
    /// Normalised: always a list.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub speeds_kmh: Option<SpeedsSpec>,
}

/// A list of speeds or a range `from, from + step, ...` up to `to` (included
/// when it falls on a step, within 1e-9 km/h).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum SpeedsSpec {
    List(Vec<f64>),
    Range { from: f64, to: f64, step: f64 },
}

/// One train of a sweep: a train of any kind without `speed_kmh`, and the
/// `label` its rows carry (a preset's name, else `train N`). The inner
/// `speed_kmh` is a placeholder, never read.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepTrain {
    pub train: TrainSpec,
    pub label: Option<String>,
}

/// `design`: the inputs of the verdicts (module `design`).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DesignSpec {
    #[serde(default)]
    pub track: TrackType,
    /// The maximum line speed, km/h; the speeds run to 1.2 times it.
    pub line_speed_kmh: f64,
    #[serde(default)]
    pub bridge_type: BridgeType,
    #[serde(default)]
    pub edition: Edition,
}

/// One run of a sweep.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRun {
    /// `train * speeds + speed`, the order of [`Spec::sweep_runs`].
    pub index: usize,
    pub train: usize,
    pub label: String,
    pub speed_kmh: f64,
}

impl TrainSpec {
    /// A preset as an explicit train at `speed_kmh` (sprung cars with every
    /// parameter given; their `type` only names the defaults they override).
    pub fn from_preset(preset: &Preset, speed_kmh: f64) -> TrainSpec {
        match &preset.train {
            PresetTrain::MovingForces(axles) => TrainSpec::MovingForces(MovingForcesSpec {
                speed_kmh,
                axles: axles
                    .iter()
                    .map(|a| AxleSpec {
                        offset: a.offset,
                        force: a.force,
                    })
                    .collect(),
            }),
            PresetTrain::Sprung { cars, car_length } => TrainSpec::Sprung(SprungTrainSpec {
                cars: CarsSpec::List(
                    cars.iter()
                        .map(|&p| CarSpec::explicit(CarType::Trailer, p))
                        .collect(),
                ),
                car_length: *car_length,
                speed_kmh,
            }),
        }
    }

    fn with_speed(&self, speed_kmh: f64) -> TrainSpec {
        let mut train = self.clone();
        match &mut train {
            TrainSpec::Sprung(t) => t.speed_kmh = speed_kmh,
            TrainSpec::MovingForces(t) => t.speed_kmh = speed_kmh,
        }
        train
    }
}

impl Serialize for SweepTrain {
    /// The train's own fields without `speed_kmh`, and `label`.
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let value = serde_json::to_value(&self.train).map_err(serde::ser::Error::custom)?;
        let serde_json::Value::Object(fields) = value else {
            return Err(serde::ser::Error::custom("a train serialises as an object"));
        };
        let mut map = serializer.serialize_map(None)?;
        for (key, value) in fields.iter().filter(|(k, _)| *k != "speed_kmh") {
            map.serialize_entry(key, value)?;
        }
        if let Some(label) = &self.label {
            map.serialize_entry("label", label)?;
        }
        map.end()
    }
}

impl Serialize for Spec {
    /// Derived but for `train`, which a sweep job does not have. The
    /// exhaustive destructuring makes a new field a compile error here.
    fn serialize<S: Serializer>(&self, serializer: S) -> Result<S::Ok, S::Error> {
        let Spec {
            name,
            bridge,
            track,
            train,
            irregularity,
            analysis,
            outputs,
            sweep,
            design,
        } = self;
        let mut map = serializer.serialize_map(None)?;
        if let Some(name) = name {
            map.serialize_entry("name", name)?;
        }
        map.serialize_entry("bridge", bridge)?;
        map.serialize_entry("track", track)?;
        if sweep.is_none() {
            map.serialize_entry("train", train)?;
        }
        map.serialize_entry("irregularity", irregularity)?;
        map.serialize_entry("analysis", analysis)?;
        map.serialize_entry("outputs", outputs)?;
        if let Some(sweep) = sweep {
            map.serialize_entry("sweep", sweep)?;
        }
        if let Some(design) = design {
            map.serialize_entry("design", design)?;
        }
        map.end()
    }
}

impl SpeedsSpec {
    fn list(&self) -> Vec<f64> {
        match self {
            SpeedsSpec::List(v) => v.clone(),
            SpeedsSpec::Range { from, to, step } => {
                let n = ((to - from) / step + 1e-9).floor().max(0.0) as usize;
                (0..=n).map(|i| from + i as f64 * step).collect()
            }
        }
    }
}

impl Spec {
    /// The speeds of a sweep, km/h: `sweep.speeds_kmh`, else the design
    /// check's default range (144 km/h to 1.2 x line speed, 5 km/h steps).
    pub fn sweep_speeds(&self) -> Vec<f64> {
        let Some(sweep) = &self.sweep else {
            return Vec::new();
        };
        match (&sweep.speeds_kmh, &self.design) {
            (Some(s), _) => s.list(),
            (None, Some(d)) => design::default_speeds(d.line_speed_kmh, 5.0),
            (None, None) => Vec::new(),
        }
    }

    /// Every run of a sweep, train-major (empty for a single run).
    pub fn sweep_runs(&self) -> Vec<SweepRun> {
        let speeds = self.sweep_speeds();
        (0..self.sweep_run_count())
            .filter_map(|i| self.sweep_run_in(&speeds, i))
            .collect()
    }

    /// How many runs [`Self::sweep_runs`] lists: trains x speeds.
    pub fn sweep_run_count(&self) -> usize {
        self.sweep
            .as_ref()
            .map_or(0, |s| s.trains.len() * self.sweep_speeds().len())
    }

    /// Run `index` of [`Self::sweep_runs`], without listing the others
    /// (a worker looks up one run at a time).
    pub fn sweep_run_at(&self, index: usize) -> Option<SweepRun> {
        self.sweep_run_in(&self.sweep_speeds(), index)
    }

    fn sweep_run_in(&self, speeds: &[f64], index: usize) -> Option<SweepRun> {
        let trains = &self.sweep.as_ref()?.trains;
        let (t, s) = (index.checked_div(speeds.len())?, index % speeds.len());
        let train = trains.get(t)?;
        Some(SweepRun {
            index,
            train: t,
            label: train
                .label
                .clone()
                .unwrap_or_else(|| format!("train {}", t + 1)),
            speed_kmh: speeds[s],
        })
    }

    /// The single-run spec of train `train` of the sweep at `speed_kmh`,
    /// normalised when `self` is.
    pub fn sweep_run(&self, train: usize, speed_kmh: f64) -> Spec {
        let mut run = self.clone();
        let sweep = run.sweep.take();
        run.design = None;
        if let Some(t) = sweep.as_ref().and_then(|s| s.trains.get(train)) {
            run.train = t.train.with_speed(speed_kmh);
        }
        run.normalise()
    }

    /// Sum of `bridge DOFs * steps` over the runs (the sweep's size limit).
    pub fn sweep_work(&self) -> f64 {
        self.sweep_runs()
            .iter()
            .map(|r| self.sweep_run(r.train, r.speed_kmh).estimated_size().work)
            .sum()
    }

    /// Validates and normalises a sweep or design job (`validated` calls
    /// it when either is present).
    pub(super) fn validated_sweep(self) -> Result<Spec, SpecError> {
        let mut c = Checker::default();
        let Some(sweep) = &self.sweep else {
            c.fail(
                "/design",
                "a design check runs a sweep: add `sweep` with the trains to check",
            );
            return Err(SpecError::Invalid(c.problems));
        };
        if let Some(d) = &self.design {
            let v = d.line_speed_kmh;
            if !(v.is_finite() && v > 0.0 && 1.2 * v <= super::validate::MAX_SPEED_KMH) {
                c.fail(
                    "/design/line_speed_kmh",
                    format!(
                        "must be > 0 with 1.2 x line speed <= {} km/h, got {v}",
                        super::validate::MAX_SPEED_KMH
                    ),
                );
            }
        }
        c.count("/sweep/trains", sweep.trains.len(), 1, MAX_SWEEP_TRAINS);
        match &sweep.speeds_kmh {
            None if self.design.is_none() => c.fail(
                "/sweep/speeds_kmh",
                "is required without `design` (whose line_speed_kmh gives the default \
                 144 km/h to 1.2 x line speed)",
            ),
            None => {}
            Some(SpeedsSpec::List(list)) => {
                for (i, &v) in list.iter().enumerate() {
                    check_speed(&mut c, &format!("/sweep/speeds_kmh/{i}"), v);
                }
            }
            Some(SpeedsSpec::Range { from, to, step }) => {
                check_speed(&mut c, "/sweep/speeds_kmh/from", *from);
                check_speed(&mut c, "/sweep/speeds_kmh/to", *to);
                if to < from {
                    c.fail(
                        "/sweep/speeds_kmh/to",
                        format!("must be >= from = {from}, got {to}"),
                    );
                }
                if !(step.is_finite() && *step > 0.0) {
                    c.fail("/sweep/speeds_kmh/step", format!("must be > 0, got {step}"));
                }
            }
        }
        if !c.problems.is_empty() {
            return Err(SpecError::Invalid(c.problems));
        }
        let speeds = self.sweep_speeds();
        c.count("/sweep/speeds_kmh", speeds.len(), 1, MAX_SWEEP_SPEEDS);
        let runs = speeds.len() * sweep.trains.len();
        if runs > MAX_SWEEP_RUNS {
            c.fail(
                "/sweep",
                format!("trains x speeds = {runs} runs exceeds {MAX_SWEEP_RUNS}"),
            );
        }
        if !c.problems.is_empty() {
            return Err(SpecError::Invalid(c.problems));
        }
        // Each train at its slowest and fastest speed as a single run (a
        // run's step count, the only thing speed changes, is monotone in it).
        let (lo, hi) = speeds
            .iter()
            .fold((f64::INFINITY, 0f64), |(lo, hi), &v| (lo.min(v), hi.max(v)));
        for t in 0..sweep.trains.len() {
            for v in [lo, hi] {
                let mut run = self.clone();
                run.sweep = None;
                run.design = None;
                run.train = sweep.trains[t].train.with_speed(v);
                if let Err(SpecError::Invalid(problems)) = run.validated() {
                    for p in problems {
                        let p = repoint(p, t, v);
                        if !c.problems.contains(&p) {
                            c.problems.push(p);
                        }
                    }
                }
            }
        }
        if !c.problems.is_empty() {
            return Err(SpecError::Invalid(c.problems));
        }
        let spec = self.normalise_sweep(speeds);
        let work = spec.sweep_work();
        if work > MAX_SWEEP_WORK {
            c.fail(
                "/sweep",
                format!(
                    "bridge DOFs * steps summed over the {runs} runs = {work:.3e} exceeds \
                     {MAX_SWEEP_WORK:e}: fewer trains or speeds, a coarser deck, or a larger dx"
                ),
            );
            return Err(SpecError::Invalid(c.problems));
        }
        Ok(spec)
    }

    fn normalise_sweep(mut self, speeds: Vec<f64>) -> Spec {
        let Some(mut sweep) = self.sweep.take() else {
            return self;
        };
        self.train = TrainSpec::default();
        self.bridge.thickness = Some(self.bridge.deck_thickness());
        self.bridge.width_thickness_ratio = None;
        if self.analysis.dt.is_none() {
            self.analysis.dx = Some(self.analysis.dx.unwrap_or(DEFAULT_DX));
        }
        for (t, train) in sweep.trains.iter_mut().enumerate() {
            let mut run = self.clone();
            run.train = train.train.clone();
            train.train = run.normalise().train;
            train
                .label
                .get_or_insert_with(|| format!("train {}", t + 1));
        }
        sweep.speeds_kmh = Some(SpeedsSpec::List(speeds));
        self.sweep = Some(sweep);
        self
    }
}

fn check_speed(c: &mut Checker, pointer: &str, v: f64) {
    let max = super::validate::MAX_SPEED_KMH;
    if !(v.is_finite() && v > 0.0 && v <= max) {
        c.fail(pointer, format!("must be in (0, {max}], got {v}"));
    }
}

/// A single run's problem as a problem of the sweep: `/train/...` is the
/// sweep train's, `/train/speed_kmh` the speeds'.
fn repoint(p: Problem, train: usize, speed: f64) -> Problem {
    if p.pointer == "/train/speed_kmh" {
        return Problem {
            pointer: "/sweep/speeds_kmh".to_owned(),
            detail: format!("{speed} km/h: {}", p.detail),
        };
    }
    match p.pointer.strip_prefix("/train") {
        Some(rest) => Problem {
            pointer: format!("/sweep/trains/{train}{rest}"),
            detail: p.detail,
        },
        None => p,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn problems(json: &str) -> Vec<Problem> {
        match Spec::parse(json.as_bytes()) {
            Err(SpecError::Invalid(p)) => p,
            other => panic!("expected 422 problems, got {other:?}"),
        }
    }

    fn round_trips(spec: &Spec) {
        let json = serde_json::to_vec(spec).unwrap();
        assert_eq!(&Spec::parse(&json).unwrap(), spec);
    }

    #[test]
    fn a_preset_train_is_expanded_in_the_spec_as_run() {
        let spec = Spec::parse(
            br#"{"bridge": {"model": "beam"},
                 "train": {"kind": "preset", "name": "HSLM-A1", "speed_kmh": 300}}"#,
        )
        .unwrap();
        let TrainSpec::MovingForces(t) = &spec.train else {
            panic!("HSLM-A1 is moving forces");
        };
        assert_eq!((t.axles.len(), t.speed_kmh), (50, 300.0));
        round_trips(&spec);
        let ice3 = Spec::parse(
            br#"{"bridge": {"model": "beam"}, "train": {"kind": "preset", "name": "ICE3"},
                 "irregularity": {"kind": "none"}}"#,
        )
        .unwrap();
        assert_eq!(ice3.train().car_count(), 8);
        round_trips(&ice3);
    }

    #[test]
    fn preset_errors_point_at_the_field() {
        let p =
            problems(r#"{"bridge": {"model": "beam"}, "train": {"kind": "preset", "name": "X"}}"#);
        assert_eq!(p[0].pointer, "/train/name");
        assert!(p[0].detail.contains("HSLM-A1"), "{}", p[0].detail);
        let p = problems(
            r#"{"bridge": {"model": "beam"}, "train": {"kind": "preset", "name": "ICE2", "axles": []}}"#,
        );
        assert_eq!(p[0].pointer, "/train/axles");
    }

    #[test]
    fn a_sweep_has_no_top_level_train_and_its_trains_no_speed() {
        let p = problems(
            r#"{"bridge": {"model": "beam"}, "train": {"cars": 2},
                "sweep": {"trains": [{"kind": "preset", "name": "ICE2"}], "speeds_kmh": [200]}}"#,
        );
        assert_eq!(p[0].pointer, "/train");
        let p = problems(
            r#"{"bridge": {"model": "beam"},
                "sweep": {"trains": [{"kind": "preset", "name": "ICE2", "speed_kmh": 200}],
                          "speeds_kmh": [200]}}"#,
        );
        assert_eq!(p[0].pointer, "/sweep/trains/0/speed_kmh");
        let p = problems(
            r#"{"bridge": {"model": "beam"}, "sweep": {"trains": [{"kind": "preset", "name": "ICE2"}]}}"#,
        );
        assert_eq!(p[0].pointer, "/sweep/speeds_kmh");
        let p = problems(
            r#"{"bridge": {"model": "beam"},
                "sweep": {"trains": [{"kind": "moving_forces", "axles": [{"offset": 0, "force": -1}]}],
                          "speeds_kmh": [200, 1200]}}"#,
        );
        let pointers: Vec<&str> = p.iter().map(|p| p.pointer.as_str()).collect();
        assert!(pointers.contains(&"/sweep/speeds_kmh/1"), "{pointers:?}");
    }

    #[test]
    fn a_design_sweep_runs_the_default_speeds_and_round_trips() {
        let spec = Spec::parse(
            br#"{"bridge": {"model": "beam"},
                 "sweep": {"trains": [{"kind": "preset", "name": "HSLM-A1"},
                                      {"kind": "preset", "name": "ICE3", "label": "Velaro"}]},
                 "irregularity": {"kind": "none"},
                 "design": {"line_speed_kmh": 250}}"#,
        )
        .unwrap();
        let speeds = spec.sweep_speeds();
        assert_eq!((speeds[0], *speeds.last().unwrap()), (144.0, 300.0));
        let runs = spec.sweep_runs();
        assert_eq!(runs.len(), 2 * speeds.len());
        assert_eq!(runs[speeds.len()].label, "Velaro");
        assert_eq!(runs[0].label, "HSLM-A1");
        round_trips(&spec);
        let json = serde_json::to_value(&spec).unwrap();
        assert!(json.get("train").is_none());
        assert!(json["sweep"]["trains"][0].get("speed_kmh").is_none());
        // A run is a valid single-run spec at its speed, dt = dx / v.
        let run = spec.sweep_run(1, 200.0);
        assert_eq!(run.train.speed_kmh(), 200.0);
        assert!((run.dt() - 0.05 / (200.0 / 3.6)).abs() < 1e-15);
        assert_eq!(run.clone().validated().unwrap(), run);
        let range = Spec::parse(
            br#"{"bridge": {"model": "beam"},
                 "sweep": {"trains": [{"kind": "preset", "name": "HSLM-A1"}],
                           "speeds_kmh": {"from": 145, "to": 420, "step": 5}}}"#,
        )
        .unwrap();
        assert_eq!(range.sweep_runs().len(), 56);
    }
}
