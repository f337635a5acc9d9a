//! Time histories: curves against time with a legend.

use super::axis::{Area, AxisTitles, Scale, draw_axes, padded, tight};
use super::colour::{REFERENCE, Rgb, curve_colour};
use super::downsample::downsample_min_max;
use super::svg::{Anchor, Svg, px, shortened};
use super::{PlotError, Size, Window, axis_title, quantity};
use crate::solver::output::Series;

/// One curve: `values[k]` at `t[k]` (s, non-decreasing).
#[derive(Debug, Clone)]
pub struct Trace<'a> {
    pub label: String,
    pub t: &'a [f64],
    pub values: &'a [f64],
    /// Drawn dashed in a dark neutral colour: a reference curve (the beam
    /// model beside the plate, say) rather than one of the compared ones.
    pub dashed: bool,
}

/// Several curves against time on one pair of axes.
#[derive(Debug, Clone)]
pub struct LinePlot<'a> {
    pub title: String,
    /// Title of the vertical axis, quantity and unit (see [`axis_title`]).
    pub y_title: String,
    pub traces: Vec<Trace<'a>>,
    pub window: Window,
    pub size: Size,
}

/// A time history of one stored series of a job.
#[derive(Debug, Clone, Copy)]
pub struct HistoryRequest<'a> {
    /// The job's name (or id), shown in the title.
    pub job: &'a str,
    /// Indices into `series.columns`; `None` plots every column.
    pub columns: Option<&'a [usize]>,
    pub window: Window,
    pub size: Size,
}

impl<'a> HistoryRequest<'a> {
    /// Every column over the whole run at the default size.
    pub fn new(job: &'a str) -> Self {
        HistoryRequest {
            job,
            columns: None,
            window: Window::ALL,
            size: Size::default(),
        }
    }
}

/// The chosen columns of `series` against time: one curve per column, the
/// axes titled with quantity and unit, a legend of the column labels.
pub fn time_history(series: &Series, request: &HistoryRequest<'_>) -> Result<String, PlotError> {
    let all: Vec<usize>;
    let indices = match request.columns {
        Some(indices) => indices,
        None => {
            all = (0..series.columns.len()).collect();
            &all
        }
    };
    let traces = indices
        .iter()
        .map(|&index| {
            let column = series
                .columns
                .get(index)
                .ok_or_else(|| PlotError::UnknownColumn {
                    series: series.name.clone(),
                    index,
                    count: series.columns.len(),
                })?;
            Ok(Trace {
                label: column.label.clone(),
                t: &series.t,
                values: &column.values,
                dashed: false,
            })
        })
        .collect::<Result<Vec<_>, PlotError>>()?;
    let plot = LinePlot {
        title: format!("{} — {}", request.job, quantity(&series.name).1),
        y_title: axis_title(&series.name, &series.unit),
        traces,
        window: request.window,
        size: request.size,
    };
    // Keep the caller's column numbers in the document: the page links a
    // curve back to its column.
    render(&plot, Some(indices))
}

/// Several curves (typically the same probe of several runs) against time.
pub fn line_plot(plot: &LinePlot<'_>) -> Result<String, PlotError> {
    render(plot, None)
}

/// Margins around the plot area, px.
const LEFT: f64 = 84.0;
const TOP: f64 = 46.0;
const BOTTOM: f64 = 58.0;
/// Between the plot area and its legend.
pub(crate) const LEGEND_GAP: f64 = 14.0;
/// Longest legend label shown in full.
const LEGEND_CHARS: usize = 30;

