//! `tbis run spec.json [--out DIR]`: one job in-process, no server (README, "Using the service").

use std::fs;
use std::io::{BufWriter, Write};
use std::path::Path;

use anyhow::Context;

use crate::plots::{self, PlotError};
use crate::solver::{self, Control, SimulationOutput};
use crate::spec::{Spec, SpecError};

/// Runs the spec at `spec_path`, prints the summary, and with `out` writes
/// `results.json`, `envelopes.json` and one CSV per series into it.
pub fn run(spec_path: &Path, out: Option<&Path>) -> anyhow::Result<()> {
    let bytes = fs::read(spec_path).with_context(|| format!("reading {}", spec_path.display()))?;
    let spec = Spec::parse(&bytes).map_err(|e| describe(spec_path, e))?;
    if spec.sweep.is_some() {
        anyhow::bail!(
            "{}: /sweep {}",
            spec_path.display(),
            crate::sweep::NOT_RUN_BY_THE_CLI
        );
    }
    let job = spec
        .name
        .clone()
        .unwrap_or_else(|| spec_path.display().to_string());
    let mut last_tenth = 0;
    let output = solver::simulate(&spec, &mut |fraction| {
        let tenth = (fraction * 10.0) as usize;
        if tenth > last_tenth {
            last_tenth = tenth;
            eprint!("\r{:>3} %", tenth * 10);
            if tenth == 10 {
                eprintln!();
            }
        }
        Control::Continue
    })?;
    println!("{}", serde_json::to_string_pretty(&output.results)?);
    if let Some(dir) = out {
        write_outputs(&output, &job, dir)?;
        eprintln!("wrote {}", dir.display());
    }
    Ok(())
}

/// A readable list of every problem of an invalid spec.
fn describe(path: &Path, error: SpecError) -> anyhow::Error {
    match error {
        SpecError::Malformed(detail) => anyhow::anyhow!("{}: {detail}", path.display()),
        SpecError::Invalid(problems) => {
            let lines: Vec<String> = problems
                .iter()
                .map(|p| format!("  {}: {}", p.pointer, p.detail))
                .collect();
            anyhow::anyhow!(
                "{} is not a valid job spec:\n{}",
                path.display(),
                lines.join("\n")
            )
        }
    }
}

/// `DIR/results.json`, `DIR/envelopes.json`, `DIR/<series>.csv`, and the
/// plots the service serves: `DIR/<series>.svg`, `DIR/envelope.svg` and, for a
/// deck with probes across its width, `DIR/acceleration_map.svg`. A plot with
/// nothing to draw (the carbody series of a moving-force train, the map of a
/// beam) is skipped with one line on stderr; every CSV is written.
pub fn write_outputs(output: &SimulationOutput, job: &str, dir: &Path) -> anyhow::Result<()> {
    fs::create_dir_all(dir).with_context(|| format!("creating {}", dir.display()))?;
    write_json(&dir.join("results.json"), &output.results)?;
    write_json(&dir.join("envelopes.json"), &output.envelopes)?;
    for series in &output.series {
        let path = dir.join(format!("{}.csv", series.name));
        let file =
            fs::File::create(&path).with_context(|| format!("writing {}", path.display()))?;
        let mut w = BufWriter::new(file);
        series.write_csv(&mut w)?;
        w.flush()?;
        let file = format!("{}.svg", series.name);
        if series.columns.is_empty() {
            eprintln!(
                "skipped {file}: series `{}` has no columns{}",
                series.name,
                if series.name == "carbody_acceleration" {
                    " (a moving-force train has no carbodies)"
                } else {
                    ""
                }
            );
            continue;
        }
        plot(dir, &file, || {
            plots::time_history(series, &plots::HistoryRequest::new(job))
        })?;
    }
    plot(dir, "envelope.svg", || {
        plots::envelope(&output.envelopes, &plots::EnvelopeRequest::new(job))
    })?;
    let acceleration = output
        .series
        .iter()
        .find(|s| s.name == "bridge_acceleration")
        .expect("every run records bridge_acceleration");
    // A beam, or a single probe, has no width to map.
    plot(dir, "acceleration_map.svg", || {
        plots::acceleration_map(acceleration, &plots::MapRequest::new(job))
    })
}

/// Writes `DIR/file` from `draw`, or, when the results hold nothing to draw
/// that way, says so on stderr and goes on.
fn plot(
    dir: &Path,
    file: &str,
    draw: impl FnOnce() -> Result<String, PlotError>,
) -> anyhow::Result<()> {
    match draw() {
        Ok(svg) => write_text(&dir.join(file), &svg),
        Err(
            e @ (PlotError::NoColumns
            | PlotError::NoProbes { .. }
            | PlotError::NotAcrossTheWidth { .. }),
        ) => {
            eprintln!("skipped {file}: {e}");
            Ok(())
        }
        Err(e) => Err(e).with_context(|| format!("drawing {file}")),
    }
}

fn write_text(path: &Path, text: &str) -> anyhow::Result<()> {
    fs::write(path, text).with_context(|| format!("writing {}", path.display()))
}

fn write_json(path: &Path, value: &impl serde::Serialize) -> anyhow::Result<()> {
    fs::write(path, serde_json::to_string_pretty(value)?)
        .with_context(|| format!("writing {}", path.display()))
}
