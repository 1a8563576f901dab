//! Forward kinematics of every frame, geometric Jacobians and their time derivative.
//!
//! Sources: Craig (2005) ch. 3 and 5; Spong, Hutchinson and Vidyasagar (2006) sec. 4.6 for the geometric
//! Jacobian `J = [z_i x (p_P - p_i); z_i]` (revolute) and `[z_i; 0]` (prismatic), linear rows first;
//! the body (tool-frame) Jacobian is `blockdiag(R_0P^T, R_0P^T) J` (Corke 2017, eq. 8.4).

use rayon::prelude::*;

use crate::data::Data;
use crate::error::{all_finite, check_finite, check_len, Error, Result};
use crate::lanes::{cross3, joint_frames4, sub3, F4, LANES};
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

/// Below this many states a batch runs on the calling thread only.
const PARALLEL_THRESHOLD: usize = 4096;
/// States per parallel work item.
const CHUNK: usize = 1024;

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

/// Checks a batch of joint vectors (`N * n` values, row-major) and returns `N`.
pub fn check_batch(what: &str, model: &Model, qs: &[f64]) -> Result<usize> {
    let n = model.n();
    if qs.len() % n != 0 {
        return Err(Error::DimensionMismatch {
            what: what.to_string(),
            expected: format!("a multiple of {n} values (rows of n = {n})"),
            got: format!("{} values", qs.len()),
        });
    }
    if !all_finite(qs) {
        let k = qs.iter().position(|v| !v.is_finite()).unwrap_or(0);
        return Err(Error::NonFinite {
            what: format!("{what}[{}]", k / n),
            index: k % n,
            value: qs[k],
        });
    }
    Ok(qs.len() / n)
}

/// Runs `f(data, q_row, out_row)` for every state of a checked batch, in parallel for large batches.
/// Each worker owns one [`Data`]; nothing else is allocated per state.
pub fn for_each_state<F>(model: &Model, qs: &[f64], out: &mut [f64], out_stride: usize, f: F)
where
    F: Fn(&mut Data, &[f64], &mut [f64]) + Sync,
{
    let n = model.n();
    for_each_chunk(model, qs, out, out_stride, |data, qc, oc| {
        for (q, o) in qc.chunks_exact(n).zip(oc.chunks_exact_mut(out_stride)) {
            f(data, q, o);
        }
    });
}

/// [`for_each_state`] with [`LANES`] states at a time by `four(data, rows of q, rows of out)` (the
/// batch kernels of [`crate::lanes`]) and the states left over by `one`.
fn for_each_group<G, F>(
    model: &Model,
    qs: &[f64],
    out: &mut [f64],
    out_stride: usize,
    four: G,
    one: F,
) where
    G: Fn(&Model, &mut Data, &[f64], &mut [f64]) + Sync,
    F: Fn(&mut Data, &[f64], &mut [f64]) + Sync,
{
    let n = model.n();
    let group = |data: &mut Data, qc: &[f64], oc: &mut [f64]| {
        let whole = qc.len() / (LANES * n) * LANES;
        let (q4, q1) = qc.split_at(whole * n);
        let (o4, o1) = oc.split_at_mut(whole * out_stride);
        for (q, o) in q4
            .chunks_exact(LANES * n)
            .zip(o4.chunks_exact_mut(LANES * out_stride))
        {
            four(model, data, q, o);
        }
        for (q, o) in q1.chunks_exact(n).zip(o1.chunks_exact_mut(out_stride)) {
            one(data, q, o);
        }
    };
    for_each_chunk(model, qs, out, out_stride, group);
}

/// Runs `f(data, rows of q, rows of out)` over runs of consecutive states covering the batch, in
/// parallel (runs of [`CHUNK`]) for large batches.
fn for_each_chunk<F>(model: &Model, qs: &[f64], out: &mut [f64], out_stride: usize, f: F)
where
    F: Fn(&mut Data, &[f64], &mut [f64]) + Sync,
{
    let n = model.n();
    let count = qs.len() / n;
    debug_assert_eq!(out.len(), count * out_stride);
    if count < PARALLEL_THRESHOLD {
        f(&mut Data::new(model), qs, out);
    } else {
        qs.par_chunks(CHUNK * n)
            .zip(out.par_chunks_mut(CHUNK * out_stride))
            .for_each_init(|| Data::new(model), |data, (qc, oc)| f(data, qc, oc));
    }
}

