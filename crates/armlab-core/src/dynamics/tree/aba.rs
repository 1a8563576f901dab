//! Forward dynamics of a kinematic tree without mimic joints by the articulated-body algorithm,
//! in O(N_B) and without forming `M`.
//!
//! Source: Featherstone, *Rigid Body Dynamics Algorithms* (2008), Table 7.1, in its symbols, with
//! spatial vectors linear first:
//!
//! ```text
//! v_0 = 0
//! for i = 1..N_B:   v_i = iX_λ(i) v_λ(i) + S_i qd_i;   c_i = v_i × S_i qd_i
//!                   I^A_i = I_i;   p^A_i = v_i ×* I_i v_i - f_i^ext
//! for i = N_B..1:   U_i = I^A_i S_i;   D_i = S_i^T U_i;   u_i = tau_i - S_i^T p^A_i
//!                   if λ(i) != 0:
//!                       I^a = I^A_i - U_i D_i^-1 U_i^T;   p^a = p^A_i + I^a c_i + U_i D_i^-1 u_i
//!                       I^A_λ(i) += λ(i)X*_i I^a iX_λ(i);   p^A_λ(i) += λ(i)X*_i p^a
//! (with a joint's drive: D_i += armature_i,   u_i -= tau_f,i(qd_i), Featherstone 2008, sec. 7.3)
//! a_0 = -a_g
//! for i = 1..N_B:   a' = iX_λ(i) a_λ(i) + c_i;   qdd_i = D_i^-1 (u_i - U_i^T a');   a_i = a' + S_i qdd_i
//! ```
//!
//! The external force is the optional tool wrench, on the body of `Model::tool_joint`.
//!
//! Relative to the book-literal [`crate::dynamics::reference::aba`]: poses (R, p) instead of 6x6
//! transforms; `I^A_i` in 3x3 blocks (`ArticulatedInertia`), moved to the parent by
//! `Se3::act_articulated` (a congruence in blocks); `S_i` along z written out (`U_i` is a block
//! column of `I^A_i`, `D_i` one of its entries); `1 / D_i` computed once. The chain's kernel is
//! `crate::dynamics::aba` (low-rank articulated inertias, constant-n copies).

use crate::data::Data;
use crate::error::Result;
use crate::model::{JointType, Model};
use crate::spatial::{ArticulatedInertia, Force, Motion};

use super::super::aba::not_positive;
use super::super::{add_subspace, cross_subspace, gravity_acceleration, place_frames, project};
use super::tool_wrench_on_body;

crate::cpu::multiversion! {
/// `qdd` of every joint (`nb` values) for torques `tau` at `(q, qd)` (`nb` values each), drives
/// included, with an optional tool wrench; fails only if some `D_i` is not positive.
pub(crate) fn aba_full(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    f_tool: Option<&Force>,
    qdd: &mut [f64],
) -> Result<()> {
    place_frames(model, &mut data.parent_frames, q);
    velocity_pass(model, data, qd);
    // f^ext: the tool wrench on the tool's body.
    if let Some(w) = f_tool {
        let fw = tool_wrench_on_body(model, &data.parent_frames, w);
        data.p_a[model.tool_joint()] -= fw;
    }
    articulate(model, data, qd, tau)?;
    acceleration_pass(model, data, qdd);
    Ok(())
}
}

/// Pass 1, base to tips: `v_i` (in `data.v`), `c_i` (`data.c`), `I^A_i = I_i` (`data.abi`) and
/// `p^A_i = v_i ×* I_i v_i` (`data.p_a`).
#[inline(always)]
fn velocity_pass(model: &Model, data: &mut Data, qd: &[f64]) {
    let inertias = model.body_inertias();
    for (i, j) in model.joints().iter().enumerate() {
        let jt = j.joint_type;
        let v_l = j.parent.map_or(Motion::zero(), |p| data.v[p]);
        let mut v = data.parent_frames[i].inv_act_motion(&v_l);
        // c_i = v_i × S qd_i (the S qd × S qd part is zero).
        data.c[i] = cross_subspace(&v, jt, qd[i]);
        add_subspace(&mut v, jt, qd[i]);
        data.v[i] = v;
        data.abi[i] = ArticulatedInertia::from_rigid(&inertias[i]);
        data.p_a[i] = v.cross_force(&inertias[i].mul_motion(&v));
    }
}

