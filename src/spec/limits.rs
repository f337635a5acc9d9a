//! Job size limits: the one place that says how big a job the service runs.
//!
//! A job runs on one worker thread with the results held in memory until
//! stored, so a spec that would run for hours or exhaust memory is refused
//! up front (422) with what to reduce, instead of failing late. The bounds
//! leave ample room for the paper's cases (plate: 1,755 nodes per span,
//! about 4.5e7 DOF-steps and 7.7e5 stored values; beam far less).

use super::validate::Checker;
use super::{PlateSpec, Spec};

/// Most time steps of one run. At the paper's dt = 6e-4 s that is 20 minutes
/// of simulated time, far beyond any crossing; more means a too small `dx`
/// or absurd lead-in, lead-out or tail.
pub const MAX_STEPS: usize = 2_000_000;

/// Most plate nodes per span (`nodes_x * nodes_y`): the sparse factorisation
/// of a span's 3 DOFs per node with 25-node RPIM supports grows faster than
/// linearly in memory and time; 10,000 is about 6 times the paper's grid.
pub const MAX_PLATE_NODES_PER_SPAN: usize = 10_000;

/// Most `bridge DOFs * steps` (bridge DOFs: plate `3 nodes_x nodes_y spans`,
/// beam `2 (elements_per_span + 1) spans`): each step solves the coupled
/// system, so the solver's time grows at least with this product. 2e9 is
/// about 45 times the paper's plate case.
pub const MAX_BRIDGE_WORK: f64 = 2e9;

/// Most numbers kept in the result series, `(2 probes + cars + 2 axles) *
/// steps / every` (see [`super::JobSize::stored_values`]): 3e7 doubles are
/// 240 MB in memory, more as JSON or CSV.
pub const MAX_STORED_VALUES: f64 = 3e7;

/// `nodes_x * nodes_y <= MAX_PLATE_NODES_PER_SPAN`, a field rule of a plate.
pub(super) fn check_plate_nodes(plate: &PlateSpec, c: &mut Checker) {
    let nodes = plate.nodes_x.saturating_mul(plate.nodes_y);
    if nodes > MAX_PLATE_NODES_PER_SPAN {
        c.fail(
            "/bridge/plate",
            format!(
                "nodes_x * nodes_y = {nodes} nodes per span exceeds {MAX_PLATE_NODES_PER_SPAN}: \
                 reduce nodes_x or nodes_y"
            ),
        );
    }
}

/// The limits on the whole job, for a normalised spec whose fields are valid.
/// `step_pointer` is `/analysis/dx` or `/analysis/dt`, whichever was given.
pub(super) fn check(spec: &Spec, step_pointer: &str, c: &mut Checker) {
    let dt = spec.dt();
    // dx / v can under- or overflow even when both are valid numbers.
    if !(dt.is_finite() && dt > 0.0) {
        c.fail(
            step_pointer,
            format!("gives a time step dt = {dt} s, which must be finite and > 0"),
        );
        return;
    }
    let size = spec.estimated_size();
    if size.steps == 0 {
        c.fail(
            step_pointer,
            "is longer than the whole run (no time steps): reduce dx or dt",
        );
    } else if size.steps > MAX_STEPS {
        c.fail(
            step_pointer,
            format!(
                "gives {} steps, more than {MAX_STEPS}: increase dx (or dt), or shorten \
                 lead_in, lead_out or tail",
                size.steps
            ),
        );
        // The other two bounds scale with the steps: fix those first.
        return;
    }
    if size.work > MAX_BRIDGE_WORK {
        c.fail(
            "",
            format!(
                "bridge DOFs * steps = {} * {} = {:.3e} exceeds {MAX_BRIDGE_WORK:e}: reduce \
                 nodes (or elements), spans, or increase dx",
                size.bridge_dofs, size.steps, size.work
            ),
        );
    }
    if size.stored_values > MAX_STORED_VALUES {
        c.fail(
            "/outputs",
            format!(
                "(2 probes + cars + 2 axles) * steps / every = {:.3e} stored values exceeds \
                 {MAX_STORED_VALUES:e}: increase outputs.every, give fewer probes, or \
                 increase dx",
                size.stored_values
            ),
        );
    }
}
