//! What a run produces (openapi.yaml, `ResultsIndex`): the bodies of
//! `GET /v1/jobs/{id}/results`, `.../envelopes` and one `.../results/{series}` each.

use serde::{Deserialize, Serialize};

/// Everything a finished run returns.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimulationOutput {
    pub results: ResultsIndex,
    pub envelopes: Envelopes,
    pub series: Vec<Series>,
}

/// Body of `GET /v1/jobs/{id}/results`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ResultsIndex {
    /// Integration steps after the initial state.
    pub steps: usize,
    /// s
    pub dt: f64,
    /// Every k-th step is kept in the series.
    pub every: usize,
    /// Lowest natural frequencies of one span, Hz.
    pub frequencies_hz: Vec<f64>,
    pub rayleigh: RayleighCoefficients,
    /// What the modal solver kept; absent for `direct`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub modal: Option<ModalResults>,
    /// Names of the stored series.
    pub series: Vec<String>,
    pub summary: Summary,
    pub timing: Timing,
}

/// `C = a M + b K` (MODEL.md, Damping).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RayleighCoefficients {
    /// 1/s
    pub a: f64,
    /// s
    pub b: f64,
}

/// Peak values of a run (over every step, not only the kept ones). The contact
/// values describe the crossing: a contact point counts while it is on a span
/// (MODEL.md, Time integration); the `_whole_run` ones include the lead-in and
/// lead-out.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Most negative probe displacement, m (a deflection is negative).
    pub min_bridge_displacement: f64,
    /// m
    pub max_bridge_displacement: f64,
    /// m/s²
    pub max_abs_bridge_acceleration: f64,
    /// m/s²; `None` for a moving-force train.
    pub max_abs_carbody_acceleration: Option<f64>,
    /// Smallest wheel–rail contact force (static plus dynamic) of a wheel on
    /// the bridge, N.
    pub min_contact_force: f64,
    /// Largest contact force of a wheel on the bridge, N.
    pub max_contact_force: f64,
    /// Largest wheel load reduction `(P - Q) / P` of a wheel on the bridge.
    pub max_unloading_ratio: f64,
    /// Smallest contact force over the whole run, on the bridge or off, N.
    pub min_contact_force_whole_run: f64,
    /// N
    pub max_contact_force_whole_run: f64,
    pub max_unloading_ratio_whole_run: f64,
    /// Wheel lift-off (a contact force `<= 0`) anywhere in the run; `None`
    /// when every wheel stayed on the rail.
    pub contact_loss: Option<ContactLoss>,
}

/// Where and when wheels left the rail: the linear contact spring of the
/// model then pulls the wheel down, so the results past this point overstate
/// the contact (MODEL.md, Wheel–rail contact).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ContactLoss {
    /// Steps at which at least one contact force was `<= 0`.
    pub steps: usize,
    /// Contact points whose force was `<= 0` at least once.
    pub contacts: usize,
    /// First time a contact force was `<= 0`, s.
    pub first_t: f64,
    /// That contact point, as labelled in the `contact_force` series.
    pub first_contact: String,
    /// Whether that contact point was on the bridge then.
    pub first_on_bridge: bool,
}

/// The modes a modal run kept (`analysis.solver: "modal"`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModalResults {
    /// Modes kept per span.
    pub modes: usize,
    /// Their natural frequencies, Hz, increasing.
    pub frequencies_hz: Vec<f64>,
    /// Bridge accelerations are the modes' own: they cover `[0, this]` Hz
    /// (the highest mode kept).
    pub acceleration_band_hz: f64,
    /// Whether the quasi-static (residual) flexibility of the modes left out
    /// is in the displacements and the wheel–rail coupling.
    pub residual_flexibility: bool,
}

/// Whether a run built its bridge or reused one prepared before.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BridgeOrigin {
    #[default]
    Built,
    Reused,
}

/// Wall time of the phases of a run, s (zero for a phase a reused bridge skipped).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct Timing {
    pub assembly_s: f64,
    pub eigen_s: f64,
    /// The solver's constant operators: the factor and `Z` (direct), the
    /// modes and residual flexibility (modal).
    #[serde(default)]
    pub operators_s: f64,
    pub integration_s: f64,
    #[serde(default)]
    pub bridge: BridgeOrigin,
}

/// A point on the deck (span index, x within the span, y across), m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Probe {
    pub span: usize,
    pub x: f64,
    pub y: f64,
}

/// One time history: `t` and one column per probe, car or contact point.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Series {
    pub name: String,
    pub unit: String,
    /// s from the start of the run
    pub t: Vec<f64>,
    pub columns: Vec<Column>,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Column {
    pub label: String,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub probe: Option<Probe>,
    pub values: Vec<f64>,
}

/// Body of `GET /v1/jobs/{id}/envelopes`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Envelopes {
    pub probes: Vec<ProbeEnvelope>,
    pub cars: Vec<CarEnvelope>,
    pub contact: ContactEnvelope,
}

#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ProbeEnvelope {
    pub probe: Probe,
    pub displacement: Extremes,
    pub acceleration: Extremes,
}

/// Minimum and maximum over time and when they occur.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Extremes {
    pub min: f64,
    pub t_min: f64,
    pub max: f64,
    pub t_max: f64,
}

#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CarEnvelope {
    pub car: usize,
    /// m/s²
    pub max_abs_acceleration: f64,
}

/// The contact forces of the wheels on the bridge (as in [`Summary`]).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactEnvelope {
    /// N
    pub min_force: f64,
    pub max_unloading_ratio: f64,
}

/// Names of the series every run stores, in this order.
pub const SERIES: [(&str, &str); 4] = [
    ("bridge_displacement", "m"),
    ("bridge_acceleration", "m/s^2"),
    ("carbody_acceleration", "m/s^2"),
    ("contact_force", "N"),
];

impl Series {
    /// The CSV body (openapi.yaml): a header `t,<label>,...` and one row per kept
    /// step; numbers in Rust's shortest round-trip form.
    pub fn write_csv(&self, out: &mut impl std::io::Write) -> std::io::Result<()> {
        write!(out, "t")?;
        for column in &self.columns {
            write!(out, ",{}", column.label)?;
        }
        writeln!(out)?;
        for (k, t) in self.t.iter().enumerate() {
            write!(out, "{t}")?;
            for column in &self.columns {
                write!(out, ",{}", column.values[k])?;
            }
            writeln!(out)?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn csv_has_a_header_and_one_row_per_sample() {
        let series = Series {
            name: "bridge_displacement".into(),
            unit: "m".into(),
            t: vec![0.0, 0.5],
            columns: vec![
                Column {
                    label: "a".into(),
                    probe: None,
                    values: vec![1.0, -2.5e-5],
                },
                Column {
                    label: "b".into(),
                    probe: None,
                    values: vec![0.0, 3.0],
                },
            ],
        };
        let mut out = Vec::new();
        series.write_csv(&mut out).unwrap();
        assert_eq!(
            String::from_utf8(out).unwrap(),
            "t,a,b\n0,1,0\n0.5,-0.000025,3\n"
        );
    }
}
