//! The Christoffel-consistent Coriolis matrix `C(q, qd)`: `C_ij = sum_k Gamma_ijk qd_k` with the
//! Christoffel symbols of the first kind of `M`, so that `C qd` is the Coriolis and centrifugal
//! torque and `Mdot - 2C` is skew-symmetric.
//!
//! Source: Echeandia and Wensing, "Numerical methods to compute the Coriolis matrix and Christoffel
//! symbols for rigid-body systems", J. Comput. Nonlinear Dynam. 16(9), 2021 (arXiv:2010.01033). In
//! ground (frame 0) coordinates each body k has the velocity `v_k = J_k qd`, the inertia `I_k` and
//! the Coriolis factor `B_k = B(I_k, v_k) = 1/2 (v_k×* I_k - I_k v_k× + (I_k v_k)×̄)`
//! (`SpatialMatrix::coriolis_factor`), and
//!
//! ```text
//! C = sum_k J_k^T (I_k Jdot_k + B_k J_k)
//! ```
//!
//! Column j of `J_k` is `S_j` (in frame 0) for every joint j up to k, and that of `Jdot_k` is
//! `Sdot_j = v_j × S_j`. For a chain, the pairs (a, b) that body k couples are those with
//! `max(a, b) <= k`, so with the composites `I^c_j = sum_{k >= j} I_k`, `B^c_j = sum_{k >= j} B_k`:
//!
//! ```text
//! for j = n..1:   f1 = I^c_j Sdot_j + B^c_j S_j;   f2 = I^c_j S_j;   f3 = B^c_j^T S_j
//!                 C_jj = S_j^T f1
//!                 for i < j:   C_ij = S_i^T f1;   C_ji = Sdot_i^T f2 + S_i^T f3
//! ```
//!
//! which is the paper's O(n d) recursion for a chain (any other model: `tree/coriolis.rs`).
//! `C qd = sum_k J_k^T (I_k Jdot_k qd + v_k ×* I_k v_k)` because `B v = v ×* I v`, and
//! `C + C^T = Mdot` because `B + B^T = v×* I - I v× = Idot`.

use crate::data::Data;
use crate::error::Result;
use crate::model::{JointType, Model};
use crate::spatial::{Motion, SpatialMatrix, Vec3};

use super::{check_inputs, check_out, check_result, place_joints};

/// The Coriolis matrix `C(q, qd)` (n x n, row-major; N m s or N s per unit rate) into `out`
/// (`n * n` values).
pub fn coriolis_matrix(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    out: &mut [f64],
) -> Result<()> {
    check_inputs(model, data, &[("q", q), ("qd", qd)])?;
    check_out("out", out, model.n() * model.n())?;
    coriolis_unchecked(model, data, q, qd, out);
    check_result("C", out)
}

/// [`coriolis_matrix`] without checks: the chain's recursion below for a chain, the tree's
/// (`super::tree::coriolis`) for any other model.
#[inline(always)]
pub(crate) fn coriolis_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    out: &mut [f64],
) {
    if model.is_chain() {
        coriolis_chain_unchecked(model, data, q, qd, out)
    } else {
        super::tree::coriolis(model, data, q, qd, out)
    }
}

/// [`coriolis_unchecked`] of a chain (`model.is_chain()`).
fn coriolis_chain_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    out: &mut [f64],
) {
    let n = model.n();
    place_joints(model, data, q);
    // Forward pass in frame 0: S_j, v_j, Sdot_j = v_j × S_j, I_j and B_j.
    let mut v = Motion::zero();
    for (i, j) in model.joints().iter().enumerate() {
        let t = &data.joint_frames[i];
        let z = t.r.column(2).into_owned();
        let s = match j.joint_type {
            JointType::Revolute => Motion::new(t.p.cross(&z), z),
            JointType::Prismatic => Motion::new(z, Vec3::zeros()),
        };
        v += s * qd[i];
        let inertia = t.act_inertia(&model.body_inertias()[i]);
        data.s[i] = s;
        data.s_dot[i] = v.cross_motion(&s);
        data.inertia[i] = inertia;
        data.spatial[i] = SpatialMatrix::coriolis_factor(&inertia, &v);
    }
    // Backward pass over the composites I^c_j, B^c_j.
    for j in (0..n).rev() {
        if j + 1 < n {
            let (ic, bc) = (data.inertia[j + 1], data.spatial[j + 1]);
            data.inertia[j] += ic;
            data.spatial[j] += bc;
        }
        let (ic, bc) = (&data.inertia[j], &data.spatial[j]);
        let s_j = data.s[j];
        let f1 = ic.mul_motion(&data.s_dot[j]) + bc.mul_motion(&s_j);
        let f2 = ic.mul_motion(&s_j);
        let f3 = bc.tr_mul_motion(&s_j);
        out[j * n + j] = s_j.dot(&f1);
        for i in 0..j {
            out[i * n + j] = data.s[i].dot(&f1);
            out[j * n + i] = data.s_dot[i].dot(&f2) + data.s[i].dot(&f3);
        }
    }
}
