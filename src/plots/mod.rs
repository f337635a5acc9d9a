//! Plots of a run's results as SVG documents, and the web page's assets.
//!
//! Pure functions from output data ([`Series`](crate::solver::output::Series),
//! [`Envelopes`](crate::solver::output::Envelopes)) to an SVG `String`: no
//! HTTP, no SQL, no files. The API serves them as
//! `GET /v1/jobs/{id}/plots/{series}.svg` ([`time_history`]),
//! `.../plots/envelope.svg` ([`envelope`]),
//! `.../plots/acceleration_map.svg` ([`acceleration_map`]) and a sweep's
//! peaks against speed as `.../plots/sweep.svg` ([`sweep_plot`]); the paper
//! reproduction (`examples/reproduce.rs`) also draws comparisons of several
//! runs with [`line_plot`].
//!
//! The SVG is written directly rather than through a plotting crate so that
//! every data curve is one `<path class="series">` (tests, style sheets and
//! scripts can find it), the heat-map cells are one group, and layout never
//! depends on font metrics: text is placed by anchor and rendered by the
//! viewer's generic `sans-serif` font, so nothing here needs fonts installed.

pub mod assets;
mod axis;
mod colour;
mod downsample;
mod envelope;
mod lines;
mod map;
mod svg;
mod sweep;

pub use downsample::downsample_min_max;
pub use envelope::{EnvelopeRequest, envelope};
pub use lines::{HistoryRequest, LinePlot, Trace, line_plot, time_history};
pub use map::{MapRequest, acceleration_map};
pub use sweep::{SpeedCurve, SweepPlotRequest, sweep_plot};

/// Why a plot could not be drawn. Every variant is a problem with the
/// request (HTTP 400/404), not an internal error.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    #[error("series `{series}` has no column {index} (it has {count}, numbered from 0)")]
    UnknownColumn {
        series: String,
        index: usize,
        count: usize,
    },
    #[error("no columns to plot")]
    NoColumns,
    #[error("`{input}` is not a comma-separated list of column indices")]
    BadColumnList { input: String },
    #[error("the time window from {from} s to {to} s is not an interval (from must be before to)")]
    InvalidWindow { from: f64, to: f64 },
    #[error("no samples lie in the time window from {from} s to {to} s")]
    EmptyWindow { from: f64, to: f64 },
    #[error("curve `{label}` has {values} values for {times} times")]
    MismatchedLengths {
        label: String,
        values: usize,
        times: usize,
    },
    #[error("no probe envelopes on span {span}")]
    NoProbes { span: usize },
    #[error(
        "an acceleration map needs probes at two or more positions across one line of span {span} \
         (a plate job's default probes); series `{series}` has {rows}"
    )]
    NotAcrossTheWidth {
        series: String,
        span: usize,
        rows: usize,
    },
    #[error("nothing to plot: no train of the sweep has a value of `{quantity}`")]
    NoCurves { quantity: String },
    #[error("curve `{label}` has {values} values for {speeds} speeds")]
    MismatchedSpeeds {
        label: String,
        values: usize,
        speeds: usize,
    },
    #[error("`{label}` has a value that is not a finite number")]
    NotFinite { label: String },
}

/// Size of a plot, px. Smaller sizes than [`Size::MIN`] are raised to it, so
/// that the axes always have room.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Size {
    pub width: u32,
    pub height: u32,
}

impl Size {
    /// The smallest plot drawn.
    pub const MIN: Size = Size {
        width: 360,
        height: 260,
    };

    fn clamped(self) -> Size {
        Size {
            width: self.width.max(Self::MIN.width),
            height: self.height.max(Self::MIN.height),
        }
    }
}

impl Default for Size {
    fn default() -> Self {
        Size {
            width: 800,
            height: 450,
        }
    }
}

/// A time window `[from, to]`, s; an open end takes the data's own end.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Window {
    pub from: Option<f64>,
    pub to: Option<f64>,
}

impl Window {
    /// The whole run.
    pub const ALL: Window = Window {
        from: None,
        to: None,
    };

    /// Both ends must be finite and `from < to`.
    fn validate(self) -> Result<(), PlotError> {
        let from = self.from.unwrap_or(f64::NEG_INFINITY);
        let to = self.to.unwrap_or(f64::INFINITY);
        let finite = self.from.is_none_or(f64::is_finite) && self.to.is_none_or(f64::is_finite);
        if finite && from < to {
            Ok(())
        } else {
            Err(PlotError::InvalidWindow { from, to })
        }
    }

    /// The index range of the samples of a non-decreasing `t` inside the window.
    fn indices(self, t: &[f64]) -> std::ops::Range<usize> {
        let lo = self.from.map_or(0, |from| t.partition_point(|&x| x < from));
        let hi = self
            .to
            .map_or(t.len(), |to| t.partition_point(|&x| x <= to));
        lo..hi.max(lo)
    }

