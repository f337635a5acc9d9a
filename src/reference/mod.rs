//! Closed-form solutions used as independent references by tests and examples.

pub mod agreement;
pub mod car_response;
pub mod levy;
pub mod moving_force;
pub mod plain_span;
