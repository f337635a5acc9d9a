//! How close two runs of the same spec are, in the measures of issue 9
//! (modal against direct): each relative to the reference run's own scale.

use crate::solver::SimulationOutput;
use crate::sweep::low_pass_zero_phase;

/// The worst of each measure over probes, cars and contact points.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Agreement {
    /// `max_t |u - u_ref| / max_t |u_ref|`, worst probe.
    pub displacement: f64,
    /// `|max_t |a| - max_t |a_ref|| / max_t |a_ref|`, worst probe.
    pub bridge_acceleration_peak: f64,
    /// The same for the carbody accelerations, worst car (0 without cars).
    pub carbody_acceleration_peak: f64,
    /// `max_t |Q - Q_ref| / max_t |Q_ref - P|`, worst contact point (`P`
    /// its static force, `Q - P` the dynamic part).
    pub contact_force: f64,
}

fn peak(values: &[f64]) -> f64 {
    values.iter().fold(0.0, |m, v| m.max(v.abs()))
}

fn largest_difference(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).fold(0.0, |m, (x, y)| m.max((x - y).abs()))
}

/// `run` against `reference` (the same spec, so the same series layout);
/// `static_forces[c]` is `P` of contact column `c` (`Train::contact_points`).
pub fn agreement(
    run: &SimulationOutput,
    reference: &SimulationOutput,
    static_forces: &[f64],
) -> Agreement {
    let series = |out: &'_ SimulationOutput, name: &str| -> Vec<Vec<f64>> {
        out.series
            .iter()
            .find(|s| s.name == name)
            .map(|s| s.columns.iter().map(|c| c.values.clone()).collect())
            .unwrap_or_default()
    };
    let worst = |name: &str, measure: &dyn Fn(&[f64], &[f64]) -> f64| {
        series(run, name)
            .iter()
            .zip(&series(reference, name))
            .map(|(a, b)| measure(a, b))
            .fold(0.0, f64::max)
    };
    let peak_ratio = |a: &[f64], b: &[f64]| {
        let p = peak(b);
        if p == 0.0 {
            0.0
        } else {
            (peak(a) - p).abs() / p
        }
    };
    let contact_force = series(run, "contact_force")
        .iter()
        .zip(&series(reference, "contact_force"))
        .zip(static_forces)
        .map(|((a, b), &p)| {
            let scale = b.iter().fold(0.0, |m: f64, v| m.max((v - p).abs()));
            if scale == 0.0 {
                0.0
            } else {
                largest_difference(a, b) / scale
            }
        })
        .fold(0.0, f64::max);
    Agreement {
        displacement: worst("bridge_displacement", &|a, b| {
            let p = peak(b);
            if p == 0.0 {
                0.0
            } else {
                largest_difference(a, b) / p
            }
        }),
        bridge_acceleration_peak: worst("bridge_acceleration", &peak_ratio),
        carbody_acceleration_peak: worst("carbody_acceleration", &peak_ratio),
        contact_force,
    }
}

/// [`agreement`] with the bridge accelerations and contact forces of both
/// runs low-passed at `band_hz` first (`low_pass_zero_phase`): the measures
/// within the band a modal run's accelerations cover
/// (`results.modal.acceleration_band_hz`). Displacements and carbody
/// accelerations are compared as they are.
pub fn agreement_in_band(
    run: &SimulationOutput,
    reference: &SimulationOutput,
    static_forces: &[f64],
    band_hz: f64,
) -> Agreement {
    let filtered = |out: &SimulationOutput| {
        let mut out = out.clone();
        let dt = out.results.dt * out.results.every as f64;
        for s in &mut out.series {
            if s.name == "bridge_acceleration" || s.name == "contact_force" {
                for c in &mut s.columns {
                    c.values = low_pass_zero_phase(&c.values, dt, band_hz);
                }
            }
        }
        out
    };
    agreement(&filtered(run), &filtered(reference), static_forces)
}
