//! Engineering ranges: what a spec can still get wrong once every field is a
//! valid number of its kind (`validate.rs`). Two tiers:
//!
//! - refused (422, with a pointer) as not meant: a value no bridge has in the
//!   field's unit, the mark of a unit slip (GPa typed as Pa);
//! - warned: a value outside the range of real railway bridges and trains,
//!   and a time step too coarse for the frequencies the results claim to
//!   resolve. The job runs; the job resource and its results carry the
//!   warnings, computed from the spec as run by [`warnings`].

use serde::{Deserialize, Serialize};

use super::validate::Checker;
use super::{IrregularitySpec, Spec, TrainSpec};
use crate::design::{self, Edition};

/// A value that runs but is outside engineering ranges.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Warning {
    /// RFC 6901 pointer into the spec as run (the job resource's `spec`).
    pub pointer: String,
    /// What is unusual, the usual range and what was given.
    pub detail: String,
}

/// Softest deck accepted, Pa: rubber is about 1e6 Pa, timber 1e10 Pa, so a
/// smaller value is a modulus in GPa or MPa typed as Pa.
pub const MIN_YOUNGS_MODULUS: f64 = 1e6;
/// Lightest deck accepted, kg/m³: air is 1.2, the lightest timber about 150,
/// so a smaller value is a density in t/m³ typed as kg/m³.
pub const MIN_DENSITY: f64 = 10.0;

/// A time step resolves a frequency f when dt <= 1 / (STEPS_PER_PERIOD f).
const STEPS_PER_PERIOD: f64 = 10.0;

/// An engineering range of one field: typical values, for the message.
struct Range {
    lo: f64,
    hi: f64,
    unit: &'static str,
    typical: &'static str,
}

impl Range {
    /// Warns at `pointer` unless `lo <= v <= hi`.
    fn check(&self, pointer: &str, v: f64, out: &mut Vec<Warning>) {
        if !(self.lo..=self.hi).contains(&v) {
            let unit = self.unit;
            warn(
                out,
                pointer,
                format!(
                    "{v} {unit} is outside the usual range [{}, {}] {unit} ({}); check the \
                     value and its unit",
                    self.lo, self.hi, self.typical,
                ),
            );
        }
    }
}

fn warn(out: &mut Vec<Warning>, pointer: impl Into<String>, detail: String) {
    out.push(Warning {
        pointer: pointer.into(),
        detail,
    });
}

/// Refuses the values that cannot be meant (a field rule of `validate.rs`;
/// values that are not positive are refused there).
pub(super) fn refuse_unmeant(spec: &Spec, c: &mut Checker) {
    let b = &spec.bridge;
    if b.youngs_modulus > 0.0 && b.youngs_modulus < MIN_YOUNGS_MODULUS {
        c.fail(
            "/bridge/youngs_modulus",
            format!(
                "is in Pa and must be >= {MIN_YOUNGS_MODULUS:e}, got {}: no deck is that soft \
                 (for a modulus in GPa multiply by 1e9; concrete is about 3.4e10 Pa)",
                b.youngs_modulus
            ),
        );
    }
    if b.density > 0.0 && b.density < MIN_DENSITY {
        c.fail(
            "/bridge/density",
            format!(
                "is in kg/m³ and must be >= {MIN_DENSITY}, got {}: no deck is that light \
                 (for t/m³ multiply by 1000; concrete is about 2500 kg/m³)",
                b.density
            ),
        );
    }
}

/// The warnings of a valid spec (see the module docs), in field order. A
/// sweep's trains are its own (`sweep.rs`): of a sweep, the bridge, the
/// irregularity and the time step at its slowest speed (the coarsest `dt =
/// dx / v`) are checked.
pub(super) fn warnings(spec: &Spec) -> Vec<Warning> {
    let mut out = Vec::new();
    check_bridge(spec, &mut out);
    if spec.sweep.is_none() {
        check_train(spec, &mut out);
    }
    if let IrregularitySpec::Harmonic(h) = &spec.irregularity {
        HARMONIC_AMPLITUDE.check("/irregularity/amplitude", h.amplitude, &mut out);
    }
    if spec.sweep.is_none() {
        check_time_step(spec, "/analysis/dt", &mut out);
    } else if let Some(slowest) = spec.sweep_speeds().into_iter().reduce(f64::min) {
        let pointer = if spec.analysis.dt.is_some() {
            "/analysis/dt"
        } else {
            "/analysis/dx"
        };
        check_time_step(&spec.sweep_run(0, slowest), pointer, &mut out);
    }
    out
}

