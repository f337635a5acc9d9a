//! Rail irregularity (MODEL.md, "Rail irregularity"; paper Eqs. 61–63).
//!
//! A rail profile `r(x)` (m, positive up) is one of:
//!
//! - a trigonometric series of the German spectrum ([`TrigonometricSeries`],
//!   paper Eq. 61 with the `Omega_c^2` factor restored, see [`GermanSpectrum`]),
//! - a single harmonic ([`Harmonic`]),
//! - measured samples interpolated by a natural cubic spline ([`CubicSpline`]),
//! - nothing ([`Profile::None`]),
//!
//! optionally modulated on the bridge by paper Eq. (63) ([`Modulation`]).
//! [`RailIrregularity`] is the façade the solver calls: per rail and position it
//! returns value, slope and curvature ([`RailSample`]), all analytic, because
//! the contact velocity and acceleration are `v r'` and `v^2 r''` (MODEL.md,
//! Wheel–rail contact) and finite differences would add a step-size error.

use std::f64::consts::PI;

use nalgebra::Complex;
use rand::{RngCore, SeedableRng};
use rand_chacha::ChaCha20Rng;
use rustfft::FftPlanner;

use crate::model::train::Rail;

/// Rail elevation and its first two derivatives along the track at one `x`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct RailSample {
    /// `r(x)`, m (positive up).
    pub r: f64,
    /// `dr/dx`, m/m.
    pub slope: f64,
    /// `d²r/dx²`, 1/m.
    pub curvature: f64,
}

/// An invalid irregularity description. The spec layer validates first, so
/// the solver only sees these if it builds a model from unvalidated numbers.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum IrregularityError {
    /// `omega_min`, `omega_max` in rad/m.
    #[error(
        "frequency band [{omega_min}, {omega_max}] rad/m must satisfy 0 <= omega_min < omega_max (finite)"
    )]
    InvalidBand { omega_min: f64, omega_max: f64 },
    /// Zero bands asked for.
    #[error("the trigonometric series needs at least one band")]
    NoBands,
    /// Non-finite amplitude or phase, or a wavelength that is not positive.
    #[error(
        "harmonic: amplitude and phase must be finite and the wavelength positive, got amplitude {amplitude} m, wavelength {wavelength} m, phase {phase} rad"
    )]
    InvalidHarmonic {
        amplitude: f64,
        wavelength: f64,
        phase: f64,
    },
    /// Non-finite start or non-positive spacing of the samples.
    #[error(
        "sampled profile: start must be finite and spacing positive, got start {start} m, spacing {spacing} m"
    )]
    InvalidGrid { start: f64, spacing: f64 },
    /// A spline needs two knots.
    #[error("sampled profile: needs at least 2 values, got {count}")]
    TooFewSamples { count: usize },
    /// The first non-finite sample.
    #[error("sampled profile: value {index} is not finite")]
    NonFiniteSample { index: usize },
    /// A negative or non-finite modulation parameter.
    #[error(
        "modulation: needs c >= 0, transition >= 0 and bridge_length >= 0 (finite), got c {c}, transition {transition} m, bridge_length {bridge_length} m"
    )]
    InvalidModulation {
        c: f64,
        transition: f64,
        bridge_length: f64,
    },
}

/// Track quality of the German spectrum (MODEL.md, Rail irregularity).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum InterferenceLevel {
    /// `A_v = 4.032e-7` m·rad/m (the paper's case).
    Low,
    /// `A_v = 1.080e-6` m·rad/m.
    High,
}

/// German vertical-profile spectrum (MODEL.md, Rail irregularity; paper Eq. 61):
///
/// `S_v(Omega) = A_v Omega_c^2 / ((Omega^2 + Omega_r^2)(Omega^2 + Omega_c^2))`
///
/// in m²/(rad/m), `Omega` in rad/m. The paper prints Eq. (61) without the
/// `Omega_c^2` in the numerator; the spectrum as published by its authors has
/// it, and that published form is the one used here (the paper's formula as
/// printed is `1 / Omega_c^2 ≈ 1.47` times this density).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GermanSpectrum {
    /// `A_v`, m·rad/m.
    pub a_v: f64,
    /// `Omega_r`, rad/m.
    pub omega_r: f64,
    /// `Omega_c`, rad/m.
    pub omega_c: f64,
}

impl GermanSpectrum {
    /// `Omega_r` of both levels, rad/m.
    pub const OMEGA_R: f64 = 0.0206;
    /// `Omega_c` of both levels, rad/m.
    pub const OMEGA_C: f64 = 0.8246;

    /// The published parameters of `level`.
    pub fn new(level: InterferenceLevel) -> Self {
        let a_v = match level {
            InterferenceLevel::Low => 4.032e-7,
            InterferenceLevel::High => 1.080e-6,
        };
        Self {
            a_v,
            omega_r: Self::OMEGA_R,
            omega_c: Self::OMEGA_C,
        }
    }

    /// `S_v(Omega)`, m²/(rad/m).
    pub fn density(&self, omega: f64) -> f64 {
        let (or2, oc2) = (self.omega_r.powi(2), self.omega_c.powi(2));
        let o2 = omega * omega;
        self.a_v * oc2 / ((o2 + or2) * (o2 + oc2))
    }

    /// `∫_a^b S_v dOmega`, m² — the variance a profile restricted to that band
    /// has. Closed form by partial fractions:
    /// `A_v Oc²/(Oc²-Or²) [ (1/Or) atan(O/Or) - (1/Oc) atan(O/Oc) ]_a^b`.
    pub fn integral(&self, a: f64, b: f64) -> f64 {
        self.antiderivative(b) - self.antiderivative(a)
    }

    fn antiderivative(&self, omega: f64) -> f64 {
        let (or, oc) = (self.omega_r, self.omega_c);
        self.a_v * oc * oc / (oc * oc - or * or)
            * ((omega / or).atan() / or - (omega / oc).atan() / oc)
    }
}

/// Random phases of the trigonometric series, `[0, 2π)` rad.
///
/// **Compatibility promise**: the same `(seed, stream, count)` gives the same
/// phases on every machine and every release of tbis. The generator is
/// `rand_chacha::ChaCha20Rng::seed_from_u64(seed)` followed by
/// `set_stream(stream)`, and phase `k` is
/// `2π * ((next_u64() >> 11) as f64 * 2^-53)` from the `k`-th draw. rand's
/// float distributions are deliberately not used: their output may change
/// between rand releases. A golden-value test pins the first phases of seed 1.
/// Stream 0 is the left rail (and both rails when they are identical), stream 1
/// the right rail when the rails are independent.
pub fn series_phases(seed: u64, stream: u64, count: usize) -> Vec<f64> {
    let mut rng = ChaCha20Rng::seed_from_u64(seed);
    rng.set_stream(stream);
    // 2^-53: the 53 high bits of a draw as a uniform double in [0, 1).
    let unit = 1.0 / (1u64 << 53) as f64;
    (0..count)
        .map(|_| 2.0 * PI * ((rng.next_u64() >> 11) as f64 * unit))
        .collect()
}