crate::cpu::multiversion! {
/// The tool pose of [`LANES`] states (`q`: [`LANES`] rows of `n` values), each written row-major
/// (16 values) into `out`: [`forward_unchecked`] and [`tool_pose`] on several states at once.
fn fk_lanes(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) {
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
/// `6 n` values, each 6 x n row-major): [`forward_unchecked`] and [`jacobian_into`] on several
/// states at once.
fn jacobian_lanes(model: &Model, data: &mut Data, q: &[f64], frame: JacobianFrame, out: &mut [f64]) {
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
        if frame == JacobianFrame::Tool {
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

fn check_out(what: &str, out: &[f64], expected: usize) -> Result<()> {
    if out.len() != expected {
        return Err(Error::DimensionMismatch {
            what: what.to_string(),
            expected: format!("{expected} values"),
            got: format!("{} values", out.len()),
        });
    }
    Ok(())
}

/// Tool poses of a batch: `qs` holds `N * n` values, `out` receives `N * 16` (row-major 4x4 each).
pub fn fk_batch(model: &Model, qs: &[f64], out: &mut [f64]) -> Result<()> {
    let count = check_batch("q", model, qs)?;
    check_out("out", out, count * 16)?;
    for_each_group(model, qs, out, 16, fk_lanes, |data, q, o| {
        forward_unchecked(model, data, q);
        tool_pose(model, data).write_row_major(o);
    });
    Ok(())
}

/// Every frame of a batch: frames 0..=n and the tool, `out` receives `N * (n + 2) * 16`.
pub fn fk_all_batch(model: &Model, qs: &[f64], out: &mut [f64]) -> Result<()> {
    let count = check_batch("q", model, qs)?;
    let frames = model.n() + 2;
    check_out("out", out, count * frames * 16)?;
    for_each_state(model, qs, out, frames * 16, |data, q, o| {
        forward_unchecked(model, data, q);
        for (k, m) in o.chunks_exact_mut(16).enumerate() {
            frame_pose(model, data, k).write_row_major(m);
        }
    });
    Ok(())
}

/// Jacobians of a batch: `out` receives `N * 6 * n` (row-major 6 x n each).
pub fn jacobian_batch(
    model: &Model,
    qs: &[f64],
    frame: JacobianFrame,
    out: &mut [f64],
) -> Result<()> {
    let count = check_batch("q", model, qs)?;
    let n = model.n();
    check_out("out", out, count * 6 * n)?;
    let four =
        |m: &Model, data: &mut Data, q: &[f64], o: &mut [f64]| jacobian_lanes(m, data, q, frame, o);
    for_each_group(model, qs, out, 6 * n, four, |data, q, o| {
        forward_unchecked(model, data, q);
        jacobian_into(model, data, frame, o);
    });
    Ok(())
}

/// `Jdot qd` of a batch: `qs`, `qds` hold `N * n` values each, `out` receives `N * 6`.
pub fn jacobian_dot_qd_batch(
    model: &Model,
    qs: &[f64],
    qds: &[f64],
    frame: JacobianFrame,
    out: &mut [f64],
) -> Result<()> {
    let count = check_batch("q", model, qs)?;
    if check_batch("qd", model, qds)? != count {
        return Err(Error::DimensionMismatch {
            what: "qd".to_string(),
            expected: format!("{count} rows like q"),
            got: format!("{} rows", qds.len() / model.n()),
        });
    }
    check_out("out", out, count * 6)?;
    let n = model.n();
    let mut data = Data::new(model);
    for (k, o) in out.chunks_exact_mut(6).enumerate() {
        let r = jacobian_dot_qd(
            model,
            &mut data,
            &qs[k * n..(k + 1) * n],
            &qds[k * n..(k + 1) * n],
            frame,
        )?;
        o.copy_from_slice(&r);
    }
    Ok(())
}
