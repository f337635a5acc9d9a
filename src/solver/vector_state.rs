//! A clean vector-register state after faer's wide matrix kernels.
//!
//! faer's x86 matrix-product microkernels (AVX-512 on these machines) return
//! with the upper halves of the vector registers dirty. Until a
//! `vzeroupper`, every legacy-SSE instruction after them pays a transition
//! penalty, and that is all of this crate's scalar code and libm's `pow`
//! (built for baseline x86-64): one 48 x 48 product made the RPIM
//! deflection rows after it 4-5x slower, for as long as the process ran.
//! [`clear`] issues the `vzeroupper`; it is called where faer's dense work
//! (a product, a factorisation, a supernodal solve) hands back to scalar
//! code.

/// Zeroes the upper halves of the vector registers (nothing on CPUs
/// without AVX, whose kernels cannot have dirtied them).
#[inline]
pub fn clear() {
    #[cfg(target_arch = "x86_64")]
    if std::arch::is_x86_feature_detected!("avx") {
        // SAFETY: the CPU has AVX, checked just above, which is all
        // `vzeroupper` needs; it touches no memory.
        unsafe { zero_upper() }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx")]
fn zero_upper() {
    std::arch::x86_64::_mm256_zeroupper();
}

#[cfg(test)]
mod tests {
    use faer::Mat;

    /// A product large enough for faer's wide kernels, then `clear`: the
    /// values are untouched (the instruction only zeroes register halves
    /// no live value uses) and scalar code after it still computes.
    #[test]
    fn clearing_after_a_wide_product_keeps_every_value() {
        let a = Mat::<f64>::from_fn(64, 64, |i, j| (i as f64 + 1.0) / (j as f64 + 1.0));
        let b = Mat::<f64>::from_fn(64, 3, |i, j| (i * j) as f64);
        let c = &a * &b;
        super::clear();
        for j in 0..3 {
            for i in 0..64 {
                let expected: f64 = (0..64).map(|k| a[(i, k)] * b[(k, j)]).sum();
                assert!((c[(i, j)] - expected).abs() <= 1e-12 * expected.abs().max(1.0));
            }
        }
        assert_eq!(2.0f64.powf(0.5), std::f64::consts::SQRT_2);
    }
}
