//! Colours: a categorical palette for a few curves, a sequential map for
//! many ordered curves (probes across the width) and a diverging map for a
//! signed field (acceleration is as often up as down).

use std::fmt;

/// An sRGB colour.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Rgb(pub(crate) u8, pub(crate) u8, pub(crate) u8);

impl fmt::Display for Rgb {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "#{:02x}{:02x}{:02x}", self.0, self.1, self.2)
    }
}

/// Matplotlib's `tab10`: ten colours distinguishable on white.
const CATEGORICAL: [Rgb; 10] = [
    Rgb(0x1f, 0x77, 0xb4),
    Rgb(0xff, 0x7f, 0x0e),
    Rgb(0x2c, 0xa0, 0x2c),
    Rgb(0xd6, 0x27, 0x28),
    Rgb(0x94, 0x67, 0xbd),
    Rgb(0x8c, 0x56, 0x4b),
    Rgb(0xe3, 0x77, 0xc2),
    Rgb(0x7f, 0x7f, 0x7f),
    Rgb(0xbc, 0xbd, 0x22),
    Rgb(0x17, 0xbe, 0xcf),
];

/// Viridis (perceptually uniform), sampled at ten equal steps.
const VIRIDIS: [Rgb; 10] = [
    Rgb(0x44, 0x01, 0x54),
    Rgb(0x48, 0x28, 0x78),
    Rgb(0x3e, 0x49, 0x89),
    Rgb(0x31, 0x68, 0x8e),
    Rgb(0x26, 0x82, 0x8e),
    Rgb(0x1f, 0x9e, 0x89),
    Rgb(0x35, 0xb7, 0x79),
    Rgb(0x6e, 0xce, 0x58),
    Rgb(0xb5, 0xde, 0x2b),
    Rgb(0xfd, 0xe7, 0x25),
];

/// ColorBrewer RdBu reversed: blue for negative, white at zero, red for positive.
const DIVERGING: [Rgb; 11] = [
    Rgb(0x05, 0x30, 0x61),
    Rgb(0x21, 0x66, 0xac),
    Rgb(0x43, 0x93, 0xc3),
    Rgb(0x92, 0xc5, 0xde),
    Rgb(0xd1, 0xe5, 0xf0),
    Rgb(0xf7, 0xf7, 0xf7),
    Rgb(0xfd, 0xdb, 0xc7),
    Rgb(0xf4, 0xa5, 0x82),
    Rgb(0xd6, 0x60, 0x4d),
    Rgb(0xb2, 0x18, 0x2b),
    Rgb(0x67, 0x00, 0x1f),
];

/// Colour of dashed reference curves (e.g. the beam model beside the plate).
pub(crate) const REFERENCE: Rgb = Rgb(0x22, 0x22, 0x22);

/// Colour of a design limit drawn over the data.
pub(crate) const LIMIT: Rgb = Rgb(0xcc, 0x00, 0x00);

/// Up to ten curves get distinct categorical colours; more curves are taken
/// to be ordered (probes at increasing `y`) and get a sequential ramp, which
/// reads as "position across the deck" where ten hues would not.
pub(crate) fn curve_colour(index: usize, count: usize) -> Rgb {
    if count <= CATEGORICAL.len() {
        CATEGORICAL[index % CATEGORICAL.len()]
    } else {
        // Stop short of viridis' yellow end, which is faint on white.
        sequential(0.88 * index as f64 / (count - 1) as f64)
    }
}

/// Viridis at `s` in `[0, 1]`.
pub(crate) fn sequential(s: f64) -> Rgb {
    interpolate(&VIRIDIS, s)
}

/// The diverging map at `s` in `[-1, 1]` (0 is white).
pub(crate) fn diverging(s: f64) -> Rgb {
    interpolate(&DIVERGING, 0.5 * (s + 1.0))
}

/// Piecewise-linear interpolation of `stops` at `s` in `[0, 1]` (clamped).
fn interpolate(stops: &[Rgb], s: f64) -> Rgb {
    let s = if s.is_finite() {
        s.clamp(0.0, 1.0)
    } else {
        0.5
    };
    let pos = s * (stops.len() - 1) as f64;
    let k = (pos.floor() as usize).min(stops.len() - 2);
    let f = pos - k as f64;
    let (a, b) = (stops[k], stops[k + 1]);
    let mix = |a: u8, b: u8| (f64::from(a) + f * (f64::from(b) - f64::from(a))).round() as u8;
    Rgb(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn maps_hit_their_end_stops_and_clamp() {
        assert_eq!(sequential(0.0), VIRIDIS[0]);
        assert_eq!(sequential(1.0), VIRIDIS[9]);
        assert_eq!(diverging(0.0), DIVERGING[5]);
        assert_eq!(diverging(-7.0), DIVERGING[0]);
        assert_eq!(diverging(f64::NAN), DIVERGING[5]);
        assert_eq!(Rgb(255, 0, 16).to_string(), "#ff0010");
    }

    #[test]
    fn many_curves_get_a_ramp_few_get_categories() {
        assert_eq!(curve_colour(3, 4), CATEGORICAL[3]);
        assert_eq!(curve_colour(0, 27), VIRIDIS[0]);
        assert_ne!(curve_colour(26, 27), curve_colour(25, 27));
    }
}
