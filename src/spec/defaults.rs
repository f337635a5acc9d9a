//! The paper's numerical example as defaults (API.md, "Job spec").

use super::*;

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
            dx: Some(0.05),
            dt: None,
            lead_in: 150.0,
            lead_out: 150.0,
            tail: 0.0,
            newmark_beta: 0.25,
            newmark_gamma: 0.5,
            solver: SolverKind::Direct,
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
            spans: 1,
            span_length: 32.0,
            width: 13.0,
            thickness: Some(2.6),
            width_thickness_ratio: None,
            youngs_modulus: 3.451e10,
            poisson_ratio: 0.2,
            density: 2650.0,
            damping_ratio: 0.05,
            plate: PlateSpec::default(),
            beam: BeamSpec::default(),
        }
    }
}

impl Spec {
    /// The paper's numerical example with the given bridge model.
    pub fn paper(model: BridgeModelKind) -> Self {
        Self {
            name: None,
            bridge: BridgeSpec::paper(model),
            track: TrackSpec::default(),
            train: TrainSpec::default(),
            irregularity: IrregularitySpec::default(),
            analysis: AnalysisSpec::default(),
            outputs: OutputsSpec::default(),
        }
    }
}
