//! A width × time map of a probe series (the paper's Fig. 11, left): one row
//! per mid-span probe across the deck, one column per time cell, coloured by
//! the signed value on a diverging scale.

use super::axis::{Area, AxisTitles, Scale, draw_axes, ticks};
use super::colour::diverging;
use super::lines::{clip, title};
use super::svg::{Anchor, Svg, power_of_ten, px};
use super::{PlotError, Size, Window, axis_title, quantity};
use crate::solver::output::{Column, Series};

/// A heat map of one span of a job's probe series.
#[derive(Debug, Clone, Copy)]
pub struct MapRequest<'a> {
    /// The job's name (or id), shown in the title.
    pub job: &'a str,
    /// The span whose mid-span line is mapped (0 is the first).
    pub span: usize,
    pub window: Window,
    pub size: Size,
    /// At most this many cells along time (never more than one per pixel
    /// nor more than there are samples).
    pub max_time_cells: usize,
}

impl<'a> MapRequest<'a> {
    /// Span 0, the whole run, up to 320 time cells.
    pub fn new(job: &'a str) -> Self {
        MapRequest {
            job,
            span: 0,
            window: Window::ALL,
            size: Size {
                width: 800,
                height: 420,
            },
            max_time_cells: 320,
        }
    }
}

/// Margins, px; the right one holds the colour scale.
const LEFT: f64 = 84.0;
const TOP: f64 = 46.0;
const BOTTOM: f64 = 58.0;
const RIGHT: f64 = 118.0;

/// The probe columns of `series` on the fullest line across the width of
/// `request.span` (for a plate job's `bridge_acceleration`: the mid-span
/// probes), as a `y` × time map. Each cell shows the sample of largest
/// magnitude in its time interval, with its sign, so that pooling many
/// samples into a cell keeps the peaks (an average of an oscillation would
/// cancel them). The colour scale is symmetric about zero.
pub fn acceleration_map(series: &Series, request: &MapRequest<'_>) -> Result<String, PlotError> {
    request.window.validate()?;
    let rows = width_line(series, request.span)?;
    for column in &rows {
        if column.values.len() != series.t.len() {
            return Err(PlotError::MismatchedLengths {
                label: column.label.clone(),
                values: column.values.len(),
                times: series.t.len(),
            });
        }
    }
    let range = request.window.indices(&series.t);
    if range.is_empty() {
        return Err(request.window.empty_error());
    }

    let size = request.size.clamped();
    let area = Area {
        left: LEFT,
        top: TOP,
        right: size.width as f64 - RIGHT,
        bottom: size.height as f64 - BOTTOM,
    };
    let n = range.len();
    let cells = n
        .min(request.max_time_cells)
        .min(area.width() as usize)
        .max(1);
    // Sample index where each time cell starts, and one past the end.
    let starts: Vec<usize> = (0..=cells).map(|k| range.start + k * n / cells).collect();
    let t = &series.t;
    let (t0, t1) = (t[range.start], t[range.end - 1]);
    let x_domain = if t1 > t0 {
        (t0, t1)
    } else {
        (t0 - 0.5, t0 + 0.5)
    };
    let edge = |k: usize| {
        if k == 0 {
            x_domain.0
        } else if k == cells {
            x_domain.1
        } else {
            t[starts[k]]
        }
    };
    let peaks: Vec<Vec<f64>> = rows
        .iter()
        .map(|column| {
            (0..cells)
                .map(|k| signed_peak(&column.values[starts[k]..starts[k + 1]]))
                .collect()
        })
        .collect();
    let largest = peaks
        .iter()
        .flatten()
        .filter(|v| v.is_finite())
        .fold(0.0f64, |m, v| m.max(v.abs()));
    let scale = if largest > 0.0 { largest } else { 1.0 };

    // Each row spans half-way to its neighbours; the outer rows as far out
    // as they reach in.
    let ys: Vec<f64> = rows.iter().map(|c| probe_y(c)).collect();
    let mut row_edges = Vec::with_capacity(ys.len() + 1);
    row_edges.push(ys[0] - 0.5 * (ys[1] - ys[0]));
    row_edges.extend(ys.windows(2).map(|w| 0.5 * (w[0] + w[1])));
    row_edges.push(ys[ys.len() - 1] + 0.5 * (ys[ys.len() - 1] - ys[ys.len() - 2]));
    let y_domain = (row_edges[0], row_edges[row_edges.len() - 1]);

    let x = rows[0].probe.map_or(0.0, |p| p.x);
    let text = format!(
        "{} — {} across the width, span {} at x = {x} m",
        request.job,
        quantity(&series.name).1,
        request.span
    );
    let mut svg = Svg::new(size.width, size.height, &text);
    title(&mut svg, size, &text);
    let xs = Scale::new(x_domain, (area.left, area.right));
    let vs = Scale::new(y_domain, (area.bottom, area.top));
    clip(&mut svg, area, "plot-area");
    // crispEdges and a slight overlap keep hairline seams out of the map.
    svg.raw(format_args!(
        "<g class=\"cells\" clip-path=\"url(#plot-area)\" shape-rendering=\"crispEdges\">\n"
    ));
    for (r, row) in peaks.iter().enumerate() {
        let (y_top, y_bottom) = (vs.map(row_edges[r + 1]), vs.map(row_edges[r]));
        for (k, &v) in row.iter().enumerate() {
            let (x0, x1) = (xs.map(edge(k)), xs.map(edge(k + 1)));
            let fill = if v.is_finite() {
                diverging(v / scale).to_string()
            } else {
                "#bdbdbd".to_string()
            };
            svg.raw(format_args!(
                "<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"{fill}\"/>\n",
                px(x0),
                px(y_top),
                px(x1 - x0 + 0.4),
                px(y_bottom - y_top + 0.4)
            ));
        }
    }
    svg.raw(format_args!("</g>\n"));
    draw_axes(
        &mut svg,
        area,
        x_domain,
        y_domain,
        &AxisTitles {
            x: "Time (s)",
            y: "Width coordinate y (m)",
            grid: false,
        },
    );
    colour_scale(
        &mut svg,
        area,
        scale,
        &axis_title(&series.name, &series.unit),
    );
    Ok(svg.finish())
}