/// Trigonometric series (MODEL.md, Rail irregularity):
/// `r(x) = Σ_k A_k cos(Omega_k x + phase_k)`, `A_k = sqrt(2 S(Omega_k) dOmega)`,
/// over `n` equal bands of `[omega_min, omega_max]` with `Omega_k` the band
/// centres. Defined for every `x`; the profile length of the job spec only
/// bounds where the run may go (validation), not the series.
#[derive(Debug, Clone, PartialEq)]
pub struct TrigonometricSeries {
    /// Per band `[A_k, Omega_k, phase_k]`.
    bands: Vec<[f64; 3]>,
    /// Per band `(c_k = A_k e^{i phase_k}, Omega_k, Omega_k²)`, precomputed
    /// because `sample` runs per contact point and time step.
    coefficients: Vec<(Complex<f64>, f64, f64)>,
    /// Band width `dOmega`, rad/m.
    d_omega: f64,
}

/// Bands summed by complex rotation between two fresh `sin_cos` in
/// [`TrigonometricSeries::sample`]: short enough that the rounding of the
/// repeated product stays ~1e-15 relative.
const ROTATION_RUN: usize = 32;

impl TrigonometricSeries {
    /// The series of a one-sided `spectrum` (m²/(rad/m) as a function of
    /// rad/m, non-negative) over `phases.len()` equal bands of
    /// `[omega_min, omega_max]`, with the given phases (one per band, rad).
    pub fn new(
        spectrum: impl Fn(f64) -> f64,
        omega_min: f64,
        omega_max: f64,
        phases: &[f64],
    ) -> Result<Self, IrregularityError> {
        if !(omega_min.is_finite()
            && omega_max.is_finite()
            && 0.0 <= omega_min
            && omega_min < omega_max)
        {
            return Err(IrregularityError::InvalidBand {
                omega_min,
                omega_max,
            });
        }
        if phases.is_empty() {
            return Err(IrregularityError::NoBands);
        }
        let d_omega = (omega_max - omega_min) / phases.len() as f64;
        let bands: Vec<[f64; 3]> = phases
            .iter()
            .enumerate()
            .map(|(k, &phase)| {
                let omega = omega_min + (k as f64 + 0.5) * d_omega;
                [(2.0 * spectrum(omega) * d_omega).sqrt(), omega, phase]
            })
            .collect();
        let coefficients = bands
            .iter()
            .map(|&[a, omega, phase]| (Complex::from_polar(a, phase), omega, omega * omega))
            .collect();
        Ok(Self {
            bands,
            coefficients,
            d_omega,
        })
    }

    /// The German spectrum of `level` with the phases of [`series_phases`]`(seed, stream, bands)`.
    pub fn german(
        level: InterferenceLevel,
        seed: u64,
        stream: u64,
        omega_min: f64,
        omega_max: f64,
        bands: usize,
    ) -> Result<Self, IrregularityError> {
        let spectrum = GermanSpectrum::new(level);
        Self::new(
            |o| spectrum.density(o),
            omega_min,
            omega_max,
            &series_phases(seed, stream, bands),
        )
    }

    /// Amplitudes `A_k`, m.
    pub fn amplitudes(&self) -> impl Iterator<Item = f64> + '_ {
        self.bands.iter().map(|b| b[0])
    }

    /// Band width `dOmega`, rad/m.
    pub fn band_width(&self) -> f64 {
        self.d_omega
    }

    /// Band centres `Omega_k`, rad/m.
    pub fn wavenumbers(&self) -> impl Iterator<Item = f64> + '_ {
        self.bands.iter().map(|b| b[1])
    }

    /// Phases `phase_k`, rad.
    pub fn phases(&self) -> impl Iterator<Item = f64> + '_ {
        self.bands.iter().map(|b| b[2])
    }

    /// Variance of the series over its period, `Σ A_k² / 2`, m² — the midpoint
    /// rule of `∫ S dOmega` over the band.
    pub fn variance(&self) -> f64 {
        self.bands.iter().map(|b| 0.5 * b[0] * b[0]).sum()
    }

    /// `r`, `r'`, `r''` at `x` (m): `Re Σ_k c_k e^{i Omega_k x}` and its
    /// derivatives. The band centres are equally spaced, so
    /// `e^{i Omega_{k+1} x} = e^{i Omega_k x} e^{i dOmega x}`: one complex
    /// product per band and one `sin_cos` per run of bands (measured about
    /// twice as fast as a `sin_cos` per band: ~11 µs for 1,000 bands; the same
    /// value to rounding, which a test checks against the term-by-term sum).
    pub fn sample(&self, x: f64) -> RailSample {
        let (s, c) = (self.d_omega * x).sin_cos();
        let step = Complex::new(c, s);
        let mut out = RailSample::default();
        for (run, coefficients) in self.coefficients.chunks(ROTATION_RUN).enumerate() {
            let (s, c) = (self.bands[run * ROTATION_RUN][1] * x).sin_cos();
            let mut rotation = Complex::new(c, s);
            for &(c_k, omega, omega2) in coefficients {
                // term = A_k e^{i(Omega_k x + phase_k)}: r = Re, r' = -Omega Im,
                // r'' = -Omega² Re.
                let term = c_k * rotation;
                out.r += term.re;
                out.slope -= omega * term.im;
                out.curvature -= omega2 * term.re;
                rotation *= step;
            }
        }
        out
    }

    /// [`Self::sample`] at `start + j spacing` for `j < count`, by
    /// Bluestein's chirp z-transform (a run tabulates its profile so, see
    /// [`QuinticTable`]). With `Omega_k = Omega_0 + k dOmega` and the nodes
    /// `x_j = x_b + j h` of a block,
    /// `e^{i Omega_k x_j} = e^{i Omega_k x_b} e^{i Omega_0 j h} w^{kj}` with
    /// `w = e^{i dOmega h}`, and `kj = (k² + j² - (j - k)²) / 2`, so
    ///
    /// ```text
    /// Σ_k a_k w^{kj} = w^{j²/2} Σ_k (a_k w^{k²/2}) w^{-(j-k)²/2}
    /// ```
    ///
    /// is one convolution, done by FFT: `O((K + J) log(K + J))` for `K`
    /// bands at `J` nodes, not the `K J` of sampling node by node. The value,
    /// slope and curvature are three such sums (of `a_k`, `i Omega_k a_k`
    /// and `-Omega_k² a_k`). Blocks of about `K` nodes keep the chirp phases
    /// `dOmega h m² / 2` below ~`0.1 K` rad at the tables' spacing
    /// ([`QuinticTable::spacing_for`]), so their rounding stays ~1e-14
    /// relative (`series_on_a_grid_matches_the_sum_of_its_terms`).
    pub fn sample_grid(&self, start: f64, spacing: f64, count: usize) -> Vec<RailSample> {
        let bands = self.coefficients.len();
        let block = bands.max(MIN_GRID_BLOCK).min(count.max(1));
        let n = (bands + block - 1).next_power_of_two();
        let theta = self.d_omega * spacing;
        // w^{m²/2}; m² is exact in f64 at these sizes.
        let chirp = |m: usize| Complex::from_polar(1.0, 0.5 * theta * (m * m) as f64);
        let mut planner = FftPlanner::new();
        let (forward, inverse) = (planner.plan_fft_forward(n), planner.plan_fft_inverse(n));
        let mut scratch = vec![
            Complex::ZERO;
            forward
                .get_inplace_scratch_len()
                .max(inverse.get_inplace_scratch_len())
        ];
        // w^{-m²/2} at m = j - k in [1 - K, block - 1], stored circularly.
        let mut kernel = vec![Complex::ZERO; n];
        for (m, k) in kernel.iter_mut().enumerate().take(block) {
            *k = chirp(m).conj();
        }
        for m in 1..bands {
            kernel[n - m] = chirp(m).conj();
        }
        forward.process_with_scratch(&mut kernel, &mut scratch);
        let weights: Vec<Complex<f64>> = (0..bands).map(chirp).collect();
        // e^{i Omega_0 j h} w^{j²/2}, and the 1/n the inverse FFT leaves out.
        let omega_0 = self.bands[0][1];
        let outer: Vec<Complex<f64>> = (0..block)
            .map(|j| {
                let j2 = (j * j) as f64;
                Complex::from_polar(
                    1.0 / n as f64,
                    omega_0 * spacing * j as f64 + 0.5 * theta * j2,
                )
            })
            .collect();
        let mut sums: [Vec<Complex<f64>>; 3] = std::array::from_fn(|_| vec![Complex::ZERO; n]);
        let mut nodes = Vec::with_capacity(count);
        for first in (0..count).step_by(block) {
            let x_b = start + first as f64 * spacing;
            for s in &mut sums {
                s.fill(Complex::ZERO);
            }
            for (k, (&(c_k, omega, omega2), w)) in
                self.coefficients.iter().zip(&weights).enumerate()
            {
                let a = c_k * Complex::from_polar(1.0, omega * x_b) * w;
                sums[0][k] = a;
                sums[1][k] = Complex::new(-omega * a.im, omega * a.re);
                sums[2][k] = -omega2 * a;
            }
            for s in &mut sums {
                forward.process_with_scratch(s, &mut scratch);
                for (v, k) in s.iter_mut().zip(&kernel) {
                    *v *= k;
                }
                inverse.process_with_scratch(s, &mut scratch);
            }
            let [r, slope, curvature] = &sums;
            nodes.extend((0..block.min(count - first)).map(|j| RailSample {
                r: (outer[j] * r[j]).re,
                slope: (outer[j] * slope[j]).re,
                curvature: (outer[j] * curvature[j]).re,
            }));
        }
        nodes
    }
}

