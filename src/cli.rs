//! `tbis run spec.json [--out DIR]`: one job in-process, no server (API.md, "Running it").

use std::path::Path;

/// Runs the spec at `spec_path`, prints the summary, and with `out` writes
/// `results.json`, `envelopes.json` and one CSV per series into it.
pub fn run(spec_path: &Path, out: Option<&Path>) -> anyhow::Result<()> {
    let _ = (spec_path, out);
    anyhow::bail!("not implemented yet")
}
