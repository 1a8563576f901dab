//! Forward kinematics of every frame, geometric Jacobians and their time derivative, for chains and
//! trees (the model's `λ(i)`; see `crate::model`).
//!
//! Sources: Craig (2005) ch. 3 and 5; Spong, Hutchinson and Vidyasagar (2006) sec. 4.6 for the geometric
//! Jacobian `J = [z_i x (p_P - p_i); z_i]` (revolute) and `[z_i; 0]` (prismatic), linear rows first;
//! the body (tool-frame) Jacobian is `blockdiag(R_0P^T, R_0P^T) J` (Corke 2017, eq. 8.4). In a tree,
//! the columns of a frame's Jacobian are those of the joints on its support `κ(i)` (the path from
//! the base to its body); the others are zero (Featherstone 2008, sec. 4.1.2). With mimic joints the
//! Jacobian of the independent coordinates is `J_full G` (see `crate::model`).
//!
//! Optimisations relative to the book-literal FK of [`crate::dynamics::reference::forward_kinematics`]
//! (`^0T_i = ^0T_λ(i) X_T(i) X_J(q_i)` with 4x4 matrices): poses as (R, p), and the joint's motion
//! applied to the placed frame directly (`Se3::mul_rot_z`: two columns rotated, with the
//! branch-free `crate::math::sin_cos`; `Se3::mul_trans_z`: one column added), not as a product.

use crate::data::Data;
use crate::error::{check_finite, check_len, Result};
use crate::model::{JointType, Model};
use crate::spatial::{Se3, Vec3};

/// In which axes a Jacobian expresses a frame's twist (the velocity of its origin and its angular
/// velocity).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JacobianFrame {
    /// Base (frame 0) axes: `[v_P; w]` in frame 0 (Corke's `jacob0`).
    Base,
    /// The frame's own axes: the same twist expressed in that frame (for the tool, Corke's `jacobe`).
    Local,
}

/// Computes `T_0_Ji` of every joint frame into `data.joint_frames`, checking `q`.
pub fn forward(model: &Model, data: &mut Data, q: &[f64]) -> Result<()> {
    check_len("q", q, model.n())?;
    check_finite("q", q)?;
    forward_unchecked(model, data, q);
    Ok(())
}

crate::cpu::multiversion! {
/// [`forward`] without checks: `q` must have `n` finite entries.
#[inline]
pub fn forward_unchecked(model: &Model, data: &mut Data, q: &[f64]) {
    if !model.is_chain() {
        return forward_tree(model, data, q);
    }
    let mut prev = Se3::identity();
    for (i, j) in model.joints().iter().enumerate() {
        // T_0_Ji = T_0_J(i-1) * placement * Motion_z(q_i + offset)
        let t = prev.mul(&j.placement);
        let v = q[i] + j.offset;
        let t = match j.joint_type {
            JointType::Revolute => t.mul_rot_z(v),
            JointType::Prismatic => t.mul_trans_z(v),
        };
        data.joint_frames[i] = t;
        prev = t;
    }
}
}

/// [`forward_unchecked`] of a tree: `T_0_Ji = T_0_Jλ(i) * placement * Motion_z(q_i + offset)`, every
/// joint's value from the independent coordinates (`data.q_full`).
fn forward_tree(model: &Model, data: &mut Data, q: &[f64]) {
    let qf = std::mem::take(&mut data.q_full);
    let mut qf = qf;
    model.expand(q, &mut qf, true);
    for (i, j) in model.joints().iter().enumerate() {
        let prev = j.parent.map_or(Se3::identity(), |p| data.joint_frames[p]);
        let t = prev.mul(&j.placement);
        let v = qf[i] + j.offset;
        data.joint_frames[i] = match j.joint_type {
            JointType::Revolute => t.mul_rot_z(v),
            JointType::Prismatic => t.mul_trans_z(v),
        };
    }
    data.q_full = qf;
}

