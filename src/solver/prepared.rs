//! A bridge prepared once and run many times: the span model (assembly), its
//! lowest frequencies and the solver's constant operators (direct: the
//! factor of `A_b` and `Z`, which depend on `dt` through Newmark's `a0, a1`;
//! modal: the modes and the residual flexibility, which do not), and a
//! process-wide cache of them bounded in bytes.

use std::sync::{Arc, Mutex, PoisonError};
use std::time::Instant;

use serde::Serialize;

use super::SolveError;
use super::damping::rayleigh_coefficients;
use super::direct::DirectOperators;
use super::mirror::span_basis;
use super::modal::{ModalBasis, ModeSelection};
use super::moving_load::RailTables;
use super::newmark::Newmark;
use super::output::Probe;
use super::output::{BridgeOrigin, RayleighCoefficients};
use super::simulation::span_model;
use crate::model::bridge::SpanModel;
use crate::spec::{
    BeamSpec, BridgeModelKind, DEFAULT_MAX_FREQUENCY_HZ, PlateSpec, SolverKind, Spec,
};

/// Probe sets whose moving-force tables a prepared bridge keeps (a sweep
/// uses one).
const KEPT_RAIL_TABLES: usize = 2;

/// How many natural frequencies of a span are reported.
const REPORTED_FREQUENCIES: usize = 6;

/// The constant operators of one solver.
#[allow(clippy::large_enum_variant)] // one per prepared bridge, behind an `Arc`
pub enum Operators {
    Direct(DirectOperators),
    Modal(ModalBasis),
}

/// Everything about a bridge that does not change from one train to the next.
pub struct PreparedBridge {
    key: String,
    span: Box<dyn SpanModel>,
    /// Lowest circular frequencies of one span, rad/s.
    omegas: Vec<f64>,
    rayleigh: RayleighCoefficients,
    operators: Operators,
    rail_y: [f64; 2],
    /// The moving-force tables of the probe sets run last (modal only).
    rail_tables: Mutex<Vec<Arc<RailTables>>>,
    /// Wall time of the phases of the preparation, s.
    pub assembly_s: f64,
    pub eigen_s: f64,
    pub operators_s: f64,
    bytes: usize,
}

/// The modes `analysis.modal` asks for.
pub fn mode_selection(spec: &Spec) -> ModeSelection {
    let m = &spec.analysis.modal;
    match (m.modes, m.max_frequency_hz) {
        (Some(n), _) => ModeSelection::Count(n),
        (None, Some(hz)) => ModeSelection::MaxFrequency(hz),
        (None, None) => ModeSelection::MaxFrequency(DEFAULT_MAX_FREQUENCY_HZ),
    }
}

impl PreparedBridge {
    /// The normalised fields the preparation of `spec` depends on, as text:
    /// the deck (one span: `spans` is not part of it), the rail lines, and
    /// for `direct` the step size, Newmark's parameters and the damping
    /// ratio; for `modal` the mode selection.
    pub fn key(spec: &Spec) -> String {
        let b = &spec.bridge;
        let a = &spec.analysis;
        let key = Key {
            deck: Deck {
                model: b.model,
                span_length: b.span_length,
                width: b.width,
                thickness: b.deck_thickness(),
                youngs_modulus: b.youngs_modulus,
                poisson_ratio: b.poisson_ratio,
                density: b.density,
                plate: &b.plate,
                beam: &b.beam,
                rail_y: spec.track.rail_y,
            },
            solver: match a.solver {
                SolverKind::Direct => SolverKey::Direct {
                    dt: spec.dt(),
                    newmark_beta: a.newmark_beta,
                    newmark_gamma: a.newmark_gamma,
                    damping_ratio: b.damping_ratio,
                },
                SolverKind::Modal => SolverKey::Modal(format!("{:?}", mode_selection(spec))),
            },
        };
        serde_json::to_string(&key).expect("a key of numbers and names serialises")
    }

