//! The joint-space mass matrix `M(q)` by the composite-rigid-body algorithm (CRBA).
//!
//! Source: Featherstone, *Rigid Body Dynamics Algorithms* (2008), Table 6.2, in its symbols (`H` is
//! the book's name for `M`), with spatial vectors linear first:
//!
//! ```text
//! I^c_i = I_i                                         for every body
//! for i = n..1:   I^c_λ += λX*_i I^c_i iX_λ          (if i has a parent)
//!                 F = I^c_i S_i;   H_ii = S_i^T F
//!                 j = i
//!                 while j has a parent:  F = λX*_j F;  j = λ(j);  H_ij = H_ji = S_j^T F
//! ```
//!
//! The composite inertia of a rigid subtree is itself a rigid-body inertia, so `I^c` is kept as
//! (mass, first moment, rotational inertia) and moved between frames by `Se3::act_inertia`.
//! Each joint's rotor adds its reflected inertia (armature, `gear_ratio^2 rotor_inertia`) to `H_ii`.

use crate::data::Data;
use crate::error::Result;
use crate::model::Model;

use super::{
    check_inputs, check_out, check_result, inertia_times_subspace, place_parent_frames, project,
};

/// The mass matrix `M(q)` (n x n, row-major, symmetric positive definite; kg, kg m or kg m^2),
/// rotor armature included on the diagonal, into `out` (`n * n` values).
pub fn mass_matrix(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) -> Result<()> {
    check_inputs(model, data, &[("q", q)])?;
    check_out("out", out, model.n() * model.n())?;
    crba_unchecked(model, data, q, out);
    check_result("M", out)
}

/// [`mass_matrix`] without checks.
pub(crate) fn crba_unchecked(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) {
    let n = model.n();
    let joints = &model.joints()[..n];
    let armatures = &model.armatures()[..n];
    place_parent_frames(model, data, q);
    let frames = &data.parent_frames[..n];
    let composite = &mut data.inertia[..n];
    // I^c_i = I_i.
    composite.copy_from_slice(&model.body_inertias()[..n]);
    let out = &mut out[..n * n];
    for i in (0..n).rev() {
        // Add this subtree's composite inertia to its parent's.
        if i > 0 {
            let ic = frames[i].act_inertia(&composite[i]);
            composite[i - 1] += ic;
        }
        // F = I^c_i S_i; H_ii = S_i^T F.
        let mut f = inertia_times_subspace(&composite[i], joints[i].joint_type);
        out[i * n + i] = project(joints[i].joint_type, &f) + armatures[i];
        // Carry F down to each ancestor j: H_ij = H_ji = S_j^T F.
        for k in (0..i).rev() {
            f = frames[k + 1].act_force(&f);
            let h = project(joints[k].joint_type, &f);
            out[i * n + k] = h;
            out[k * n + i] = h;
        }
    }
}
