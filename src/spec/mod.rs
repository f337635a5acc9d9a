//! The job document (openapi.yaml, `JobSpec`): serde types with the paper's
//! defaults, parsed and validated once at the edge (`Spec::parse`).
//!
//! A `Spec` that `parse` returned is *normalised*: every default is filled in
//! (`thickness` is set and `width_thickness_ratio` cleared, `cars` is an
//! explicit list with all 11 parameters and the `type` of each car,
//! `analysis.dt` is set and `analysis.dx` cleared, moving-force axles are
//! sorted by offset), so that the solver never re-checks anything and the
//! serialised spec is the spec as run: parsing it again gives the same `Spec`.
//! `outputs.probes` stays `None` when not given ("the model's defaults").
//!
//! Deserialisation alone (`serde_json::from_*`) fills defaults and rejects
//! unknown fields everywhere but neither normalises nor validates; use
//! [`Spec::parse`] for a document, [`Spec::validated`] for a spec built in code.
//! [`Spec::parse`] takes objects only: serde's positional form of a derived
//! struct (an array of its fields in order) is refused where it appears.
//!
//! A valid spec may still be implausible: [`Spec::warnings`] lists the values
//! outside engineering ranges (`plausible.rs`).

mod de;
mod defaults;
mod derived;
mod limits;
mod normalise;
mod plausible;
mod sweep;
mod validate;

#[cfg(test)]
mod tests;

pub use defaults::{DEFAULT_DX, DEFAULT_THICKNESS};
pub use derived::JobSize;
pub use limits::{MAX_BRIDGE_WORK, MAX_PLATE_NODES_PER_SPAN, MAX_STEPS, MAX_STORED_VALUES};
pub use plausible::{MIN_DENSITY, MIN_YOUNGS_MODULUS, Warning};
pub use sweep::{
    DesignSpec, MAX_SWEEP_RUNS, MAX_SWEEP_WORK, SpeedsSpec, SweepRun, SweepSpec, SweepTrain,
};
pub use validate::{Problem, SpecError};

use serde::{Deserialize, Serialize};

/// A whole simulation job (openapi.yaml, `JobSpec`). `Serialize` is written by
/// hand (`sweep.rs`): a sweep job has no top-level `train`.
#[derive(Debug, Clone, PartialEq, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Spec {
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub name: Option<String>,
    pub bridge: BridgeSpec,
    #[serde(default)]
    pub track: TrackSpec,
    #[serde(default)]
    pub train: TrainSpec,
    #[serde(default)]
    pub irregularity: IrregularitySpec,
    #[serde(default)]
    pub analysis: AnalysisSpec,
    #[serde(default)]
    pub outputs: OutputsSpec,
    /// Every train of a list at every speed of a list (`sweep.rs`).
    #[serde(default)]
    pub sweep: Option<SweepSpec>,
    /// The inputs of a design check's verdicts (`sweep.rs`, `design`).
    #[serde(default)]
    pub design: Option<DesignSpec>,
}

/// `bridge.model`, the one field without a default.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum BridgeModelKind {
    Plate,
    Beam,
}

/// `bridge`: `spans` identical simply supported spans (MODEL.md, Bridge).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BridgeSpec {
    pub model: BridgeModelKind,
    #[serde(default = "defaults::spans")]
    pub spans: usize,
    /// m
    #[serde(default = "defaults::span_length")]
    pub span_length: f64,
    /// m
    #[serde(default = "defaults::width")]
    pub width: f64,
    /// m; at most one of `thickness` and `width_thickness_ratio` may be given
    /// (neither: 2.6 m). Normalised: always set.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thickness: Option<f64>,
    /// `W_t = width / thickness`. Normalised: always `None`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub width_thickness_ratio: Option<f64>,
    /// Pa
    #[serde(default = "defaults::youngs_modulus")]
    pub youngs_modulus: f64,
    #[serde(default = "defaults::poisson_ratio")]
    pub poisson_ratio: f64,
    /// kg/m³
    #[serde(default = "defaults::density")]
    pub density: f64,
    /// Damping ratio: of the two lowest modes (`rayleigh`) or of every mode
    /// (`modal`) (MODEL.md, Damping).
    #[serde(default = "defaults::damping_ratio")]
    pub damping_ratio: f64,
    #[serde(default)]
    pub damping_model: DampingModel,
    #[serde(default)]
    pub plate: PlateSpec,
    #[serde(default)]
    pub beam: BeamSpec,
}

