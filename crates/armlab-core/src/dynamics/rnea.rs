//! Inverse dynamics by the recursive Newton-Euler algorithm (RNEA), and its two special cases: the
//! gravity torque `g(q)` and the bias `C(q, qd) qd + g(q)`. The kernel here is that of a serial
//! chain; every other model (`!Model::is_chain()`) goes to the tree algorithm of
//! `super::tree` (`tree/rnea.rs`), with mimic joints reduced as `tree/mimic.rs` describes.
//!
//! Source: Featherstone, *Rigid Body Dynamics Algorithms* (2008), Table 5.1, in its symbols, with
//! spatial vectors linear first (`[v; w]`, `[f; n]`):
//!
//! ```text
//! v_0 = 0,  a_0 = -a_g
//! for i = 1..n:   X_i = placement_i Motion_z(q_i + offset_i)     (pose of frame i in frame i-1)
//!                 v_i = iX_λ v_λ + S_i qd_i
//!                 a_i = iX_λ a_λ + S_i qdd_i + v_i × S_i qd_i
//!                 f_i = I_i a_i + v_i ×* I_i v_i - f_i^ext
//! for i = n..1:   tau_i = S_i^T f_i;   f_λ += λX*_i f_i
//! ```
//!
//! `iX_λ` maps a motion from the parent's coordinates into frame i (`X_i.inv_act_motion`), `λX*_i`
//! a force from frame i into the parent's (`X_i.act_force`); `S_i` is the unit twist about or along
//! `z_i`. The only external force is the optional tool wrench on the last body.
//!
//! The joints' drives (see [`crate::model::Drive`]) then add, per joint, the rotor's reflected
//! inertia and the friction: `tau_i += armature_i qdd_i + tau_f,i(qd_i)`. [`rnea`] includes them;
//! [`rnea_with`] with `drive = false` gives the rigid-body torque alone.
//!
//! Optimisations relative to the book-literal [`super::reference::rnea`]:
//! - no 6x6 matrices: `X_i` is kept as a pose (R, p) and applied as `inv_act_motion` /
//!   `act_force` (24 multiply-adds, not 36), `I_i` as (m, h, Ibar) (`RigidInertia::mul_motion`);
//! - `S_i` is along z, so `S_i qd_i`, `v_i × S_i qd_i` and `S_i^T f_i` are written out
//!   (`add_subspace`, `cross_subspace`, `project`: one entry, four products, one entry);
//! - one forward pass per case (`qd`, `qdd` present or zero) chosen outside the loop; `g(q)` has its
//!   own pass (`v = 0`: `a_i` is gravity rotated, `f_i = [m a; h × a]`);
//! - the force of the first body is not carried to the base (nothing reads it);
//! - chains of 2, 3, 4, 6 and 7 joints get copies with `n` a constant (`with_const_n!`: loops
//!   unrolled, no bound checks), and an AVX2/FMA copy is chosen at run time (`multiversion!`);
//!   the four-state batch copy is `crate::batch::kernels::rnea_lanes_unchecked`.

use crate::data::Data;
use crate::error::Result;
use crate::model::Model;
use crate::spatial::{cross3, mat_tr_vec, Force, Motion};

use super::{
    add_subspace, carry_motion, check_inputs, check_out, check_result, check_wrench,
    cross_subspace, gravity_acceleration, place_frames, project, tool_wrench_in_last_frame,
};

/// Joint torques `tau = M(q) qdd + C(q, qd) qd + g(q) + tau_f(qd) - J^T f_tool` (N m or N per joint)
/// into `tau` (`n` values), where `M` includes the rotors' reflected inertia (armature, on its
/// diagonal) and `tau_f` is the joints' friction, opposing motion (see [`crate::model::Drive`]).
/// For the rigid-body torque alone, without friction and armature, use [`rnea_with`].
///
/// `q`, `qd`, `qdd`: `n` values each (m or rad, per s, per s^2). `f_tool`: `[f; n]` (6 values, N and
/// N m) applied by the environment to the tool point P, in base axes with the moment about P.
pub fn rnea(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    f_tool: Option<&[f64]>,
    tau: &mut [f64],
) -> Result<()> {
    rnea_with(model, data, q, qd, qdd, f_tool, tau, true)
}