    fn empty_error(self) -> PlotError {
        PlotError::EmptyWindow {
            from: self.from.unwrap_or(f64::NEG_INFINITY),
            to: self.to.unwrap_or(f64::INFINITY),
        }
    }
}

/// Parses the `columns` query parameter, `"0,3,5"`, into column indices.
pub fn parse_columns(input: &str) -> Result<Vec<usize>, PlotError> {
    let bad = || PlotError::BadColumnList {
        input: input.to_string(),
    };
    let columns = input
        .split(',')
        .map(|s| s.trim().parse::<usize>().map_err(|_| bad()))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(columns)
}

/// The physical quantity of a stored series, for axis titles and plot titles:
/// `(axis quantity, phrase)`.
fn quantity(series: &str) -> (String, String) {
    let (axis, phrase) = match series {
        "bridge_displacement" => ("Vertical displacement", "bridge vertical displacement"),
        "bridge_acceleration" => ("Vertical acceleration", "bridge vertical acceleration"),
        "carbody_acceleration" => (
            "Carbody vertical acceleration",
            "carbody vertical acceleration",
        ),
        "contact_force" => ("Wheel–rail contact force", "wheel–rail contact forces"),
        other => {
            let words = other.replace('_', " ");
            let mut axis = words.clone();
            if let Some(first) = axis.get_mut(0..1) {
                first.make_ascii_uppercase();
            }
            return (axis, words);
        }
    };
    (axis.to_string(), phrase.to_string())
}

/// Axis title of a series: quantity and unit, e.g. `Vertical displacement (m)`.
pub fn axis_title(series: &str, unit: &str) -> String {
    with_unit(&quantity(series).0, unit)
}

/// An axis title from a quantity's name and its unit; a dimensionless
/// quantity (an empty unit) gets none.
fn with_unit(quantity: &str, unit: &str) -> String {
    if unit.is_empty() {
        quantity.to_string()
    } else {
        format!("{quantity} ({})", svg::pretty_unit(unit))
    }
}

#[cfg(test)]
pub(crate) mod testing {
    //! Helpers shared by the tests of the plot modules.

    use crate::solver::output::{Column, Probe, Series};