/// The fewest nodes per block of [`TrigonometricSeries::sample_grid`]: a
/// series of few bands still fills FFTs of some length.
const MIN_GRID_BLOCK: usize = 512;

/// A single harmonic `r(x) = amplitude cos(2πx/wavelength + phase)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Harmonic {
    /// m
    pub amplitude: f64,
    /// m, positive.
    pub wavelength: f64,
    /// rad
    pub phase: f64,
}

impl Harmonic {
    /// Wavenumber `2π / wavelength`, rad/m.
    pub fn wavenumber(&self) -> f64 {
        2.0 * PI / self.wavelength
    }

    /// `r`, `r'`, `r''` at `x` (m).
    pub fn sample(&self, x: f64) -> RailSample {
        let omega = self.wavenumber();
        let (s, c) = (omega * x + self.phase).sin_cos();
        RailSample {
            r: self.amplitude * c,
            slope: -self.amplitude * omega * s,
            curvature: -self.amplitude * omega * omega * c,
        }
    }

    fn validate(&self) -> Result<(), IrregularityError> {
        let ok = self.amplitude.is_finite()
            && self.phase.is_finite()
            && self.wavelength.is_finite()
            && self.wavelength > 0.0;
        if ok {
            Ok(())
        } else {
            Err(IrregularityError::InvalidHarmonic {
                amplitude: self.amplitude,
                wavelength: self.wavelength,
                phase: self.phase,
            })
        }
    }
}

/// Measured values `y_i` at `x_i = start + i * spacing`, interpolated by the
/// natural cubic spline (C², `r'' = 0` at both ends), so that value, slope and
/// curvature are those of one piecewise cubic. Outside `[x_0, x_{n-1}]` the
/// profile continues as the straight line tangent at the end knot, which keeps
/// it C² (the end curvature is zero) and finite; validation keeps the run inside.
#[derive(Debug, Clone, PartialEq)]
pub struct CubicSpline {
    start: f64,
    spacing: f64,
    values: Vec<f64>,
    /// Spline curvatures `M_i` at the knots, 1/m.
    moments: Vec<f64>,
}

impl CubicSpline {
    /// The natural spline through `values` (m) at `start + i * spacing` (m).
    pub fn new(start: f64, spacing: f64, values: Vec<f64>) -> Result<Self, IrregularityError> {
        if !(start.is_finite() && spacing.is_finite() && spacing > 0.0) {
            return Err(IrregularityError::InvalidGrid { start, spacing });
        }
        if values.len() < 2 {
            return Err(IrregularityError::TooFewSamples {
                count: values.len(),
            });
        }
        if let Some(index) = values.iter().position(|v| !v.is_finite()) {
            return Err(IrregularityError::NonFiniteSample { index });
        }
        let moments = natural_moments(spacing, &values);
        Ok(Self {
            start,
            spacing,
            values,
            moments,
        })
    }

    /// `r`, `r'`, `r''` at `x` (m).
    pub fn sample(&self, x: f64) -> RailSample {
        let n = self.values.len();
        let end = self.start + (n - 1) as f64 * self.spacing;
        if x < self.start {
            self.tangent_line(0, x)
        } else if x > end {
            self.tangent_line(n - 1, x)
        } else {
            let i = (((x - self.start) / self.spacing) as usize).min(n - 2);
            self.segment(i, x)
        }
    }

    fn knot(&self, i: usize) -> f64 {
        self.start + i as f64 * self.spacing
    }

    /// The straight continuation beyond end knot `i`.
    fn tangent_line(&self, i: usize, x: f64) -> RailSample {
        let segment = if i == 0 { 0 } else { i - 1 };
        let at = self.segment(segment, self.knot(i));
        RailSample {
            r: at.r + at.slope * (x - self.knot(i)),
            slope: at.slope,
            curvature: 0.0,
        }
    }

    /// The cubic of segment `[x_i, x_{i+1}]` in the moment form
    /// `S = M_i b³/6h + M_{i+1} a³/6h + (y_i/h - M_i h/6) b + (y_{i+1}/h - M_{i+1} h/6) a`,
    /// `a = x - x_i`, `b = x_{i+1} - x`.
    fn segment(&self, i: usize, x: f64) -> RailSample {
        let h = self.spacing;
        let a = x - self.knot(i);
        let b = h - a;
        let (y0, y1) = (self.values[i], self.values[i + 1]);
        let (m0, m1) = (self.moments[i], self.moments[i + 1]);
        RailSample {
            r: (m0 * b * b * b + m1 * a * a * a) / (6.0 * h)
                + (y0 / h - m0 * h / 6.0) * b
                + (y1 / h - m1 * h / 6.0) * a,
            slope: (m1 * a * a - m0 * b * b) / (2.0 * h) + (y1 - y0) / h - (m1 - m0) * h / 6.0,
            curvature: (m0 * b + m1 * a) / h,
        }
    }
}

