//! Recording of time histories, envelopes and peak values during a run
//! (MODEL.md, "Results a user expects").

use super::output::{
    CarEnvelope, Column, ContactEnvelope, ContactLoss, Envelopes, Extremes, Probe, ProbeEnvelope,
    SERIES, Series, Summary,
};
use crate::model::train::{ContactPoint, Train};

/// Running minimum and maximum of one signal.
#[derive(Debug, Clone, Copy)]
struct Tracker {
    min: f64,
    t_min: f64,
    max: f64,
    t_max: f64,
}

impl Tracker {
    fn new() -> Self {
        Self {
            min: f64::INFINITY,
            t_min: 0.0,
            max: f64::NEG_INFINITY,
            t_max: 0.0,
        }
    }

    fn push(&mut self, t: f64, value: f64) {
        if value < self.min {
            self.min = value;
            self.t_min = t;
        }
        if value > self.max {
            self.max = value;
            self.t_max = t;
        }
    }

    fn extremes(&self) -> Extremes {
        Extremes {
            min: self.min,
            t_min: self.t_min,
            max: self.max,
            t_max: self.t_max,
        }
    }

    fn max_abs(&self) -> f64 {
        self.min.abs().max(self.max.abs())
    }
}

/// One sample of every recorded quantity at time `t`.
pub struct Sample<'a> {
    pub t: f64,
    pub probe_displacement: &'a [f64],
    pub probe_acceleration: &'a [f64],
    pub carbody_acceleration: &'a [f64],
    pub contact_force: &'a [f64],
    /// Whether each contact point is on a span at `t`.
    pub contact_on_bridge: &'a [bool],
}

/// Extremes of the contact forces and the largest unloading ratio `(P - Q) / P`
/// (MODEL.md, Results a user expects) over some of the samples, kept per
/// contact point: `P` is constant per point, so its largest ratio is that
/// of its smallest force, and a step costs no division.
#[derive(Debug, Clone)]
struct ContactTracker {
    min: Vec<f64>,
    max: Vec<f64>,
}

impl ContactTracker {
    fn new(contacts: usize) -> Self {
        Self {
            min: vec![f64::INFINITY; contacts],
            max: vec![f64::NEG_INFINITY; contacts],
        }
    }

    fn push(&mut self, c: usize, q: f64) {
        self.min[c] = self.min[c].min(q);
        self.max[c] = self.max[c].max(q);
    }

    fn is_empty(&self) -> bool {
        self.min() > self.max()
    }

    fn min(&self) -> f64 {
        self.min.iter().copied().fold(f64::INFINITY, f64::min)
    }

    fn max(&self) -> f64 {
        self.max.iter().copied().fold(f64::NEG_INFINITY, f64::max)
    }

    /// Largest `(P - Q) / P` over the points with `P > 0`.
    fn max_unloading(&self, static_forces: &[f64]) -> f64 {
        self.min
            .iter()
            .zip(static_forces)
            .filter(|&(q, &p)| p > 0.0 && q.is_finite())
            .map(|(&q, &p)| (p - q) / p)
            .fold(f64::NEG_INFINITY, f64::max)
    }
}

/// Wheel lift-off seen so far: which points had a force `<= 0` and when first.
#[derive(Debug, Clone)]
struct LossTracker {
    lost: Vec<bool>,
    steps: usize,
    first: Option<(f64, usize, bool)>,
}

/// `car0 axle0 left`, … (openapi.yaml, `ResultsIndex`); `axle0 left` for moving forces.
pub fn contact_labels<'a>(
    train: &Train,
    points: impl IntoIterator<Item = &'a ContactPoint>,
) -> Vec<String> {
    let mut first_axle_of_car: Vec<Option<usize>> = vec![None; train.car_count()];
    points
        .into_iter()
        .map(|p| match p.bogie {
            Some(b) => {
                let first = *first_axle_of_car[b.car].get_or_insert(p.axle);
                format!("car{} axle{} {}", b.car, p.axle - first, p.rail.label())
            }
            None => format!("axle{} {}", p.axle, p.rail.label()),
        })
        .collect()
}