fn render(plot: &LinePlot<'_>, column_numbers: Option<&[usize]>) -> Result<String, PlotError> {
    plot.window.validate()?;
    if plot.traces.is_empty() {
        return Err(PlotError::NoColumns);
    }
    for trace in &plot.traces {
        if trace.t.len() != trace.values.len() {
            return Err(PlotError::MismatchedLengths {
                label: trace.label.clone(),
                values: trace.values.len(),
                times: trace.t.len(),
            });
        }
    }
    let ranges: Vec<_> = plot
        .traces
        .iter()
        .map(|trace| plot.window.indices(trace.t))
        .collect();
    let (mut t0, mut t1) = (f64::INFINITY, f64::NEG_INFINITY);
    for (trace, range) in plot.traces.iter().zip(&ranges) {
        if let (Some(first), Some(last)) = (trace.t.get(range.start), range.end.checked_sub(1)) {
            t0 = t0.min(*first);
            t1 = t1.max(trace.t[last]);
        }
    }
    if t0 > t1 {
        return Err(plot.window.empty_error());
    }
    // A requested end is honoured even where the data stop short of it, so
    // that plots of one window line up.
    let x_domain = tight(plot.window.from.unwrap_or(t0), plot.window.to.unwrap_or(t1));

    let size = plot.size.clamped();
    let (area, legend) = panel_with_legend(size, plot.traces.iter().map(|t| t.label.as_str()));

    let buckets = area.width().max(1.0) as usize;
    let curves: Vec<Vec<(f64, f64)>> = plot
        .traces
        .iter()
        .zip(&ranges)
        .map(|(trace, r)| {
            downsample_min_max(&trace.t[r.clone()], &trace.values[r.clone()], buckets)
        })
        .collect();
    let (lo, hi) = curves
        .iter()
        .flatten()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
            (lo.min(p.1), hi.max(p.1))
        });
    if lo > hi {
        // Every sample in the window was non-finite.
        return Err(plot.window.empty_error());
    }

    let mut svg = Svg::new(size.width, size.height, &plot.title);
    title(&mut svg, size, &plot.title);
    let (xs, ys) = draw_axes(
        &mut svg,
        area,
        x_domain,
        padded(lo, hi),
        &AxisTitles {
            x: "Time (s)",
            y: &plot.y_title,
            grid: true,
        },
    );
    clip(&mut svg, area, "plot-area");
    svg.raw(format_args!(
        "<g class=\"data\" clip-path=\"url(#plot-area)\">\n"
    ));
    let colours = trace_colours(&plot.traces);
    // Dashed references go on top, where a bundle of solid curves cannot
    // hide them; the legend keeps the given order.
    let mut order: Vec<usize> = (0..plot.traces.len()).collect();
    order.sort_by_key(|&k| plot.traces[k].dashed);
    for k in order {
        let (curve, trace) = (&curves[k], &plot.traces[k]);
        let index = column_numbers.map_or(k, |c| c[k]);
        path(
            &mut svg,
            "",
            curve,
            (xs, ys),
            index,
            &trace.label,
            Stroke::curve(colours[k], trace.dashed),
        );
    }
    svg.raw(format_args!("</g>\n"));
    legend.draw(
        &mut svg,
        area,
        plot.traces
            .iter()
            .zip(&colours)
            .map(|(t, &c)| (t.label.as_str(), Stroke::curve(c, t.dashed))),
    );
    Ok(svg.finish())
}

/// The plot area of a one-panel plot of `size` with a legend of `labels`
/// right of it.
pub(crate) fn panel_with_legend<'l>(
    size: Size,
    labels: impl Iterator<Item = &'l str>,
) -> (Area, Legend) {
    let legend = Legend::layout(labels, size.height as f64 - TOP - BOTTOM);
    let area = Area {
        left: LEFT,
        top: TOP,
        right: size.width as f64 - legend.width - LEGEND_GAP,
        bottom: size.height as f64 - BOTTOM,
    };
    (area, legend)
}

