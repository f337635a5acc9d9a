//! Cartesian axes: linear scales, "nice" ticks (1, 2, 5 × 10^k) and the
//! frame, grid, tick labels and axis titles of one plot panel.

use super::svg::{Anchor, Svg, power_of_ten, px, signed};

/// A linear map from a data interval onto a pixel interval.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scale {
    d0: f64,
    d1: f64,
    p0: f64,
    p1: f64,
}

impl Scale {
    /// `domain` must have `domain.0 < domain.1` (see [`padded`]).
    pub(crate) fn new(domain: (f64, f64), range: (f64, f64)) -> Self {
        Scale {
            d0: domain.0,
            d1: domain.1,
            p0: range.0,
            p1: range.1,
        }
    }

    pub(crate) fn map(&self, v: f64) -> f64 {
        self.p0 + (v - self.d0) / (self.d1 - self.d0) * (self.p1 - self.p0)
    }
}

/// The plot area of a panel in pixels (`y` grows downwards).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Area {
    pub(crate) left: f64,
    pub(crate) top: f64,
    pub(crate) right: f64,
    pub(crate) bottom: f64,
}

impl Area {
    pub(crate) fn width(&self) -> f64 {
        self.right - self.left
    }

    pub(crate) fn height(&self) -> f64 {
        self.bottom - self.top
    }
}

/// Tick positions with their labels; the labels are in units of
/// `10^exponent` (shown once at the end of the axis, as in the paper's
/// "×10⁻⁴ m") so that a displacement axis does not read 0.000113.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Ticks {
    pub(crate) values: Vec<f64>,
    pub(crate) labels: Vec<String>,
    pub(crate) exponent: i32,
}

/// About `target` ticks inside `[lo, hi]` at a step of 1, 2 or 5 × 10^k.
pub(crate) fn ticks(lo: f64, hi: f64, target: usize) -> Ticks {
    let raw = (hi - lo) / target.max(1) as f64;
    let magnitude = 10f64.powf(raw.log10().floor());
    // The round step nearest to the raw one (in ratio), so that the count
    // of ticks stays near the target either way.
    let step = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|m| m * magnitude)
        .min_by(|a, b| (a / raw).ln().abs().total_cmp(&(b / raw).ln().abs()))
        .unwrap_or(magnitude);
    let first = (lo / step).ceil() as i64;
    let last = (hi / step + 1e-9).floor() as i64;
    let values: Vec<f64> = (first..=last).map(|k| k as f64 * step).collect();

    let largest = lo.abs().max(hi.abs());
    let e = largest.log10().floor() as i32;
    let exponent = if (-2..=3).contains(&e) { 0 } else { e };
    let scale = 10f64.powi(exponent);
    // Enough decimals to tell neighbouring ticks apart, no more.
    let decimals = (-((step / scale).log10() + 1e-9).floor()).max(0.0) as usize;
    let labels = values
        .iter()
        .map(|&v| {
            let s = format!("{:.*}", decimals, v / scale);
            // A tick at zero may come out as "-0.0".
            if s.trim_start_matches('-')
                .chars()
                .all(|c| c == '0' || c == '.')
            {
                "0".to_string()
            } else {
                signed(s)
            }
        })
        .collect();
    Ticks {
        values,
        labels,
        exponent,
    }
}

/// A data range widened for display: 5 % each side; a flat range (a signal
/// that is all zeros, or a single probe) gets a visible height around it.
pub(crate) fn padded(lo: f64, hi: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 0.0 && span > 1e-12 * lo.abs().max(hi.abs()) {
        return (lo - 0.05 * span, hi + 0.05 * span);
    }
    let half = if lo == 0.0 { 1.0 } else { 0.1 * lo.abs() };
    (lo - half, hi + half)
}

/// The data range as it is (a time window, a speed range); a single value
/// gets a visible width around it.
pub(crate) fn tight(lo: f64, hi: f64) -> (f64, f64) {
    if hi > lo { (lo, hi) } else { padded(lo, hi) }
}

/// What [`draw_axes`] writes on the two axes.
pub(crate) struct AxisTitles<'a> {
    pub(crate) x: &'a str,
    pub(crate) y: &'a str,
    /// Grid lines at the ticks (not under a heat map, which hides them).
    pub(crate) grid: bool,
}

