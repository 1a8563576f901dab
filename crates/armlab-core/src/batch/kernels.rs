//! The four-state kernels of the batches: FK, the Jacobian and the RNEA on [`LANES`] states side
//! by side, with the arithmetic of [`super::lanes`].
//!
//! Each performs the operations of its one-state algorithm ([`crate::kinematics::forward_unchecked`]
//! with [`crate::kinematics::tool_pose`] and [`crate::kinematics::jacobian_into`]; the RNEA of
//! [`crate::dynamics::rnea`], Featherstone 2008, Table 5.1) in the same order, so a batch gives the
//! one-state results bit for bit (the tests check it). What differs is only that every number is an
//! [`F4`], one vector instruction for four states in the AVX2 copies (see [`crate::cpu`]).

use crate::data::Data;
use crate::kinematics::JacobianFrame;
use crate::model::{JointType, Model};

use super::lanes::{
    cross3, inertia_mul_motion, joint_frames4, parent_frame4, splat3, sub3, Force4, Motion4, F4,
};
#[cfg(doc)]
use super::LANES;

crate::cpu::multiversion! {
/// The tool pose of [`LANES`] states (`q`: [`LANES`] rows of `n` values), each written row-major
/// (16 values) into `out`: [`crate::kinematics::forward_unchecked`] and [`crate::kinematics::tool_pose`] on several states at once.
pub(crate) fn fk_lanes(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) {
    let n = model.n();
    joint_frames4(model, q, &mut data.frames4[..n]);
    let tool = data.frames4[n - 1].mul_const(model.tool_in_joint_frame());
    for i in 0..3 {
        for j in 0..3 {
            tool.r.cols[j][i].scatter(out, 16, 4 * i + j);
        }
        tool.p[i].scatter(out, 16, 4 * i + 3);
    }
    for (k, v) in [0.0, 0.0, 0.0, 1.0].into_iter().enumerate() {
        F4::splat(v).scatter(out, 16, 12 + k);
    }
}
}

crate::cpu::multiversion! {
/// The Jacobians of [`LANES`] states (`q`: [`LANES`] rows of `n` values) into `out` (rows of
/// `6 n` values, each 6 x n row-major): [`crate::kinematics::forward_unchecked`] and [`crate::kinematics::jacobian_into`] on several
/// states at once.
pub(crate) fn jacobian_lanes(model: &Model, data: &mut Data, q: &[f64], frame: JacobianFrame, out: &mut [f64]) {
    let n = model.n();
    joint_frames4(model, q, &mut data.frames4[..n]);
    let tool = data.frames4[n - 1].mul_const(model.tool_in_joint_frame());
    let stride = 6 * n;
    for (i, j) in model.joints().iter().enumerate() {
        let f = &data.frames4[i];
        let z = f.r.cols[2];
        let (mut lin, mut ang) = match j.joint_type {
            JointType::Revolute => (cross3(&z, &sub3(&tool.p, &f.p)), z),
            JointType::Prismatic => (z, [F4::zero(); 3]),
        };
        if frame == JacobianFrame::Local {
            lin = tool.r.tr_mul(&lin);
            ang = tool.r.tr_mul(&ang);
        }
        for k in 0..3 {
            lin[k].scatter(out, stride, k * n + i);
            ang[k].scatter(out, stride, (k + 3) * n + i);
        }
    }
}
}

crate::cpu::multiversion! {
/// [`crate::dynamics::rnea`] of [`LANES`] states at once, without a tool wrench (the batch kernel, see
/// [`super::lanes`]): `q`, and `qd`, `qdd` unless `None` (zeros), are [`LANES`] rows of `n` values;
/// `tau` receives [`LANES`] rows of `n` torques. Uses `data.frames4` and `data.f4`.
pub(crate) fn rnea_lanes_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    tau: &mut [f64],
) {
    let n = model.n();
    let frames = &mut data.frames4[..n];
    for (i, (x, j)) in frames.iter_mut().zip(model.joints()).enumerate() {
        *x = parent_frame4(j, F4::gather(q, n, i));
    }
    match (qd, qdd) {
        (Some(qd), Some(qdd)) => forward_pass4::<true, true>(model, data, qd, qdd),
        (Some(qd), None) => forward_pass4::<true, false>(model, data, qd, qd),
        (None, Some(qdd)) => forward_pass4::<false, true>(model, data, qdd, qdd),
        (None, None) => forward_pass4::<false, false>(model, data, q, q),
    }
    backward_pass4(model, data, tau);
}
}

/// The RNEA's forward pass of [`LANES`] states (rows of `n` values in `qd`, `qdd`).
#[inline(always)]
fn forward_pass4<const VEL: bool, const ACC: bool>(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    qdd: &[f64],
) {
    let n = model.n();
    let mut v = Motion4::default();
    let mut a = Motion4 {
        v: splat3(&-model.gravity()),
        ..Motion4::default()
    };
    let joints = &model.joints()[..n];
    let inertias = &model.body_inertias()[..n];
    let frames = &data.frames4[..n];
    let forces = &mut data.f4[..n];
    for i in 0..n {
        let (x, jt, inertia) = (&frames[i], joints[i].joint_type, &inertias[i]);
        a = x.inv_act_motion(&a);
        if ACC {
            a.add_subspace(jt, F4::gather(qdd, n, i));
        }
        if VEL {
            let qdi = F4::gather(qd, n, i);
            v = x.inv_act_motion(&v);
            a = a + v.cross_subspace(jt, qdi);
            v.add_subspace(jt, qdi);
            forces[i] =
                inertia_mul_motion(inertia, &a) + v.cross_force(&inertia_mul_motion(inertia, &v));
        } else {
            forces[i] = inertia_mul_motion(inertia, &a);
        }
    }
}

/// The RNEA's backward pass of [`LANES`] states: torques into [`LANES`] rows of `tau`.
#[inline(always)]
fn backward_pass4(model: &Model, data: &Data, tau: &mut [f64]) {
    let n = model.n();
    let joints = &model.joints()[..n];
    let frames = &data.frames4[..n];
    let forces = &data.f4[..n];
    let mut carried = Force4::default();
    for i in (0..n).rev() {
        let f = forces[i] + carried;
        f.project(joints[i].joint_type).scatter(tau, n, i);
        if i > 0 {
            carried = frames[i].act_force(&f);
        }
    }
}
