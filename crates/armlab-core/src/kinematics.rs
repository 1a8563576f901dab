//! Forward kinematics of every frame, geometric Jacobians and their time derivative.
//!
//! Sources: Craig (2005) ch. 3 and 5; Spong, Hutchinson and Vidyasagar (2006) sec. 4.6 for the geometric
//! Jacobian `J = [z_i x (p_P - p_i); z_i]` (revolute) and `[z_i; 0]` (prismatic), linear rows first;
//! the body (tool-frame) Jacobian is `blockdiag(R_0P^T, R_0P^T) J` (Corke 2017, eq. 8.4).
//!
//! Optimisations relative to the book-literal FK of [`crate::dynamics::reference::forward_kinematics`]
//! (`^0T_i = ^0T_λ(i) X_T(i) X_J(q_i)` with 4x4 matrices): poses as (R, p), and the joint's motion
//! applied to the placed frame directly (`Se3::mul_rot_z`: two columns rotated, with the
//! branch-free `crate::math::sin_cos`; `Se3::mul_trans_z`: one column added), not as a product.

use crate::data::Data;
use crate::error::{check_finite, check_len, Result};
use crate::model::{JointType, Model};
use crate::spatial::{Se3, Vec3};

/// In which axes a Jacobian expresses the tool-point twist.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JacobianFrame {
    /// Base (frame 0) axes: `[v_P; w]` in frame 0 (Corke's `jacob0`).
    Base,
    /// Tool axes: the same twist expressed in the tool frame P (Corke's `jacobe`).
    Tool,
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

/// Tool pose `T_0_P` after [`forward`].
#[inline]
pub fn tool_pose(model: &Model, data: &Data) -> Se3 {
    data.joint_frames[model.n() - 1].mul(model.tool_in_joint_frame())
}

/// Pose `T_0_i` of link frame `i` (0 = base, n = last link) after [`forward`]; `i = n + 1` is the tool.
pub fn frame_pose(model: &Model, data: &Data, i: usize) -> Se3 {
    match i {
        0 => Se3::identity(),
        i if i <= model.n() => data.joint_frames[i - 1].mul(&model.joints()[i - 1].link_offset),
        _ => tool_pose(model, data),
    }
}

crate::cpu::multiversion! {
/// Writes the geometric Jacobian (6 x n, row-major, linear rows first) of the tool point after
/// [`forward`] into `out` (length `6 n`).
pub fn jacobian_into(model: &Model, data: &Data, frame: JacobianFrame, out: &mut [f64]) {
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
        if frame == JacobianFrame::Tool {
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

/// `Jdot(q, qd) qd` (6 values, linear first) in `frame`: the tool-point acceleration at `qdd = 0`.
///
/// Base axes: the classical linear acceleration of P and the angular acceleration, by the outward
/// recursion of Craig (2005) eqs. 6.32-6.34 with `qdd = 0`. Tool axes: the derivative of the body
/// Jacobian, `[R^T (a_P - w x v_P); R^T alpha]`.
pub fn jacobian_dot_qd(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    frame: JacobianFrame,
) -> Result<[f64; 6]> {
    forward(model, data, q)?;
    check_len("qd", qd, model.n())?;
    check_finite("qd", qd)?;
    let (mut w, mut alpha, mut v, mut a) =
        (Vec3::zeros(), Vec3::zeros(), Vec3::zeros(), Vec3::zeros());
    let mut p_prev = Vec3::zeros();
    for (i, j) in model.joints().iter().enumerate() {
        let f = &data.joint_frames[i];
        let z: Vec3 = f.r.column(2).into_owned();
        let r = f.p - p_prev;
        // Velocity and acceleration of the parent-body point that coincides with this joint's origin.
        v += w.cross(&r);
        a += alpha.cross(&r) + w.cross(&w.cross(&r));
        let s = z * qd[i];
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
        p_prev = f.p;
    }
    let tool = tool_pose(model, data);
    let r = tool.p - p_prev;
    let v_p = v + w.cross(&r);
    let a_p = a + alpha.cross(&r) + w.cross(&w.cross(&r));
    let (lin, ang) = match frame {
        JacobianFrame::Base => (a_p, alpha),
        JacobianFrame::Tool => {
            let rt = tool.r.transpose();
            (rt * (a_p - w.cross(&v_p)), rt * alpha)
        }
    };
    Ok([lin[0], lin[1], lin[2], ang[0], ang[1], ang[2]])
}