/// Solid curves share the palette among themselves; dashed references are
/// a neutral dark grey, so that 27 probes plus one beam still get a clean
/// ramp across the width.
fn trace_colours(traces: &[Trace<'_>]) -> Vec<Rgb> {
    let solid = traces.iter().filter(|t| !t.dashed).count();
    let mut k = 0;
    traces
        .iter()
        .map(|t| {
            if t.dashed {
                REFERENCE
            } else {
                k += 1;
                curve_colour(k - 1, solid)
            }
        })
        .collect()
}

/// The plot title, centred above the plot.
pub(crate) fn title(svg: &mut Svg, size: Size, text: &str) {
    svg.text(
        size.width as f64 / 2.0,
        24.0,
        Anchor::Middle,
        "title",
        "font-size=\"15\" font-weight=\"bold\"",
        text,
    );
}

/// Defines the clip rectangle `#id` of a data layer, so that a curve
/// leaving a fixed window is cut at the frame rather than drawn over the
/// axes.
pub(crate) fn clip(svg: &mut Svg, area: Area, id: &str) {
    svg.raw(format_args!(
        "<defs><clipPath id=\"{id}\"><rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\"/></clipPath></defs>\n",
        px(area.left),
        px(area.top),
        px(area.width()),
        px(area.height())
    ));
}

/// How a curve is stroked.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Stroke {
    colour: Rgb,
    width_px: f64,
    dashed: bool,
    /// 1 is opaque.
    opacity: f64,
}

impl Stroke {
    pub(crate) const fn new(colour: Rgb, width_px: f64, dashed: bool, opacity: f64) -> Stroke {
        Stroke {
            colour,
            width_px,
            dashed,
            opacity,
        }
    }

    /// A data curve: thin, opaque, dashed for a reference curve.
    pub(crate) fn curve(colour: Rgb, dashed: bool) -> Stroke {
        Stroke::new(colour, 1.4, dashed, 1.0)
    }

    /// The stroke attributes, at least `min_width` px wide (a legend
    /// sample is short and needs the weight to show its colour).
    fn attributes(&self, min_width: f64) -> String {
        let mut a = format!(
            "stroke=\"{}\" stroke-width=\"{}\"",
            self.colour,
            self.width_px.max(min_width)
        );
        if self.dashed {
            a.push_str(" stroke-dasharray=\"7 4\"");
        }
        if self.opacity < 1.0 {
            a.push_str(&format!(" stroke-opacity=\"{}\"", self.opacity));
        }
        a
    }
}

/// One data curve as a `<path class="series">`, with the `more` class
/// tokens if any (`envelope`); `index` is its number in the request (the
/// column index for a series), for scripts and tests.
pub(crate) fn path(
    svg: &mut Svg,
    more: &str,
    points: &[(f64, f64)],
    (xs, ys): (Scale, Scale),
    index: usize,
    label: &str,
    stroke: Stroke,
) {
    let mut d = String::with_capacity(points.len() * 12);
    for (k, &(t, v)) in points.iter().enumerate() {
        // "M x y L x y x y ...": the repeated line-to is implicit.
        d.push_str(match k {
            0 => "M",
            1 => "L",
            _ => " ",
        });
        d.push_str(&format!("{} {}", px(xs.map(t)), px(ys.map(v))));
    }
    svg.raw(format_args!(
        "<path class=\"series{}{more}\" data-index=\"{index}\" data-label=\"{}\" d=\"{d}\" fill=\"none\" \
         {} stroke-linejoin=\"round\"/>\n",
        if more.is_empty() { "" } else { " " },
        super::svg::escape(label),
        stroke.attributes(0.0)
    ));
}

/// A legend right of the plot: as many entries per column as fit the
/// height, more columns when they do not.
pub(crate) struct Legend {
    rows: usize,
    row_height: f64,
    column_width: f64,
    font_size: f64,
    /// Total width, px.
    pub(crate) width: f64,
}