/// `bridge.plate`: the RPIM discretisation (MODEL.md, RPIM shape functions).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct PlateSpec {
    /// Nodes along the span.
    pub nodes_x: usize,
    /// Nodes across the width.
    pub nodes_y: usize,
    /// `chi`: support half-size in nodal spacings.
    pub support_factor: f64,
    pub rbf_alpha: f64,
    pub rbf_q: f64,
    /// Gauss points per direction per background cell.
    pub gauss_points: usize,
    /// Shear-term quadrature: `full` (`gauss_points`) or `reduced` (one point
    /// per background cell, bending unchanged): selective reduced integration,
    /// the mitigation of shear locking for thin decks (width / h >~ 50).
    pub shear_integration: ShearIntegration,
}

/// `bridge.plate.shear_integration` (MODEL.md: shear locking of thin decks).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ShearIntegration {
    Full,
    Reduced,
}

/// `bridge.beam`: Hermite elements of the Euler–Bernoulli beam (MODEL.md, Beam model).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BeamSpec {
    pub elements_per_span: usize,
}

/// `track.rail_y`: lateral positions of the left and right contact lines, m.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct TrackSpec {
    pub rail_y: [f64; 2],
}

/// `train`, tagged by `kind` (`sprung` when absent). `Deserialize` is written
/// by hand (`de.rs`) so that the tag may be absent, unknown fields are
/// rejected per kind, and errors keep exact JSON pointers.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum TrainSpec {
    Sprung(SprungTrainSpec),
    MovingForces(MovingForcesSpec),
}

/// The paper's 6-DOF cars (MODEL.md, Train).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SprungTrainSpec {
    pub cars: CarsSpec,
    /// m, between the same points of consecutive cars.
    pub car_length: f64,
    pub speed_kmh: f64,
}

/// A paper formation by count (motor + (N - 2) trailers + motor; one motor car
/// for N = 1), or an explicit list. Normalised: always `List`.
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(untagged)]
pub enum CarsSpec {
    Count(usize),
    List(Vec<CarSpec>),
}

/// The paper's two car presets (MODEL.md, Train; paper Table 2).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CarType {
    Motor,
    Trailer,
}

/// One car: a preset (`type`, default trailer) with per-parameter overrides.
/// Normalised: `type` and every parameter set.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarSpec {
    #[serde(rename = "type", default, skip_serializing_if = "Option::is_none")]
    pub car_type: Option<CarType>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub m_c: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub j_c: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub m_t: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub j_t: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub m_w: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_s: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub k_p: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub c_p: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub l_c: Option<f64>,
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub l_t: Option<f64>,
}

/// Constant axle forces (MODEL.md, Moving forces). Normalised: `axles`
/// sorted by offset.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MovingForcesSpec {
    pub speed_kmh: f64,
    pub axles: Vec<AxleSpec>,
}

/// One moving axle force.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxleSpec {
    /// Distance behind the first axle, m (so the smallest offset is 0).
    pub offset: f64,
    /// Downward force, N.
    pub force: f64,
}

/// `irregularity`, tagged by `kind` (`german` when absent); `Deserialize` by
/// hand like [`TrainSpec`].
#[derive(Debug, Clone, PartialEq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum IrregularitySpec {
    German(GermanSpec),
    None,
    Harmonic(HarmonicSpec),
    Profile(ProfileSpec),
}

/// Low or high interference German spectrum (MODEL.md, Rail irregularity).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InterferenceLevel {
    Low,
    High,
}

/// Whether both rails share one generated profile.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RailsSpec {
    Identical,
    Independent,
}

/// German spectrum by the trigonometric series (MODEL.md, Rail irregularity).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GermanSpec {
    pub level: InterferenceLevel,
    pub seed: u64,
    /// Length of the generated profile, m, centred on the bridge.
    pub length: f64,
    /// rad/m
    pub omega_min: f64,
    /// rad/m
    pub omega_max: f64,
    pub bands: usize,
    pub rails: RailsSpec,
    /// Eq. (63); `null` for none, absent for the paper's (c = 0.7, 20 m).
    pub modulation: Option<ModulationSpec>,
}

