//! Envelopes of one span (the paper's Fig. 10): the minimum and maximum over
//! time of the displacement and acceleration at the probes, drawn against
//! the probes' position across the width (a plate) or along the span (a
//! beam, which has no width).

use super::axis::{Area, AxisTitles, Scale, draw_axes, padded};
use super::colour::Rgb;
use super::lines::{LEGEND_GAP, Legend, Stroke, clip, path, title};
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
    /// A beam deck of this span length (m): the envelope is drawn along the
    /// span, through `w = 0` at both supports. `None`: along the line of
    /// probes the data has (across the width when one holds two or more).
    pub beam_span_length: Option<f64>,
    pub size: Size,
}

impl<'a> EnvelopeRequest<'a> {
    /// Span 0 at a size that gives both panels room.
    pub fn new(job: &'a str) -> Self {
        EnvelopeRequest {
            job,
            span: 0,
            beam_span_length: None,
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

/// The line of probes a plot is drawn along.
struct Line<'p> {
    /// The probes, by increasing position on the line.
    probes: Vec<&'p ProbeEnvelope>,
    /// Across the width (position `y`) or along the span (position `x`).
    across: bool,
    /// The supports (x = 0 and the span length) where the deck is held at
    /// `w = 0`, for a beam.
    supports: Option<(f64, f64)>,
}

impl Line<'_> {
    fn position(&self, p: &ProbeEnvelope) -> f64 {
        if self.across { p.probe.y } else { p.probe.x }
    }

    /// The curve of one extreme, through zero at the supports of a beam
    /// (a support neither moves nor accelerates).
    fn curve(&self, value: impl Fn(&ProbeEnvelope) -> f64) -> Vec<(f64, f64)> {
        let inner = self.probes.iter().map(|p| (self.position(p), value(p)));
        match self.supports {
            Some((a, b)) => std::iter::once((a, 0.0))
                .chain(inner)
                .chain(std::iter::once((b, 0.0)))
                .collect(),
            None => inner.collect(),
        }
    }

    fn domain(&self) -> (f64, f64) {
        match self.supports {
            Some((a, b)) => (a, b),
            None => {
                let first = self.position(self.probes[0]);
                let last = self.position(self.probes[self.probes.len() - 1]);
                padded(first, last)
            }
        }
    }
}

/// Two panels, displacement above acceleration, each with the maximum and
/// the minimum over time and the band between them shaded. The probes are
/// those of `span` on its fullest line across the width (the mid-span line
/// of a plate's default probes) or, for a beam or when no line across the
/// width has two probes, along the span.
pub fn envelope(envelopes: &Envelopes, request: &EnvelopeRequest<'_>) -> Result<String, PlotError> {
    let line = probe_line(&envelopes.probes, request)?;
    let size = request.size.clamped();
    let first = &line.probes[0].probe;
    let (text, x_title) = if line.across {
        (
            format!(
                "{} — envelopes across the width, span {} at x = {} m",
                request.job, request.span, first.x
            ),
            "Width coordinate y (m)",
        )
    } else if line.supports.is_some() {
        (
            format!("{} — envelopes along span {}", request.job, request.span),
            "Position along the span x (m)",
        )
    } else {
        (
            format!(
                "{} — envelopes along span {} at y = {} m",
                request.job, request.span, first.y
            ),
            "Position along the span x (m)",
        )
    };

    const TOP: f64 = 46.0;
    const GAP: f64 = 72.0;
    const BOTTOM: f64 = 58.0;
    let legend_labels = ["Maximum over time", "Minimum over time"];
    let panel_height = (size.height as f64 - TOP - GAP - BOTTOM) / 2.0;
    let legend = Legend::layout(legend_labels.into_iter(), panel_height);
    let right = size.width as f64 - legend.width - LEGEND_GAP;

    let mut svg = Svg::new(size.width, size.height, &text);
    title(&mut svg, size, &text);
    let x_domain = line.domain();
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
        let max = line.curve(|p| extremes(p).max);
        let min = line.curve(|p| extremes(p).min);
        let lo = min.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let hi = max.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let y_title = format!("Vertical {quantity} ({})", pretty_unit(unit));
        let (xs, vs) = draw_axes(
            &mut svg,
            area,
            x_domain,
            padded(lo, hi),
            &AxisTitles {
                x: x_title,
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
        let at_probes = |which: fn(Extremes) -> (f64, f64)| -> Vec<(f64, f64, f64)> {
            line.probes
                .iter()
                .map(|p| {
                    let (v, t) = which(extremes(p));
                    (line.position(p), v, t)
                })
                .collect()
        };
        let curves = [
            (&max, at_probes(|e| (e.max, e.t_max)), MAX_COLOUR, "max"),
            (&min, at_probes(|e| (e.min, e.t_min)), MIN_COLOUR, "min"),
        ];
        let axis = if line.across { "y" } else { "x" };
        for (j, (points, dots, colour, which)) in curves.into_iter().enumerate() {
            let label = format!("{quantity} {which}");
            path(
                &mut svg,
                "",
                points,
                (xs, vs),
                2 * k + j,
                &label,
                Stroke::curve(colour, false),
            );
            markers(&mut svg, &dots, (xs, vs), colour, (axis, unit));
        }
        svg.raw(format_args!("</g>\n"));
        if k == 0 {
            legend.draw(
                &mut svg,
                area,
                legend_labels
                    .into_iter()
                    .zip([MAX_COLOUR, MIN_COLOUR])
                    .map(|(l, c)| (l, Stroke::curve(c, false))),
            );
        }
    }
    Ok(svg.finish())
}

/// The probes of `span` on the line the plot is drawn along.
fn probe_line<'p>(
    probes: &'p [ProbeEnvelope],
    request: &EnvelopeRequest<'_>,
) -> Result<Line<'p>, PlotError> {
    let span = request.span;
    let on_span: Vec<&ProbeEnvelope> = probes.iter().filter(|p| p.probe.span == span).collect();
    let across = fullest(&on_span, |p| p.probe.x, |p| p.probe.y);
    if across.is_empty() {
        return Err(PlotError::NoProbes { span });
    }
    let beam = request.beam_span_length.filter(|l| *l > 0.0);
    if beam.is_none() && across.len() >= 2 {
        return Ok(Line {
            probes: across,
            across: true,
            supports: None,
        });
    }
    Ok(Line {
        probes: fullest(&on_span, |p| p.probe.y, |p| p.probe.x),
        across: false,
        supports: beam.map(|l| (0.0, l)),
    })
}

