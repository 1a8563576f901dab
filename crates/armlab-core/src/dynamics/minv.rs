//! The inverse mass matrix `M(q)^-1`, and forward dynamics by factorising `M`, through the Cholesky
//! factorisation `M = L L^T`.
//!
//! Source: Golub and Van Loan, *Matrix Computations* (4th ed., 2013), sec. 4.2 (the Cholesky
//! factorisation, column by column): `L_jj = sqrt(M_jj - sum_{k<j} L_jk^2)`, `L_ij = (M_ij - sum_{k<j} L_ik L_jk) / L_jj` for `i > j`.
//! `M` comes from the CRBA (Featherstone 2008, Table 6.2) and `C qd + g` from the RNEA (Table 5.1);
//! the CRBA route to `qdd` (Featherstone 2008, ch. 6) is an independent check on the ABA, and the
//! forward dynamics of a model with mimic joints (`tree/mimic.rs`). Both work for any model: `M`
//! and the bias come from the dispatching `crba_unchecked` and `rnea_unchecked`.

use crate::data::Data;
use crate::error::{Error, Result};
use crate::model::Model;

use crate::math::cholesky_solve_in_place;
use crate::spatial::Force;

use super::crba::crba_unchecked;
use super::rnea::{add_drive, rnea_unchecked};
use super::{check_inputs, check_out, check_result, check_wrench};

/// `M(q)^-1` (n x n, row-major) into `out` (`n * n` values).
pub fn inverse_mass_matrix(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    out: &mut [f64],
) -> Result<()> {
    check_inputs(model, data, &[("q", q)])?;
    check_out("out", out, model.n() * model.n())?;
    minv_unchecked(model, data, q, out)?;
    check_result("M^-1", out)
}

/// Forward dynamics by the CRBA: `qdd = M^-1 (tau - (C qd + g + tau_f) + J^T f_tool)`, solved with the
/// Cholesky factor of `M` (never `M^-1` itself). Same arguments as [`super::aba()`].
pub fn forward_dynamics_crba(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    f_tool: Option<&[f64]>,
    qdd: &mut [f64],
) -> Result<()> {
    check_inputs(model, data, &[("q", q), ("qd", qd), ("tau", tau)])?;
    let w = check_wrench(f_tool)?;
    check_out("qdd", qdd, model.n())?;
    forward_dynamics_unchecked(model, data, q, qd, tau, w.as_ref(), qdd)?;
    check_result("qdd", qdd)
}

/// [`forward_dynamics_crba`] without input checks; fails only if `M` is not positive definite to
/// double precision. For a model with mimic joints this is its forward dynamics (the reduced
/// system, `tree/mimic.rs`): `M` and the bias are those of the independent coordinates.
pub(crate) fn forward_dynamics_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    f_tool: Option<&Force>,
    qdd: &mut [f64],
) -> Result<()> {
    // b = RNEA(q, qd, 0, f_tool) = C qd + g + tau_f(qd) - J^T f_tool; the right-hand side is tau - b.
    rnea_unchecked(model, data, q, Some(qd), None, f_tool, qdd);
    add_drive(model, Some(qd), None, qdd);
    for (x, t) in qdd.iter_mut().zip(tau) {
        *x = t - *x;
    }
    // M qdd = tau - b, by the Cholesky factor of M.
    factorise(model, data, q)?;
    cholesky_solve_in_place(&data.factor, model.n(), qdd);
    Ok(())
}

/// [`inverse_mass_matrix`] without input checks.
pub(crate) fn minv_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    out: &mut [f64],
) -> Result<()> {
    let n = model.n();
    factorise(model, data, q)?;
    // Column k of M^-1 solves L L^T x = e_k.
    let mut col = std::mem::take(&mut data.tmp);
    for k in 0..n {
        col.iter_mut().for_each(|x| *x = 0.0);
        col[k] = 1.0;
        cholesky_solve_in_place(&data.factor, n, &mut col);
        for (i, x) in col[..n].iter().enumerate() {
            out[i * n + k] = *x;
        }
    }
    data.tmp = col;
    // Symmetrise the rounding.
    for i in 0..n {
        for k in 0..i {
            let m = 0.5 * (out[i * n + k] + out[k * n + i]);
            out[i * n + k] = m;
            out[k * n + i] = m;
        }
    }
    Ok(())
}

/// `M(q)` by the CRBA into `data.mass`, and its Cholesky factor `L` (lower, row-major) into
/// `data.factor`.
pub(crate) fn factorise(model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
    let n = model.n();
    let mut m = std::mem::take(&mut data.mass);
    crba_unchecked(model, data, q, &mut m);
    data.mass = m;
    let (m, l) = (&data.mass, &mut data.factor);
    for j in 0..n {
        // Diagonal: L_jj^2 = M_jj - sum_{k<j} L_jk^2.
        let mut d = m[j * n + j];
        for k in 0..j {
            d -= l[j * n + k] * l[j * n + k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return Err(Error::Numerical {
                reason: format!(
                    "the mass matrix is not positive definite to double precision (pivot {j} is \
                     {d}): the bodies from joint {j} on are too light"
                ),
            });
        }
        let ljj = d.sqrt();
        l[j * n + j] = ljj;
        // Below the diagonal: L_ij = (M_ij - sum_{k<j} L_ik L_jk) / L_jj.
        for i in j + 1..n {
            let mut s = m[i * n + j];
            for k in 0..j {
                s -= l[i * n + k] * l[j * n + k];
            }
            l[i * n + j] = s / ljj;
        }
        for i in 0..j {
            l[i * n + j] = 0.0;
        }
    }
    Ok(())
}
