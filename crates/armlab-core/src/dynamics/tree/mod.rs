//! Rigid-body dynamics of kinematic trees: the algorithms of Featherstone, *Rigid Body Dynamics
//! Algorithms* (2008), in their tree form, with the parent `λ(i)` of every body
//! (`Joint::parent`, `None` for the base) and the joints in topological order (a parent before its
//! children), as the book numbers them (sec. 4.1.2).
//!
//! - [`mod@rnea`]: inverse dynamics, Table 5.1;
//! - [`mod@crba`]: the mass matrix, Table 6.2, with the branch-induced sparsity of sec. 6.2
//!   (`H_ij` is non-zero only for j on the support `κ(i)` of i or i on that of j);
//! - [`mod@aba`]: forward dynamics, Table 7.1, with 6x6 articulated inertias (in 3x3 blocks);
//! - [`mod@coriolis`]: the Coriolis matrix by the composite algorithm of Echeandia and Wensing
//!   (2021), its composites summed over subtrees;
//! - [`mod@energy`]: kinetic and potential energy (sec. 2.13).
//!
//! These kernels work on all `nb` moving joints (the full state `q_full`, one value a joint); the
//! reduced system of a model with mimic joints is formed from them in [`mimic`], whose functions
//! are the entry points the dispatch in [`super`] calls for every model that is not a plain chain
//! (`!Model::is_chain()`). A chain keeps its own kernels (constant-`n` copies, low-rank ABA, the
//! four-state batch lanes; a tree's batch RNEA has its own four-state copy, `crate::batch::tree`);
//! the tree kernels differ from them only where a tree must: each body
//! reads its parent's velocity and acceleration from `Data` (`data.v`, `data.a`) instead of a
//! register, forces and composites are added to the parent's slot instead of carried, the mass and
//! Coriolis matrices are zero off the supports, and the tool wrench acts on the body of
//! `Model::tool_joint` (not necessarily the last). Nothing is allocated per call.

pub(crate) mod aba;
pub(crate) mod coriolis;
pub(crate) mod crba;
pub(crate) mod energy;
pub(crate) mod mimic;
pub(crate) mod rnea;

pub(crate) use mimic::{aba, coriolis, crba, kinetic, potential, rnea};

use crate::data::Data;
use crate::model::Model;
use crate::spatial::{Force, Se3};

use super::place_frames;

/// Fills `data.parent_frames` (`X_i`, joint frame i in joint frame λ(i)) and `data.joint_frames`
/// (`T_0_Ji = T_0_Jλ(i) X_i`, Featherstone 2008, sec. 4.1-4.2) at the full state `q` (`nb` values).
#[inline]
pub(crate) fn place_tree_joints(model: &Model, data: &mut Data, q: &[f64]) {
    place_frames(model, &mut data.parent_frames, q);
    for (i, j) in model.joints().iter().enumerate() {
        let x = data.parent_frames[i];
        data.joint_frames[i] = match j.parent {
            Some(p) => data.joint_frames[p].mul(&x),
            None => x,
        };
    }
}

/// A wrench given at the tool point P in base axes (the moment about P), as a spatial force on the
/// tool's body (`Model::tool_joint`) in its joint frame, about its origin, from `X_i` in `frames`:
/// the pose of that frame is the product of the `X_k` along its support.
#[inline]
pub(crate) fn tool_wrench_on_body(model: &Model, frames: &[Se3], w: &Force) -> Force {
    let t = model
        .support(model.tool_joint())
        .iter()
        .fold(Se3::identity(), |t, &k| t.mul(&frames[k]));
    let p_tool = t.transform_point(&model.tool_in_joint_frame().p);
    // Moment about the frame-0 origin, then the frame-0 force into the body's joint frame.
    let at_origin = Force::new(w.f, w.n + p_tool.cross(&w.f));
    t.inv_act_force(&at_origin)
}