/// A probe's column label, `span0 x=16 y=1.857`: positions to the millimetre,
/// so that a grid coordinate such as 13/7 m fits a legend.
fn probe_label(p: &Probe) -> String {
    format!(
        "span{} x={} y={}",
        p.span,
        millimetres(p.x),
        millimetres(p.y)
    )
}

/// Metres rounded to 1 mm, without trailing zeros (`16`, `1.857`, `0.5`).
fn millimetres(metres: f64) -> String {
    let rounded = format!("{metres:.3}");
    let trimmed = rounded.trim_end_matches('0').trim_end_matches('.');
    match trimmed {
        "-0" => "0".to_string(),
        _ => trimmed.to_string(),
    }
}

/// Keeps every `every`-th sample and the extremes of all of them.
pub struct Recorder {
    every: usize,
    probes: Vec<Probe>,
    probe_labels: Vec<String>,
    contact_labels: Vec<String>,
    /// Static force of each contact point, N, for the unloading ratio.
    static_forces: Vec<f64>,
    t: Vec<f64>,
    columns: [Vec<Vec<f64>>; 4],
    displacement: Vec<Tracker>,
    acceleration: Vec<Tracker>,
    carbody: Vec<Tracker>,
    /// Contact points while on a span: the crossing.
    on_bridge: ContactTracker,
    /// Every contact point over the whole run, lead-in and lead-out included.
    whole_run: ContactTracker,
    loss: LossTracker,
    samples: usize,
}

impl Recorder {
    pub fn new(
        every: usize,
        probes: Vec<Probe>,
        cars: usize,
        contact_labels: Vec<String>,
        static_forces: Vec<f64>,
    ) -> Self {
        let probe_labels = probes.iter().map(probe_label).collect();
        let n = [probes.len(), probes.len(), cars, contact_labels.len()];
        Self {
            every: every.max(1),
            displacement: vec![Tracker::new(); probes.len()],
            acceleration: vec![Tracker::new(); probes.len()],
            carbody: vec![Tracker::new(); cars],
            on_bridge: ContactTracker::new(contact_labels.len()),
            whole_run: ContactTracker::new(contact_labels.len()),
            loss: LossTracker {
                lost: vec![false; contact_labels.len()],
                steps: 0,
                first: None,
            },
            probes,
            probe_labels,
            contact_labels,
            static_forces,
            t: Vec::new(),
            columns: n.map(|k| vec![Vec::new(); k]),
            samples: 0,
        }
    }

    /// Records step `step` (0 is the initial state).
    pub fn push(&mut self, step: usize, s: &Sample<'_>) {
        for (tracker, &v) in self.displacement.iter_mut().zip(s.probe_displacement) {
            tracker.push(s.t, v);
        }
        for (tracker, &v) in self.acceleration.iter_mut().zip(s.probe_acceleration) {
            tracker.push(s.t, v);
        }
        for (tracker, &v) in self.carbody.iter_mut().zip(s.carbody_acceleration) {
            tracker.push(s.t, v);
        }
        let mut lift_off = false;
        for (c, &q) in s.contact_force.iter().enumerate() {
            let on_bridge = s.contact_on_bridge[c];
            self.whole_run.push(c, q);
            if on_bridge {
                self.on_bridge.push(c, q);
            }
            if q <= 0.0 {
                lift_off = true;
                self.loss.lost[c] = true;
                self.loss.first.get_or_insert((s.t, c, on_bridge));
            }
        }
        self.loss.steps += usize::from(lift_off);
        self.samples += 1;
        if !step.is_multiple_of(self.every) {
            return;
        }
        self.t.push(s.t);
        let values = [
            s.probe_displacement,
            s.probe_acceleration,
            s.carbody_acceleration,
            s.contact_force,
        ];
        for (columns, values) in self.columns.iter_mut().zip(values) {
            for (column, &v) in columns.iter_mut().zip(values) {
                column.push(v);
            }
        }
    }

