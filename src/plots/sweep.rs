//! A sweep's peaks against speed (docs/design-check-api.md, `sweep.svg`):
//! one curve per train, the envelope over the trains, the design limit and
//! the resonance speeds `v_i = n0 D / i` (EN 1991-2 6.4.6.1.1) of the HSLM
//! trains. The caller picks the quantity and passes plain numbers; which
//! extreme the envelope takes (the minimum for a contact force) is its
//! business.

use super::axis::{Area, AxisTitles, Scale, draw_axes, padded, tight};
use super::colour::{LIMIT, REFERENCE, curve_colour};
use super::lines::{Stroke, clip, panel_with_legend, path, title};
use super::svg::{Anchor, Svg, escape, px, shortened};
use super::{PlotError, Size, with_unit};

/// One quantity at a list of speeds: a train's peaks, or their envelope.
#[derive(Debug, Clone, PartialEq)]
pub struct SpeedCurve<'a> {
    pub label: &'a str,
    /// km/h, in any order (drawn by increasing speed).
    pub speeds: Vec<f64>,
    /// `values[k]` at `speeds[k]`, in `unit`.
    pub values: Vec<f64>,
}

/// A sweep plot of one quantity.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepPlotRequest<'a> {
    /// The job's name (or id), shown in the title.
    pub label: &'a str,
    /// The quantity, e.g. `Max deck acceleration`.
    pub quantity_title: &'a str,
    /// Its SI unit, e.g. `m/s^2`; empty for a dimensionless one.
    pub unit: &'a str,
    /// One per train that has the quantity.
    pub curves: Vec<SpeedCurve<'a>>,
    /// The envelope over the trains.
    pub envelope: Option<SpeedCurve<'a>>,
    /// The limit and its label, e.g. `(3.5, "limit 3.5 m/s², EN 1990 A2.4.4.2.1")`.
    pub limit: Option<(f64, &'a str)>,
    /// Resonance speeds (km/h) and their labels, e.g. `HSLM-A4 i=1`; those
    /// outside the speeds of the curves are not drawn.
    pub resonances: Vec<(f64, String)>,
    pub size: Size,
}

/// The envelope lies under the train curves, wide and translucent, so that
/// the curve of the governing train shows on top of it.
const ENVELOPE: Stroke = Stroke::new(REFERENCE, 5.0, false, 0.35);

/// Resonance labels run up their line; lines closer than this (px) share
/// one label, so that the labels never overprint.
const RESONANCE_LABEL_SPACING: f64 = 11.0;
const RESONANCE_FONT: f64 = 9.0;

/// A white outline under a label, so that it reads over curves and lines.
const HALO: &str =
    "stroke=\"#ffffff\" stroke-width=\"3\" stroke-linejoin=\"round\" paint-order=\"stroke\"";

