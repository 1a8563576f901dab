//! The Christoffel-consistent Coriolis matrix of a kinematic tree, on every joint.
//!
//! Source: Echeandia and Wensing, "Numerical methods to compute the Coriolis matrix and Christoffel
//! symbols for rigid-body systems", J. Comput. Nonlinear Dynam. 16(9), 2021 (arXiv:2010.01033), the
//! composite form of `C = sum_k J_k^T (I_k Jdot_k + B_k J_k)` in ground (frame 0) coordinates, with
//! `B_k = B(I_k, v_k)` the body's Coriolis factor (`SpatialMatrix::coriolis_factor`).
//!
//! Column j of `J_k` is `S_j` (in frame 0) for j on the support `κ(k)` and zero elsewhere, and that
//! of `Jdot_k` is `Sdot_j = v_j × S_j`. A body k couples the pairs (i, j) with both on `κ(k)`: one
//! is an ancestor of the other (or they are equal), and k lies in the subtree `ν(j)` of the deeper
//! one. With the subtree composites `I^c_j = sum_{k ∈ ν(j)} I_k`, `B^c_j = sum_{k ∈ ν(j)} B_k`
//! (plain sums: everything is in frame 0):
//!
//! ```text
//! for j = N_B..1:   f1 = I^c_j Sdot_j + B^c_j S_j;   f2 = I^c_j S_j;   f3 = B^c_j^T S_j
//!                   C_jj = S_j^T f1
//!                   for i = λ(j), λ(λ(j)), ... (the ancestors of j):
//!                       C_ij = S_i^T f1;   C_ji = Sdot_i^T f2 + S_i^T f3
//!                   if λ(j) != 0:  I^c_λ(j) += I^c_j;   B^c_λ(j) += B^c_j
//! ```
//!
//! and `C_ij = 0` for i, j on different branches. For a chain this is `crate::dynamics::coriolis`.

use crate::data::Data;
use crate::model::{JointType, Model};
use crate::spatial::{Motion, SpatialMatrix, Vec3};

use super::place_tree_joints;

/// `C(q, qd)` of every joint (`nb x nb`, row-major) at the full state `(q, qd)` (`nb` values each)
/// into `out` (`nb * nb` values).
pub(crate) fn coriolis_full(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    out: &mut [f64],
) {
    let nb = model.nb();
    place_tree_joints(model, data, q);
    // Forward pass in frame 0: S_j, v_j = v_λ(j) + S_j qd_j, Sdot_j = v_j × S_j, I_j and B_j.
    for (i, j) in model.joints().iter().enumerate() {
        let t = &data.joint_frames[i];
        let z = t.r.column(2).into_owned();
        let s = match j.joint_type {
            JointType::Revolute => Motion::new(t.p.cross(&z), z),
            JointType::Prismatic => Motion::new(z, Vec3::zeros()),
        };
        let v = j.parent.map_or(Motion::zero(), |p| data.v[p]) + s * qd[i];
        let inertia = t.act_inertia(&model.body_inertias()[i]);
        data.v[i] = v;
        data.s[i] = s;
        data.s_dot[i] = v.cross_motion(&s);
        data.inertia[i] = inertia;
        data.spatial[i] = SpatialMatrix::coriolis_factor(&inertia, &v);
    }
    // Off the supports C is zero.
    out[..nb * nb].iter_mut().for_each(|x| *x = 0.0);
    // Backward pass over the subtree composites I^c_j, B^c_j (complete once j's children are done).
    for j in (0..nb).rev() {
        let (ic, bc, s_j) = (data.inertia[j], data.spatial[j], data.s[j]);
        let f1 = ic.mul_motion(&data.s_dot[j]) + bc.mul_motion(&s_j);
        let f2 = ic.mul_motion(&s_j);
        let f3 = bc.tr_mul_motion(&s_j);
        out[j * nb + j] = s_j.dot(&f1);
        // The ancestors i of j: C_ij = S_i^T f1;  C_ji = Sdot_i^T f2 + S_i^T f3.
        let mut i = j;
        while let Some(p) = model.parent(i) {
            i = p;
            out[i * nb + j] = data.s[i].dot(&f1);
            out[j * nb + i] = data.s_dot[i].dot(&f2) + data.s[i].dot(&f3);
        }
        // The subtree of j joins its parent's.
        if let Some(p) = model.parent(j) {
            data.inertia[p] += ic;
            data.spatial[p] += bc;
        }
    }
}
