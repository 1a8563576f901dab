//! The one error type of armlab-core.

use thiserror::Error;

/// Everything that can go wrong in the core. Each variant carries what a user needs to fix the input.
///
/// Not `#[non_exhaustive]`: the bindings map it to Python exceptions in one `match` without a
/// catch-all arm, so a new variant does not compile until it is given its Python class.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum Error {
    /// An input has the wrong length or shape.
    #[error("{what}: expected {expected}, got {got}")]
    DimensionMismatch {
        /// Which input (for example `"q"`).
        what: String,
        /// What was expected, in words (for example `"4 values"`).
        expected: String,
        /// What was given.
        got: String,
    },
    /// An input holds NaN or infinity.
    #[error("{what}[{index}] is {value}: expected a finite number")]
    NonFinite {
        /// Which input.
        what: String,
        /// Flat index of the first non-finite entry.
        index: usize,
        /// The offending value.
        value: f64,
    },
    /// The model is not valid (non-physical inertia, bad limits, ...).
    #[error("invalid model: {reason}")]
    InvalidModel {
        /// What is wrong.
        reason: String,
    },
    /// An argument is outside its domain (an unknown frame name, a bad tolerance, ...).
    #[error("invalid argument {what}: {reason}")]
    InvalidArgument {
        /// Which argument.
        what: String,
        /// What is wrong with it.
        reason: String,
    },
    /// A numerical computation failed.
    #[error("numerical failure: {reason}")]
    Numerical {
        /// What failed.
        reason: String,
    },
}

/// Result alias of the core.
pub type Result<T> = std::result::Result<T, Error>;

/// Checks that `values` has `expected` entries.
#[inline]
pub fn check_len(what: &str, values: &[f64], expected: usize) -> Result<()> {
    if values.len() != expected {
        return Err(len_error(what, values.len(), expected));
    }
    Ok(())
}

/// The error of [`check_len`] (also for output buffers).
#[cold]
#[inline(never)]
pub(crate) fn len_error(what: &str, got: usize, expected: usize) -> Error {
    Error::DimensionMismatch {
        what: what.to_string(),
        expected: format!("{expected} values"),
        got: format!("{got} values"),
    }
}

/// Checks that every entry of `values` is finite.
#[inline]
pub fn check_finite(what: &str, values: &[f64]) -> Result<()> {
    if all_finite(values) {
        return Ok(());
    }
    Err(finite_error(what, values))
}

/// Whether every entry is finite, in one branch-free pass (`x - x` is 0 for a finite x, NaN for an
/// infinite or NaN one). Long slices are summed into eight independent accumulators (vector
/// instructions, no chain of dependent additions); short ones in one.
#[inline]
#[allow(clippy::eq_op)]
pub fn all_finite(values: &[f64]) -> bool {
    if values.len() < 16 {
        return values.iter().fold(0.0, |a, v| a + (v - v)) == 0.0;
    }
    let mut chunks = values.chunks_exact(8);
    let mut acc = [0.0f64; 8];
    for c in &mut chunks {
        for (a, v) in acc.iter_mut().zip(c) {
            *a += v - v;
        }
    }
    let rest = chunks.remainder().iter().fold(0.0, |a, v| a + (v - v));
    acc.iter().fold(rest, |s, a| s + a) == 0.0
}

#[cold]
#[inline(never)]
fn finite_error(what: &str, values: &[f64]) -> Error {
    let index = values.iter().position(|v| !v.is_finite()).unwrap_or(0);
    Error::NonFinite {
        what: what.to_string(),
        index,
        value: values[index],
    }
}

/// `dst.copy_from_slice(src)` for the short vectors of the simulation loop: up to 16 values it is
/// inlined as fixed-size moves (the general copy is a call into the C library, whose cost dominates
/// for a few values). Panics if the lengths differ, as `copy_from_slice` does.
#[inline(always)]
pub(crate) fn copy_small(dst: &mut [f64], src: &[f64]) {
    macro_rules! fixed {
        ($($k:literal)*) => {
            match dst.len() {
                $($k => {
                    let d: &mut [f64; $k] = dst.try_into().expect("same length");
                    let s: &[f64; $k] = src.try_into().expect("same length");
                    *d = *s;
                })*
                _ => dst.copy_from_slice(src),
            }
        };
    }
    fixed!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16);
}

/// `dst.fill(0.0)` for short vectors, inlined up to 16 values (see [`copy_small`]).
#[inline(always)]
pub(crate) fn zero_small(dst: &mut [f64]) {
    macro_rules! fixed {
        ($($k:literal)*) => {
            match dst.len() {
                $($k => {
                    let d: &mut [f64; $k] = dst.try_into().expect("same length");
                    *d = [0.0; $k];
                })*
                _ => dst.fill(0.0),
            }
        };
    }
    fixed!(1 2 3 4 5 6 7 8 9 10 11 12 13 14 15 16);
}
