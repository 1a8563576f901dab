//! Numerical helpers of the property tests: scales, differences, finite differences, conditioning.

use armlab_core::Model;
use nalgebra::{DMatrix, SymmetricEigen};

/// `1 + max |x_i|`: the scale a tolerance is relative to.
pub fn scale(x: &[f64]) -> f64 {
    1.0 + x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// `max |a_i - b_i|`.
pub fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    assert_eq!(a.len(), b.len());
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

/// `x + s y`.
pub fn axpy(x: &[f64], s: f64, y: &[f64]) -> Vec<f64> {
    x.iter().zip(y).map(|(a, b)| a + s * b).collect()
}

/// `x . y`.
pub fn dot(x: &[f64], y: &[f64]) -> f64 {
    x.iter().zip(y).map(|(a, b)| a * b).sum()
}

/// `A x` for an `n x n` row-major `A`.
pub fn mat_vec(a: &[f64], x: &[f64]) -> Vec<f64> {
    let n = x.len();
    (0..n).map(|i| dot(&a[i * n..(i + 1) * n], x)).collect()
}

/// Sixth-order central difference `f'(0)` of a vector function of one variable, step `h`:
/// `(45 (f(h) - f(-h)) - 9 (f(2h) - f(-2h)) + (f(3h) - f(-3h))) / (60 h)`.
pub fn derivative(h: f64, f: impl Fn(f64) -> Vec<f64>) -> Vec<f64> {
    let (p1, m1, p2, m2, p3, m3) = (
        f(h),
        f(-h),
        f(2.0 * h),
        f(-2.0 * h),
        f(3.0 * h),
        f(-3.0 * h),
    );
    (0..p1.len())
        .map(|k| (45.0 * (p1[k] - m1[k]) - 9.0 * (p2[k] - m2[k]) + (p3[k] - m3[k])) / (60.0 * h))
        .collect()
}

/// The condition number of a symmetric positive definite `n x n` row-major matrix.
pub fn condition(m: &[f64], n: usize) -> f64 {
    let e = SymmetricEigen::new(DMatrix::from_row_slice(n, n, m)).eigenvalues;
    let (lo, hi) = e
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), v| (l.min(*v), h.max(*v)));
    hi / lo
}

/// `A` (n x n, row-major) as nalgebra's matrix.
pub fn matrix(a: &[f64], n: usize) -> nalgebra::DMatrix<f64> {
    nalgebra::DMatrix::from_row_slice(n, n, a)
}

/// `G` (nb x n) of a model, row-major.
pub fn coupling_matrix(m: &Model) -> Vec<f64> {
    let n = m.n();
    let mut g = vec![0.0; m.nb() * n];
    for (j, c) in m.couplings().iter().enumerate() {
        g[j * n + c.index] = c.multiplier;
    }
    g
}

/// `G^T A G` for an nb x nb row-major `A`, written as the matrix product.
pub fn congruence(m: &Model, a: &[f64]) -> Vec<f64> {
    let (n, nb) = (m.n(), m.nb());
    let g = nalgebra::DMatrix::from_row_slice(nb, n, &coupling_matrix(m));
    let r = g.transpose() * nalgebra::DMatrix::from_row_slice(nb, nb, a) * g;
    r.transpose().as_slice().to_vec()
}
