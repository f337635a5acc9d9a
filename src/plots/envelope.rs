//! Envelopes across the deck width (the paper's Fig. 10): the minimum and
//! maximum over time of the mid-span displacement and acceleration against
//! the probe's `y`.

use super::axis::{Area, AxisTitles, Scale, draw_axes, padded};
use super::colour::Rgb;
use super::lines::{Legend, clip, path, title};
use super::svg::{Svg, escape, pretty_unit, px};
use super::{PlotError, Size};
use crate::solver::output::{Envelopes, Extremes, ProbeEnvelope};

/// An envelope plot of one span of a job.
#[derive(Debug, Clone, Copy)]
pub struct EnvelopeRequest<'a> {
    /// The job's name (or id), shown in the title.
    pub job: &'a str,
    /// The span whose probes are plotted (0 is the first).
    pub span: usize,
    pub size: Size,
}

impl<'a> EnvelopeRequest<'a> {
    /// Span 0 at a size that gives both panels room.
    pub fn new(job: &'a str) -> Self {
        EnvelopeRequest {
            job,
            span: 0,
            size: Size {
                width: 800,
                height: 640,
            },
        }
    }
}

/// Picks the displacement or the acceleration extremes of a probe.
type Pick = fn(&ProbeEnvelope) -> Extremes;

const MAX_COLOUR: Rgb = Rgb(0xd6, 0x27, 0x28);
const MIN_COLOUR: Rgb = Rgb(0x1f, 0x77, 0xb4);

/// Two panels, displacement above acceleration, each with the maximum and
/// the minimum over time against `y` and the band between them shaded. The
/// probes are those of `span` on the line across the width with the most
/// probes (the mid-span line for the default probes).
pub fn envelope(envelopes: &Envelopes, request: &EnvelopeRequest<'_>) -> Result<String, PlotError> {
    let line = width_line(&envelopes.probes, request.span)?;
    let x = line[0].probe.x;
    let size = request.size.clamped();
    let text = format!(
        "{} — envelopes across the width, span {} at x = {x} m",
        request.job, request.span
    );

    const TOP: f64 = 46.0;
    const GAP: f64 = 72.0;
    const BOTTOM: f64 = 58.0;
    let legend_labels = ["Maximum over time", "Minimum over time"];
    let panel_height = (size.height as f64 - TOP - GAP - BOTTOM) / 2.0;
    let legend = Legend::layout(legend_labels.into_iter(), panel_height);
    let right = size.width as f64 - legend.width - 14.0;

    let mut svg = Svg::new(size.width, size.height, &text);
    title(&mut svg, size, &text);
    let ys: Vec<f64> = line.iter().map(|p| p.probe.y).collect();
    let y_domain = padded(ys[0], ys[ys.len() - 1]);
    let panels: [(&str, &str, Pick); 2] = [
        ("displacement", "m", |p| p.displacement),
        ("acceleration", "m/s^2", |p| p.acceleration),
    ];
    for (k, (quantity, unit, extremes)) in panels.into_iter().enumerate() {
        let top = TOP + k as f64 * (panel_height + GAP);
        let area = Area {
            left: 84.0,
            top,
            right,
            bottom: top + panel_height,
        };
        let max: Vec<(f64, f64)> = line.iter().map(|p| (p.probe.y, extremes(p).max)).collect();
        let min: Vec<(f64, f64)> = line.iter().map(|p| (p.probe.y, extremes(p).min)).collect();
        let lo = min.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let hi = max.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let y_title = format!("Vertical {quantity} ({})", pretty_unit(unit));
        let (xs, vs) = draw_axes(
            &mut svg,
            area,
            y_domain,
            padded(lo, hi),
            &AxisTitles {
                x: "Width coordinate y (m)",
                y: &y_title,
                grid: true,
            },
        );
        let clip_id = format!("plot-area-{k}");
        clip(&mut svg, area, &clip_id);
        svg.raw(format_args!(
            "<g class=\"data {quantity}\" clip-path=\"url(#{clip_id})\">\n"
        ));
        band(&mut svg, &max, &min, xs, vs);
        let max_t: Vec<f64> = line.iter().map(|p| extremes(p).t_max).collect();
        let min_t: Vec<f64> = line.iter().map(|p| extremes(p).t_min).collect();
        let curves = [
            (&max, &max_t, MAX_COLOUR, "max"),
            (&min, &min_t, MIN_COLOUR, "min"),
        ];
        for (j, (points, times, colour, which)) in curves.into_iter().enumerate() {
            let label = format!("{quantity} {which}");
            path(
                &mut svg,
                points,
                (xs, vs),
                2 * k + j,
                &label,
                (colour, false),
            );
            markers(&mut svg, points, times, (xs, vs), colour, unit);
        }
        svg.raw(format_args!("</g>\n"));
        if k == 0 {
            legend.draw(
                &mut svg,
                right + 14.0,
                area.top,
                legend_labels
                    .into_iter()
                    .zip([(MAX_COLOUR, false), (MIN_COLOUR, false)])
                    .map(|(l, (c, d))| (l, c, d)),
            );
        }
    }
    Ok(svg.finish())
}

