//! The typed façade: a validated [`Spec`] in, a [`SimulationOutput`] out.

use std::sync::Arc;
use std::time::Instant;

use std::f64::consts::TAU;

use super::coupled::{Problem, integrate_on};
use super::direct::DirectDeck;
use super::modal::{ModalDamping, ModalDeck};
use super::moving_load::{
    Block, MovingForces, ProbeResponse, RailTables, respond_blocks, respond_into,
};
use super::newmark::Newmark;
use super::output::{
    BridgeOrigin, ModalResults, Probe, ResultsIndex, SERIES, SimulationOutput, Timing,
};
use super::prepared::{Operators, PreparedBridge};
use super::record::{Recorder, Sample, contact_labels};
use super::{Control, SolveError};
use crate::model::beam::{BeamParameters, BeamSpan};
use crate::model::bridge::SpanModel;
use crate::model::irregularity::{InterferenceLevel, Modulation, RailIrregularity};
use crate::model::plate::{PlateParameters, PlateSpan};
use crate::spec::{
    BridgeModelKind, DampingModel, IrregularitySpec, ModulationSpec, RailsSpec, ShearIntegration,
    Spec, TrainSpec,
};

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

/// Runs one job: prepares its bridge, then runs the train over it.
/// `progress` is called with the completed fraction (0..=1) every few steps
/// and at the end; returning [`Control::Stop`] ends the run promptly with
/// [`SolveError::Cancelled`].
pub fn simulate(
    spec: &Spec,
    progress: &mut dyn FnMut(f64) -> Control,
) -> Result<SimulationOutput, SolveError> {
    let bridge = PreparedBridge::prepare(spec)?;
    simulate_on(&bridge, BridgeOrigin::Built, spec, progress)
}

/// Runs the train of `spec` over `bridge`, which must have been prepared for
/// it ([`PreparedBridge::fits`]); `origin` says whether it was built for this
/// run (its preparation times are then reported) or reused.
pub fn simulate_on(
    bridge: &PreparedBridge,
    origin: BridgeOrigin,
    spec: &Spec,
    progress: &mut dyn FnMut(f64) -> Control,
) -> Result<SimulationOutput, SolveError> {
    ensure_fits(bridge, spec)?;
    let (response, modal, integration_s) = with_problem(bridge, spec, |problem| {
        let started = Instant::now();
        let newmark = problem.newmark;
        let span = problem.span;
        let (response, modal) = match bridge.operators() {
            Operators::Direct(ops) => {
                let mut deck = DirectDeck::new(ops, span, problem.spans, newmark);
                (integrate_on(problem, &mut deck, progress)?, None)
            }
            Operators::Modal(basis) => {
                let damping = match spec.bridge.damping_model {
                    DampingModel::Rayleigh => ModalDamping::Rayleigh(problem.rayleigh),
                    DampingModel::Modal => ModalDamping::Uniform(spec.bridge.damping_ratio),
                };
                let mut deck = ModalDeck::new(basis, span, problem.spans, newmark, damping);
                let response = integrate_on(problem, &mut deck, progress)?;
                let frequencies_hz: Vec<f64> = basis.omegas().iter().map(|w| w / TAU).collect();
                let modal = ModalResults {
                    modes: frequencies_hz.len(),
                    acceleration_band_hz: frequencies_hz.last().copied().unwrap_or(0.0),
                    frequencies_hz,
                    residual_flexibility: basis.has_residual(),
                };
                (response, Some(modal))
            }
        };
        Ok((response, modal, started.elapsed().as_secs_f64()))
    })?;
    Ok(finished(
        bridge,
        origin,
        spec,
        response.recorder,
        modal,
        integration_s,
    ))
}