/// The largest group of `probes` sharing one `key`, by increasing `position`
/// (one probe per position).
fn fullest<'p>(
    probes: &[&'p ProbeEnvelope],
    key: fn(&ProbeEnvelope) -> f64,
    position: fn(&ProbeEnvelope) -> f64,
) -> Vec<&'p ProbeEnvelope> {
    let mut best: Vec<&ProbeEnvelope> = Vec::new();
    for p in probes {
        let line: Vec<&ProbeEnvelope> = probes
            .iter()
            .copied()
            .filter(|q| key(q) == key(p))
            .collect();
        if line.len() > best.len() {
            best = line;
        }
    }
    best.sort_by(|a, b| position(a).total_cmp(&position(b)));
    best.dedup_by(|a, b| position(a) == position(b));
    best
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
    dots: &[(f64, f64, f64)],
    (xs, vs): (Scale, Scale),
    colour: Rgb,
    (axis, unit): (&str, &str),
) {
    for &(s, v, t) in dots {
        let tip = format!(
            "{axis} = {s} m: {v:.4e} {} at t = {t:.3} s",
            pretty_unit(unit)
        );
        svg.raw(format_args!(
            "<circle class=\"marker\" cx=\"{}\" cy=\"{}\" r=\"2.6\" fill=\"{colour}\"><title>{}</title></circle>\n",
            px(xs.map(s)),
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

    /// A beam job's default probe: one point at mid-span.
    fn beam_envelopes() -> Envelopes {
        let mut e = envelopes();
        e.probes = vec![ProbeEnvelope {
            probe: Probe {
                span: 0,
                x: 16.0,
                y: 6.5,
            },
            ..e.probes[0]
        }];
        e
    }

    /// The `(x, y)` pixel coordinates of a path's points.
    fn path_points(d: &str) -> Vec<(f64, f64)> {
        let numbers: Vec<f64> = d
            .split(|c: char| c == 'M' || c == 'L' || c.is_whitespace() || c == ',')
            .filter(|s| !s.is_empty())
            .map(|s| s.parse().unwrap())
            .collect();
        numbers.chunks(2).map(|c| (c[0], c[1])).collect()
    }

    #[test]
    fn a_beam_is_drawn_along_the_span_through_its_supports() {
        let request = EnvelopeRequest {
            beam_span_length: Some(32.0),
            ..EnvelopeRequest::new("beam")
        };
        let svg = envelope(&beam_envelopes(), &request).unwrap();
        let doc = parse(&svg);
        assert_eq!(
            texts_of_class(&doc, "title"),
            ["beam — envelopes along span 0"]
        );
        let labels = texts_of_class(&doc, "axis-label");
        assert_eq!(labels[0], "Position along the span x (m)");
        // Each curve runs support, mid-span probe, support: three points,
        // the middle one half-way across and the ends at the same height
        // (zero), spanning the whole axis.
        for p in paths(&doc) {
            let points = path_points(p.attribute("d").unwrap());
            assert_eq!(points.len(), 3, "{points:?}");
            let (a, m, b) = (points[0], points[1], points[2]);
            assert!((m.0 - (a.0 + b.0) / 2.0).abs() < 0.6, "{points:?}");
            assert!((a.1 - b.1).abs() < 1e-9, "{points:?}");
            assert!(b.0 - a.0 > 500.0, "{points:?}");
        }
        // Dots only where the envelope is known: the probe.
        let markers = doc.descendants().filter(|n| has_class(n, "marker")).count();
        assert_eq!(markers, 4);
    }

    #[test]
    fn a_single_probe_without_a_span_length_is_along_the_span_not_across_a_width() {
        let svg = envelope(&beam_envelopes(), &EnvelopeRequest::new("one")).unwrap();
        let doc = parse(&svg);
        assert_eq!(
            texts_of_class(&doc, "title"),
            ["one — envelopes along span 0 at y = 6.5 m"]
        );
        assert_eq!(
            texts_of_class(&doc, "axis-label")[0],
            "Position along the span x (m)"
        );
    }

    #[test]
    fn beam_probes_along_the_span_are_sorted_by_x() {
        let mut e = beam_envelopes();
        let template = e.probes[0].clone();
        e.probes = [24.0, 8.0, 16.0]
            .into_iter()
            .map(|x| ProbeEnvelope {
                probe: Probe { span: 0, x, y: 6.5 },
                ..template.clone()
            })
            .collect();
        let request = EnvelopeRequest {
            beam_span_length: Some(32.0),
            ..EnvelopeRequest::new("beam")
        };
        let svg = envelope(&e, &request).unwrap();
        let doc = parse(&svg);
        for p in paths(&doc) {
            let points = path_points(p.attribute("d").unwrap());
            assert_eq!(points.len(), 5);
            assert!(points.windows(2).all(|w| w[0].0 < w[1].0), "{points:?}");
        }
    }
}