/// Grid, frame, ticks, tick labels and axis titles of one panel; returns the
/// scales of the panel. With the grid comes a zero line when zero lies inside
/// the vertical range: the sign of a response matters (a deflection is
/// negative).
pub(crate) fn draw_axes(
    svg: &mut Svg,
    area: Area,
    x_domain: (f64, f64),
    y_domain: (f64, f64),
    titles: &AxisTitles<'_>,
) -> (Scale, Scale) {
    let xs = Scale::new(x_domain, (area.left, area.right));
    let ys = Scale::new(y_domain, (area.bottom, area.top));
    let xt = ticks(
        x_domain.0,
        x_domain.1,
        (area.width() / 90.0).round() as usize,
    );
    let yt = ticks(
        y_domain.0,
        y_domain.1,
        (area.height() / 45.0).round() as usize,
    );

    if titles.grid {
        svg.raw(format_args!("<g class=\"grid\" stroke=\"#e4e4e4\">\n"));
        for &v in &xt.values {
            let x = xs.map(v);
            svg.line((x, area.top), (x, area.bottom), "");
        }
        for &v in &yt.values {
            let y = ys.map(v);
            svg.line((area.left, y), (area.right, y), "");
        }
        svg.raw(format_args!("</g>\n"));
    }
    if titles.grid && y_domain.0 < 0.0 && y_domain.1 > 0.0 {
        let y = ys.map(0.0);
        svg.line(
            (area.left, y),
            (area.right, y),
            "class=\"zero\" stroke=\"#9a9a9a\" stroke-width=\"1\"",
        );
    }

    svg.raw(format_args!(
        "<g class=\"axes\" stroke=\"#333333\">\n\
         <rect class=\"frame\" x=\"{}\" y=\"{}\" width=\"{}\" height=\"{}\" fill=\"none\"/>\n",
        px(area.left),
        px(area.top),
        px(area.width()),
        px(area.height())
    ));
    for &v in &xt.values {
        let x = xs.map(v);
        svg.line((x, area.bottom), (x, area.bottom + 5.0), "");
    }
    for &v in &yt.values {
        let y = ys.map(v);
        svg.line((area.left - 5.0, y), (area.left, y), "");
    }
    svg.raw(format_args!(
        "</g>\n<g class=\"tick-labels\" fill=\"#333333\">\n"
    ));
    for (v, label) in xt.values.iter().zip(&xt.labels) {
        svg.text(
            xs.map(*v),
            area.bottom + 18.0,
            Anchor::Middle,
            "tick",
            "",
            label,
        );
    }
    for (v, label) in yt.values.iter().zip(&yt.labels) {
        svg.text(
            area.left - 8.0,
            ys.map(*v),
            Anchor::End,
            "tick",
            "dominant-baseline=\"middle\"",
            label,
        );
    }
    if xt.exponent != 0 {
        let text = power_of_ten(xt.exponent);
        svg.text(
            area.right,
            area.bottom + 32.0,
            Anchor::End,
            "exponent",
            "",
            &text,
        );
    }
    if yt.exponent != 0 {
        let text = power_of_ten(yt.exponent);
        svg.text(
            area.left,
            area.top - 6.0,
            Anchor::Start,
            "exponent",
            "",
            &text,
        );
    }
    svg.raw(format_args!("</g>\n"));

    let x_mid = (area.left + area.right) / 2.0;
    svg.text(
        x_mid,
        area.bottom + 38.0,
        Anchor::Middle,
        "axis-label x",
        "font-size=\"13\"",
        titles.x,
    );
    let (lx, ly) = (area.left - 62.0, (area.top + area.bottom) / 2.0);
    let rotate = format!(
        "font-size=\"13\" transform=\"rotate(-90 {} {})\"",
        px(lx),
        px(ly)
    );
    svg.text(lx, ly, Anchor::Middle, "axis-label y", &rotate, titles.y);
    (xs, ys)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_numbers_inside_the_range() {
        let t = ticks(0.0, 5.1, 6);
        assert_eq!(t.values, vec![0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
        assert_eq!(t.labels, vec!["0", "1", "2", "3", "4", "5"]);
        assert_eq!(t.exponent, 0);
    }

    #[test]
    fn the_step_nearest_the_target_is_taken() {
        // A raw step of 0.209 rounds to 0.2, not up to 0.5 (two ticks only).
        let t = ticks(-0.4975, 0.5475, 5);
        assert_eq!(t.labels, ["−0.4", "−0.2", "0", "0.2", "0.4"]);
    }

    #[test]
    fn small_quantities_get_a_common_power_of_ten() {
        // A mid-span deflection of about -1.13e-4 m.
        let t = ticks(-1.2e-4, 0.1e-4, 6);
        assert_eq!(t.exponent, -4);
        assert!(t.labels.contains(&"−1.0".to_string()), "{:?}", t.labels);
        assert!(t.labels.contains(&"0".to_string()), "{:?}", t.labels);
    }

    #[test]
    fn a_flat_range_is_widened() {
        let (lo, hi) = padded(0.0, 0.0);
        assert!(lo < 0.0 && hi > 0.0);
        let (lo, hi) = padded(-2.0, -2.0);
        assert!(lo < -2.0 && hi > -2.0);
    }
}