/// Knot curvatures of the natural spline on a uniform grid:
/// `M_{i-1} + 4 M_i + M_{i+1} = 6 (y_{i-1} - 2 y_i + y_{i+1}) / h²`,
/// `M_0 = M_{n-1} = 0`, by the Thomas algorithm (the system is diagonally dominant).
fn natural_moments(h: f64, y: &[f64]) -> Vec<f64> {
    let n = y.len();
    let mut m = vec![0.0; n];
    if n < 3 {
        return m;
    }
    let inner = n - 2;
    let mut diag = vec![4.0; inner];
    let mut rhs: Vec<f64> = (1..n - 1)
        .map(|i| 6.0 * (y[i - 1] - 2.0 * y[i] + y[i + 1]) / (h * h))
        .collect();
    for k in 1..inner {
        let factor = 1.0 / diag[k - 1];
        diag[k] -= factor;
        rhs[k] -= factor * rhs[k - 1];
    }
    m[inner] = rhs[inner - 1] / diag[inner - 1];
    for k in (0..inner - 1).rev() {
        m[k + 1] = (rhs[k] - m[k + 2]) / diag[k];
    }
    m
}

/// Modulation on the bridge, paper Eq. (63), MODEL.md: `r = Phi r_hat` with
///
/// - `Phi = sqrt(c)` on the bridge, `0 <= x < bridge_length`,
/// - `Phi = (1 + sqrt c)/2 - (1 - sqrt c)/2 cos(π d / L_0)` at distance
///   `0 <= d < L_0` before or after it (the half-sine transitions),
/// - `Phi = 1` elsewhere.
///
/// The paper's `L` is read as the bridge length `L_total` (MODEL.md), and its
/// after-bridge argument `-x - L - 0.5 L_0` as `L - x - 0.5 L_0`, the one that
/// gives `Phi(L) = sqrt c` and `Phi(L + L_0) = 1`. `Phi` is C¹ (`Phi'` vanishes
/// at all four junctions); `Phi''` jumps there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Modulation {
    /// Modulation coefficient `c` (paper: 0.7), >= 0.
    pub c: f64,
    /// Transition length `L_0`, m (paper: 20), >= 0.
    pub transition: f64,
    /// Bridge length `L_total` (all spans), m, from the start of the first span.
    pub bridge_length: f64,
}

impl Modulation {
    /// `(Phi, Phi', Phi'')` at `x` (m): 1, 1/m, 1/m².
    pub fn factor(&self, x: f64) -> (f64, f64, f64) {
        let root = self.c.sqrt();
        // Distance outside the bridge and the sign of d(distance)/dx.
        let (d, sign) = if x < 0.0 {
            (-x, -1.0)
        } else if x >= self.bridge_length {
            (x - self.bridge_length, 1.0)
        } else {
            return (root, 0.0, 0.0);
        };
        if d >= self.transition {
            return (1.0, 0.0, 0.0);
        }
        let k = PI / self.transition;
        let half = 0.5 * (1.0 - root);
        let (s, co) = (k * d).sin_cos();
        (
            0.5 * (1.0 + root) - half * co,
            sign * half * k * s,
            half * k * k * co,
        )
    }

    /// `Phi r_hat` and its derivatives by the product rule:
    /// `r' = Phi' r_hat + Phi r_hat'`, `r'' = Phi'' r_hat + 2 Phi' r_hat' + Phi r_hat''`.
    pub fn apply(&self, x: f64, raw: RailSample) -> RailSample {
        let (p, dp, ddp) = self.factor(x);
        RailSample {
            r: p * raw.r,
            slope: dp * raw.r + p * raw.slope,
            curvature: ddp * raw.r + 2.0 * dp * raw.slope + p * raw.curvature,
        }
    }

    fn validate(&self) -> Result<(), IrregularityError> {
        let ok = [self.c, self.transition, self.bridge_length]
            .iter()
            .all(|v| v.is_finite() && *v >= 0.0);
        if ok {
            Ok(())
        } else {
            Err(IrregularityError::InvalidModulation {
                c: self.c,
                transition: self.transition,
                bridge_length: self.bridge_length,
            })
        }
    }
}

/// One unmodulated rail profile `r_hat(x)`.
#[derive(Debug, Clone, PartialEq)]
pub enum Profile {
    /// A perfectly smooth rail, `r = 0`.
    None,
    /// A random profile of a spectrum.
    Series(TrigonometricSeries),
    /// One cosine.
    Harmonic(Harmonic),
    /// Measured values.
    Sampled(CubicSpline),
    /// A series tabulated for speed (see [`QuinticTable`]).
    Tabulated(QuinticTable),
}

impl Profile {
    /// `r_hat`, `r_hat'`, `r_hat''` at `x` (m).
    pub fn sample(&self, x: f64) -> RailSample {
        match self {
            Profile::None => RailSample::default(),
            Profile::Series(series) => series.sample(x),
            Profile::Harmonic(harmonic) => harmonic.sample(x),
            Profile::Sampled(spline) => spline.sample(x),
            Profile::Tabulated(table) => table.sample(x),
        }
    }
}

/// A smooth profile tabulated on a uniform grid with its *exact* value, slope
/// and curvature at every node, interpolated by the quintic Hermite polynomial
/// of each cell (C², interpolation error at most `h^6 max|r^(6)| / 46080`).
///
/// Why: a 1,000-band series costs ~10 µs per evaluation, and a run evaluates it
/// for every wheel at every step (32 × 8,500 for the paper's case, > 1 s). The
/// table costs one series evaluation per node and ~30 flops per lookup. At the
/// spacing [`QuinticTable::spacing_for`] picks (`0.05 / Omega_max`) the error
/// bound is ~`2e-11` of the amplitude for the value, ~`1e-7` for the
/// curvature (`tabulated_series_matches_the_series`).
#[derive(Debug, Clone, PartialEq)]
pub struct QuinticTable {
    start: f64,
    /// `1 / spacing`.
    inverse: f64,
    /// Per cell, the polynomial's coefficients in the local `t` in `[0, 1]`
    /// (computed once: a look-up is then only the Horner sums).
    cells: Vec<[f64; 6]>,
}

impl QuinticTable {
    /// Grid spacing for a profile whose highest wavenumber is `omega_max` rad/m.
    pub fn spacing_for(omega_max: f64) -> f64 {
        0.05 / omega_max
    }

    /// Tabulates `profile` over `[start, end]` (m) at about `spacing` m.
    pub fn new(profile: impl Fn(f64) -> RailSample, start: f64, end: f64, spacing: f64) -> Self {
        let (cells, spacing) = Self::grid(start, end, spacing);
        let nodes: Vec<RailSample> = (0..=cells)
            .map(|i| profile(start + i as f64 * spacing))
            .collect();
        Self::of_nodes(start, spacing, &nodes)
    }

    /// [`Self::new`] of a series, its nodes from
    /// [`TrigonometricSeries::sample_grid`] (the same nodes, the same values
    /// to rounding).
    pub fn of_series(series: &TrigonometricSeries, start: f64, end: f64, spacing: f64) -> Self {
        let (cells, spacing) = Self::grid(start, end, spacing);
        Self::of_nodes(
            start,
            spacing,
            &series.sample_grid(start, spacing, cells + 1),
        )
    }