    /// Assembles the span, finds its frequencies and builds the operators
    /// of `spec`'s solver; a modal basis keeps the quasi-static residual
    /// flexibility of the modes left out (see `modal.rs`).
    pub fn prepare(spec: &Spec) -> Result<Self, SolveError> {
        Self::prepare_with(spec, true)
    }

    /// [`Self::prepare`], choosing whether the modal basis keeps the
    /// residual flexibility of the modes left out (tests compare both).
    pub fn prepare_with(spec: &Spec, residual: bool) -> Result<Self, SolveError> {
        let started = Instant::now();
        let span = span_model(spec)?;
        let assembly_s = started.elapsed().as_secs_f64();

        // The modal solver's eigensolve also gives the reported frequencies.
        let started = Instant::now();
        let count = REPORTED_FREQUENCIES.min(span.dofs()).max(2);
        let a = &spec.analysis;
        // Found once: the eigensolve and the direct operators both split by it.
        let basis = span_basis(span.as_ref());
        let (omegas, modes) = match a.solver {
            SolverKind::Direct => {
                // The lowest of the modes solved (block by block for a mirrored span).
                let selection = ModeSelection::Count(count);
                let (all, _) = selection.solve(span.as_ref(), &basis, count, false)?;
                (all.omegas[..count].to_vec(), None)
            }
            SolverKind::Modal => {
                // One factor of K for the eigensolve and the residual.
                let (all, factor) =
                    mode_selection(spec).solve(span.as_ref(), &basis, count, residual)?;
                let factor = factor.filter(|_| residual);
                (all.omegas[..count].to_vec(), Some((all, factor)))
            }
        };
        let rayleigh = rayleigh_coefficients(spec.bridge.damping_ratio, omegas[0], omegas[1]);
        let eigen_s = started.elapsed().as_secs_f64();

        let started = Instant::now();
        let operators = match modes {
            None => Operators::Direct(DirectOperators::new(
                span.as_ref(),
                basis,
                spec.track.rail_y,
                Newmark::new(a.newmark_beta, a.newmark_gamma, spec.dt()),
                rayleigh,
            )?),
            Some((all, factor)) => Operators::Modal(ModalBasis::with_factor(
                span.as_ref(),
                spec.track.rail_y,
                mode_selection(spec).keep(&all),
                factor,
            )?),
        };
        let operators_s = started.elapsed().as_secs_f64();
        let matrices = 16 * (span.stiffness().compute_nnz() + span.mass().compute_nnz());
        let bytes = matrices
            + match &operators {
                Operators::Direct(d) => d.bytes(),
                Operators::Modal(m) => m.bytes(),
            };
        Ok(Self {
            key: Self::key(spec),
            span,
            omegas,
            rayleigh,
            operators,
            rail_y: spec.track.rail_y,
            rail_tables: Mutex::new(Vec::new()),
            assembly_s,
            eigen_s,
            operators_s,
            bytes,
        })
    }

    /// Whether this bridge was prepared for `spec`.
    pub fn fits(&self, spec: &Spec) -> bool {
        self.key == Self::key(spec)
    }

    pub fn span(&self) -> &dyn SpanModel {
        self.span.as_ref()
    }

    /// Lowest circular frequencies of one span, rad/s.
    pub fn omegas(&self) -> &[f64] {
        &self.omegas
    }

    /// The Rayleigh coefficients of `bridge.damping_ratio` at the two lowest modes.
    pub fn rayleigh(&self) -> RayleighCoefficients {
        self.rayleigh
    }

    pub fn operators(&self) -> &Operators {
        &self.operators
    }

    /// The modal deck's moving-force tables for `probes` on `spans` spans,
    /// built on first use (concurrent callers wait for one build).
    pub fn rail_tables(
        &self,
        spans: usize,
        probes: &[Probe],
    ) -> Result<Arc<RailTables>, SolveError> {
        let Operators::Modal(basis) = &self.operators else {
            return Err(SolveError::ModelContract(
                "moving-force tables need a modal deck".into(),
            ));
        };
        let mut kept = self
            .rail_tables
            .lock()
            .unwrap_or_else(PoisonError::into_inner);
        if let Some(t) = kept.iter().find(|t| t.fits(spans, probes)) {
            return Ok(Arc::clone(t));
        }
        let tables = Arc::new(RailTables::new(
            basis,
            self.span(),
            self.rail_y,
            spans,
            probes,
        )?);
        if kept.len() >= KEPT_RAIL_TABLES {
            kept.remove(0);
        }
        kept.push(Arc::clone(&tables));
        Ok(tables)
    }

