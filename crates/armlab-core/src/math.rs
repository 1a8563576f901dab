//! Scalar kernels of the hot paths: `(sin x, cos x)` for the joint transforms, for one state
//! (`f64`) or several side by side (`crate::batch::lanes::F4`, through [`Real`]); the solve with a
//! Cholesky factor shared by the CRBA's forward dynamics and the numeric IK's damped step.
//!
//! Sources: W. J. Cody and W. Waite, *Software Manual for the Elementary Functions* (1980), ch. 8
//! (the argument reduction by pi/2 in two parts); the minimax polynomials of fdlibm's `__kernel_sin`
//! and `__kernel_cos` (Sun Microsystems, 1993); Estrin's scheme for evaluating them.

use std::ops::{Add, Mul, Sub};

/// `(sin x, cos x)` for the joint transforms, within about one ulp of libm's values: a Cody-Waite
/// reduction by pi/2 (`x - k P1 - k P1T`, P1 with 33 significant bits so that `k P1` is exact),
/// then minimax polynomials on [-pi/4, pi/4] (the fdlibm kernels), evaluated by Estrin's scheme.
/// There is no branch on the size of x below |x| = 2^19 pi/2 (the absolute error of the reduction
/// stays below 1e-25 |k|), so the latency is short and the same for every angle; beyond that, and
/// for non-finite x, it defers to [`f64::sin_cos`].
#[inline(always)]
pub fn sin_cos(x: f64) -> (f64, f64) {
    if !sin_cos_in_range(x) {
        return x.sin_cos();
    }
    sin_cos_reduced(x)
}

/// Whether [`sin_cos`] computes `x` itself: finite and `|x| <= 823550` (about 2^19 pi/2).
#[inline(always)]
pub(crate) fn sin_cos_in_range(x: f64) -> bool {
    x.abs() <= 823_550.0
}

/// What [`sin_cos_reduced`] needs of a number type: `f64`, or several `f64` processed at once
/// (`crate::batch::lanes::F4`), with the same IEEE operations lane by lane.
pub(crate) trait Real:
    Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self>
{
    /// `x` (in every lane).
    fn splat(x: f64) -> Self;
    /// From `kb = k + 1.5 * 2^52` (k an integer, |k| < 2^51, held in kb's low mantissa bits):
    /// `(odd, sign)` with `odd = 1` for odd k (else 0) and `sign = -1` when `k mod 4` is 2 or 3
    /// (else 1), by bit operations on kb (no integer conversion, which has no vector form in AVX2).
    fn quadrant(kb: Self) -> (Self, Self);
}

