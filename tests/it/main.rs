//! The integration tests, one binary (one link instead of one per file):
//! `cargo test --release --test it <module>::` runs one file's tests.
//! `common` is the harness: a real server on a loopback port with a fresh
//! SQLite file, real HTTP, the real solver.

mod api_errors;
mod api_events;
mod api_jobs;
mod api_openapi;
mod api_plots;
mod api_recovery;
mod api_sweeps;
mod cli;
mod common;
mod design_references;
mod plate;
mod plate_coupled;
mod scale_out;
mod solver_beam;
mod solver_modal;
mod solver_naive;
mod solver_references;
mod solver_robustness;
mod solver_start;