/// [`rnea`] with the joints' drives (friction and rotor armature) included when `drive` is true,
/// as [`rnea`] does, or left out for the rigid-body torque alone,
/// `tau = M_rb(q) qdd + C(q, qd) qd + g(q) - J^T f_tool`. The other arguments are those of [`rnea`].
#[allow(clippy::too_many_arguments)]
#[inline]
pub fn rnea_with(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    qdd: &[f64],
    f_tool: Option<&[f64]>,
    tau: &mut [f64],
    drive: bool,
) -> Result<()> {
    check_inputs(model, data, &[("q", q), ("qd", qd), ("qdd", qdd)])?;
    let w = check_wrench(f_tool)?;
    check_out("tau", tau, model.n())?;
    rnea_unchecked(model, data, q, Some(qd), Some(qdd), w.as_ref(), tau);
    if drive {
        add_drive(model, Some(qd), Some(qdd), tau);
    }
    check_result("tau", tau)
}

/// Adds the drives' torques `armature_i qdd_i + tau_f,i(qd_i)` to `tau` (`None` means zeros); with
/// mimic joints, those of every joint reduced, `G^T (armature G qdd + tau_f(G qd))`.
#[inline(always)]
pub(crate) fn add_drive(model: &Model, qd: Option<&[f64]>, qdd: Option<&[f64]>, tau: &mut [f64]) {
    if model.ideal_drives() {
        return;
    }
    if model.has_mimic() {
        return add_coupled_drive(model, qd, qdd, tau);
    }
    for (i, j) in model.joints().iter().enumerate() {
        if let Some(qd) = qd {
            tau[i] += j.drive.friction(qd[i]);
        }
        if let Some(qdd) = qdd {
            tau[i] += j.drive.armature() * qdd[i];
        }
    }
}

/// [`add_drive`] with mimic joints: each joint's drive at its rate `m qd_k` and acceleration
/// `m qdd_k` (`m` its multiplier, `k` its coordinate), its torque reduced onto `k` by `m`.
#[inline(never)]
fn add_coupled_drive(model: &Model, qd: Option<&[f64]>, qdd: Option<&[f64]>, tau: &mut [f64]) {
    for (j, c) in model.joints().iter().zip(model.couplings()) {
        let mut t = 0.0;
        if let Some(qd) = qd {
            t += j.drive.friction(c.multiplier * qd[c.index]);
        }
        if let Some(qdd) = qdd {
            t += j.drive.armature() * c.multiplier * qdd[c.index];
        }
        tau[c.index] += c.multiplier * t;
    }
}

/// The gravity torque `g(q)` into `out` (`n` values): what the joints must apply to hold the arm
/// still, `RNEA(q, 0, 0)`.
pub fn gravity(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) -> Result<()> {
    check_inputs(model, data, &[("q", q)])?;
    check_out("out", out, model.n())?;
    rnea_unchecked(model, data, q, None, None, None, out);
    check_result("g", out)
}

/// The rigid-body bias `C(q, qd) qd + g(q)` into `out` (`n` values): `RNEA(q, qd, 0)` without the
/// joints' friction (add [`crate::model::Drive::friction`] for the full velocity-dependent torque).
pub fn bias(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], out: &mut [f64]) -> Result<()> {
    check_inputs(model, data, &[("q", q), ("qd", qd)])?;
    check_out("out", out, model.n())?;
    rnea_unchecked(model, data, q, Some(qd), None, None, out);
    check_result("bias", out)
}

/// [`rnea`] without checks and without the drives; `None` for `qd` or `qdd` means zeros. A chain
/// takes the chain kernel below, any other model (a tree, mimic joints, the tool on an inner body)
/// the tree algorithm (`super::tree::rnea`).
#[inline(always)]
pub(crate) fn rnea_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    f_tool: Option<&Force>,
    tau: &mut [f64],
) {
    if model.is_chain() {
        rnea_chain_unchecked(model, data, q, qd, qdd, f_tool, tau)
    } else {
        super::tree::rnea(model, data, q, qd, qdd, f_tool, tau)
    }
}