    /// Records contact forces that are constant over the run (a moving-force
    /// run's static loads), after every step was pushed without any:
    /// `forces[c]` at every sample, `ever_on_bridge[c]` whether point `c`
    /// was on a span at some sample, `on_bridge_first[c]` whether at the
    /// first. The same series, envelopes and summary as pushing `forces`
    /// with every sample, without a push per point and sample.
    pub fn constant_contacts(
        &mut self,
        forces: &[f64],
        ever_on_bridge: &[bool],
        on_bridge_first: &[bool],
    ) {
        let recorded = self.t.len();
        let first_t = self.t.first().copied().unwrap_or(0.0);
        // No sample, nothing to track (the columns are empty too).
        if self.samples > 0 {
            for (c, &q) in forces.iter().enumerate() {
                self.whole_run.push(c, q);
                if ever_on_bridge[c] {
                    self.on_bridge.push(c, q);
                }
                if q <= 0.0 {
                    self.loss.lost[c] = true;
                    self.loss
                        .first
                        .get_or_insert((first_t, c, on_bridge_first[c]));
                    self.loss.steps = self.samples;
                }
            }
        }
        for (column, &q) in self.columns[3].iter_mut().zip(forces) {
            *column = vec![q; recorded];
        }
    }

    /// Makes room for `steps` steps after the initial state, so that the
    /// series never move while they grow.
    pub fn reserve(&mut self, steps: usize) {
        let samples = steps / self.every + 1;
        self.t.reserve(samples);
        for column in self.columns.iter_mut().flatten() {
            column.reserve(samples);
        }
    }

