//! The paper's numerical example as defaults (openapi.yaml, `JobSpec`).
//!
//! Two defaults depend on what else was given and are filled in by
//! normalisation instead: `bridge.thickness` ([`DEFAULT_THICKNESS`] unless
//! `width_thickness_ratio` is given) and `analysis.dx` ([`DEFAULT_DX`] unless
//! `dt` is given).

use super::*;

/// Deck thickness when neither `thickness` nor `width_thickness_ratio` is
/// given: the paper's W_t = 5 on its 13 m deck, m. A fixed thickness (not a
/// fixed ratio), so changing only `width` keeps the same deck depth.
pub const DEFAULT_THICKNESS: f64 = 2.6;

/// Distance travelled per step when neither `dx` nor `dt` is given (the
/// paper's 0.05 m, i.e. dt = 6e-4 s at 300 km/h), m.
pub const DEFAULT_DX: f64 = 0.05;

// Field defaults of `BridgeSpec` (it has no `Default`: `model` is required).
pub(super) fn spans() -> usize {
    1
}
pub(super) fn span_length() -> f64 {
    32.0
}
pub(super) fn width() -> f64 {
    13.0
}
pub(super) fn youngs_modulus() -> f64 {
    3.451e10
}
pub(super) fn poisson_ratio() -> f64 {
    0.2
}
pub(super) fn density() -> f64 {
    2650.0
}
pub(super) fn damping_ratio() -> f64 {
    0.05
}

impl Default for TrackSpec {
    fn default() -> Self {
        Self { rail_y: [2.5, 4.0] }
    }
}

impl Default for TrainSpec {
    fn default() -> Self {
        TrainSpec::Sprung(SprungTrainSpec::default())
    }
}

impl Default for SprungTrainSpec {
    fn default() -> Self {
        Self {
            cars: CarsSpec::Count(4),
            car_length: 25.0,
            speed_kmh: 300.0,
        }
    }
}

impl Default for MovingForcesSpec {
    /// No axles: a `moving_forces` train must list them (validation says so).
    fn default() -> Self {
        Self {
            speed_kmh: SprungTrainSpec::default().speed_kmh,
            axles: Vec::new(),
        }
    }
}

impl Default for IrregularitySpec {
    fn default() -> Self {
        IrregularitySpec::German(GermanSpec::default())
    }
}

impl Default for GermanSpec {
    fn default() -> Self {
        Self {
            level: InterferenceLevel::Low,
            seed: 1,
            length: 1000.0,
            omega_min: 0.05,
            omega_max: 0.3,
            bands: 1000,
            rails: RailsSpec::Identical,
            modulation: Some(ModulationSpec::default()),
        }
    }
}

impl Default for HarmonicSpec {
    /// The documented example: 1 mm at 20 m wavelength, unmodulated.
    fn default() -> Self {
        Self {
            amplitude: 0.001,
            wavelength: 20.0,
            phase: 0.0,
            modulation: None,
        }
    }
}

impl Default for ProfileSpec {
    /// No samples: a `profile` must give its `values` (validation says so).
    fn default() -> Self {
        Self {
            start: -200.0,
            spacing: 0.25,
            values: Vec::new(),
            modulation: None,
        }
    }
}

impl Default for ModulationSpec {
    fn default() -> Self {
        Self {
            c: 0.7,
            transition: 20.0,
        }
    }
}

impl Default for AnalysisSpec {
    fn default() -> Self {
        Self {
            dx: Some(DEFAULT_DX),
            dt: None,
            lead_in: 150.0,
            lead_out: 150.0,
            tail: 0.0,
            newmark_beta: 0.25,
            newmark_gamma: 0.5,
            solver: SolverKind::Direct,
            modal: ModalSpec::default(),
        }
    }
}

impl Default for OutputsSpec {
    fn default() -> Self {
        Self {
            probes: None,
            every: 1,
        }
    }
}

impl Default for PlateSpec {
    fn default() -> Self {
        Self {
            nodes_x: 65,
            nodes_y: 27,
            support_factor: 2.4,
            rbf_alpha: 1.0,
            rbf_q: 1.03,
            gauss_points: 4,
            shear_integration: ShearIntegration::Full,
        }
    }
}

impl Default for BeamSpec {
    fn default() -> Self {
        Self {
            elements_per_span: 64,
        }
    }
}

impl BridgeSpec {
    /// The paper's deck with the given model: one 32 m span, 13 m wide, W_t = 5.
    pub fn paper(model: BridgeModelKind) -> Self {
        Self {
            model,
            spans: spans(),
            span_length: span_length(),
            width: width(),
            thickness: Some(DEFAULT_THICKNESS),
            width_thickness_ratio: None,
            youngs_modulus: youngs_modulus(),
            poisson_ratio: poisson_ratio(),
            density: density(),
            damping_ratio: damping_ratio(),
            damping_model: DampingModel::default(),
            plate: PlateSpec::default(),
            beam: BeamSpec::default(),
        }
    }
}

impl Spec {
    /// The paper's numerical example with the given bridge model, as the
    /// defaults read (not normalised: `dx` set, `cars` a count; see
    /// [`Spec::validated`]).
    pub fn paper(model: BridgeModelKind) -> Self {
        Self {
            name: None,
            bridge: BridgeSpec::paper(model),
            track: TrackSpec::default(),
            train: TrainSpec::default(),
            irregularity: IrregularitySpec::default(),
            analysis: AnalysisSpec::default(),
            outputs: OutputsSpec::default(),
            sweep: None,
            design: None,
        }
    }
}