    /// The number of cells over `[start, end]` and their spacing, about `spacing`.
    fn grid(start: f64, end: f64, spacing: f64) -> (usize, f64) {
        let cells = ((end - start) / spacing).ceil().max(1.0) as usize;
        (cells, (end - start).max(spacing) / cells as f64)
    }

    /// The quintic Hermite polynomial of each cell between two `nodes`, in
    /// `t = (x - x_i) / h`: value, `h` slope and `h²` curvature at both ends.
    fn of_nodes(start: f64, spacing: f64, nodes: &[RailSample]) -> Self {
        let h = spacing;
        let cells = nodes
            .windows(2)
            .map(|pair| {
                let (n0, n1) = (&pair[0], &pair[1]);
                let (p0, p1) = (n0.r, n1.r);
                let (m0, m1) = (n0.slope * h, n1.slope * h);
                let (a0, a1) = (n0.curvature * h * h, n1.curvature * h * h);
                let dp = p1 - p0;
                [
                    p0,
                    m0,
                    0.5 * a0,
                    10.0 * dp - 6.0 * m0 - 4.0 * m1 - 0.5 * (3.0 * a0 - a1),
                    -15.0 * dp + 8.0 * m0 + 7.0 * m1 + 0.5 * (3.0 * a0 - 2.0 * a1),
                    6.0 * dp - 3.0 * (m0 + m1) - 0.5 * (a0 - a1),
                ]
            })
            .collect();
        Self {
            start,
            inverse: 1.0 / spacing,
            cells,
        }
    }

    /// Value, slope and curvature at `x`; outside the table the end cell's
    /// polynomial continues (validation keeps every wheel inside).
    pub fn sample(&self, x: f64) -> RailSample {
        let u = (x - self.start) * self.inverse;
        // Truncation is the floor for u >= 0 (and cheaper than `floor`
        // without SSE4.1).
        let i = (u.max(0.0) as usize).min(self.cells.len() - 1);
        let t = u - i as f64;
        let c = &self.cells[i];
        let value = c[0] + t * (c[1] + t * (c[2] + t * (c[3] + t * (c[4] + t * c[5]))));
        let slope = c[1] + t * (2.0 * c[2] + t * (3.0 * c[3] + t * (4.0 * c[4] + t * 5.0 * c[5])));
        let curvature = 2.0 * c[2] + t * (6.0 * c[3] + t * (12.0 * c[4] + t * 20.0 * c[5]));
        RailSample {
            r: value,
            slope: slope * self.inverse,
            curvature: curvature * self.inverse * self.inverse,
        }
    }
}

/// The irregularity of both rails (MODEL.md, Rail irregularity): a left
/// profile, an independent right one or none (identical rails), and an
/// optional modulation on the bridge applied to both.
#[derive(Debug, Clone, PartialEq)]
pub struct RailIrregularity {
    left: Profile,
    right: Option<Profile>,
    modulation: Option<Modulation>,
}

impl RailIrregularity {
    /// Both rails from their profiles; `right = None` means identical rails.
    pub fn new(
        left: Profile,
        right: Option<Profile>,
        modulation: Option<Modulation>,
    ) -> Result<Self, IrregularityError> {
        if let Some(m) = &modulation {
            m.validate()?;
        }
        Ok(Self {
            left,
            right,
            modulation,
        })
    }

    /// Smooth rails, `r = 0` everywhere.
    pub fn none() -> Self {
        Self {
            left: Profile::None,
            right: None,
            modulation: None,
        }
    }

    /// German spectrum of `level` by the trigonometric series over `bands`
    /// bands of `[omega_min, omega_max]` rad/m (paper: `[0.05, 0.3]`); phases
    /// from [`series_phases`] with `seed`, stream 0 for the left rail and, if
    /// `independent`, stream 1 for the right rail.
    pub fn german(
        level: InterferenceLevel,
        seed: u64,
        omega_min: f64,
        omega_max: f64,
        bands: usize,
        independent: bool,
        modulation: Option<Modulation>,
    ) -> Result<Self, IrregularityError> {
        let series =
            |stream| TrigonometricSeries::german(level, seed, stream, omega_min, omega_max, bands);
        let left = Profile::Series(series(0)?);
        let right = if independent {
            Some(Profile::Series(series(1)?))
        } else {
            None
        };
        Self::new(left, right, modulation)
    }

    /// The same harmonic `amplitude cos(2πx/wavelength + phase)` on both
    /// rails (m, m, rad).
    pub fn harmonic(
        amplitude: f64,
        wavelength: f64,
        phase: f64,
        modulation: Option<Modulation>,
    ) -> Result<Self, IrregularityError> {
        let harmonic = Harmonic {
            amplitude,
            wavelength,
            phase,
        };
        harmonic.validate()?;
        Self::new(Profile::Harmonic(harmonic), None, modulation)
    }

    /// The same measured profile on both rails: `values` (m) at
    /// `start + i * spacing` (m), natural cubic spline ([`CubicSpline`]).
    pub fn sampled(
        start: f64,
        spacing: f64,
        values: &[f64],
        modulation: Option<Modulation>,
    ) -> Result<Self, IrregularityError> {
        let spline = CubicSpline::new(start, spacing, values.to_vec())?;
        Self::new(Profile::Sampled(spline), None, modulation)
    }

    /// Whether both rails are smooth (`r = 0` everywhere, modulated or not).
    pub fn is_none(&self) -> bool {
        self.left == Profile::None && self.right.as_ref().is_none_or(|r| *r == Profile::None)
    }

    /// The unmodulated profile of `rail`.
    pub fn profile(&self, rail: Rail) -> &Profile {
        match (rail, &self.right) {
            (Rail::Right, Some(right)) => right,
            _ => &self.left,
        }
    }

    /// The modulation on the bridge, if any.
    pub fn modulation(&self) -> Option<&Modulation> {
        self.modulation.as_ref()
    }

    /// Whether the right rail has its own profile.
    pub fn independent_rails(&self) -> bool {
        self.right.is_some()
    }

    /// `r`, `r'`, `r''` of `rail` at `x` (m, from the start of the first span).
    /// The same irregularity with every series profile replaced by a
    /// [`QuinticTable`] over `[start, end]` (m): what a time integration over
    /// that range should sample.
    pub fn tabulated(&self, start: f64, end: f64) -> Self {
        let table = |profile: &Profile| match profile {
            Profile::Series(series) => {
                let omega_max = series.wavenumbers().fold(0.0, f64::max);
                Profile::Tabulated(QuinticTable::of_series(
                    series,
                    start,
                    end,
                    QuinticTable::spacing_for(omega_max),
                ))
            }
            other => other.clone(),
        };
        Self {
            left: table(&self.left),
            right: self.right.as_ref().map(table),
            modulation: self.modulation,
        }
    }

