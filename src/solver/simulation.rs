//! The typed façade: a validated [`Spec`] in, a [`SimulationOutput`] out.

use std::time::Instant;

use super::coupled::{Problem, integrate};
use super::damping::rayleigh_coefficients;
use super::eigen::lowest_circular_frequencies;
use super::newmark::Newmark;
use super::output::{Probe, ResultsIndex, SERIES, SimulationOutput, Timing};
use super::{Control, SolveError};
use crate::model::beam::{BeamParameters, BeamSpan};
use crate::model::bridge::SpanModel;
use crate::model::irregularity::{InterferenceLevel, Modulation, RailIrregularity};
use crate::model::plate::{PlateParameters, PlateSpan};
use crate::spec::{
    BridgeModelKind, IrregularitySpec, ModulationSpec, RailsSpec, ShearIntegration, Spec,
};

/// How many natural frequencies of a span are reported.
const REPORTED_FREQUENCIES: usize = 6;

/// The span model a spec describes.
pub fn span_model(spec: &Spec) -> Result<Box<dyn SpanModel>, SolveError> {
    let b = &spec.bridge;
    let thickness = b
        .thickness
        .expect("a normalised spec always carries the thickness");
    Ok(match b.model {
        BridgeModelKind::Beam => Box::new(BeamSpan::new(BeamParameters::rectangular(
            b.span_length,
            b.width,
            thickness,
            b.youngs_modulus,
            b.density,
            b.beam.elements_per_span,
        ))),
        BridgeModelKind::Plate => Box::new(PlateSpan::new(PlateParameters {
            length: b.span_length,
            width: b.width,
            thickness,
            youngs_modulus: b.youngs_modulus,
            poisson_ratio: b.poisson_ratio,
            density: b.density,
            nodes_x: b.plate.nodes_x,
            nodes_y: b.plate.nodes_y,
            support_factor: b.plate.support_factor,
            rbf_alpha: b.plate.rbf_alpha,
            rbf_q: b.plate.rbf_q,
            gauss_points: b.plate.gauss_points,
            reduced_shear: b.plate.shear_integration == ShearIntegration::Reduced,
        })?),
    })
}

/// The rail irregularity a spec describes (MODEL.md, Rail irregularity).
pub fn rail_irregularity(spec: &Spec) -> Result<RailIrregularity, SolveError> {
    let bridge_length = spec.bridge_length();
    let modulation = |m: &Option<ModulationSpec>| {
        m.map(|m| Modulation {
            c: m.c,
            transition: m.transition,
            bridge_length,
        })
    };
    Ok(match &spec.irregularity {
        IrregularitySpec::None => RailIrregularity::none(),
        IrregularitySpec::German(g) => RailIrregularity::german(
            match g.level {
                crate::spec::InterferenceLevel::Low => InterferenceLevel::Low,
                crate::spec::InterferenceLevel::High => InterferenceLevel::High,
            },
            g.seed,
            g.omega_min,
            g.omega_max,
            g.bands,
            g.rails == RailsSpec::Independent,
            modulation(&g.modulation),
        )?,
        IrregularitySpec::Harmonic(h) => RailIrregularity::harmonic(
            h.amplitude,
            h.wavelength,
            h.phase,
            modulation(&h.modulation),
        )?,
        IrregularitySpec::Profile(p) => {
            RailIrregularity::sampled(p.start, p.spacing, &p.values, modulation(&p.modulation))?
        }
    })
}

/// The probes of a spec, or the model's default mid-span line of every span.
pub fn probes(spec: &Spec, span: &dyn SpanModel) -> Vec<Probe> {
    match &spec.outputs.probes {
        Some(list) => list
            .iter()
            .map(|p| Probe {
                span: p.span,
                x: p.x,
                y: p.y,
            })
            .collect(),
        None => (0..spec.bridge.spans)
            .flat_map(|s| {
                span.default_probe_ys().into_iter().map(move |y| Probe {
                    span: s,
                    x: span.length() / 2.0,
                    y,
                })
            })
            .collect(),
    }
}

/// Runs one job. `progress` is called with the completed fraction (0..=1)
/// every few steps and at the end; returning [`Control::Stop`] ends the run
/// promptly with [`SolveError::Cancelled`].
pub fn simulate(
    spec: &Spec,
    progress: &mut dyn FnMut(f64) -> Control,
) -> Result<SimulationOutput, SolveError> {
    let started = Instant::now();
    let span = span_model(spec)?;
    let assembly_s = started.elapsed().as_secs_f64();

    let started = Instant::now();
    let count = REPORTED_FREQUENCIES.min(span.dofs()).max(2);
    let omegas = lowest_circular_frequencies(span.stiffness(), span.mass(), count)?;
    let rayleigh = rayleigh_coefficients(spec.bridge.damping_ratio, omegas[0], omegas[1]);
    let eigen_s = started.elapsed().as_secs_f64();

    let grid = spec.time_grid();
    let train = spec.train();
    let (first, last) = spec.contact_range();
    let irregularity = rail_irregularity(spec)?.tabulated(first, last);
    let rails = |rail, x| {
        let s = irregularity.sample(rail, x);
        [s.r, s.slope, s.curvature]
    };
    let a = &spec.analysis;
    let problem = Problem {
        span: span.as_ref(),
        spans: spec.bridge.spans,
        train: &train,
        rails: &rails,
        rail_y: spec.track.rail_y,
        speed: grid.speed,
        start_position: grid.start_position,
        steps: grid.steps,
        newmark: Newmark::new(a.newmark_beta, a.newmark_gamma, grid.dt),
        rayleigh,
        probes: probes(spec, span.as_ref()),
        every: spec.outputs.every,
    };
    let started = Instant::now();
    let response = integrate(&problem, progress)?;
    let integration_s = started.elapsed().as_secs_f64();
    let (series, envelopes, summary) = response.recorder.finish();
    Ok(SimulationOutput {
        results: ResultsIndex {
            steps: grid.steps,
            dt: grid.dt,
            every: spec.outputs.every,
            frequencies_hz: omegas
                .iter()
                .map(|w| w / (2.0 * std::f64::consts::PI))
                .collect(),
            rayleigh,
            series: SERIES.iter().map(|(name, _)| name.to_string()).collect(),
            summary,
            timing: Timing {
                assembly_s,
                eigen_s,
                integration_s,
            },
        },
        envelopes,
        series,
    })
}