/// Tool pose `T_0_P` after [`forward`].
#[inline]
pub fn tool_pose(model: &Model, data: &Data) -> Se3 {
    data.joint_frames[model.tool_joint()].mul(model.tool_in_joint_frame())
}

/// Pose `T_0_F` of frame `k` of [`Model::frames`] after [`forward`]: 0 the base, `1..=nb` the link
/// frames, `nb + 1` the tool, then the extra frames. `k` must be below `model.frames().len()`.
pub fn frame_pose(model: &Model, data: &Data, k: usize) -> Se3 {
    let f = &model.frames()[k];
    match f.joint {
        None => f.placement,
        Some(j) => data.joint_frames[j].mul(&f.placement),
    }
}

/// Checks a frame index against the model (an error naming how many frames it has).
pub fn check_frame(model: &Model, k: usize) -> Result<()> {
    let count = model.frames().len();
    if k >= count {
        return Err(crate::error::Error::InvalidArgument {
            what: "frame".to_string(),
            reason: format!(
                "frame index {k} is out of range: the model has frames 0..{}",
                count - 1
            ),
        });
    }
    Ok(())
}

crate::cpu::multiversion! {
/// Writes the geometric Jacobian (6 x n, row-major, linear rows first) of the tool point after
/// [`forward`] into `out` (length `6 n`).
pub fn jacobian_into(model: &Model, data: &Data, frame: JacobianFrame, out: &mut [f64]) {
    if !model.is_chain() {
        return frame_jacobian_into(model, data, model.tool_frame(), frame, out);
    }
    let n = model.n();
    let tool = tool_pose(model, data);
    let p = tool.p;
    let rt = tool.r.transpose();
    for (i, j) in model.joints().iter().enumerate() {
        let f = &data.joint_frames[i];
        let z: Vec3 = f.r.column(2).into_owned();
        let (mut lin, mut ang) = match j.joint_type {
            JointType::Revolute => (z.cross(&(p - f.p)), z),
            JointType::Prismatic => (z, Vec3::zeros()),
        };
        if frame == JacobianFrame::Local {
            lin = rt * lin;
            ang = rt * ang;
        }
        for k in 0..3 {
            out[k * n + i] = lin[k];
            out[(k + 3) * n + i] = ang[k];
        }
    }
}
}

/// Writes the geometric Jacobian (6 x n, row-major, linear rows first) of frame `k` of
/// [`Model::frames`] (its origin's velocity and its angular velocity) after [`forward`] into `out`
/// (length `6 n`), in base or the frame's own axes. Columns of joints off the frame's support are
/// zero; a mimic joint's column is added to its coordinate's, times its multiplier (`J_full G`).
/// `k` must be a valid frame index ([`check_frame`]).
pub fn frame_jacobian_into(
    model: &Model,
    data: &Data,
    k: usize,
    axes: JacobianFrame,
    out: &mut [f64],
) {
    let n = model.n();
    out.iter_mut().for_each(|v| *v = 0.0);
    let f = &model.frames()[k];
    let Some(body) = f.joint else {
        return; // a frame fixed to the base does not move
    };
    let pose = data.joint_frames[body].mul(&f.placement);
    let rt = pose.r.transpose();
    for &i in model.support(body) {
        let j = &model.joints()[i];
        let t = &data.joint_frames[i];
        let z: Vec3 = t.r.column(2).into_owned();
        let (mut lin, mut ang) = match j.joint_type {
            JointType::Revolute => (z.cross(&(pose.p - t.p)), z),
            JointType::Prismatic => (z, Vec3::zeros()),
        };
        if axes == JacobianFrame::Local {
            lin = rt * lin;
            ang = rt * ang;
        }
        let c = model.couplings()[i];
        for r in 0..3 {
            out[r * n + c.index] += c.multiplier * lin[r];
            out[(r + 3) * n + c.index] += c.multiplier * ang[r];
        }
    }
}

