//! The deck acceleration "counting every mode up to" a frequency (EN 1990
//! A2.4.4.2.1(4)P), for a direct (non-modal) solution: a zero-phase
//! low-pass filter of the history.

use std::f64::consts::{PI, SQRT_2};

/// A second-order Butterworth low-pass run forwards then backwards (no phase
/// shift, fourth-order roll-off), its cut-off raised by `1/0.802` so that
/// the two passes together have the -3 dB point at `band` Hz. `dt` the
/// sample interval, s. Unchanged when `band` is at or above the Nyquist
/// frequency. The ends are padded with their own values so that the
/// filter starts in its steady state.
pub fn low_pass_zero_phase(values: &[f64], dt: f64, band: f64) -> Vec<f64> {
    let cutoff = band / 0.802;
    if values.is_empty() || dt.is_nan() || dt <= 0.0 || cutoff * dt >= 0.5 {
        return values.to_vec();
    }
    let k = (PI * cutoff * dt).tan();
    let norm = 1.0 / (1.0 + SQRT_2 * k + k * k);
    let b0 = k * k * norm;
    let (b1, b2) = (2.0 * b0, b0);
    let a1 = 2.0 * (k * k - 1.0) * norm;
    let a2 = (1.0 - SQRT_2 * k + k * k) * norm;
    let pad = ((3.0 / (cutoff * dt)).ceil() as usize).max(3);
    let pass = |x: &mut Vec<f64>| {
        let (mut x1, mut x2, mut y1, mut y2) = (x[0], x[0], x[0], x[0]);
        for v in x.iter_mut() {
            let y = b0 * *v + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
            x2 = x1;
            x1 = *v;
            y2 = y1;
            y1 = y;
            *v = y;
        }
    };
    let (first, last) = (values[0], values[values.len() - 1]);
    let mut x: Vec<f64> = std::iter::repeat_n(first, pad)
        .chain(values.iter().copied())
        .chain(std::iter::repeat_n(last, pad))
        .collect();
    pass(&mut x);
    x.reverse();
    pass(&mut x);
    x.reverse();
    x[pad..pad + values.len()].to_vec()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn amplitude(f: f64, band: f64) -> f64 {
        let dt = 1e-3;
        let x: Vec<f64> = (0..20_000)
            .map(|k| (2.0 * PI * f * k as f64 * dt).sin())
            .collect();
        let y = low_pass_zero_phase(&x, dt, band);
        // Away from the ends.
        y[5_000..15_000].iter().fold(0f64, |m, v| m.max(v.abs()))
    }

    #[test]
    fn passes_below_the_band_and_cuts_above_it() {
        // Gain of the two passes: 1 / (1 + (f / fc)^4), fc = band / 0.802.
        for (f, band) in [(4.0, 30.0), (30.0, 30.0), (90.0, 30.0)] {
            let fc: f64 = band / 0.802;
            let expected = 1.0 / (1.0 + (f / fc).powi(4));
            let got = amplitude(f, band);
            // Bilinear warping and the sampled peak: 1 % of the amplitude.
            assert!((got - expected).abs() < 0.01, "{f} Hz: {got} vs {expected}");
        }
        assert!((amplitude(30.0, 30.0) - 0.5f64.sqrt()).abs() < 0.01);
        assert!(amplitude(4.0, 30.0) > 0.999);
        // No phase shift: a slow sine stays in place.
        let dt = 1e-3;
        let x: Vec<f64> = (0..4000)
            .map(|k| (2.0 * PI * 2.0 * k as f64 * dt).sin())
            .collect();
        let y = low_pass_zero_phase(&x, dt, 30.0);
        assert!(
            y[1000..3000]
                .iter()
                .zip(&x[1000..3000])
                .all(|(a, b)| (a - b).abs() < 1e-3)
        );
    }
}
