//! Run-time selection of a copy of the hot paths compiled for the CPU's wider vector units.
//!
//! [`multiversion!`] defines a function twice from one body: as written (for the baseline x86-64
//! or any other target) and, on x86-64, once more with AVX2 and FMA enabled, and calls that copy
//! when the CPU has both (checked at run time, cached by the standard library). Both copies perform
//! the same IEEE operations in the same order, so their results are identical bit for bit: Rust
//! never fuses a multiply and an add on its own and the vectoriser does not reassociate, and where
//! the kernels fuse one on purpose ([`f64::mul_add`], one rounding) the baseline copy calls the C
//! library's `fma`, which rounds the same way. The AVX2 copy needs fewer instructions (fused
//! multiply-adds, three-operand forms, wider registers).

use std::sync::atomic::{AtomicBool, Ordering};

static BASELINE_ONLY: AtomicBool = AtomicBool::new(false);

/// Makes every [`multiversion!`] function use its baseline copy (`true`) or pick the AVX2 one when
/// the CPU has it (`false`, the default); for comparing the two copies.
pub fn set_baseline_only(on: bool) {
    BASELINE_ONLY.store(on, Ordering::Relaxed);
}

/// Whether the AVX2 copies are used: the CPU has AVX2 and FMA (x86-64 only; cached after the
/// first call) and [`set_baseline_only`] is off.
#[inline(always)]
pub fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        !BASELINE_ONLY.load(Ordering::Relaxed)
            && std::arch::is_x86_feature_detected!("avx2")
            && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        let _ = &BASELINE_ONLY;
        false
    }
}

/// `multiversion! { fn name(args) -> T { body } }`: see the module documentation. The body is
/// inlined into both copies; it may not take generic parameters.
macro_rules! multiversion {
    ($(#[$m:meta])* $vis:vis fn $name:ident($($arg:ident : $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block) => {
        $(#[$m])*
        #[allow(clippy::too_many_arguments)]
        $vis fn $name($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            #[allow(clippy::too_many_arguments)]
            fn generic($($arg: $ty),*) $(-> $ret)? $body
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2,fma")]
                #[allow(clippy::too_many_arguments)]
                unsafe fn avx2($($arg: $ty),*) $(-> $ret)? {
                    generic($($arg),*)
                }
                if $crate::cpu::has_avx2() {
                    // SAFETY: the CPU supports AVX2 (checked just above).
                    return unsafe { avx2($($arg),*) };
                }
            }
            generic($($arg),*)
        }
    };
}
pub(crate) use multiversion;

/// `with_const_n!(n, k => body)`: `body` with `k = n`, in a separate copy for each of the common
/// chain lengths (2, 3, 4, 6 and 7 joints) where `k` is a constant, so that inside an
/// `#[inline(always)]` body its loops unroll and its slice bounds are known at compile time; other
/// lengths share one copy with `k` a variable.
macro_rules! with_const_n {
    ($n:expr, $k:ident => $body:expr) => {
        $crate::cpu::with_const_n!(@arms $n, $k, $body, 2, 3, 4, 6, 7)
    };
    (@arms $n:expr, $k:ident, $body:expr, $($c:literal),*) => {
        match $n {
            $($c => {
                let $k = $c;
                $body
            })*
            other => {
                let $k = other;
                $body
            }
        }
    };
}
pub(crate) use with_const_n;
