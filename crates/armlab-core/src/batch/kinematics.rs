//! Batches of the kinematics (FK, every frame, Jacobians, `Jdot qd`): `qs` of `N * n` values, run
//! by the driver of [`super`] with the `KINEMATICS` grain, four states at a time by the
//! kernels of [`super::kernels`] where there is one. The per-state algorithms and their sources are
//! in [`crate::kinematics`].

use crate::data::Data;
use crate::error::Result;
use crate::kinematics::{
    check_frame, forward_unchecked, frame_jacobian_dot_qd, frame_jacobian_into, frame_pose,
    jacobian_dot_qd, jacobian_into, tool_pose, JacobianFrame,
};
use crate::model::Model;

use super::kernels::{fk_lanes, jacobian_lanes};
use super::{check_batch, for_each_chunk, for_each_row, row, rows, KINEMATICS, LANES};

/// Runs the batch `qs` into `out` (`out_stride` values a state): [`LANES`] states at a time by
/// `four(model, data, rows of q, rows of out)` (a kernel of [`super::kernels`]) and the states left
/// over by `one(data, q, out_row)`.
fn for_each_group<G, F>(
    model: &Model,
    qs: &[f64],
    out: &mut [f64],
    out_stride: usize,
    four: G,
    one: F,
) -> Result<()>
where
    G: Fn(&Model, &mut Data, &[f64], &mut [f64]) + Sync,
    F: Fn(&mut Data, &[f64], &mut [f64]) + Sync,
{
    let n = model.n();
    let count = check_batch("q", model, qs)?;
    let group = |data: &mut Data, first: usize, oc: &mut [f64]| {
        let qc = &qs[first * n..(first + oc.len() / out_stride) * n];
        // The four-state kernels are written for chains; a tree runs state by state.
        let whole = if model.is_chain() {
            qc.len() / (LANES * n) * LANES
        } else {
            0
        };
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
        Ok(())
    };
    for_each_chunk(model, count, out, out_stride, KINEMATICS, group)
}

/// Tool poses of a batch: `qs` holds `N * n` values, `out` receives `N * 16` (row-major 4x4 each).
pub fn fk_batch(model: &Model, qs: &[f64], out: &mut [f64]) -> Result<()> {
    for_each_group(model, qs, out, 16, fk_lanes, |data, q, o| {
        forward_unchecked(model, data, q);
        tool_pose(model, data).write_row_major(o);
    })
}

/// Every frame of a batch (all of [`Model::frames`], in that order), `out` receives
/// `N * frames * 16`.
pub fn fk_all_batch(model: &Model, qs: &[f64], out: &mut [f64]) -> Result<()> {
    let n = model.n();
    let count = check_batch("q", model, qs)?;
    let frames = model.frames().len();
    for_each_row(model, count, out, frames * 16, KINEMATICS, |data, k, o| {
        forward_unchecked(model, data, row(qs, n, k));
        for (i, m) in o.chunks_exact_mut(16).enumerate() {
            frame_pose(model, data, i).write_row_major(m);
        }
        Ok(())
    })
}

/// Poses of frame `k` of [`Model::frames`] over a batch: `out` receives `N * 16`.
pub fn frame_batch(model: &Model, qs: &[f64], k: usize, out: &mut [f64]) -> Result<()> {
    check_frame(model, k)?;
    let n = model.n();
    let count = check_batch("q", model, qs)?;
    for_each_row(model, count, out, 16, KINEMATICS, |data, r, o| {
        forward_unchecked(model, data, row(qs, n, r));
        frame_pose(model, data, k).write_row_major(o);
        Ok(())
    })
}

/// Jacobians of frame `k` of [`Model::frames`] over a batch: `out` receives `N * 6 * n`.
pub fn frame_jacobian_batch(
    model: &Model,
    qs: &[f64],
    k: usize,
    axes: JacobianFrame,
    out: &mut [f64],
) -> Result<()> {
    check_frame(model, k)?;
    let n = model.n();
    let count = check_batch("q", model, qs)?;
    for_each_row(model, count, out, 6 * n, KINEMATICS, |data, r, o| {
        forward_unchecked(model, data, row(qs, n, r));
        frame_jacobian_into(model, data, k, axes, o);
        Ok(())
    })
}

/// `Jdot qd` of frame `k` of [`Model::frames`] over a batch: `out` receives `N * 6`.
pub fn frame_jacobian_dot_qd_batch(
    model: &Model,
    qs: &[f64],
    qds: &[f64],
    k: usize,
    axes: JacobianFrame,
    out: &mut [f64],
) -> Result<()> {
    check_frame(model, k)?;
    let count = rows(model, &[("q", qs), ("qd", qds)])?;
    let n = model.n();
    for_each_row(model, count, out, 6, KINEMATICS, |data, r, o| {
        let v = frame_jacobian_dot_qd(model, data, row(qs, n, r), row(qds, n, r), k, axes)?;
        o.copy_from_slice(&v);
        Ok(())
    })
}

/// Jacobians of a batch: `out` receives `N * 6 * n` (row-major 6 x n each).
pub fn jacobian_batch(
    model: &Model,
    qs: &[f64],
    frame: JacobianFrame,
    out: &mut [f64],
) -> Result<()> {
    let four =
        |m: &Model, data: &mut Data, q: &[f64], o: &mut [f64]| jacobian_lanes(m, data, q, frame, o);
    for_each_group(model, qs, out, 6 * model.n(), four, |data, q, o| {
        forward_unchecked(model, data, q);
        jacobian_into(model, data, frame, o);
    })
}

/// `Jdot qd` of a batch: `qs`, `qds` hold `N * n` values each, `out` receives `N * 6`.
pub fn jacobian_dot_qd_batch(
    model: &Model,
    qs: &[f64],
    qds: &[f64],
    frame: JacobianFrame,
    out: &mut [f64],
) -> Result<()> {
    let count = rows(model, &[("q", qs), ("qd", qds)])?;
    let n = model.n();
    for_each_row(model, count, out, 6, KINEMATICS, |data, k, o| {
        let r = jacobian_dot_qd(model, data, row(qs, n, k), row(qds, n, k), frame)?;
        o.copy_from_slice(&r);
        Ok(())
    })
}