fn check_bridge(spec: &Spec, out: &mut Vec<Warning>) {
    let b = &spec.bridge;
    let fields = [
        (
            "/bridge/span_length",
            b.span_length,
            Range {
                lo: 2.0,
                hi: 150.0,
                unit: "m",
                typical: "railway spans are about 5 to 100 m",
            },
        ),
        (
            "/bridge/width",
            b.width,
            Range {
                lo: 2.0,
                hi: 40.0,
                unit: "m",
                typical: "about 5 m per track",
            },
        ),
        (
            "/bridge/youngs_modulus",
            b.youngs_modulus,
            Range {
                lo: 5e9,
                hi: 2.5e11,
                unit: "Pa",
                typical: "timber about 1e10, concrete 3e10 to 4.5e10, steel 2.1e11",
            },
        ),
        (
            "/bridge/poisson_ratio",
            b.poisson_ratio,
            Range {
                lo: 0.1,
                hi: 0.35,
                unit: "",
                typical: "concrete 0.2, steel 0.3",
            },
        ),
        (
            "/bridge/density",
            b.density,
            Range {
                lo: 300.0,
                hi: 10_000.0,
                unit: "kg/m³",
                typical: "timber about 500, concrete 2500, steel 7850",
            },
        ),
        (
            "/bridge/damping_ratio",
            b.damping_ratio,
            Range {
                lo: 0.0,
                hi: 0.1,
                unit: "",
                typical: "EN 1991-2 Table 6.6 gives 0.005 to 0.04",
            },
        ),
    ];
    for (pointer, v, range) in &fields {
        range.check(pointer, *v, out);
    }
    let slenderness = b.span_length / b.deck_thickness();
    if !(3.0..=50.0).contains(&slenderness) {
        warn(
            out,
            "/bridge/thickness",
            format!(
                "span_length / thickness = {slenderness:.3} is outside the usual range [3, 50] \
                 of decks (about 10 to 25 for railway bridges)"
            ),
        );
    }
}

fn check_train(spec: &Spec, out: &mut Vec<Warning>) {
    SPEED.check("/train/speed_kmh", spec.train.speed_kmh(), out);
    if let TrainSpec::MovingForces(t) = &spec.train {
        for (i, axle) in t.axles.iter().enumerate() {
            AXLE_FORCE.check(&format!("/train/axles/{i}/force"), axle.force, out);
        }
    }
}

/// A train's speed, km/h.
const SPEED: Range = Range {
    lo: 0.0,
    hi: 420.0,
    unit: "km/h",
    typical: "the fastest lines run at 350 km/h",
};

/// A downward axle force, N (a value in kN is below the range).
const AXLE_FORCE: Range = Range {
    lo: 1e3,
    hi: 3e5,
    unit: "N",
    typical: "railway axles carry 1e5 to 2.5e5 N; EN 1991-2 LM71: 2.5e5 N",
};

/// A harmonic rail irregularity, m.
const HARMONIC_AMPLITUDE: Range = Range {
    lo: 0.0,
    hi: 0.02,
    unit: "m",
    typical: "track geometry defects are a few mm",
};

/// The time step must resolve the highest frequency the bridge results
/// promise: a tenth of its period at most.
fn check_time_step(spec: &Spec, pointer: &str, out: &mut Vec<Warning>) {
    let band = AccelerationBand::of(spec);
    let dt = spec.dt();
    let needed = 1.0 / (STEPS_PER_PERIOD * band.upper);
    if dt > needed {
        warn(
            out,
            pointer,
            format!(
                "dt = {dt:.4e} s is coarser than a tenth of the period of {upper:.4} Hz, \
                 the highest frequency of the deck accelerations (EN 1990 A2.4.4.2.1: \
                 max(30 Hz, 1.5 f1, f3), f1 = {f1:.4} Hz for the span as a beam): give \
                 dt <= {needed:.4e} s, or dx <= {dx:.4e} m at this speed",
                upper = band.upper,
                f1 = band.f1,
                dx = needed * spec.speed(),
            ),
        );
    }
}

/// EN 1990 A2.4.4.2.1(4) ([`design::acceleration_band`]): deck
/// accelerations count every mode up to `max(30 Hz, 1.5 f1, f3)`, with `f_n`
/// the bending frequencies of one
/// simply supported span as an Euler–Bernoulli beam of rectangular section,
/// `f_n = n² π / (2 L²) sqrt(E I / (ρ A)) = n² π h / (2 L²) sqrt(E / (12 ρ))`
/// (an estimate for the plate, whose first bending modes are close to it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct AccelerationBand {
    /// Hz
    pub f1: f64,
    /// Hz
    pub upper: f64,
}

impl AccelerationBand {
    pub(super) fn of(spec: &Spec) -> Self {
        let b = &spec.bridge;
        let f1 = std::f64::consts::PI * b.deck_thickness() / (2.0 * b.span_length.powi(2))
            * (b.youngs_modulus / (12.0 * b.density)).sqrt();
        let f3 = 9.0 * f1;
        AccelerationBand {
            f1,
            upper: design::acceleration_band(Edition::default(), f1, f3).value,
        }
    }
}
