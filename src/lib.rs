//! tbis: train–bridge interaction simulation (see `docs/ARCHITECTURE.md`).
//!
//! Domain: [`model`] (train, irregularity, beam and plate spans), [`solver`]
//! (assembly, eigenvalues, coupled Newmark integration), [`reference`]
//! (closed-form solutions the tests check against), [`spec`] (the validated
//! job document). Service: [`api`] (HTTP), [`jobs`] (worker pool), [`store`]
//! (SQLite). The domain imports nothing from the service.

pub mod api;
pub mod app;
pub mod cli;
pub mod config;
pub mod design;
pub mod jobs;
pub mod model;
pub mod parallel;
pub mod plots;
pub mod reference;
pub mod solver;
pub mod spec;
pub mod store;
pub mod sweep;