/// The probe columns of `span` on its line across the width with the most
/// probes, by increasing `y`; at least two are needed for a map.
fn width_line(series: &Series, span: usize) -> Result<Vec<&Column>, PlotError> {
    let on_span: Vec<&Column> = series
        .columns
        .iter()
        .filter(|c| c.probe.is_some_and(|p| p.span == span))
        .collect();
    let mut best: Vec<&Column> = Vec::new();
    for c in &on_span {
        let x = c.probe.map(|p| p.x);
        let line: Vec<&Column> = on_span
            .iter()
            .copied()
            .filter(|d| d.probe.map(|p| p.x) == x)
            .collect();
        if line.len() > best.len() {
            best = line;
        }
    }
    best.sort_by(|a, b| probe_y(a).total_cmp(&probe_y(b)));
    best.dedup_by(|a, b| probe_y(a) == probe_y(b));
    if best.len() < 2 {
        return Err(PlotError::NotAcrossTheWidth {
            series: series.name.clone(),
            span,
            rows: best.len(),
        });
    }
    Ok(best)
}

fn probe_y(column: &Column) -> f64 {
    column.probe.map_or(0.0, |p| p.y)
}

/// The finite sample of largest magnitude, with its sign (NaN if none).
fn signed_peak(values: &[f64]) -> f64 {
    values
        .iter()
        .copied()
        .filter(|v| v.is_finite())
        .fold(f64::NAN, |m, v| {
            if m.is_nan() || v.abs() > m.abs() {
                v
            } else {
                m
            }
        })
}