/// `r(x) = amplitude cos(2 pi x / wavelength + phase)` on both rails.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct HarmonicSpec {
    /// m
    pub amplitude: f64,
    /// m
    pub wavelength: f64,
    /// rad
    pub phase: f64,
    /// Eq. (63); absent or `null` for none.
    pub modulation: Option<ModulationSpec>,
}

/// Measured samples `values[i]` at `start + i * spacing`, both rails.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProfileSpec {
    /// m
    pub start: f64,
    /// m
    pub spacing: f64,
    /// m
    pub values: Vec<f64>,
    /// Eq. (63); absent or `null` for none.
    pub modulation: Option<ModulationSpec>,
}

/// Paper Eq. (63): `sqrt(c)` on the bridge, half-sine transitions of `transition` m.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModulationSpec {
    pub c: f64,
    /// m
    pub transition: f64,
}

/// `bridge.damping_model`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DampingModel {
    /// `C = a M + b K` with `damping_ratio` at the two lowest modes.
    #[default]
    Rayleigh,
    /// `damping_ratio` in every mode (EN 1991-2 Table 6.6); `modal` solver only.
    Modal,
}

/// `analysis.solver`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolverKind {
    /// Every bridge DOF, the span's effective matrix factored once.
    Direct,
    /// The lowest modes of a span plus the quasi-static residual of the
    /// modes left out (see `solver::modal`).
    Modal,
}

/// `analysis.modal`: which modes the modal solver keeps. At most one field;
/// neither: every mode up to [`DEFAULT_MAX_FREQUENCY_HZ`].
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ModalSpec {
    /// Hz
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max_frequency_hz: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub modes: Option<usize>,
}

/// Highest frequency of the modes the modal solver keeps by default, Hz.
pub const DEFAULT_MAX_FREQUENCY_HZ: f64 = 100.0;

impl ModalSpec {
    fn is_default(&self) -> bool {
        *self == ModalSpec::default()
    }
}

/// `analysis`: time grid and Newmark parameters (MODEL.md, Time integration).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct AnalysisSpec {
    /// m travelled per step; at most one of `dx` and `dt` may be given
    /// (neither: dx = 0.05 m). Normalised: always `None`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dx: Option<f64>,
    /// s. Normalised: always set (`dx / v`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub dt: Option<f64>,
    /// m before the bridge where the first axle starts.
    pub lead_in: f64,
    /// m past the bridge where the last axle ends.
    pub lead_out: f64,
    /// s of free vibration after the lead-out.
    pub tail: f64,
    pub newmark_beta: f64,
    pub newmark_gamma: f64,
    pub solver: SolverKind,
    #[serde(skip_serializing_if = "ModalSpec::is_default")]
    pub modal: ModalSpec,
}

/// A point on the deck where displacement and acceleration are recorded.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ProbeSpec {
    pub span: usize,
    /// m from the start of the span
    pub x: f64,
    /// m across the deck
    pub y: f64,
}

/// `outputs`: what is recorded.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct OutputsSpec {
    /// `None`: the mid-span line of every span (the bridge model's default
    /// probes; see [`Spec::default_probe_count`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub probes: Option<Vec<ProbeSpec>>,
    /// Keep every k-th step.
    pub every: usize,
}

impl Spec {
    /// The values of a valid spec that run but are outside engineering
    /// ranges, and a time step too coarse for the deck accelerations
    /// (`plausible.rs`). Derived from the spec alone, so the job resource
    /// and the results of a job give the same list.
    pub fn warnings(&self) -> Vec<Warning> {
        plausible::warnings(self)
    }
}

/// The time grid of a run, derived from the spec (MODEL.md, Time integration).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeGrid {
    /// s
    pub dt: f64,
    /// Number of steps after the initial state.
    pub steps: usize,
    /// Position of the first axle at t = 0, m (`-lead_in`).
    pub start_position: f64,
    /// m/s
    pub speed: f64,
}