    /// The four series of `SERIES`, the envelopes and the summary.
    pub fn finish(self) -> (Vec<Series>, Envelopes, Summary) {
        let Recorder {
            probes,
            probe_labels,
            contact_labels,
            static_forces,
            t,
            columns,
            displacement,
            acceleration,
            carbody,
            on_bridge,
            whole_run,
            loss,
            ..
        } = self;
        // No wheel on a span happens only for a run that never reaches the
        // bridge (a valid spec always carries the train across): then the
        // crossing is the whole run.
        let crossing = if on_bridge.is_empty() {
            &whole_run
        } else {
            &on_bridge
        };
        let car_labels: Vec<String> = (0..carbody.len()).map(|c| format!("car{c}")).collect();
        let labels = [&probe_labels, &probe_labels, &car_labels, &contact_labels];
        let series = SERIES
            .iter()
            .zip(columns)
            .zip(labels)
            .enumerate()
            .map(|(k, ((&(name, unit), columns), labels))| Series {
                name: name.to_string(),
                unit: unit.to_string(),
                t: t.clone(),
                columns: columns
                    .into_iter()
                    .zip(labels)
                    .enumerate()
                    .map(|(i, (values, label))| Column {
                        label: label.clone(),
                        probe: (k < 2).then(|| probes[i]),
                        values,
                    })
                    .collect(),
            })
            .collect();
        let fold = |trackers: &[Tracker],
                    f: fn(&Tracker) -> f64,
                    pick: fn(f64, f64) -> f64,
                    init| { trackers.iter().map(f).fold(init, pick) };
        let summary = Summary {
            min_bridge_displacement: fold(&displacement, |t| t.min, f64::min, f64::INFINITY),
            max_bridge_displacement: fold(&displacement, |t| t.max, f64::max, f64::NEG_INFINITY),
            max_abs_bridge_acceleration: fold(&acceleration, Tracker::max_abs, f64::max, 0.0),
            max_abs_carbody_acceleration: (!carbody.is_empty())
                .then(|| fold(&carbody, Tracker::max_abs, f64::max, 0.0)),
            min_contact_force: crossing.min(),
            max_contact_force: crossing.max(),
            max_unloading_ratio: crossing.max_unloading(&static_forces),
            min_contact_force_whole_run: whole_run.min(),
            max_contact_force_whole_run: whole_run.max(),
            max_unloading_ratio_whole_run: whole_run.max_unloading(&static_forces),
            contact_loss: loss.first.map(|(t, c, on_bridge)| ContactLoss {
                steps: loss.steps,
                contacts: loss.lost.iter().filter(|&&l| l).count(),
                first_t: t,
                first_contact: contact_labels[c].clone(),
                first_on_bridge: on_bridge,
            }),
        };
        let envelopes = Envelopes {
            probes: probes
                .iter()
                .enumerate()
                .map(|(i, &probe)| ProbeEnvelope {
                    probe,
                    displacement: displacement[i].extremes(),
                    acceleration: acceleration[i].extremes(),
                })
                .collect(),
            cars: carbody
                .iter()
                .enumerate()
                .map(|(car, t)| CarEnvelope {
                    car,
                    max_abs_acceleration: t.max_abs(),
                })
                .collect(),
            contact: ContactEnvelope {
                min_force: crossing.min(),
                max_unloading_ratio: crossing.max_unloading(&static_forces),
            },
        };
        (series, envelopes, summary)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Constant forces recorded once give what pushing them with every
    /// sample gives: the columns at the kept samples, the trackers on and
    /// off the bridge, and a lift-off (a force `<= 0`) from the first sample.
    #[test]
    fn constant_contacts_record_what_pushing_them_every_sample_records() {
        let probes = vec![Probe {
            span: 0,
            x: 16.0,
            y: 0.0,
        }];
        let labels = vec![
            "axle0 left".to_string(),
            "axle1 left".into(),
            "axle2 left".into(),
        ];
        for forces in [vec![1.0e5, 2.0e5, 3.0e5], vec![1.0e5, -5.0, 0.0]] {
            let new = || Recorder::new(3, probes.clone(), 0, labels.clone(), forces.clone());
            let (mut pushed, mut once) = (new(), new());
            let (mut ever, mut first) = (vec![false; 3], vec![false; 3]);
            for step in 0..10 {
                let t = 0.01 * step as f64;
                // Point 0 is on the bridge from step 4, point 1 throughout,
                // point 2 never.
                let on = [step >= 4, true, false];
                for c in 0..3 {
                    ever[c] |= on[c];
                    if step == 0 {
                        first[c] = on[c];
                    }
                }
                let (u, a) = ([1e-3 * step as f64], [0.1 * (step % 3) as f64]);
                let sample = |contact_force, contact_on_bridge| Sample {
                    t,
                    probe_displacement: &u,
                    probe_acceleration: &a,
                    carbody_acceleration: &[],
                    contact_force,
                    contact_on_bridge,
                };
                pushed.push(step, &sample(&forces, &on));
                once.push(step, &sample(&[], &[]));
            }
            once.constant_contacts(&forces, &ever, &first);
            let (pushed, once) = (pushed.finish(), once.finish());
            assert_eq!(once, pushed, "{forces:?}");
            assert_eq!(once.0[3].columns[1].values, vec![forces[1]; 4]);
        }
    }

    #[test]
    fn probe_labels_are_rounded_to_the_millimetre() {
        let label = |x, y| probe_label(&Probe { span: 1, x, y });
        assert_eq!(label(16.0, 13.0 / 7.0), "span1 x=16 y=1.857");
        assert_eq!(label(16.0, 0.0), "span1 x=16 y=0");
        assert_eq!(label(8.25, 6.5), "span1 x=8.25 y=6.5");
        assert_eq!(label(1.0006, -0.0001), "span1 x=1.001 y=0");
        assert_eq!(label(32.0, 12.9999), "span1 x=32 y=13");
    }
}
