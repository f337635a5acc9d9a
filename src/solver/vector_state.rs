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
//! code. `cargo bench --bench paper_cases -- ratios` prints the cost of a
//! row with and without it.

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