/// Pass 2, tips to base: `U_i`, `1 / D_i`, `u_i` (`data.u`, `data.d_inv`, `data.u_scalar`), each
/// body's articulated inertia and bias force handed to its parent.
#[inline(always)]
fn articulate(model: &Model, data: &mut Data, qd: &[f64], tau: &[f64]) -> Result<()> {
    let (joints, armatures) = (model.joints(), model.armatures());
    let ideal = model.ideal_drives();
    for i in (0..model.nb()).rev() {
        let jt = joints[i].joint_type;
        // The children (after i) have added theirs: I^A_i and p^A_i are complete.
        let (ia, p_a) = (data.abi[i], data.p_a[i]);
        // U = I^A S: the block column of the joint's axis;  D = S^T U (+ armature).
        let u = articulated_times_subspace(&ia, jt);
        let d = project(jt, &u) + armatures[i];
        if !(d > 0.0 && d.is_finite()) {
            return Err(not_positive(i, d));
        }
        // u_i = tau_i - tau_f,i - S^T p^A_i.
        let friction = if ideal {
            0.0
        } else {
            joints[i].drive.friction(qd[i])
        };
        let u_i = tau[i] - friction - project(jt, &p_a);
        let inv_d = 1.0 / d;
        data.u[i] = u;
        data.d_inv[i] = inv_d;
        data.u_scalar[i] = u_i;
        // What joint i does not absorb goes to the parent: I^a, p^a moved by λ(i)X*_i.
        if let Some(p) = joints[i].parent {
            let ia_rest = ia.sub_outer(&u, d);
            let pa = p_a + ia_rest.mul_motion(&data.c[i]) + u * (u_i * inv_d);
            let x = &data.parent_frames[i];
            let (ia_parent, pa_parent) = (x.act_articulated(&ia_rest), x.act_force(&pa));
            data.abi[p] += ia_parent;
            data.p_a[p] += pa_parent;
        }
    }
    Ok(())
}

/// Pass 3, base to tips: `a' = iX_λ a_λ + c_i`, `qdd_i = (u_i - U_i · a') / D_i`,
/// `a_i = a' + S_i qdd_i` (in `data.a`).
#[inline(always)]
fn acceleration_pass(model: &Model, data: &mut Data, qdd: &mut [f64]) {
    let a_0 = gravity_acceleration(model);
    for (i, j) in model.joints().iter().enumerate() {
        let a_l = j.parent.map_or(a_0, |p| data.a[p]);
        let mut a = data.parent_frames[i].inv_act_motion(&a_l) + data.c[i];
        let qdd_i = (data.u_scalar[i] - a.dot(&data.u[i])) * data.d_inv[i];
        qdd[i] = qdd_i;
        add_subspace(&mut a, j.joint_type, qdd_i);
        data.a[i] = a;
    }
}

/// `I^A S` for a joint's unit twist `S` along z: the third column of the blocks acting on `w`
/// (revolute: `[b_z; c_z]`) or on `v` (prismatic: `[a_z; (b^T)_z]`).
#[inline(always)]
fn articulated_times_subspace(ia: &ArticulatedInertia, jt: JointType) -> Force {
    match jt {
        JointType::Revolute => Force::new(ia.b.column(2).into_owned(), ia.c.column(2).into_owned()),
        JointType::Prismatic => Force::new(ia.a.column(2).into_owned(), ia.b.row(2).transpose()),
    }
}
