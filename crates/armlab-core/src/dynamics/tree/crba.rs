//! The mass matrix of a kinematic tree, on every joint, by the composite-rigid-body algorithm.
//!
//! Source: Featherstone, *Rigid Body Dynamics Algorithms* (2008), Table 6.2 (`H` is the book's
//! name for `M`), with spatial vectors linear first:
//!
//! ```text
//! I^c_i = I_i                                         for every body
//! for i = N_B..1:   if λ(i) != 0:  I^c_λ(i) += λ(i)X*_i I^c_i iX_λ(i)
//!                   F = I^c_i S_i;   H_ii = S_i^T F
//!                   j = i
//!                   while λ(j) != 0:  F = λ(j)X*_j F;  j = λ(j);  H_ij = H_ji = S_j^T F
//! ```
//!
//! Branch-induced sparsity (sec. 6.2): the inner loop walks only up the support `κ(i)` of i, so
//! `H_ij` is formed only for j an ancestor of i; every other entry is zero (two joints on
//! different branches do not couple through inertia). Each joint's rotor adds its reflected
//! inertia (armature) to `H_ii`.
//!
//! Relative to the book-literal [`crate::dynamics::reference::crba`]: `I^c_i` is a rigid-body
//! inertia (mass, first moment, rotational inertia; 10 numbers) moved by `Se3::act_inertia`, not
//! a 6x6 congruence, and kept per body in `data.inertia`; `F = I^c_i S_i` and `S^T F` are written
//! out for an axis along z. The chain's kernel is `crate::dynamics::crba`.

use crate::data::Data;
use crate::model::Model;

use super::super::{inertia_times_subspace, place_frames, project};

crate::cpu::multiversion! {
/// `H(q)` of every joint (`nb x nb`, row-major, rotor armature on the diagonal) at the full state
/// `q` (`nb` values) into `h` (`nb * nb` values).
pub(crate) fn crba_full(model: &Model, data: &mut Data, q: &[f64], h: &mut [f64]) {
    let nb = model.nb();
    let (joints, armatures) = (model.joints(), model.armatures());
    place_frames(model, &mut data.parent_frames, q);
    // Off the supports H is zero.
    h[..nb * nb].iter_mut().for_each(|x| *x = 0.0);
    // I^c_i = I_i.
    data.inertia[..nb].copy_from_slice(model.body_inertias());
    for i in (0..nb).rev() {
        // The children (after i) have added their composites: I^c_i is complete.
        let (jt, ic) = (joints[i].joint_type, data.inertia[i]);
        // I^c_λ(i) += λ(i)X*_i I^c_i iX_λ(i).
        if let Some(p) = joints[i].parent {
            let moved = data.parent_frames[i].act_inertia(&ic);
            data.inertia[p] += moved;
        }
        // F = I^c_i S_i;  H_ii = S_i^T F.
        let mut f = inertia_times_subspace(&ic, jt);
        h[i * nb + i] = project(jt, &f) + armatures[i];
        // Up the support: F = λ(j)X*_j F;  j = λ(j);  H_ij = H_ji = S_j^T F.
        let mut j = i;
        while let Some(p) = joints[j].parent {
            f = data.parent_frames[j].act_force(&f);
            j = p;
            let h_ij = project(joints[j].joint_type, &f);
            h[i * nb + j] = h_ij;
            h[j * nb + i] = h_ij;
        }
    }
}
}