crate::cpu::multiversion! {
/// [`rnea_unchecked`] of a chain (`model.is_chain()`).
fn rnea_chain_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    f_tool: Option<&Force>,
    tau: &mut [f64],
) {
    crate::cpu::with_const_n!(model.n(), n => rnea_n(model, data, q, qd, qdd, f_tool, tau, n))
}
}

/// The body of [`rnea_unchecked`] for a chain of `n = model.n()` joints.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn rnea_n(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    f_tool: Option<&Force>,
    tau: &mut [f64],
    n: usize,
) {
    place_frames(model, &mut data.parent_frames[..n], &q[..n]);
    // One forward pass per case, so that no branch on the inputs is left in the loop.
    match (qd, qdd) {
        (Some(qd), Some(qdd)) => forward_pass::<true, true>(model, data, qd, qdd, n),
        (Some(qd), None) => forward_pass::<true, false>(model, data, qd, qd, n),
        (None, Some(qdd)) => forward_pass::<false, true>(model, data, qdd, qdd, n),
        (None, None) => gravity_forward_pass(model, data, n),
    }
    if let Some(w) = f_tool {
        let fw = tool_wrench_in_last_frame(model, &data.parent_frames, w);
        data.f[n - 1] -= fw;
    }
    backward_pass(model, data, tau, n);
}

/// Velocities, accelerations and the net force each body needs (`data.f`), base to tip. With
/// `VEL = false` the velocities are zero (`qd` is not read), with `ACC = false` so is `qdd`.
#[inline(always)]
fn forward_pass<const VEL: bool, const ACC: bool>(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    qdd: &[f64],
    n: usize,
) {
    let (mut v, mut a) = (Motion::zero(), gravity_acceleration(model));
    let joints = &model.joints()[..n];
    let inertias = &model.body_inertias()[..n];
    let frames = &data.parent_frames[..n];
    let forces = &mut data.f[..n];
    for i in 0..n {
        let (x, jt, inertia) = (&frames[i], joints[i].joint_type, &inertias[i]);
        let qddi = if ACC { qdd[i] } else { 0.0 };
        if VEL {
            // v_i = iX_λ v_λ + S qd_i;  a_i = iX_λ a_λ + S qdd_i + v_i × S qd_i (the S qd × S qd
            // part is zero, so the carried v may stand for v_i in the product).
            v = x.inv_act_motion(&v);
            a = carry_motion(x, &a, jt, qddi) + cross_subspace(&v, jt, qd[i]);
            add_subspace(&mut v, jt, qd[i]);
            forces[i] = inertia.mul_motion(&a) + v.cross_force(&inertia.mul_motion(&v));
        } else {
            a = carry_motion(x, &a, jt, qddi);
            forces[i] = inertia.mul_motion(&a);
        }
    }
}

/// The forward pass of `g(q)`: with `v = 0` and `qdd = 0` each body's acceleration is gravity
/// alone, `a_i = [R_0i^T (-g); 0]`, and its force `I_i a_i = [m a; h × a]`.
#[inline(always)]
fn gravity_forward_pass(model: &Model, data: &mut Data, n: usize) {
    let mut a = -model.gravity();
    let inertias = &model.body_inertias()[..n];
    let frames = &data.parent_frames[..n];
    let forces = &mut data.f[..n];
    for i in 0..n {
        a = mat_tr_vec(&frames[i].r, &a);
        let inertia = &inertias[i];
        forces[i] = Force::new(a * inertia.mass, cross3(&inertia.h, &a));
    }
}

/// Tip to base: project each body's force (with what its children pass on) onto the joint axis
/// and hand the rest to the parent, `tau_i = S_i^T f_i`, `f_λ += λX*_i f_i`.
#[inline(always)]
fn backward_pass(model: &Model, data: &Data, tau: &mut [f64], n: usize) {
    let joints = &model.joints()[..n];
    let frames = &data.parent_frames[..n];
    let forces = &data.f[..n];
    let tau = &mut tau[..n];
    let mut carried = Force::zero();
    for i in (0..n).rev() {
        let f = forces[i] + carried;
        tau[i] = project(joints[i].joint_type, &f);
        carried = frames[i].act_force(&f);
    }
}