/// Peaks against speed: the curves of the trains over the envelope, a
/// dashed horizontal line at the limit, a thin vertical line at each
/// resonance speed. The vertical axis starts at zero for a non-negative
/// quantity (a peak is a magnitude) and always reaches the limit.
pub fn sweep_plot(req: &SweepPlotRequest<'_>) -> Result<String, PlotError> {
    let curves = req
        .curves
        .iter()
        .map(sorted_points)
        .collect::<Result<Vec<_>, _>>()?;
    let envelope = req.envelope.as_ref().map(sorted_points).transpose()?;
    if curves.iter().all(Vec::is_empty) {
        return Err(PlotError::NoCurves {
            quantity: req.quantity_title.to_string(),
        });
    }
    if let Some((value, label)) = req.limit
        && !value.is_finite()
    {
        return Err(not_finite(label));
    }
    if let Some((_, label)) = req.resonances.iter().find(|(s, _)| !s.is_finite()) {
        return Err(not_finite(label));
    }

    let points = || curves.iter().chain(&envelope).flatten();
    let (v0, v1) = points().fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
        (lo.min(p.0), hi.max(p.0))
    });
    let limit = req.limit.map(|(value, _)| value);
    let (lo, hi) = points()
        .map(|p| p.1)
        .chain(limit)
        .fold((0.0f64, 0.0f64), |(lo, hi), v| (lo.min(v), hi.max(v)));
    let (mut y0, y1) = padded(lo, hi);
    if lo >= 0.0 {
        y0 = 0.0;
    }
    let x_domain = tight(v0, v1);

    let size = req.size.clamped();
    let labels = req.curves.iter().chain(&req.envelope).map(|c| c.label);
    let (area, legend) = panel_with_legend(size, labels);
    let text = format!("{} — {} against speed", req.label, req.quantity_title);
    let mut svg = Svg::new(size.width, size.height, &text);
    title(&mut svg, size, &text);
    let y_title = with_unit(req.quantity_title, req.unit);
    let scales = draw_axes(
        &mut svg,
        area,
        x_domain,
        (y0, y1),
        &AxisTitles {
            x: "Speed (km/h)",
            y: &y_title,
            grid: true,
        },
    );
    let resonances: Vec<(f64, &str)> = {
        let mut inside: Vec<(f64, &str)> = req
            .resonances
            .iter()
            .filter(|(s, _)| (x_domain.0..=x_domain.1).contains(s))
            .map(|(s, label)| (*s, label.as_str()))
            .collect();
        inside.sort_by(|a, b| a.0.total_cmp(&b.0));
        inside
    };

    clip(&mut svg, area, "plot-area");
    svg.raw(format_args!(
        "<g class=\"data\" clip-path=\"url(#plot-area)\">\n"
    ));
    resonance_lines(&mut svg, area, scales.0, &resonances);
    let strokes: Vec<Stroke> = (0..curves.len())
        .map(|k| Stroke::curve(curve_colour(k, curves.len()), false))
        .collect();
    if let (Some(points), Some(curve)) = (&envelope, &req.envelope) {
        path(
            &mut svg,
            "envelope",
            points,
            scales,
            curves.len(),
            curve.label,
            ENVELOPE,
        );
    }
    for (k, (points, curve)) in curves.iter().zip(&req.curves).enumerate() {
        path(&mut svg, "", points, scales, k, curve.label, strokes[k]);
    }
    let labels = resonance_groups(scales.0, &resonances);
    if let Some(limit) = req.limit {
        let at: Vec<f64> = labels.iter().map(|l| l.0).collect();
        limit_line(&mut svg, area, scales.1, limit, &at);
    }
    resonance_labels(&mut svg, area, &labels);
    svg.raw(format_args!("</g>\n"));

    let entries = req
        .curves
        .iter()
        .zip(strokes)
        .map(|(c, s)| (c.label, s))
        .chain(req.envelope.iter().map(|c| (c.label, ENVELOPE)));
    legend.draw(&mut svg, area, entries);
    Ok(svg.finish())
}

fn not_finite(label: &str) -> PlotError {
    PlotError::NotFinite {
        label: label.to_string(),
    }
}

/// The `(speed, value)` points of a curve by increasing speed.
fn sorted_points(curve: &SpeedCurve<'_>) -> Result<Vec<(f64, f64)>, PlotError> {
    if curve.speeds.len() != curve.values.len() {
        return Err(PlotError::MismatchedSpeeds {
            label: curve.label.to_string(),
            values: curve.values.len(),
            speeds: curve.speeds.len(),
        });
    }
    let mut points: Vec<(f64, f64)> = curve
        .speeds
        .iter()
        .copied()
        .zip(curve.values.iter().copied())
        .collect();
    if points.iter().any(|p| !p.0.is_finite() || !p.1.is_finite()) {
        return Err(not_finite(curve.label));
    }
    points.sort_by(|a, b| a.0.total_cmp(&b.0));
    Ok(points)
}

/// A dashed line across the plot at the limit, its label above one end:
/// the end where fewer resonance labels stand.
fn limit_line(svg: &mut Svg, area: Area, ys: Scale, (value, label): (f64, &str), labels: &[f64]) {
    let y = ys.map(value);
    svg.line(
        (area.left, y),
        (area.right, y),
        &format!(
            "class=\"limit\" data-value=\"{value}\" stroke=\"{LIMIT}\" stroke-width=\"1.6\" \
             stroke-dasharray=\"8 4\""
        ),
    );
    // 0.6 em a character at the 12 px font, as the legend estimates.
    let width = 0.6 * 12.0 * label.chars().count() as f64;
    let (left, right) = (area.left + 6.0, area.right - 6.0);
    let crowding =
        |from: f64, to: f64| labels.iter().filter(|&&x| (from..=to).contains(&x)).count();
    let (x, anchor) = if crowding(left, left + width) < crowding(right - width, right) {
        (left, Anchor::Start)
    } else {
        (right, Anchor::End)
    };
    svg.text(
        x,
        y - 5.0,
        anchor,
        "limit-label",
        &format!("fill=\"{LIMIT}\" {HALO}"),
        label,
    );
}