impl Real for f64 {
    #[inline(always)]
    fn splat(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn quadrant(kb: f64) -> (f64, f64) {
        let bits = kb.to_bits();
        let odd = f64::from_bits(1.0f64.to_bits() & (bits & 1).wrapping_neg());
        let sign = f64::from_bits(1.0f64.to_bits() | ((bits & 2) << 62));
        (odd, sign)
    }
}

/// The body of [`sin_cos`] for an `x` within [`sin_cos_in_range`] (in every lane).
#[inline(always)]
#[allow(clippy::excessive_precision)] // the coefficients as published
pub(crate) fn sin_cos_reduced<T: Real>(x: T) -> (T, T) {
    // pi/2 = P1 + P1T to about 2^-107 relative.
    const P1: f64 = f64::from_bits(0x3FF9_21FB_5440_0000);
    const P1T: f64 = f64::from_bits(0x3DD0_B461_1A62_6331);
    const S: [f64; 6] = [
        -1.666_666_666_666_663_243_48e-1,
        8.333_333_333_322_489_461_24e-3,
        -1.984_126_982_985_794_931_34e-4,
        2.755_731_370_707_006_767_89e-6,
        -2.505_076_025_340_686_341_95e-8,
        1.589_690_995_211_550_102_21e-10,
    ];
    const C: [f64; 6] = [
        4.166_666_666_666_660_190_37e-2,
        -1.388_888_888_887_410_957_49e-3,
        2.480_158_728_947_672_941_78e-5,
        -2.755_731_435_139_066_330_35e-7,
        2.087_572_321_298_174_827_90e-9,
        -1.135_964_755_778_819_482_65e-11,
    ];
    let c = T::splat;
    // Round x 2/pi to the nearest integer k by adding and removing 1.5 * 2^52 (no libm call); the
    // sum also holds k's low bits, the quadrant.
    const SHIFT: f64 = 6_755_399_441_055_744.0;
    let kb = x * c(std::f64::consts::FRAC_2_PI) + c(SHIFT);
    let k = kb - c(SHIFT);
    let y = (x - k * c(P1)) - k * c(P1T);
    let z = y * y;
    let z2 = z * z;
    let z4 = z2 * z2;
    // Estrin: S0 + z S1 + ... + z^5 S5 as (S0 + z S1) + z^2 (S2 + z S3) + z^4 (S4 + z S5).
    let sp = (c(S[0]) + z * c(S[1])) + z2 * (c(S[2]) + z * c(S[3])) + z4 * (c(S[4]) + z * c(S[5]));
    let sin = y + z * y * sp;
    let cp = (c(C[0]) + z * c(C[1])) + z2 * (c(C[2]) + z * c(C[3])) + z4 * (c(C[4]) + z * c(C[5]));
    let hz = c(0.5) * z;
    let w = c(1.0) - hz;
    let cos = w + (((c(1.0) - w) - hz) + z2 * cp);
    // The quadrant by arithmetic, not branches (in a batch the angles, and so a branch, are random):
    // odd quadrants swap sin and cos, quadrants 2 and 3 flip both signs.
    let (odd, sign) = T::quadrant(kb);
    let even = c(1.0) - odd;
    (
        sign * (even * sin + odd * cos),
        sign * (even * cos - odd * sin),
    )
}

/// Solves `L L^T x = b` in place for the Cholesky factor `L` of a symmetric positive definite
/// matrix (lower triangle of `l`, n x n row-major; the upper one is not read): forward then
/// backward substitution (Golub and Van Loan 2013, sec. 3.1 and 4.2).
pub(crate) fn cholesky_solve_in_place(l: &[f64], n: usize, b: &mut [f64]) {
    // L y = b.
    for i in 0..n {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i * n + k] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
    // L^T x = y.
    for i in (0..n).rev() {
        let mut s = b[i];
        for k in i + 1..n {
            s -= l[k * n + i] * b[k];
        }
        b[i] = s / l[i * n + i];
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sin_cos_matches_libm() {
        // Within 2 ulp of 1 (absolute 4.5e-16) of libm's sin and cos, over the reduced range, the
        // quadrant boundaries, multiples of pi/2 and large arguments up to the fallback and past it.
        let mut worst: f64 = 0.0;
        let mut check = |x: f64| {
            let (s, c) = sin_cos(x);
            let (s0, c0) = x.sin_cos();
            worst = worst.max((s - s0).abs()).max((c - c0).abs());
        };
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        for _ in 0..200_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            check((u - 0.5) * 20.0);
            check((u - 0.5) * 2e6);
        }
        for k in -1000..=1000 {
            let m = k as f64 * std::f64::consts::FRAC_PI_2;
            for d in [-1e-9, -1e-15, 0.0, 1e-15, 1e-9] {
                check(m + d);
                check(m * 0.5 + d);
            }
        }
        for x in [0.0, -0.0, 1e-300, 5e-324, 823_549.9, 823_550.1, 1e10, -1e15] {
            check(x);
        }
        assert!(worst <= 4.5e-16, "worst difference {worst}");
        assert!(sin_cos(f64::NAN).0.is_nan() && sin_cos(f64::INFINITY).1.is_nan());
    }
}
