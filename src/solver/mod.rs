//! The coupled train–bridge solver: from a validated [`Spec`] to a
//! [`SimulationOutput`]. Knows nothing of HTTP or SQL.

pub mod coupled;
pub mod damping;
pub mod deck;
pub mod direct;
pub mod eigen;
pub mod linear;
pub mod mirror;
pub mod modal;
pub mod moving_load;
pub mod newmark;
pub mod output;
pub mod prepared;
pub mod record;
pub mod simulation;
pub mod vector_state;

use crate::model::bridge::BridgeError;
use crate::model::irregularity::IrregularityError;
pub use output::BridgeOrigin;
pub use output::SimulationOutput;
pub use prepared::{BridgeCache, PreparedBridge};
pub use simulation::{
    moving_force_blocks, moving_force_output, moving_force_response, simulate, simulate_on,
};

/// What a progress callback tells the solver.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Control {
    Continue,
    Stop,
}

/// Why a run did not produce results.
#[derive(Debug, thiserror::Error)]
pub enum SolveError {
    #[error(transparent)]
    Bridge(#[from] BridgeError),
    #[error(transparent)]
    Eigen(#[from] eigen::EigenError),
    #[error(transparent)]
    Irregularity(#[from] IrregularityError),
    #[error("the effective system matrix could not be factored: {0}")]
    Factorization(String),
    #[error("the response diverged at t = {t} s (step {step}): a non-finite value appeared")]
    Diverged { step: usize, t: f64 },
    #[error("cancelled at step {step}")]
    Cancelled { step: usize },
    #[error("internal model inconsistency: {0}")]
    ModelContract(String),
}