/// The probes of `span` on its fullest line across the width, by increasing `y`.
fn width_line(probes: &[ProbeEnvelope], span: usize) -> Result<Vec<&ProbeEnvelope>, PlotError> {
    let on_span: Vec<&ProbeEnvelope> = probes.iter().filter(|p| p.probe.span == span).collect();
    let mut best: Vec<&ProbeEnvelope> = Vec::new();
    for p in &on_span {
        let line: Vec<&ProbeEnvelope> = on_span
            .iter()
            .copied()
            .filter(|q| q.probe.x == p.probe.x)
            .collect();
        if line.len() > best.len() {
            best = line;
        }
    }
    if best.is_empty() {
        return Err(PlotError::NoProbes { span });
    }
    best.sort_by(|a, b| a.probe.y.total_cmp(&b.probe.y));
    Ok(best)
}

/// The shaded range between the minimum and maximum curves.
fn band(svg: &mut Svg, max: &[(f64, f64)], min: &[(f64, f64)], xs: Scale, vs: Scale) {
    let points: Vec<String> = max
        .iter()
        .chain(min.iter().rev())
        .map(|&(y, v)| format!("{},{}", px(xs.map(y)), px(vs.map(v))))
        .collect();
    svg.raw(format_args!(
        "<polygon class=\"band\" points=\"{}\" fill=\"#9aa7b8\" fill-opacity=\"0.25\" stroke=\"none\"/>\n",
        points.join(" ")
    ));
}

/// A dot at every probe, with the value and the time of the extreme as a
/// tooltip: the envelope is only known at the probes.
fn markers(
    svg: &mut Svg,
    points: &[(f64, f64)],
    times: &[f64],
    (xs, vs): (Scale, Scale),
    colour: Rgb,
    unit: &str,
) {
    for (&(y, v), t) in points.iter().zip(times) {
        let tip = format!("y = {y} m: {v:.4e} {} at t = {t:.3} s", pretty_unit(unit));
        svg.raw(format_args!(
            "<circle class=\"marker\" cx=\"{}\" cy=\"{}\" r=\"2.6\" fill=\"{colour}\"><title>{}</title></circle>\n",
            px(xs.map(y)),
            px(vs.map(v)),
            escape(&tip)
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plots::testing::{has_class, parse, paths, texts_of_class};
    use crate::solver::output::{CarEnvelope, ContactEnvelope, Probe};

    fn envelopes() -> Envelopes {
        let probe = |span, x, y: f64| ProbeEnvelope {
            probe: Probe { span, x, y },
            displacement: Extremes {
                min: -1.1e-4 * (1.0 - 0.02 * y),
                t_min: 2.0,
                max: 2e-6,
                t_max: 4.0,
            },
            acceleration: Extremes {
                min: -0.4 + 0.02 * y,
                t_min: 1.5,
                max: 0.5 - 0.02 * y,
                t_max: 1.6,
            },
        };
        let mut probes: Vec<ProbeEnvelope> = (0..27)
            .rev()
            .map(|k| probe(0, 16.0, 0.5 * k as f64))
            .collect();
        // A user probe off the mid-span line and one on another span.
        probes.push(probe(0, 8.0, 3.0));
        probes.push(probe(1, 16.0, 3.0));
        Envelopes {
            probes,
            cars: vec![CarEnvelope {
                car: 0,
                max_abs_acceleration: 0.3,
            }],
            contact: ContactEnvelope {
                min_force: 5e4,
                max_unloading_ratio: 0.2,
            },
        }
    }

    #[test]
    fn two_panels_of_min_and_max_against_y() {
        let svg = envelope(&envelopes(), &EnvelopeRequest::new("plate W_t = 5")).unwrap();
        let doc = parse(&svg);
        assert_eq!(
            texts_of_class(&doc, "title"),
            ["plate W_t = 5 — envelopes across the width, span 0 at x = 16 m"]
        );
        let labels = texts_of_class(&doc, "axis-label");
        assert_eq!(
            labels,
            [
                "Width coordinate y (m)",
                "Vertical displacement (m)",
                "Width coordinate y (m)",
                "Vertical acceleration (m/s²)"
            ]
        );
        assert_eq!(paths(&doc).len(), 4);
        // The 27 mid-span probes, not the off-line or other-span ones.
        let markers = doc.descendants().filter(|n| has_class(n, "marker")).count();
        assert_eq!(markers, 4 * 27);
        assert_eq!(
            doc.descendants().filter(|n| has_class(n, "band")).count(),
            2
        );
    }

    #[test]
    fn each_panel_clips_to_its_own_area() {
        let svg = envelope(&envelopes(), &EnvelopeRequest::new("clip")).unwrap();
        let doc = parse(&svg);
        let ids: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("clipPath"))
            .map(|n| n.attribute("id").unwrap().to_string())
            .collect();
        assert_eq!(ids, ["plot-area-0", "plot-area-1"]);
        let refs: Vec<_> = doc
            .descendants()
            .filter_map(|n| n.attribute("clip-path"))
            .collect();
        assert_eq!(refs, ["url(#plot-area-0)", "url(#plot-area-1)"]);
    }

    #[test]
    fn a_span_without_probes_is_an_error() {
        let request = EnvelopeRequest {
            span: 5,
            ..EnvelopeRequest::new("x")
        };
        assert_eq!(
            envelope(&envelopes(), &request),
            Err(PlotError::NoProbes { span: 5 })
        );
    }
}