/// The coupled problem of `spec` on `bridge`, handed to `run`: its train,
/// time grid, probes and rail irregularity (tabulated over the range the
/// wheels travel).
pub fn with_problem<R>(
    bridge: &PreparedBridge,
    spec: &Spec,
    run: impl FnOnce(&Problem<'_>) -> Result<R, SolveError>,
) -> Result<R, SolveError> {
    let span = bridge.span();
    let grid = spec.time_grid();
    let train = spec.train();
    let (first, last) = spec.contact_range();
    let irregularity = rail_irregularity(spec)?.tabulated(first, last);
    // Smooth rails (every design-check sweep) skip the profile look-up per
    // wheel and step.
    let smooth = irregularity.is_none();
    let rails = |rail, x| {
        if smooth {
            return [0.0; 3];
        }
        let s = irregularity.sample(rail, x);
        [s.r, s.slope, s.curvature]
    };
    let a = &spec.analysis;
    run(&Problem {
        span,
        spans: spec.bridge.spans,
        train: &train,
        rails: &rails,
        rail_y: spec.track.rail_y,
        speed: grid.speed,
        start_position: grid.start_position,
        steps: grid.steps,
        newmark: Newmark::new(a.newmark_beta, a.newmark_gamma, grid.dt),
        rayleigh: bridge.rayleigh(),
        probes: probes(spec, span),
        every: spec.outputs.every,
    })
}

/// An error unless `bridge` was prepared for `spec` ([`PreparedBridge::fits`]).
fn ensure_fits(bridge: &PreparedBridge, spec: &Spec) -> Result<(), SolveError> {
    if bridge.fits(spec) {
        Ok(())
    } else {
        Err(SolveError::ModelContract(
            "the prepared bridge was built for another deck or solver".into(),
        ))
    }
}

/// The output of a run of `spec` on `bridge`, from what its recorder saw.
fn finished(
    bridge: &PreparedBridge,
    origin: BridgeOrigin,
    spec: &Spec,
    recorder: Recorder,
    modal: Option<ModalResults>,
    integration_s: f64,
) -> SimulationOutput {
    let grid = spec.time_grid();
    let (series, envelopes, summary) = recorder.finish();
    let built = origin == BridgeOrigin::Built;
    let phase = |s: f64| if built { s } else { 0.0 };
    SimulationOutput {
        results: ResultsIndex {
            steps: grid.steps,
            dt: grid.dt,
            every: spec.outputs.every,
            frequencies_hz: bridge.omegas().iter().map(|w| w / TAU).collect(),
            rayleigh: bridge.rayleigh(),
            modal,
            series: SERIES.iter().map(|(name, _)| name.to_string()).collect(),
            summary,
            timing: Timing {
                assembly_s: phase(bridge.assembly_s),
                eigen_s: phase(bridge.eigen_s),
                operators_s: phase(bridge.operators_s),
                integration_s,
                bridge: origin,
            },
        },
        envelopes,
        series,
    }
}

/// A moving-force run on a modal deck straight from the modal recursion
/// (`solver::moving_load`: exact per mode, no contact system), recorded as
/// the coupled loop records it, with accelerations counting the modes up
/// to `band_hz`; `None` for a direct deck or sprung cars. A design-check
/// sweep keeps its deciding run this way, the way its row was computed.
pub fn moving_force_output(
    bridge: &PreparedBridge,
    origin: BridgeOrigin,
    spec: &Spec,
    band_hz: f64,
    progress: &mut dyn FnMut(f64) -> Control,
) -> Result<Option<SimulationOutput>, SolveError> {
    ensure_fits(bridge, spec)?;
    if progress(0.0) == Control::Stop {
        return Err(SolveError::Cancelled { step: 0 });
    }
    let started = Instant::now();
    let mut response = ProbeResponse::default();
    let Some(tables) = moving_force_response(spec, bridge, false, &mut response)? else {
        return Ok(None);
    };
    let (n, probes) = (response.samples, tables.probes());
    let mut acceleration = Vec::new();
    response.accelerations(&tables, band_hz, &mut acceleration);
    let train = spec.train();
    let contacts = train.contact_points();
    let forces: Vec<f64> = contacts.iter().map(|c| c.static_force).collect();
    let mut recorder = Recorder::new(
        1,
        probes.to_vec(),
        0,
        contact_labels(&train, &contacts),
        forces.clone(),
    );
    recorder.reserve(n - 1);
    let grid = spec.time_grid();
    let bridge_length = spec.bridge_length();
    let (mut u, mut a) = (vec![0.0; probes.len()], vec![0.0; probes.len()]);
    let mut ever_on_bridge = vec![false; contacts.len()];
    let mut on_bridge_first = vec![false; contacts.len()];
    for step in 0..n {
        let t = step as f64 * grid.dt;
        for p in 0..probes.len() {
            (u[p], a[p]) = (
                response.displacement[p * n + step],
                acceleration[p * n + step],
            );
        }
        for ((ever, first), c) in ever_on_bridge
            .iter_mut()
            .zip(&mut on_bridge_first)
            .zip(&contacts)
        {
            let x = grid.start_position + grid.speed * t - c.offset;
            let on = (0.0..bridge_length).contains(&x);
            *ever |= on;
            if step == 0 {
                *first = on;
            }
        }
        recorder.push(
            step,
            &Sample {
                t,
                probe_displacement: &u,
                probe_acceleration: &a,
                carbody_acceleration: &[],
                contact_force: &[],
                contact_on_bridge: &[],
            },
        );
    }
    // The forces are the axle loads throughout: recorded once.
    recorder.constant_contacts(&forces, &ever_on_bridge, &on_bridge_first);
    let frequencies_hz: Vec<f64> = tables.omegas().iter().map(|w| w / TAU).collect();
    let modal = ModalResults {
        modes: frequencies_hz.len(),
        acceleration_band_hz: frequencies_hz
            .iter()
            .copied()
            .filter(|&f| f <= band_hz)
            .fold(0.0, f64::max),
        frequencies_hz,
        residual_flexibility: tables.has_residual(),
    };
    progress(1.0);
    Ok(Some(finished(
        bridge,
        origin,
        spec,
        recorder,
        Some(modal),
        started.elapsed().as_secs_f64(),
    )))
}

/// The modal response to a moving-force run, straight from the modal
/// recursion (`solver::moving_load`: no contact system, no histories
/// recorded), on a modal deck, into `response`: the tables of the run's
/// probes, or `None` for a direct deck or sprung cars.
pub fn moving_force_response(
    spec: &Spec,
    bridge: &PreparedBridge,
    quasi_static: bool,
    response: &mut ProbeResponse,
) -> Result<Option<Arc<RailTables>>, SolveError> {
    moving_force_run(spec, bridge, quasi_static, |tables, run| {
        respond_into(tables, run, response)
    })
}

/// [`moving_force_response`] (not quasi-static) a block of samples at a
/// time, each handed to `visit` ([`respond_blocks`]): what the peaks of a
/// sweep run need. `None` for a direct deck or sprung cars.
pub fn moving_force_blocks(
    spec: &Spec,
    bridge: &PreparedBridge,
    band_hz: f64,
    response: &mut ProbeResponse,
    visit: &mut dyn FnMut(Block<'_>),
) -> Result<Option<Arc<RailTables>>, SolveError> {
    moving_force_run(spec, bridge, false, |tables, run| {
        respond_blocks(tables, run, band_hz, response, visit)
    })
}

/// The tables and the moving forces of `spec` on a modal `bridge`, given
/// to `respond`.
fn moving_force_run(
    spec: &Spec,
    bridge: &PreparedBridge,
    quasi_static: bool,
    respond: impl FnOnce(&RailTables, &MovingForces<'_>) -> Result<(), SolveError>,
) -> Result<Option<Arc<RailTables>>, SolveError> {
    let (Operators::Modal(_), TrainSpec::MovingForces(_)) = (bridge.operators(), &spec.train)
    else {
        return Ok(None);
    };
    let span = bridge.span();
    let probes = probes(spec, span);
    let tables = bridge.rail_tables(spec.bridge.spans, &probes)?;
    let grid = spec.time_grid();
    let contacts = spec.train().contact_points();
    let run = MovingForces {
        contacts: &contacts,
        speed: grid.speed,
        start_position: grid.start_position,
        steps: grid.steps,
        dt: grid.dt,
        damping: match spec.bridge.damping_model {
            DampingModel::Rayleigh => ModalDamping::Rayleigh(bridge.rayleigh()),
            DampingModel::Modal => ModalDamping::Uniform(spec.bridge.damping_ratio),
        },
        quasi_static,
    };
    respond(&tables, &run)?;
    Ok(Some(tables))
}