impl Legend {
    /// Sizes a legend of `labels` for a plot area `height` px high. Label
    /// widths are estimated at 0.6 em per character (generous for a
    /// sans-serif font), the only place text size matters to the layout.
    pub(crate) fn layout<'l>(labels: impl Iterator<Item = &'l str>, height: f64) -> Legend {
        let (count, chars) = labels.fold((0usize, 0usize), |(n, w), l| {
            (n + 1, w.max(l.chars().count().min(LEGEND_CHARS)))
        });
        let row_height = (height / count.max(1) as f64).clamp(12.0, 17.0);
        let font_size = if row_height < 15.0 { 10.0 } else { 11.0 };
        let rows = ((height / row_height).floor() as usize).max(1);
        let columns = count.div_ceil(rows);
        let column_width = 34.0 + 0.6 * font_size * chars as f64;
        Legend {
            rows,
            row_height,
            column_width,
            font_size,
            width: columns as f64 * column_width,
        }
    }

    /// Draws the entries right of the plot area `beside`, level with its top.
    pub(crate) fn draw<'l>(
        &self,
        svg: &mut Svg,
        beside: Area,
        entries: impl Iterator<Item = (&'l str, Stroke)>,
    ) {
        let (x, y) = (beside.right + LEGEND_GAP, beside.top);
        svg.raw(format_args!(
            "<g class=\"legend\" font-size=\"{}\">\n",
            self.font_size
        ));
        for (k, (label, stroke)) in entries.enumerate() {
            let x = x + (k / self.rows) as f64 * self.column_width;
            let y = y + ((k % self.rows) as f64 + 0.5) * self.row_height;
            svg.line((x, y), (x + 24.0, y), &stroke.attributes(2.0));
            svg.text(
                x + 30.0,
                y,
                Anchor::Start,
                "legend-label",
                "dominant-baseline=\"middle\"",
                &shortened(label, LEGEND_CHARS),
            );
        }
        svg.raw(format_args!("</g>\n"));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::testing::{has_class, parse, paths, plate_series, texts_of_class};

    #[test]
    fn a_history_has_titles_a_legend_and_one_path_per_column() {
        let series = plate_series("bridge_displacement", 27, 8_524);
        let columns = [0, 13, 26];
        let request = HistoryRequest {
            columns: Some(&columns),
            ..HistoryRequest::new("paper plate & <beam>")
        };
        let svg = time_history(&series, &request).unwrap();
        let doc = parse(&svg);

        assert_eq!(
            texts_of_class(&doc, "title"),
            ["paper plate & <beam> — bridge vertical displacement"]
        );
        let labels = texts_of_class(&doc, "axis-label");
        assert!(labels.contains(&"Time (s)".to_string()), "{labels:?}");
        assert!(labels.contains(&"Vertical displacement (m)".to_string()));
        assert_eq!(
            texts_of_class(&doc, "legend-label"),
            ["span0 x=16 y=0", "span0 x=16 y=6.5", "span0 x=16 y=13"]
        );
        let paths = paths(&doc);
        assert_eq!(paths.len(), 3);
        assert!(paths.iter().all(|p| has_class(p, "series")));
        let indices: Vec<_> = paths
            .iter()
            .map(|p| p.attribute("data-index").unwrap())
            .collect();
        assert_eq!(indices, ["0", "13", "26"]);
        // Displacements of 1e-4 m are labelled in units of 10^-4.
        assert_eq!(texts_of_class(&doc, "exponent"), ["×10⁻⁴"]);
    }

    #[test]
    fn long_series_are_drawn_with_at_most_two_points_per_pixel() {
        let series = plate_series("bridge_displacement", 1, 50_000);
        let svg = time_history(&series, &HistoryRequest::new("long")).unwrap();
        let doc = parse(&svg);
        let d = paths(&doc)[0].attribute("d").unwrap();
        let points = d.split(['M', 'L', ' ']).filter(|s| !s.is_empty()).count() / 2;
        assert!(points <= 2 * 800, "{points} points");
    }

    #[test]
    fn every_column_by_default_and_a_window_restricts_the_time_axis() {
        let series = plate_series("bridge_acceleration", 5, 2_000);
        let request = HistoryRequest {
            window: Window {
                from: Some(0.2),
                to: Some(0.6),
            },
            ..HistoryRequest::new("w")
        };
        let svg = time_history(&series, &request).unwrap();
        let doc = parse(&svg);
        assert_eq!(paths(&doc).len(), 5);
        let ticks: Vec<f64> = doc
            .descendants()
            .filter(|n| has_class(n, "tick") && n.attribute("text-anchor") == Some("middle"))
            .map(|n| n.text().unwrap().replace('−', "-").parse().unwrap())
            .collect();
        assert!(ticks.iter().all(|&t| (0.2..=0.6).contains(&t)), "{ticks:?}");
        assert!(
            texts_of_class(&doc, "axis-label").contains(&"Vertical acceleration (m/s²)".into())
        );
    }

    #[test]
    fn typed_errors_for_bad_requests() {
        let series = plate_series("bridge_displacement", 3, 100);
        let unknown = HistoryRequest {
            columns: Some(&[1, 3]),
            ..HistoryRequest::new("e")
        };
        assert_eq!(
            time_history(&series, &unknown),
            Err(PlotError::UnknownColumn {
                series: "bridge_displacement".into(),
                index: 3,
                count: 3
            })
        );
        let none = HistoryRequest {
            columns: Some(&[]),
            ..HistoryRequest::new("e")
        };
        assert_eq!(time_history(&series, &none), Err(PlotError::NoColumns));
        let empty = HistoryRequest {
            window: Window {
                from: Some(10.0),
                to: Some(11.0),
            },
            ..HistoryRequest::new("e")
        };
        assert!(matches!(
            time_history(&series, &empty),
            Err(PlotError::EmptyWindow { .. })
        ));
        let backwards = HistoryRequest {
            window: Window {
                from: Some(0.05),
                to: Some(0.01),
            },
            ..HistoryRequest::new("e")
        };
        assert!(matches!(
            time_history(&series, &backwards),
            Err(PlotError::InvalidWindow { .. })
        ));
    }

    #[test]
    fn comparisons_draw_dashed_references_and_runs_of_different_lengths() {
        let a = plate_series("bridge_displacement", 1, 1_000);
        let b = plate_series("bridge_displacement", 1, 1_500);
        let mut plot = LinePlot {
            title: "speeds".into(),
            y_title: axis_title("bridge_displacement", "m"),
            traces: vec![
                Trace {
                    label: "plate".into(),
                    t: &a.t,
                    values: &a.columns[0].values,
                    dashed: false,
                },
                Trace {
                    label: "beam".into(),
                    t: &b.t,
                    values: &b.columns[0].values,
                    dashed: true,
                },
            ],
            window: Window::ALL,
            size: Size::default(),
        };
        // The reference first in the legend, last (on top) in the drawing.
        plot.traces.swap(0, 1);
        let svg = line_plot(&plot).unwrap();
        let doc = parse(&svg);
        let paths = paths(&doc);
        assert_eq!(paths.len(), 2);
        assert_eq!(paths[1].attribute("data-label"), Some("beam"));
        assert_eq!(paths[1].attribute("stroke-dasharray"), Some("7 4"));
        assert_eq!(paths[1].attribute("stroke"), Some("#222222"));
        assert_eq!(texts_of_class(&doc, "legend-label"), ["beam", "plate"]);
    }

    proptest::proptest! {
        /// Any job name and column label, markup and control characters
        /// included, still gives well-formed XML with the name in the title.
        #[test]
        fn any_text_is_escaped(name in "\\PC{0,40}", label in ".{0,40}") {
            let mut series = plate_series("bridge_displacement", 1, 50);
            series.columns[0].label = label;
            let svg = time_history(&series, &HistoryRequest::new(&name)).unwrap();
            let doc = parse(&svg);
            let title = texts_of_class(&doc, "title").concat();
            proptest::prop_assert!(title.starts_with(&name), "{title:?}");
        }
    }

    #[test]
    fn a_flat_single_sample_series_still_draws() {
        let mut series = plate_series("bridge_displacement", 1, 1);
        series.columns[0].values[0] = 0.0;
        let svg = time_history(&series, &HistoryRequest::new("one")).unwrap();
        assert_eq!(paths(&parse(&svg)).len(), 1);
    }
}