    /// Parses an SVG document (panics if it is not well-formed XML).
    pub(crate) fn parse(svg: &str) -> roxmltree::Document<'_> {
        roxmltree::Document::parse(svg).unwrap_or_else(|e| panic!("not well-formed: {e}\n{svg}"))
    }

    /// Text of every element with the given class token.
    pub(crate) fn texts_of_class(doc: &roxmltree::Document<'_>, class: &str) -> Vec<String> {
        doc.descendants()
            .filter(|n| has_class(n, class))
            .map(|n| {
                n.descendants()
                    .filter(|d| d.is_text())
                    .filter_map(|d| d.text())
                    .collect::<String>()
            })
            .collect()
    }

    /// The elements with the given class token.
    pub(crate) fn nodes_of_class<'a>(
        doc: &'a roxmltree::Document<'a>,
        class: &str,
    ) -> Vec<roxmltree::Node<'a, 'a>> {
        doc.descendants().filter(|n| has_class(n, class)).collect()
    }

    pub(crate) fn has_class(node: &roxmltree::Node<'_, '_>, class: &str) -> bool {
        node.attribute("class")
            .is_some_and(|c| c.split_whitespace().any(|c| c == class))
    }

    /// The `<path>` elements of the document.
    pub(crate) fn paths<'a>(doc: &'a roxmltree::Document<'a>) -> Vec<roxmltree::Node<'a, 'a>> {
        doc.descendants()
            .filter(|n| n.has_tag_name("path"))
            .collect()
    }

    /// The data-to-pixel maps of a one-panel plot, fitted to its tick
    /// labels and their positions: what a reader of the plot sees,
    /// independent of the scales that placed the data.
    pub(crate) struct AxisMap {
        /// `px = a + b v` on each axis.
        x: (f64, f64),
        y: (f64, f64),
    }

    impl AxisMap {
        pub(crate) fn of(doc: &roxmltree::Document<'_>) -> AxisMap {
            let exponent = |anchor: &str| {
                doc.descendants()
                    .find(|n| {
                        has_class(n, "exponent") && n.attribute("text-anchor") == Some(anchor)
                    })
                    .map_or(0, |n| superscript_exponent(n.text().unwrap()))
            };
            let ticks = |anchor: &str, coordinate: &str, e: i32| -> Vec<(f64, f64)> {
                doc.descendants()
                    .filter(|n| has_class(n, "tick") && n.attribute("text-anchor") == Some(anchor))
                    .map(|n| {
                        let label: f64 = n.text().unwrap().replace('−', "-").parse().unwrap();
                        let px: f64 = n.attribute(coordinate).unwrap().parse().unwrap();
                        (label * 10f64.powi(e), px)
                    })
                    .collect()
            };
            AxisMap {
                x: fit(&ticks("middle", "x", exponent("end"))),
                y: fit(&ticks("end", "y", exponent("start"))),
            }
        }

        pub(crate) fn x_px(&self, v: f64) -> f64 {
            self.x.0 + self.x.1 * v
        }

        pub(crate) fn y_px(&self, v: f64) -> f64 {
            self.y.0 + self.y.1 * v
        }
    }

    /// Least-squares line `px = a + b v` through the `(v, px)` ticks.
    fn fit(ticks: &[(f64, f64)]) -> (f64, f64) {
        assert!(ticks.len() >= 2, "an axis with {} ticks", ticks.len());
        let n = ticks.len() as f64;
        let mv = ticks.iter().map(|t| t.0).sum::<f64>() / n;
        let mp = ticks.iter().map(|t| t.1).sum::<f64>() / n;
        let cov: f64 = ticks.iter().map(|t| (t.0 - mv) * (t.1 - mp)).sum();
        let var: f64 = ticks.iter().map(|t| (t.0 - mv).powi(2)).sum();
        let b = cov / var;
        (mp - b * mv, b)
    }

    /// `e` of a `×10ᵉ` label.
    fn superscript_exponent(label: &str) -> i32 {
        let digits: String = label
            .trim_start_matches("×10")
            .chars()
            .map(|c| match c {
                '⁻' => '-',
                '⁰' => '0',
                '¹' => '1',
                '²' => '2',
                '³' => '3',
                c => char::from_digit(u32::from(c) - u32::from('⁰'), 10).unwrap(),
            })
            .collect();
        digits.parse().unwrap()
    }

    /// The vertices of a path's `M x y L x y x y ...` data.
    pub(crate) fn vertices(d: &str) -> Vec<(f64, f64)> {
        let numbers: Vec<f64> = d
            .split(['M', 'L', ' '])
            .filter(|s| !s.is_empty())
            .map(|s| s.parse().unwrap())
            .collect();
        numbers.chunks(2).map(|c| (c[0], c[1])).collect()
    }

    /// A plate-like `bridge_displacement` series: `rows` mid-span probes at
    /// y = 0, 0.5, ..., `samples` steps of 6e-4 s, a static-like dip whose
    /// depth grows towards y = 0.
    pub(crate) fn plate_series(name: &str, rows: usize, samples: usize) -> Series {
        let t: Vec<f64> = (0..samples).map(|k| k as f64 * 6e-4).collect();
        let columns = (0..rows)
            .map(|r| {
                let y = 0.5 * r as f64;
                Column {
                    label: format!("span0 x=16 y={y}"),
                    probe: Some(Probe {
                        span: 0,
                        x: 16.0,
                        y,
                    }),
                    values: t
                        .iter()
                        .map(|&t| -1e-4 * (1.0 - 0.02 * y) * (3.0 * t).sin().powi(2))
                        .collect(),
                }
            })
            .collect();
        Series {
            name: name.to_string(),
            unit: if name == "bridge_displacement" {
                "m".into()
            } else {
                "m/s^2".into()
            },
            t,
            columns,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn column_lists_parse_and_reject_junk() {
        assert_eq!(parse_columns("0, 3,5").unwrap(), vec![0, 3, 5]);
        assert!(matches!(
            parse_columns("0,x"),
            Err(PlotError::BadColumnList { .. })
        ));
        assert!(parse_columns("").is_err());
    }

    #[test]
    fn windows_must_be_intervals() {
        let w = |from, to| Window { from, to }.validate();
        assert!(w(Some(1.0), Some(2.0)).is_ok());
        assert!(w(None, Some(2.0)).is_ok());
        assert!(matches!(
            w(Some(2.0), Some(1.0)),
            Err(PlotError::InvalidWindow { .. })
        ));
        assert!(w(Some(f64::NAN), None).is_err());
        assert!(w(Some(1.0), Some(1.0)).is_err());
    }

    #[test]
    fn window_indices_are_inclusive() {
        let t = [0.0, 0.5, 1.0, 1.5];
        let w = Window {
            from: Some(0.5),
            to: Some(1.0),
        };
        assert_eq!(w.indices(&t), 1..3);
        assert_eq!(Window::ALL.indices(&t), 0..4);
        let after = Window {
            from: Some(5.0),
            to: None,
        };
        assert!(after.indices(&t).is_empty());
    }

    #[test]
    fn axis_titles_name_quantity_and_unit() {
        assert_eq!(
            axis_title("bridge_displacement", "m"),
            "Vertical displacement (m)"
        );
        assert_eq!(
            axis_title("bridge_acceleration", "m/s^2"),
            "Vertical acceleration (m/s²)"
        );
        assert_eq!(axis_title("bogie_pitch", "rad"), "Bogie pitch (rad)");
        assert_eq!(with_unit("Dynamic factor", ""), "Dynamic factor");
    }
}