/// A vertical colour bar right of the map, from `-scale` to `+scale`, with
/// ticks and the quantity's title.
fn colour_scale(svg: &mut Svg, area: Area, scale: f64, quantity: &str) {
    let (x0, x1) = (area.right + 16.0, area.right + 32.0);
    svg.raw(format_args!(
        "<g class=\"colour-scale\">\n<defs><linearGradient id=\"colour-ramp\" x1=\"0\" y1=\"1\" x2=\"0\" y2=\"0\">\n"
    ));
    for k in 0..=10 {
        let s = k as f64 / 10.0;
        svg.raw(format_args!(
            "<stop offset=\"{s}\" stop-color=\"{}\"/>\n",
            diverging(2.0 * s - 1.0)
        ));
    }
    svg.raw(format_args!(
        "</linearGradient></defs>\n<rect x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"url(#colour-ramp)\" stroke=\"#333333\"/>\n",
        px(x0),
        px(area.top),
        px(x1 - x0),
        px(area.height())
    ));
    let bar = Scale::new((-scale, scale), (area.bottom, area.top));
    let marks = ticks(-scale, scale, 6);
    for (v, label) in marks.values.iter().zip(&marks.labels) {
        let y = bar.map(*v);
        svg.line((x1, y), (x1 + 4.0, y), "stroke=\"#333333\"");
        svg.text(
            x1 + 7.0,
            y,
            Anchor::Start,
            "tick",
            "dominant-baseline=\"middle\" font-size=\"11\"",
            label,
        );
    }
    if marks.exponent != 0 {
        let text = power_of_ten(marks.exponent);
        svg.text(x0, area.top - 6.0, Anchor::Start, "exponent", "", &text);
    }
    let (lx, ly) = (x1 + 62.0, (area.top + area.bottom) / 2.0);
    let rotate = format!(
        "font-size=\"13\" transform=\"rotate(-90 {} {})\"",
        px(lx),
        px(ly)
    );
    svg.text(
        lx,
        ly,
        Anchor::Middle,
        "axis-label colour",
        &rotate,
        quantity,
    );
    svg.raw(format_args!("</g>\n"));
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::testing::{parse, plate_series, texts_of_class};

    /// A zero field with one positive spike at row 2, sample 50.
    fn spike(rows: usize, samples: usize) -> Series {
        let mut series = plate_series("bridge_acceleration", rows, samples);
        for column in &mut series.columns {
            column.values.iter_mut().for_each(|v| *v = 0.0);
        }
        series.columns[2].values[50] = 0.5;
        series
    }

    fn cell_fills(svg: &str) -> Vec<String> {
        let doc = parse(svg);
        let cells = doc
            .descendants()
            .find(|n| n.attribute("class") == Some("cells"))
            .expect("a cells group");
        cells
            .children()
            .filter(|n| n.has_tag_name("rect"))
            .map(|n| n.attribute("fill").unwrap().to_string())
            .collect()
    }

    #[test]
    fn one_cell_per_probe_and_sample_when_they_fit() {
        let svg = acceleration_map(&spike(5, 100), &MapRequest::new("map")).unwrap();
        let fills = cell_fills(&svg);
        assert_eq!(fills.len(), 5 * 100);
        // Only the spike is coloured, at the top of the scale; the rest is white.
        assert_eq!(fills.iter().filter(|f| *f == "#67001f").count(), 1);
        assert_eq!(fills.iter().filter(|f| *f == "#f7f7f7").count(), 499);
        assert_eq!(fills[2 * 100 + 50], "#67001f");
    }

    #[test]
    fn pooled_cells_keep_the_peak() {
        let request = MapRequest {
            max_time_cells: 40,
            ..MapRequest::new("map")
        };
        let fills = cell_fills(&acceleration_map(&spike(5, 1_000), &request).unwrap());
        assert_eq!(fills.len(), 5 * 40);
        assert_eq!(fills.iter().filter(|f| *f == "#67001f").count(), 1);
        // Sample 50 of 1000 falls in time cell 2 of 40.
        assert_eq!(fills[2 * 40 + 2], "#67001f");
    }

    #[test]
    fn axes_and_colour_scale_are_titled() {
        let svg = acceleration_map(&spike(27, 300), &MapRequest::new("plate W_t = 5")).unwrap();
        let doc = parse(&svg);
        assert_eq!(
            texts_of_class(&doc, "axis-label"),
            [
                "Time (s)",
                "Width coordinate y (m)",
                "Vertical acceleration (m/s²)"
            ]
        );
        assert_eq!(
            texts_of_class(&doc, "title"),
            ["plate W_t = 5 — bridge vertical acceleration across the width, span 0 at x = 16 m"]
        );
        let scale_ticks = doc
            .descendants()
            .find(|n| n.attribute("class") == Some("colour-scale"))
            .unwrap()
            .descendants()
            .filter(|n| n.attribute("class") == Some("tick"))
            .count();
        assert!(scale_ticks >= 3);
    }

    #[test]
    fn a_single_probe_is_not_a_map() {
        let beam = plate_series("bridge_acceleration", 1, 100);
        assert_eq!(
            acceleration_map(&beam, &MapRequest::new("beam")),
            Err(PlotError::NotAcrossTheWidth {
                series: "bridge_acceleration".into(),
                span: 0,
                rows: 1
            })
        );
    }
}
