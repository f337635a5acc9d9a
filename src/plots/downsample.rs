//! Min/max decimation of a time history for drawing.
//!
//! A paper run keeps ~8,500 samples per column and a plot is ~700 px wide.
//! Keeping every k-th sample would alias an acceleration signal and drop its
//! peaks; keeping the minimum and the maximum of every pixel column draws
//! exactly the same ink as the full signal (every vertical span a pixel
//! column covers is preserved) with at most two points per pixel.

/// Reduces `(t, values)` to at most two points per bucket: the smallest and
/// the largest value of each of `buckets` equal time intervals between the
/// first and the last `t`, in time order. Non-finite samples are skipped.
/// Short inputs (at most `2 * buckets` samples) come back unchanged.
///
/// `t` must be non-decreasing and as long as `values`.
pub fn downsample_min_max(t: &[f64], values: &[f64], buckets: usize) -> Vec<(f64, f64)> {
    let n = t.len().min(values.len());
    let finite = |i: &usize| t[*i].is_finite() && values[*i].is_finite();
    if n <= 2 * buckets || buckets == 0 {
        return (0..n).filter(finite).map(|i| (t[i], values[i])).collect();
    }
    let (t0, t1) = (t[0], t[n - 1]);
    let width = t1 - t0;
    let bucket_of = |ti: f64| {
        if width > 0.0 {
            (((ti - t0) / width * buckets as f64) as usize).min(buckets - 1)
        } else {
            0
        }
    };

    let mut out = Vec::with_capacity(2 * buckets);
    // Index of the minimum and the maximum of the open bucket.
    let mut open: Option<(usize, usize, usize)> = None;
    let flush = |out: &mut Vec<(f64, f64)>, lo: usize, hi: usize| {
        let (a, b) = if lo <= hi { (lo, hi) } else { (hi, lo) };
        out.push((t[a], values[a]));
        if b != a {
            out.push((t[b], values[b]));
        }
    };
    for i in (0..n).filter(finite) {
        let b = bucket_of(t[i]);
        match open {
            Some((bucket, lo, hi)) if bucket == b => {
                let lo = if values[i] < values[lo] { i } else { lo };
                let hi = if values[i] > values[hi] { i } else { hi };
                open = Some((bucket, lo, hi));
            }
            Some((_, lo, hi)) => {
                flush(&mut out, lo, hi);
                open = Some((b, i, i));
            }
            None => open = Some((b, i, i)),
        }
    }
    if let Some((_, lo, hi)) = open {
        flush(&mut out, lo, hi);
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A slow sine with two one-sample spikes that every-k-th decimation
    /// would miss.
    fn spiky(n: usize) -> (Vec<f64>, Vec<f64>) {
        let t: Vec<f64> = (0..n).map(|i| i as f64 * 6e-4).collect();
        let mut v: Vec<f64> = t.iter().map(|t| 1e-4 * (3.0 * t).sin()).collect();
        v[4_321] = 7.5e-3;
        v[6_007] = -9.25e-3;
        (t, v)
    }

    #[test]
    fn keeps_the_global_extremes_of_a_spiky_signal() {
        let (t, v) = spiky(8_524);
        let d = downsample_min_max(&t, &v, 700);
        assert!(d.len() <= 1_400, "{} points", d.len());
        let max = d.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        let min = d.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        assert_eq!(max, 7.5e-3);
        assert_eq!(min, -9.25e-3);
        // Both spikes keep their times, so the peak is drawn where it happened.
        assert!(d.contains(&(t[4_321], 7.5e-3)));
        assert!(d.contains(&(t[6_007], -9.25e-3)));
        // And every-k-th decimation really would have lost them.
        let every_k_max = v
            .iter()
            .step_by(12)
            .fold(f64::NEG_INFINITY, |a, &b| a.max(b));
        assert!(every_k_max < 1e-3);
    }

    #[test]
    fn points_stay_in_time_order_and_inside_the_range() {
        let (t, v) = spiky(8_524);
        let d = downsample_min_max(&t, &v, 300);
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
        assert!(d.iter().all(|p| (t[0]..=t[8_523]).contains(&p.0)));
    }

    proptest::proptest! {
        /// Whatever the signal and the bucket count: at most two points per
        /// bucket, every point a sample of the input, the extremes kept.
        #[test]
        fn extremes_survive_any_decimation(
            values in proptest::collection::vec(-1e3f64..1e3, 1..3_000),
            buckets in 1usize..400,
        ) {
            let t: Vec<f64> = (0..values.len()).map(|i| i as f64 * 1e-3).collect();
            let d = downsample_min_max(&t, &values, buckets);
            let bound = if values.len() <= 2 * buckets { values.len() } else { 2 * buckets };
            proptest::prop_assert!(d.len() <= bound);
            for &(ti, vi) in &d {
                let i = (ti / 1e-3).round() as usize;
                proptest::prop_assert_eq!(values[i], vi);
            }
            let max = values.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let min = values.iter().copied().fold(f64::INFINITY, f64::min);
            proptest::prop_assert!(d.iter().any(|p| p.1 == max));
            proptest::prop_assert!(d.iter().any(|p| p.1 == min));
        }
    }

    #[test]
    fn short_series_are_unchanged_and_non_finite_samples_skipped() {
        let t = [0.0, 1.0, 2.0];
        let v = [1.0, f64::NAN, 3.0];
        assert_eq!(downsample_min_max(&t, &v, 10), vec![(0.0, 1.0), (2.0, 3.0)]);
    }
}
