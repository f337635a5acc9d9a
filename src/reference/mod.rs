//! Independent references for tests and examples: closed-form solutions,
//! and a span without the models' optional shortcuts.

pub mod agreement;
pub mod car_response;
pub mod levy;
pub mod moving_force;
pub mod plain_span;