/// A thin vertical line at each resonance speed (sorted).
fn resonance_lines(svg: &mut Svg, area: Area, xs: Scale, resonances: &[(f64, &str)]) {
    for &(speed, label) in resonances {
        let x = xs.map(speed);
        svg.line(
            (x, area.top),
            (x, area.bottom),
            &format!(
                "class=\"resonance\" data-label=\"{}\" data-speed=\"{speed}\" stroke=\"#6e6e6e\" \
                 stroke-width=\"0.8\" stroke-dasharray=\"2 3\"",
                escape(label)
            ),
        );
    }
}

/// The labels of the resonance lines at their `x` (px): neighbours closer
/// than a label's height share one label, listing them.
fn resonance_groups(xs: Scale, resonances: &[(f64, &str)]) -> Vec<(f64, String)> {
    let mut groups: Vec<(f64, Vec<&str>)> = Vec::new();
    for &(speed, label) in resonances {
        let x = xs.map(speed);
        match groups.last_mut() {
            Some((first, labels)) if x - *first < RESONANCE_LABEL_SPACING => labels.push(label),
            _ => groups.push((x, vec![label])),
        }
    }
    groups
        .into_iter()
        .map(|(x, labels)| (x, labels.join(", ")))
        .collect()
}

/// The resonance labels, reading upwards left of their line from the top
/// of the plot, cut to the plot's height.
fn resonance_labels(svg: &mut Svg, area: Area, groups: &[(f64, String)]) {
    // 0.6 em a character, as the legend estimates.
    let chars = ((area.height() - 8.0) / (0.6 * RESONANCE_FONT)).max(1.0) as usize;
    for (x, text) in groups {
        let (x, y) = (x - 2.0, area.top + 4.0);
        svg.text(
            x,
            y,
            Anchor::End,
            "resonance-label",
            &format!(
                "font-size=\"{RESONANCE_FONT}\" fill=\"#555555\" {HALO} transform=\"rotate(-90 {} {})\"",
                px(x),
                px(y)
            ),
            &shortened(text, chars),
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::testing::{
        AxisMap, has_class, nodes_of_class, parse, paths, texts_of_class, vertices,
    };

    /// HSLM-like peaks: a resonance bump per train at `v_1 = n0 D` with
    /// n0 = 4 Hz and D = 18 + k m.
    fn trains(count: usize) -> (Vec<String>, Vec<(f64, String)>) {
        let labels = (1..=count).map(|k| format!("HSLM-A{k}")).collect();
        let resonances = (1..=count)
            .map(|k| (4.0 * (17.0 + k as f64) * 3.6, format!("HSLM-A{k} i=1")))
            .collect();
        (labels, resonances)
    }

    fn speeds() -> Vec<f64> {
        (0..56).map(|k| 145.0 + 5.0 * k as f64).collect()
    }

    fn peaks(k: usize) -> Vec<f64> {
        let v1 = 4.0 * (18.0 + k as f64) * 3.6;
        speeds()
            .iter()
            .map(|v| 0.2 + 2.5 / (1.0 + ((v - v1) / 12.0).powi(2)))
            .collect()
    }

    fn envelope_of(curves: &[SpeedCurve<'_>]) -> Vec<f64> {
        (0..speeds().len())
            .map(|j| {
                curves
                    .iter()
                    .map(|c| c.values[j])
                    .fold(f64::NEG_INFINITY, f64::max)
            })
            .collect()
    }

    fn plot<'a>(labels: &'a [String], resonances: &[(f64, String)]) -> SweepPlotRequest<'a> {
        let curves: Vec<SpeedCurve<'a>> = labels
            .iter()
            .enumerate()
            .map(|(k, label)| SpeedCurve {
                label,
                speeds: speeds(),
                values: peaks(k),
            })
            .collect();
        let envelope = SpeedCurve {
            label: "envelope",
            speeds: speeds(),
            values: envelope_of(&curves),
        };
        SweepPlotRequest {
            label: "paper beam",
            quantity_title: "Max deck acceleration",
            unit: "m/s^2",
            curves,
            envelope: Some(envelope),
            limit: Some((3.5, "limit 3.5 m/s², EN 1990 A2.4.4.2.1(4)P")),
            resonances: resonances.to_vec(),
            size: Size::default(),
        }
    }

    /// The plot of `count` trains with their resonances.
    fn drawn(count: usize) -> (Vec<String>, Vec<(f64, String)>, String) {
        let (labels, resonances) = trains(count);
        let svg = sweep_plot(&plot(&labels, &resonances)).unwrap();
        (labels, resonances, svg)
    }

    #[test]
    fn one_path_per_train_and_the_envelope_under_them() {
        let (labels, _, svg) = drawn(10);
        let doc = parse(&svg);
        let paths = paths(&doc);
        assert_eq!(paths.len(), 11);
        assert!(paths.iter().all(|p| has_class(p, "series")));
        // The envelope is drawn first, so that the trains lie on it.
        assert!(has_class(&paths[0], "envelope"));
        assert_eq!(paths[0].attribute("data-label"), Some("envelope"));
        assert_eq!(paths[0].attribute("stroke-width"), Some("5"));
        let drawn: Vec<_> = paths[1..]
            .iter()
            .map(|p| p.attribute("data-label").unwrap())
            .collect();
        assert_eq!(drawn, labels);
        let legend = texts_of_class(&doc, "legend-label");
        assert_eq!(legend.len(), 11);
        assert_eq!(legend[10], "envelope");
        assert_eq!(
            texts_of_class(&doc, "title"),
            ["paper beam — Max deck acceleration against speed"]
        );
        let axes = texts_of_class(&doc, "axis-label");
        assert_eq!(axes, ["Speed (km/h)", "Max deck acceleration (m/s²)"]);
    }

    #[test]
    fn the_limit_line_lies_at_the_limit_on_the_value_axis() {
        let (labels, resonances) = trains(3);
        let mut req = plot(&labels, &resonances);
        // Above every peak: the axis must stretch to show it.
        req.limit = Some((5.0, "limit 5 m/s²"));
        let svg = sweep_plot(&req).unwrap();
        let doc = parse(&svg);
        let map = AxisMap::of(&doc);
        let line = nodes_of_class(&doc, "limit")[0];
        let y1: f64 = line.attribute("y1").unwrap().parse().unwrap();
        let y2: f64 = line.attribute("y2").unwrap().parse().unwrap();
        assert_eq!(y1, y2, "horizontal");
        assert!(
            (y1 - map.y_px(5.0)).abs() < 0.5,
            "{y1} vs {}",
            map.y_px(5.0)
        );
        assert_eq!(line.attribute("stroke-dasharray"), Some("8 4"));
        assert_eq!(texts_of_class(&doc, "limit-label"), ["limit 5 m/s²"]);
        // Peaks are magnitudes: the axis starts at zero.
        assert!((map.y_px(0.0) - frame_bottom(&doc)).abs() < 0.5);
    }

    /// The bottom of the plot frame, px.
    fn frame_bottom(doc: &roxmltree::Document<'_>) -> f64 {
        let frame = nodes_of_class(doc, "frame")[0];
        let y: f64 = frame.attribute("y").unwrap().parse().unwrap();
        let h: f64 = frame.attribute("height").unwrap().parse().unwrap();
        y + h
    }

    #[test]
    fn resonance_lines_stand_at_their_speeds_with_labels() {
        let (_, resonances, svg) = drawn(3);
        let doc = parse(&svg);
        let map = AxisMap::of(&doc);
        let lines = nodes_of_class(&doc, "resonance");
        assert_eq!(lines.len(), 3);
        for (line, (speed, label)) in lines.iter().zip(&resonances) {
            let x1: f64 = line.attribute("x1").unwrap().parse().unwrap();
            let x2: f64 = line.attribute("x2").unwrap().parse().unwrap();
            assert_eq!(x1, x2, "vertical");
            assert!((x1 - map.x_px(*speed)).abs() < 0.5, "{label}: {x1}");
            assert_eq!(line.attribute("data-label"), Some(label.as_str()));
        }
        // 259.2, 273.6 and 288 km/h are ~30 px apart: a label each.
        assert_eq!(
            texts_of_class(&doc, "resonance-label"),
            ["HSLM-A1 i=1", "HSLM-A2 i=1", "HSLM-A3 i=1"]
        );
    }

    #[test]
    fn close_resonances_share_a_label_and_outside_ones_are_not_drawn() {
        let (labels, _) = trains(2);
        let resonances = vec![
            (300.0, "HSLM-A5 i=1".to_string()),
            (100.0, "HSLM-A1 i=2".to_string()),
            (301.0, "HSLM-A9 i=2".to_string()),
        ];
        let svg = sweep_plot(&plot(&labels, &resonances)).unwrap();
        let doc = parse(&svg);
        assert_eq!(nodes_of_class(&doc, "resonance").len(), 2);
        assert_eq!(
            texts_of_class(&doc, "resonance-label"),
            ["HSLM-A5 i=1, HSLM-A9 i=2"]
        );
    }

    #[test]
    fn the_limit_label_stands_at_the_end_with_fewer_resonance_labels() {
        let (labels, _) = trains(2);
        let anchor = |speeds: &[f64]| {
            let resonances: Vec<(f64, String)> =
                speeds.iter().map(|&v| (v, format!("{v}"))).collect();
            let svg = sweep_plot(&plot(&labels, &resonances)).unwrap();
            let doc = parse(&svg);
            let label = nodes_of_class(&doc, "limit-label")[0];
            label.attribute("text-anchor").unwrap().to_string()
        };
        assert_eq!(anchor(&[380.0, 400.0]), "start");
        assert_eq!(anchor(&[150.0, 170.0]), "end");
        assert_eq!(anchor(&[]), "end");
    }

    #[test]
    fn curve_vertices_map_back_to_the_data() {
        let (labels, resonances) = trains(4);
        let mut req = plot(&labels, &resonances);
        // Given out of order, drawn by increasing speed.
        req.curves[2].speeds.reverse();
        req.curves[2].values.reverse();
        let svg = sweep_plot(&req).unwrap();
        let doc = parse(&svg);
        let map = AxisMap::of(&doc);
        let paths = paths(&doc);
        let mut checked = 0;
        for (k, path) in paths.iter().enumerate() {
            let data = if k == 0 {
                req.envelope.as_ref().unwrap()
            } else {
                &req.curves[k - 1]
            };
            let mut expected: Vec<(f64, f64)> = (0..data.speeds.len())
                .map(|j| (data.speeds[j], data.values[j]))
                .collect();
            expected.sort_by(|a, b| a.0.total_cmp(&b.0));
            let drawn = vertices(path.attribute("d").unwrap());
            assert_eq!(drawn.len(), expected.len());
            for ((x, y), (v, a)) in drawn.into_iter().zip(expected) {
                assert!((x - map.x_px(v)).abs() < 0.5, "{x} vs {v} km/h");
                assert!((y - map.y_px(a)).abs() < 0.5, "{y} vs {a}");
                checked += 1;
            }
        }
        assert_eq!(checked, 5 * 56);
    }

    #[test]
    fn small_values_get_short_tick_labels_and_a_power_of_ten() {
        // Deck displacements of a few mm, in m.
        let labels = ["HSLM-A1".to_string()];
        let curve = SpeedCurve {
            label: &labels[0],
            speeds: speeds(),
            values: speeds().iter().map(|v| 0.0031 * v / 420.0).collect(),
        };
        let req = SweepPlotRequest {
            label: "beam",
            quantity_title: "Max deck displacement",
            unit: "m",
            curves: vec![curve],
            envelope: None,
            limit: None,
            resonances: vec![],
            size: Size::default(),
        };
        let svg = sweep_plot(&req).unwrap();
        let doc = parse(&svg);
        let y_ticks: Vec<String> = doc
            .descendants()
            .filter(|n| has_class(n, "tick") && n.attribute("text-anchor") == Some("end"))
            .map(|n| n.text().unwrap().to_string())
            .collect();
        assert_eq!(y_ticks, ["0", "0.5", "1.0", "1.5", "2.0", "2.5", "3.0"]);
        assert_eq!(texts_of_class(&doc, "exponent"), ["×10⁻³"]);
        assert!(nodes_of_class(&doc, "limit").is_empty());
        let map = AxisMap::of(&doc);
        let d = vertices(paths(&doc)[0].attribute("d").unwrap());
        let last = d[d.len() - 1];
        assert!((last.1 - map.y_px(0.0031)).abs() < 0.5);
    }

    #[test]
    fn a_dimensionless_quantity_has_no_unit_in_its_title() {
        let (labels, resonances) = trains(1);
        let mut req = plot(&labels, &resonances);
        req.quantity_title = "Dynamic factor";
        req.unit = "";
        let doc_svg = sweep_plot(&req).unwrap();
        let doc = parse(&doc_svg);
        assert_eq!(
            texts_of_class(&doc, "axis-label"),
            ["Speed (km/h)", "Dynamic factor"]
        );
    }

    #[test]
    fn empty_and_broken_requests_are_typed_errors() {
        let (labels, resonances) = trains(2);
        let mut empty = plot(&labels, &resonances);
        empty.curves.clear();
        assert_eq!(
            sweep_plot(&empty),
            Err(PlotError::NoCurves {
                quantity: "Max deck acceleration".into()
            })
        );
        let mut no_points = plot(&labels, &resonances);
        for c in &mut no_points.curves {
            c.speeds.clear();
            c.values.clear();
        }
        assert!(matches!(
            sweep_plot(&no_points),
            Err(PlotError::NoCurves { .. })
        ));
        let mut short = plot(&labels, &resonances);
        short.curves[1].values.pop();
        assert_eq!(
            sweep_plot(&short),
            Err(PlotError::MismatchedSpeeds {
                label: "HSLM-A2".into(),
                values: 55,
                speeds: 56
            })
        );
        let mut nan = plot(&labels, &resonances);
        nan.envelope.as_mut().unwrap().values[3] = f64::NAN;
        assert_eq!(
            sweep_plot(&nan),
            Err(PlotError::NotFinite {
                label: "envelope".into()
            })
        );
        let mut bad_limit = plot(&labels, &resonances);
        bad_limit.limit = Some((f64::INFINITY, "limit"));
        assert!(matches!(
            sweep_plot(&bad_limit),
            Err(PlotError::NotFinite { .. })
        ));
    }

    #[test]
    fn a_single_speed_still_draws() {
        let labels = ["ICE3".to_string()];
        let req = SweepPlotRequest {
            label: "one",
            quantity_title: "Min contact force",
            unit: "N",
            curves: vec![SpeedCurve {
                label: &labels[0],
                speeds: vec![300.0],
                values: vec![6.2e4],
            }],
            envelope: None,
            limit: None,
            resonances: vec![(300.0, "at it".into())],
            size: Size::default(),
        };
        let doc_svg = sweep_plot(&req).unwrap();
        let doc = parse(&doc_svg);
        assert_eq!(paths(&doc).len(), 1);
        let map = AxisMap::of(&doc);
        let d = vertices(paths(&doc)[0].attribute("d").unwrap());
        assert!((d[0].0 - map.x_px(300.0)).abs() < 0.5);
        assert!((d[0].1 - map.y_px(6.2e4)).abs() < 0.5);
    }

    proptest::proptest! {
        /// Any job name, train label, limit label and resonance label,
        /// markup and control characters included, gives well-formed XML
        /// that carries the text.
        #[test]
        fn any_text_is_escaped(
            name in "\\PC{0,40}",
            train in "\\PC{0,30}",
            limit in "\\PC{0,40}",
            resonance in "\\PC{0,20}",
        ) {
            let labels = [train.clone()];
            let mut req = plot(&labels, &[(300.0, resonance.clone())]);
            req.label = &name;
            req.limit = Some((3.5, &limit));
            let svg = sweep_plot(&req).unwrap();
            let doc = parse(&svg);
            let title = texts_of_class(&doc, "title").concat();
            proptest::prop_assert!(title.starts_with(&name), "{title:?}");
            let curve = paths(&doc)[1].attribute("data-label").map(str::to_string);
            proptest::prop_assert_eq!(curve, Some(train));
            proptest::prop_assert_eq!(texts_of_class(&doc, "limit-label"), [limit]);
            let line = nodes_of_class(&doc, "resonance")[0];
            proptest::prop_assert_eq!(line.attribute("data-label"), Some(resonance.as_str()));
        }
    }
}