    pub fn sample(&self, rail: Rail, x: f64) -> RailSample {
        let raw = self.profile(rail).sample(x);
        match &self.modulation {
            Some(m) => m.apply(x, raw),
            None => raw,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Central difference of `r` (test only), step `h` m.
    fn finite_differences(f: impl Fn(f64) -> f64, x: f64, h: f64) -> (f64, f64) {
        let (fm, f0, fp) = (f(x - h), f(x), f(x + h));
        ((fp - fm) / (2.0 * h), (fp - 2.0 * f0 + fm) / (h * h))
    }

    #[test]
    fn series_on_a_grid_matches_the_sum_of_its_terms() {
        // Against A_k cos(Omega_k x + phase_k) and its derivatives term by
        // term: grids of several blocks, far from x = 0, of few and many bands.
        for (bands, start, spacing, count) in [
            (1000, -250.0, 0.17, 3119),
            (7, 4321.5, 0.31, 1500),
            (3000, -10.0, 0.0123, 1),
        ] {
            let series = paper_series(3, 0, bands);
            let grid = series.sample_grid(start, spacing, count);
            assert_eq!(grid.len(), count);
            let terms: Vec<[f64; 3]> = series
                .amplitudes()
                .zip(series.wavenumbers())
                .zip(series.phases())
                .map(|((a, w), p)| [a, w, p])
                .collect();
            let scale: f64 = series.amplitudes().sum();
            let mut worst = [0.0f64; 3];
            for (j, node) in grid.iter().enumerate() {
                let x = start + j as f64 * spacing;
                let mut exact = [0.0; 3];
                for &[a, w, p] in &terms {
                    let (s, c) = (w * x + p).sin_cos();
                    exact[0] += a * c;
                    exact[1] -= a * w * s;
                    exact[2] -= a * w * w * c;
                }
                for (d, (got, (want, unit))) in worst.iter_mut().zip(
                    [node.r, node.slope, node.curvature]
                        .iter()
                        .zip(exact.iter().zip([1.0, 0.3, 0.09])),
                ) {
                    *d = d.max((got - want).abs() / (unit * scale));
                }
            }
            assert!(worst.iter().all(|&e| e < 1e-12), "{bands} bands: {worst:?}");
        }
    }

    #[test]
    fn tabulated_series_matches_the_series() {
        // The bound h^6 max|r^(6)| / 46080 with |r^(6)| <= Omega^6 sum A_k gives
        // ~2e-11 of sum A_k for the value; slope and curvature lose h and h^2.
        let series =
            TrigonometricSeries::german(InterferenceLevel::Low, 7, 0, 0.05, 0.3, 1000).unwrap();
        let scale: f64 = series.amplitudes().sum();
        let table = QuinticTable::new(
            |x| series.sample(x),
            -300.0,
            300.0,
            QuinticTable::spacing_for(0.3),
        );
        let mut worst = [0.0f64; 3];
        for k in 0..5000 {
            let x = -299.0 + 598.0 * (k as f64 * 0.618_033_988_75).fract();
            let (a, b) = (series.sample(x), table.sample(x));
            worst[0] = worst[0].max((a.r - b.r).abs() / scale);
            worst[1] = worst[1].max((a.slope - b.slope).abs() / (0.3 * scale));
            worst[2] = worst[2].max((a.curvature - b.curvature).abs() / (0.09 * scale));
        }
        assert!(worst[0] < 1e-10, "value error {worst:?}");
        assert!(worst[1] < 1e-8, "slope error {worst:?}");
        assert!(worst[2] < 1e-6, "curvature error {worst:?}");
    }

    #[test]
    fn phases_of_seed_1_are_pinned() {
        let phases = series_phases(1, 0, 4);
        let golden = GOLDEN_SEED_1;
        for (p, g) in phases.iter().zip(golden) {
            assert!((p - g).abs() <= 1e-15, "{phases:?}");
        }
        let right = series_phases(1, 1, 4);
        for (p, g) in right.iter().zip(GOLDEN_SEED_1_STREAM_1) {
            assert!((p - g).abs() <= 1e-15, "{right:?}");
        }
        assert!(phases.iter().all(|p| (0.0..2.0 * PI).contains(p)));
    }

    /// The first phases of seed 1 as generated on introduction of the
    /// generator (rand_chacha 0.9); a change here breaks every stored profile.
    const GOLDEN_SEED_1: [f64; 4] = [
        3.887430991974691,
        0.961354107810041,
        3.4351337289051433,
        2.7078853879929157,
    ];
    const GOLDEN_SEED_1_STREAM_1: [f64; 4] = [
        5.483723006847894,
        5.327427779436822,
        0.02727272107411481,
        0.16780169129621342,
    ];

    fn paper_series(seed: u64, stream: u64, bands: usize) -> TrigonometricSeries {
        TrigonometricSeries::german(InterferenceLevel::Low, seed, stream, 0.05, 0.3, bands).unwrap()
    }

    #[test]
    fn spectrum_integral_matches_its_closed_form_and_the_density() {
        let s = GermanSpectrum::new(InterferenceLevel::Low);
        // Fine midpoint rule of the density vs the partial-fraction integral.
        let (a, b, n) = (0.05, 0.3, 200_000);
        let h = (b - a) / n as f64;
        let midpoint: f64 = (0..n)
            .map(|k| s.density(a + (k as f64 + 0.5) * h) * h)
            .sum();
        assert!((midpoint - s.integral(a, b)).abs() < 1e-9 * s.integral(a, b));
        // High interference scales by the A_v ratio.
        let high = GermanSpectrum::new(InterferenceLevel::High);
        let ratio = high.integral(a, b) / s.integral(a, b);
        assert!((ratio - 1.080e-6 / 4.032e-7).abs() < 1e-12);
    }

    #[test]
    fn series_variance_is_the_midpoint_rule_of_the_spectrum() {
        let series = paper_series(7, 0, 1000);
        let s = GermanSpectrum::new(InterferenceLevel::Low);
        let d = 0.25 / 1000.0;
        let midpoint: f64 = (0..1000)
            .map(|k| s.density(0.05 + (k as f64 + 0.5) * d) * d)
            .sum();
        assert!((series.variance() - midpoint).abs() <= 1e-14 * midpoint);
        // The midpoint rule's own error, `h² S''/24` relative to `S`, is
        // ~6e-6 at Omega = 0.05 with h = 2.5e-4 (S'' / S ≈ 6 / Omega²).
        assert!((midpoint - s.integral(0.05, 0.3)).abs() < 1e-5 * midpoint);
    }

    /// Sample variance of a long profile vs `∫ S dOmega` over the band.
    ///
    /// Tolerance 3%: over a finite length `L` the cross terms of bands closer
    /// than `~2π/L` do not average out. With `L = 20 km` and `dOmega = 2.5e-4`
    /// rad/m, each band keeps a correlation with about one neighbour on each
    /// side, with random sign; the spectrum's weight sits in the lowest ~300
    /// bands, so one profile scatters by ~`sqrt(2/300)` ≈ 8% at worst and the
    /// mean of 4 seeds (two rails each) by ~3%. Observed: single profiles
    /// within 4%, the mean within 0.5%.
    #[test]
    fn long_sample_variance_matches_the_spectrum() {
        let exact = GermanSpectrum::new(InterferenceLevel::Low).integral(0.05, 0.3);
        let (length, dx) = (20_000.0, 2.0);
        let n = (length / dx) as usize;
        let mut estimates = Vec::new();
        for seed in 1..=4 {
            for stream in 0..2 {
                let series = paper_series(seed, stream, 1000);
                let values: Vec<f64> = (0..n).map(|i| series.sample(i as f64 * dx).r).collect();
                let mean = values.iter().sum::<f64>() / n as f64;
                let var = values.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n as f64;
                estimates.push(var);
            }
        }
        let mean = estimates.iter().sum::<f64>() / estimates.len() as f64;
        assert!(
            (mean / exact - 1.0).abs() < 0.03,
            "{mean} vs {exact}: {estimates:?}"
        );
    }

    #[test]
    fn rotation_sum_matches_the_term_by_term_series() {
        // The naive form of MODEL.md, one cosine per band, over a 10 km run.
        let series = paper_series(11, 0, 1000);
        let bands: Vec<(f64, f64, f64)> = series
            .amplitudes()
            .zip(series.wavenumbers())
            .zip(series.phases())
            .map(|((a, o), p)| (a, o, p))
            .collect();
        let total: f64 = bands.iter().map(|b| b.0).sum();
        for x in [-5000.0, -123.456, 0.0, 0.7, 999.9, 5000.0, 10_000.0] {
            let (mut r, mut slope, mut curvature) = (0.0, 0.0, 0.0);
            for &(a, omega, phase) in &bands {
                let (s, c) = (omega * x + phase).sin_cos();
                r += a * c;
                slope -= a * omega * s;
                curvature -= a * omega * omega * c;
            }
            let fast = series.sample(x);
            assert!(
                (fast.r - r).abs() < 1e-13 * total,
                "x {x}: {} vs {r}",
                fast.r
            );
            assert!((fast.slope - slope).abs() < 1e-13 * total * 0.3);
            assert!((fast.curvature - curvature).abs() < 1e-13 * total * 0.09);
        }
        assert!((series.band_width() - 2.5e-4).abs() < 1e-18);
    }

    #[test]
    fn same_seed_same_profile_other_seed_or_stream_different() {
        let a = paper_series(42, 0, 200);
        assert_eq!(a, paper_series(42, 0, 200));
        assert_ne!(a, paper_series(43, 0, 200));
        assert_ne!(a, paper_series(42, 1, 200));
        let x = 123.4;
        assert_eq!(a.sample(x), paper_series(42, 0, 200).sample(x));
        assert!((a.sample(x).r - paper_series(43, 0, 200).sample(x).r).abs() > 1e-6);

        let identical =
            RailIrregularity::german(InterferenceLevel::Low, 5, 0.05, 0.3, 100, false, None)
                .unwrap();
        assert_eq!(
            identical.sample(Rail::Left, x),
            identical.sample(Rail::Right, x)
        );
        let independent =
            RailIrregularity::german(InterferenceLevel::Low, 5, 0.05, 0.3, 100, true, None)
                .unwrap();
        assert_eq!(
            independent.sample(Rail::Left, x),
            identical.sample(Rail::Left, x)
        );
        assert_ne!(
            independent.sample(Rail::Left, x),
            independent.sample(Rail::Right, x)
        );
    }

    fn assert_derivatives(f: impl Fn(f64) -> RailSample, xs: &[f64], h: f64, tol: f64) {
        for &x in xs {
            let s = f(x);
            let (d1, d2) = finite_differences(|x| f(x).r, x, h);
            let scale1 = s.slope.abs().max(1e-12);
            let scale2 = s.curvature.abs().max(1e-12);
            assert!(
                (d1 - s.slope).abs() <= tol * scale1,
                "x {x}: slope {} vs fd {d1}",
                s.slope
            );
            assert!(
                (d2 - s.curvature).abs() <= tol * scale2,
                "x {x}: curvature {} vs fd {d2}",
                s.curvature
            );
        }
    }

    #[test]
    fn slope_and_curvature_agree_with_finite_differences() {
        // Central differences with h = 0.01 m against wavelengths >= 21 m:
        // truncation error ~ (Omega h)^2 / 12 < 1e-6 relative.
        let xs = [-30.0, -7.3, 0.0, 3.1, 15.0, 31.9, 40.0, 77.7];
        let series = paper_series(3, 0, 50);
        assert_derivatives(|x| series.sample(x), &xs, 0.01, 1e-5);
        let harmonic = Harmonic {
            amplitude: 2e-3,
            wavelength: 20.0,
            phase: 0.4,
        };
        assert_derivatives(|x| harmonic.sample(x), &xs, 0.01, 1e-5);
        // Modulated, away from the junctions where Phi'' jumps.
        let modulation = Modulation {
            c: 0.7,
            transition: 20.0,
            bridge_length: 32.0,
        };
        let r = RailIrregularity::harmonic(2e-3, 20.0, 0.4, Some(modulation)).unwrap();
        let xs = [-25.0, -13.0, -5.0, 10.0, 35.0, 45.0, 60.0];
        assert_derivatives(|x| r.sample(Rail::Left, x), &xs, 0.01, 1e-5);
    }

    #[test]
    fn modulation_values_and_c1_junctions() {
        let m = Modulation {
            c: 0.7,
            transition: 20.0,
            bridge_length: 32.0,
        };
        let root = 0.7f64.sqrt();
        let phi = |x| m.factor(x).0;
        assert_eq!(phi(-20.0 - 1e-9), 1.0);
        assert_eq!(phi(-100.0), 1.0);
        assert_eq!(phi(52.0), 1.0);
        assert_eq!(phi(500.0), 1.0);
        assert!((phi(0.0) - root).abs() < 1e-15);
        assert!((phi(16.0) - root).abs() < 1e-15);
        assert!((phi(31.999) - root).abs() < 1e-15);
        // Half-way through a transition: the mean of 1 and sqrt(c).
        assert!((phi(-10.0) - 0.5 * (1.0 + root)).abs() < 1e-15);
        assert!((phi(42.0) - 0.5 * (1.0 + root)).abs() < 1e-15);
        // Continuity of Phi and Phi' across x = -L0, 0, L, L + L0.
        for x in [-20.0, 0.0, 32.0, 52.0] {
            let (below, above) = (m.factor(x - 1e-9), m.factor(x + 1e-9));
            assert!((below.0 - above.0).abs() < 1e-9, "Phi jumps at {x}");
            assert!((below.1 - above.1).abs() < 1e-9, "Phi' jumps at {x}");
            assert!(below.1.abs() < 1e-9 && above.1.abs() < 1e-9);
        }
        // Phi' against a difference quotient inside a transition.
        for x in [-15.0, -3.0, 37.0, 50.0] {
            let (d1, d2) = finite_differences(phi, x, 1e-3);
            assert!((d1 - m.factor(x).1).abs() < 1e-8);
            assert!((d2 - m.factor(x).2).abs() < 1e-6);
        }
        // Phi decreases into the bridge and increases out of it.
        assert!(m.factor(-10.0).1 < 0.0 && m.factor(42.0).1 > 0.0);
    }

    #[test]
    fn spline_reproduces_samples_and_is_c2() {
        let values: Vec<f64> = (0..40)
            .map(|i| (0.37 * i as f64).sin() * 1e-3 + 1e-5 * (i * i) as f64)
            .collect();
        let spline = CubicSpline::new(-10.0, 0.5, values.clone()).unwrap();
        for (i, v) in values.iter().enumerate() {
            assert!((spline.sample(-10.0 + 0.5 * i as f64).r - v).abs() < 1e-15);
        }
        // At each interior knot both neighbouring cubics give the same value,
        // slope and curvature.
        for i in 1..values.len() - 1 {
            let x = spline.knot(i);
            let (left, right) = (spline.segment(i - 1, x), spline.segment(i, x));
            assert!((left.r - right.r).abs() < 1e-15);
            assert!((left.slope - right.slope).abs() < 1e-13);
            assert!((left.curvature - right.curvature).abs() < 1e-12);
        }
        // Natural ends: zero curvature; beyond them the tangent line, C² and finite.
        assert!(spline.sample(-10.0).curvature.abs() < 1e-15);
        assert!(spline.sample(9.5).curvature.abs() < 1e-15);
        for x in [-1e6, -10.5, 10.0, 1e6] {
            let s = spline.sample(x);
            assert!(s.r.is_finite() && s.slope.is_finite() && s.curvature == 0.0);
        }
        let end = spline.sample(9.5);
        assert!((spline.sample(10.5).r - (end.r + end.slope)).abs() < 1e-15);
        assert_derivatives(
            |x| spline.sample(x),
            &[-9.7, -3.3, 0.1, 4.4, 9.2],
            1e-4,
            1e-5,
        );
    }

    #[test]
    fn spline_reproduces_a_line_everywhere_and_a_cubic_away_from_the_ends() {
        let line = |x: f64| 0.3 - 2e-3 * x;
        let values: Vec<f64> = (0..30).map(|i| line(1.0 + 0.25 * i as f64)).collect();
        let spline = CubicSpline::new(1.0, 0.25, values).unwrap();
        for x in [-3.0, 1.0, 1.13, 4.0, 8.25, 12.0] {
            let s = spline.sample(x);
            assert!(
                (s.r - line(x)).abs() < 1e-14
                    && (s.slope + 2e-3).abs() < 1e-13
                    && s.curvature.abs() < 1e-12
            );
        }
        // A cubic has non-zero end curvature, so the natural spline deviates
        // near the ends; the deviation decays by 2 - sqrt(3) ≈ 0.27 per knot,
        // leaving < 1e-10 relative 20 knots in.
        let cubic = |x: f64| x * x * x - 2.0 * x * x + 0.5;
        let (h, n) = (0.1, 61);
        let values: Vec<f64> = (0..n).map(|i| cubic(i as f64 * h)).collect();
        let spline = CubicSpline::new(0.0, h, values).unwrap();
        for x in [2.0, 2.55, 3.0, 3.47, 4.0] {
            let s = spline.sample(x);
            assert!(
                (s.r - cubic(x)).abs() < 1e-10,
                "x {x}: {} vs {}",
                s.r,
                cubic(x)
            );
            assert!((s.slope - (3.0 * x * x - 4.0 * x)).abs() < 1e-9);
            assert!((s.curvature - (6.0 * x - 4.0)).abs() < 1e-8);
        }
    }

    proptest::proptest! {
        /// Samples of any straight line give that line, slope and zero
        /// curvature everywhere, extension included.
        #[test]
        fn spline_reproduces_any_line(
            start in -100.0f64..100.0,
            spacing in 0.01f64..5.0,
            count in 2usize..40,
            offset in -1e-2f64..1e-2,
            gradient in -1e-3f64..1e-3,
            at in -0.5f64..1.5,
        ) {
            let values: Vec<f64> = (0..count)
                .map(|i| offset + gradient * (start + i as f64 * spacing))
                .collect();
            let spline = CubicSpline::new(start, spacing, values).unwrap();
            let x = start + at * (count - 1) as f64 * spacing;
            let s = spline.sample(x);
            proptest::prop_assert!((s.r - (offset + gradient * x)).abs() < 1e-13);
            proptest::prop_assert!((s.slope - gradient).abs() < 1e-13);
            proptest::prop_assert!(s.curvature.abs() < 1e-12);
        }

        /// `Phi` stays between `sqrt c` and 1 and its slope is bounded by the
        /// half-sine's `π (1 - sqrt c) / (2 L_0)`.
        #[test]
        fn modulation_is_bounded(
            c in 0.0f64..1.0,
            transition in 1.0f64..50.0,
            bridge_length in 0.0f64..200.0,
            x in -300.0f64..500.0,
        ) {
            let m = Modulation { c, transition, bridge_length };
            let (p, dp, _) = m.factor(x);
            proptest::prop_assert!(c.sqrt() - 1e-15 <= p && p <= 1.0 + 1e-15);
            proptest::prop_assert!(dp.abs() <= PI * (1.0 - c.sqrt()) / (2.0 * transition) + 1e-15);
        }
    }

    #[test]
    fn facade_constructors_and_errors() {
        let none = RailIrregularity::none();
        assert_eq!(none.sample(Rail::Right, 3.0), RailSample::default());
        assert!(!none.independent_rails());
        assert_eq!(
            RailIrregularity::german(InterferenceLevel::Low, 1, 0.3, 0.05, 10, false, None),
            Err(IrregularityError::InvalidBand {
                omega_min: 0.3,
                omega_max: 0.05
            })
        );
        assert_eq!(
            RailIrregularity::german(InterferenceLevel::Low, 1, 0.05, 0.3, 0, false, None),
            Err(IrregularityError::NoBands)
        );
        assert!(RailIrregularity::sampled(0.0, 0.0, &[0.0, 1.0], None).is_err());
        assert!(RailIrregularity::sampled(0.0, 1.0, &[0.0], None).is_err());
        assert_eq!(
            RailIrregularity::sampled(0.0, 1.0, &[0.0, f64::NAN], None),
            Err(IrregularityError::NonFiniteSample { index: 1 })
        );
        let bad = Modulation {
            c: -0.1,
            transition: 20.0,
            bridge_length: 32.0,
        };
        assert!(RailIrregularity::harmonic(1e-3, 10.0, 0.0, Some(bad)).is_err());
        assert!(RailIrregularity::harmonic(1e-3, 0.0, 0.0, None).is_err());
        // The façade applies the modulation to both rails of a German profile.
        let m = Modulation {
            c: 0.7,
            transition: 20.0,
            bridge_length: 64.0,
        };
        let raw = RailIrregularity::german(InterferenceLevel::High, 9, 0.05, 0.3, 100, true, None)
            .unwrap();
        let modulated =
            RailIrregularity::german(InterferenceLevel::High, 9, 0.05, 0.3, 100, true, Some(m))
                .unwrap();
        for rail in Rail::BOTH {
            for (x, phi) in [
                (-40.0, 1.0),
                (10.0, 0.7f64.sqrt()),
                (63.0, 0.7f64.sqrt()),
                (90.0, 1.0),
            ] {
                let (r, r_hat) = (modulated.sample(rail, x), raw.sample(rail, x));
                assert!((r.r - phi * r_hat.r).abs() < 1e-18);
                assert!((r.slope - phi * r_hat.slope).abs() < 1e-18);
                assert!((r.curvature - phi * r_hat.curvature).abs() < 1e-18);
            }
        }
        // A zero-length transition is a step: Phi finite everywhere.
        let step = Modulation {
            c: 0.7,
            transition: 0.0,
            bridge_length: 32.0,
        };
        for x in [-1e-12, 0.0, 31.0, 32.0] {
            let (p, dp, ddp) = step.factor(x);
            assert!(p.is_finite() && dp == 0.0 && ddp == 0.0);
        }
    }
}