    /// Memory held (approximate: the matrices, factors and dense blocks), bytes.
    pub fn bytes(&self) -> usize {
        self.bytes
    }
}

/// Weighs a cached bridge by its bytes.
#[derive(Debug, Clone, Copy)]
struct ByBytes;

impl quick_cache::Weighter<String, Arc<PreparedBridge>> for ByBytes {
    fn weight(&self, _key: &String, bridge: &Arc<PreparedBridge>) -> u64 {
        bridge.bytes() as u64
    }
}

/// What [`PreparedBridge::key`] writes: plain structs, not a
/// `serde_json::Value` (a sweep computes a key for every run).
#[derive(Serialize)]
struct Key<'a> {
    deck: Deck<'a>,
    solver: SolverKey,
}

#[derive(Serialize)]
struct Deck<'a> {
    model: BridgeModelKind,
    span_length: f64,
    width: f64,
    thickness: f64,
    youngs_modulus: f64,
    poisson_ratio: f64,
    density: f64,
    plate: &'a PlateSpec,
    beam: &'a BeamSpec,
    rail_y: [f64; 2],
}

#[derive(Serialize)]
#[serde(rename_all = "snake_case")]
enum SolverKey {
    Direct {
        dt: f64,
        newmark_beta: f64,
        newmark_gamma: f64,
        damping_ratio: f64,
    },
    Modal(String),
}

/// Prepared bridges by [`PreparedBridge::key`], least recently used evicted
/// first once their bytes pass the bound. Concurrent callers for the same
/// key wait for one preparation.
pub struct BridgeCache {
    cache: quick_cache::sync::Cache<String, Arc<PreparedBridge>, ByBytes>,
}

impl std::fmt::Debug for BridgeCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BridgeCache")
            .field("bridges", &self.cache.len())
            .field("bytes", &self.cache.weight())
            .finish()
    }
}

/// Bridges the cache expects to hold; a hint for its table size only.
const EXPECTED_BRIDGES: usize = 16;

impl BridgeCache {
    /// A cache holding at most `max_bytes` of prepared bridges (a bridge
    /// larger than that is built and used, but not kept).
    pub fn new(max_bytes: u64) -> Self {
        Self {
            cache: quick_cache::sync::Cache::with_weighter(EXPECTED_BRIDGES, max_bytes, ByBytes),
        }
    }

    /// The bridge of `spec`, from the cache or prepared now (and kept).
    pub fn get_or_prepare(
        &self,
        spec: &Spec,
    ) -> Result<(Arc<PreparedBridge>, BridgeOrigin), SolveError> {
        let key = PreparedBridge::key(spec);
        match self.cache.get_value_or_guard(&key, None) {
            quick_cache::sync::GuardResult::Value(bridge) => Ok((bridge, BridgeOrigin::Reused)),
            quick_cache::sync::GuardResult::Guard(guard) => {
                let bridge = Arc::new(PreparedBridge::prepare(spec)?);
                let _ = guard.insert(Arc::clone(&bridge));
                Ok((bridge, BridgeOrigin::Built))
            }
            quick_cache::sync::GuardResult::Timeout => Ok((
                Arc::new(PreparedBridge::prepare(spec)?),
                BridgeOrigin::Built,
            )),
        }
    }

    /// Bridges held.
    pub fn len(&self) -> usize {
        self.cache.len()
    }

    pub fn is_empty(&self) -> bool {
        self.cache.len() == 0
    }

    /// Bytes held.
    pub fn bytes(&self) -> u64 {
        self.cache.weight()
    }
}
