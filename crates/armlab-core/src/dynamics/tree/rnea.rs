//! Inverse dynamics of a kinematic tree by the recursive Newton-Euler algorithm, on every joint.
//!
//! Source: Featherstone, *Rigid Body Dynamics Algorithms* (2008), Table 5.1, in its symbols, with
//! spatial vectors linear first (`[v; w]`, `[f; n]`):
//!
//! ```text
//! v_0 = 0,  a_0 = -a_g
//! for i = 1..N_B:   X_i = placement_i Motion_z(q_i + offset_i)     (pose of frame i in frame λ(i))
//!                   v_i = iX_λ(i) v_λ(i) + S_i qd_i
//!                   a_i = iX_λ(i) a_λ(i) + S_i qdd_i + v_i × S_i qd_i
//!                   f_i = I_i a_i + v_i ×* I_i v_i - f_i^ext
//! for i = N_B..1:   tau_i = S_i^T f_i;   if λ(i) != 0:  f_λ(i) += λ(i)X*_i f_i
//! ```
//!
//! The only external force is the optional tool wrench, on the body of `Model::tool_joint`. The
//! rigid-body torque alone: the joints' drives are added by `super::super::rnea::add_drive`.
//!
//! Relative to the book-literal [`crate::dynamics::reference::rnea`]: poses (R, p) instead of 6x6
//! transforms, `S_i` along z written out (`add_subspace`, `cross_subspace`, `project`), one forward
//! pass per case (`qd`, `qdd` present or zero) chosen outside the loop, and `g(q)` (v = 0) carrying
//! only the rotated gravity; `v_i`, `a_i` and `f_i` live in `data.v`, `data.a`, `data.f`, where the
//! children read them. The chain's kernel is `crate::dynamics::rnea` (constant-n copies, batch lanes);
//! the four-state batch copy of this one is `crate::batch::tree` (the same operations in the same
//! order on four states, mimic couplings folded into its loads).

use crate::data::Data;
use crate::model::Model;
use crate::spatial::{cross3, mat_tr_vec, Force, Motion};

use super::super::{
    add_subspace, carry_motion, cross_subspace, gravity_acceleration, place_frames, project,
};
use super::tool_wrench_on_body;

crate::cpu::multiversion! {
/// The rigid-body torque of every joint (`nb` values of the full state `q`, and `qd`, `qdd` unless
/// `None`, zeros) into `tau` (`nb` values), with an optional tool wrench.
pub(crate) fn rnea_full(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    f_tool: Option<&Force>,
    tau: &mut [f64],
) {
    place_frames(model, &mut data.parent_frames, q);
    // One forward pass per case, so that no branch on the inputs is left in the loop.
    match (qd, qdd) {
        (Some(qd), Some(qdd)) => forward_pass::<true, true>(model, data, qd, qdd),
        (Some(qd), None) => forward_pass::<true, false>(model, data, qd, qd),
        (None, Some(qdd)) => forward_pass::<false, true>(model, data, qdd, qdd),
        (None, None) => gravity_forward_pass(model, data),
    }
    // f_i^ext: the tool wrench on the tool's body.
    if let Some(w) = f_tool {
        let fw = tool_wrench_on_body(model, &data.parent_frames, w);
        data.f[model.tool_joint()] -= fw;
    }
    backward_pass(model, data, tau);
}
}

/// Velocities, accelerations and the net force each body needs (`data.v`, `data.a`, `data.f`), base
/// to tips, each body from its parent's. With `VEL = false` the velocities are zero (`qd` is not
/// read), with `ACC = false` so is `qdd`.
#[inline(always)]
fn forward_pass<const VEL: bool, const ACC: bool>(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    qdd: &[f64],
) {
    let a_0 = gravity_acceleration(model);
    let inertias = model.body_inertias();
    for (i, j) in model.joints().iter().enumerate() {
        let (x, jt, inertia) = (&data.parent_frames[i], j.joint_type, &inertias[i]);
        let qddi = if ACC { qdd[i] } else { 0.0 };
        // The parent's motion (the base: at rest, accelerating by -a_g).
        let (v_l, a_l) = match j.parent {
            Some(p) => (data.v[p], data.a[p]),
            None => (Motion::zero(), a_0),
        };
        if VEL {
            // v_i = iX_λ v_λ + S qd_i;  a_i = iX_λ a_λ + S qdd_i + v_i × S qd_i (the S qd × S qd
            // part is zero, so the carried v may stand for v_i in the product).
            let mut v = x.inv_act_motion(&v_l);
            let a = carry_motion(x, &a_l, jt, qddi) + cross_subspace(&v, jt, qd[i]);
            add_subspace(&mut v, jt, qd[i]);
            data.f[i] = inertia.mul_motion(&a) + v.cross_force(&inertia.mul_motion(&v));
            data.v[i] = v;
            data.a[i] = a;
        } else {
            let a = carry_motion(x, &a_l, jt, qddi);
            data.f[i] = inertia.mul_motion(&a);
            data.a[i] = a;
        }
    }
}

/// The forward pass of `g(q)`: with `v = 0` and `qdd = 0` each body's acceleration is gravity
/// alone, `a_i = [R_0i^T (-g); 0]` (kept in `data.a[i].v`), and its force `I_i a_i = [m a; h × a]`.
#[inline(always)]
fn gravity_forward_pass(model: &Model, data: &mut Data) {
    let minus_g = -model.gravity();
    let inertias = model.body_inertias();
    for (i, j) in model.joints().iter().enumerate() {
        let a_l = j.parent.map_or(minus_g, |p| data.a[p].v);
        let a = mat_tr_vec(&data.parent_frames[i].r, &a_l);
        let inertia = &inertias[i];
        data.f[i] = Force::new(a * inertia.mass, cross3(&inertia.h, &a));
        data.a[i].v = a;
    }
}

/// Tips to base: project each body's force (with what its children added) onto its joint axis and
/// add the rest to its parent's, `tau_i = S_i^T f_i`, `f_λ(i) += λ(i)X*_i f_i`.
#[inline(always)]
fn backward_pass(model: &Model, data: &mut Data, tau: &mut [f64]) {
    for (i, j) in model.joints().iter().enumerate().rev() {
        let f = data.f[i];
        tau[i] = project(j.joint_type, &f);
        if let Some(p) = j.parent {
            let f_parent = data.parent_frames[i].act_force(&f);
            data.f[p] += f_parent;
        }
    }
}