/// `Jdot(q, qd) qd` (6 values, linear first) of the tool in `frame` axes: the tool-point
/// acceleration at `qdd = 0`. See [`frame_jacobian_dot_qd`].
pub fn jacobian_dot_qd(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    frame: JacobianFrame,
) -> Result<[f64; 6]> {
    frame_jacobian_dot_qd(model, data, q, qd, model.tool_frame(), frame)
}

/// `Jdot(q, qd) qd` (6 values, linear first) of frame `k` of [`Model::frames`] in `axes`: the
/// acceleration of the frame's origin and its angular acceleration at `qdd = 0`.
///
/// Base axes: the classical linear acceleration of the origin and the angular acceleration, by the
/// outward recursion of Craig (2005) eqs. 6.32-6.34 with `qdd = 0`, each body from its parent
/// `λ(i)`. Local axes: the derivative of the body Jacobian, `[R^T (a_P - w x v_P); R^T alpha]`.
pub fn frame_jacobian_dot_qd(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    k: usize,
    axes: JacobianFrame,
) -> Result<[f64; 6]> {
    check_frame(model, k)?;
    forward(model, data, q)?;
    check_len("qd", qd, model.n())?;
    check_finite("qd", qd)?;
    let f = &model.frames()[k];
    let Some(body) = f.joint else {
        return Ok([0.0; 6]);
    };
    let mut qdf = std::mem::take(&mut data.qd_full);
    model.expand(qd, &mut qdf, false);
    // Only the bodies on the frame's support matter; each from its parent (zero for the base).
    for &i in model.support(body) {
        let j = &model.joints()[i];
        let (mut w, mut alpha, mut v, mut a, p_prev) = match j.parent {
            None => (
                Vec3::zeros(),
                Vec3::zeros(),
                Vec3::zeros(),
                Vec3::zeros(),
                Vec3::zeros(),
            ),
            Some(p) => (
                data.omega[p],
                data.ang_acc[p],
                data.lin_vel[p],
                data.lin_acc[p],
                data.joint_frames[p].p,
            ),
        };
        let t = &data.joint_frames[i];
        let z: Vec3 = t.r.column(2).into_owned();
        let r = t.p - p_prev;
        // Velocity and acceleration of the parent-body point that coincides with this joint's origin.
        v += w.cross(&r);
        a += alpha.cross(&r) + w.cross(&w.cross(&r));
        let s = z * qdf[i];
        match j.joint_type {
            JointType::Revolute => {
                alpha += w.cross(&s);
                w += s;
            }
            JointType::Prismatic => {
                a += 2.0 * w.cross(&s);
                v += s;
            }
        }
        data.omega[i] = w;
        data.ang_acc[i] = alpha;
        data.lin_vel[i] = v;
        data.lin_acc[i] = a;
    }
    data.qd_full = qdf;
    let (w, alpha, v, a) = (
        data.omega[body],
        data.ang_acc[body],
        data.lin_vel[body],
        data.lin_acc[body],
    );
    let pose = data.joint_frames[body].mul(&f.placement);
    let r = pose.p - data.joint_frames[body].p;
    let v_p = v + w.cross(&r);
    let a_p = a + alpha.cross(&r) + w.cross(&w.cross(&r));
    let (lin, ang) = match axes {
        JacobianFrame::Base => (a_p, alpha),
        JacobianFrame::Local => {
            let rt = pose.r.transpose();
            (rt * (a_p - w.cross(&v_p)), rt * alpha)
        }
    };
    let out = [lin[0], lin[1], lin[2], ang[0], ang[1], ang[2]];
    if out.iter().any(|v| !v.is_finite()) {
        // qd of ~1e154 and more overflows the products w x (w x r)
        return Err(crate::error::Error::Numerical {
            reason: "Jdot qd is not finite (the inputs are too large for double precision)"
                .to_string(),
        });
    }
    Ok(out)
}
