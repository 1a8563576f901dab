//! Forward dynamics `qdd = M^-1 (tau - C qd - g + J^T f_tool)` by the articulated-body algorithm
//! (ABA), in O(n) and without forming or inverting `M`. The kernel here is that of a serial chain;
//! every other model goes to `tree/aba.rs` (mimic joints: `tree/mimic.rs`).
//!
//! Source: Featherstone, *Rigid Body Dynamics Algorithms* (2008), Table 7.1, in its symbols, with
//! spatial vectors linear first:
//!
//! ```text
//! v_0 = 0
//! for i = 1..n:   v_i = iX_λ v_λ + S_i qd_i;   c_i = v_i × S_i qd_i
//!                 I^A_i = I_i;   p^A_i = v_i ×* I_i v_i - f_i^ext
//! for i = n..1:   U_i = I^A_i S_i;   D_i = S_i^T U_i;   u_i = tau_i - S_i^T p^A_i
//!                 if i has a parent:
//!                     I^a = I^A_i - U_i D_i^-1 U_i^T;   p^a = p^A_i + I^a c_i + U_i D_i^-1 u_i
//!                     I^A_λ += λX*_i I^a iX_λ;          p^A_λ += λX*_i p^a
//! (with a joint's drive: D_i += armature_i,   u_i -= tau_f,i(qd_i), Featherstone 2008, sec. 7.3)
//! a_0 = -a_g
//! for i = 1..n:   a' = iX_λ a_λ + c_i;   qdd_i = D_i^-1 (u_i - U_i^T a');   a_i = a' + S_i qdd_i
//! ```
//!
//! Optimisations relative to the book-literal [`super::reference::aba`]:
//! - poses and 3x3 blocks instead of 6x6 matrices; `S_i` along z written out (`U_i` is a block
//!   column of `I^A_i`, `D_i` one of its entries);
//! - for chains up to [`LOW_RANK_MAX`] joints `I^A_i` is kept as a rigid composite minus rank-one
//!   terms (`articulate_low_rank`): moving it to the parent is one rigid-inertia transform and one
//!   force transform a term, not a 6x6 congruence; longer chains use 3x3 blocks
//!   (`articulate_blocks`);
//! - `1 / D_i` is computed once (one division a joint, off the passes' dependency chains);
//! - pass 2 leaves `U_i` in the parent's frame and `u_i - U_i · c_i`, so pass 3 needs no motion
//!   transform on its chain; the first joint is seen from the second's frame (one force transform
//!   instead of moving every term and the composite);
//! - `c_1 = 0` and `a'_1` is gravity rotated (the first body moves with its joint alone);
//! - constant-`n` copies for the common chain lengths and an AVX2/FMA copy, as in the RNEA.

use crate::data::Data;
use crate::error::{Error, Result};
use crate::model::{JointType, Model};
use crate::spatial::{mat_tr_vec, ArticulatedInertia, Force, Motion, RigidInertia, Se3, Vec3};

use super::{
    add_subspace, along, check_inputs, check_out, check_result, check_wrench, cross_subspace,
    inertia_times_subspace, place_frames, project, tool_wrench_in_last_frame,
};

/// Joint accelerations `qdd` (m/s^2 or rad/s^2) into `qdd` (`n` values) for torques `tau` (N or N m)
/// at state `(q, qd)`, with an optional tool wrench `f_tool` (as in [`super::rnea()`]). The joints'
/// friction is subtracted from `tau` and their rotor armature added to the inertia, so
/// `aba(q, qd, rnea(q, qd, qdd)) = qdd`.
pub fn aba(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    f_tool: Option<&[f64]>,
    qdd: &mut [f64],
) -> Result<()> {
    check_inputs(model, data, &[("q", q), ("qd", qd), ("tau", tau)])?;
    let w = check_wrench(f_tool)?;
    check_out("qdd", qdd, model.n())?;
    aba_unchecked(model, data, q, qd, tau, w.as_ref(), qdd)?;
    check_result("qdd", qdd)
}

/// [`aba`] without input checks; fails only if an articulated inertia `D_i` (or a pivot of `M`)
/// is not positive. A chain takes the chain kernel below, any other model the tree algorithm
/// (`super::tree::aba`: the tree ABA, or with mimic joints the reduced system's Cholesky solve).
#[inline(always)]
pub(crate) fn aba_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    f_tool: Option<&Force>,
    qdd: &mut [f64],
) -> Result<()> {
    if model.is_chain() {
        aba_chain_unchecked(model, data, q, qd, tau, f_tool, qdd)
    } else {
        super::tree::aba(model, data, q, qd, tau, f_tool, qdd)
    }
}

crate::cpu::multiversion! {
/// [`aba_unchecked`] of a chain (`model.is_chain()`).
fn aba_chain_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    f_tool: Option<&Force>,
    qdd: &mut [f64],
) -> Result<()> {
    // The common chain lengths get a copy with `n` a constant: their loops unroll, the low-rank
    // terms stay in registers, and no bound is checked at run time.
    crate::cpu::with_const_n!(model.n(), n => aba_n(model, data, q, qd, tau, f_tool, qdd, n))
}
}

/// The body of [`aba_unchecked`] for a chain of `n = model.n()` joints.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn aba_n(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    f_tool: Option<&Force>,
    qdd: &mut [f64],
    n: usize,
) -> Result<()> {
    let joints = &model.joints()[..n];
    let inertias = &model.body_inertias()[..n];
    place_frames(model, &mut data.parent_frames[..n], &q[..n]);
    let (qd, tau, qdd) = (&qd[..n], &tau[..n], &mut qdd[..n]);
    // Pass 1: velocities, velocity-product accelerations c_i (in data.c) and bias forces p^A_i
    // (in data.p_a).
    {
        let frames = &data.parent_frames[..n];
        let (cs, ps) = (&mut data.c[..n], &mut data.p_a[..n]);
        // The first body moves with its joint alone: v_1 = S qd_1, c_1 = 0.
        let mut v = along(joints[0].joint_type, qd[0]);
        cs[0] = Motion::zero();
        ps[0] = v.cross_force(&inertias[0].mul_motion(&v));
        for i in 1..n {
            let jt = joints[i].joint_type;
            v = frames[i].inv_act_motion(&v);
            // c_i = v_i × S qd_i (the S qd × S qd part is zero).
            cs[i] = cross_subspace(&v, jt, qd[i]);
            add_subspace(&mut v, jt, qd[i]);
            ps[i] = v.cross_force(&inertias[i].mul_motion(&v));
        }
    }
    if let Some(w) = f_tool {
        let fw = tool_wrench_in_last_frame(model, &data.parent_frames, w);
        data.p_a[n - 1] -= fw;
    }
    // Pass 2: articulated-body inertias and bias forces, tip to base.
    if n <= LOW_RANK_MAX {
        articulate_low_rank(model, data, qd, tau, n)?;
    } else {
        articulate_blocks(model, data, qd, tau, n)?;
    }
    // Pass 3: accelerations, base to tip.
    let frames = &data.parent_frames[..n];
    let (cs, us, ds, uss) = (
        &data.c[..n],
        &data.u[..n],
        &data.d_inv[..n],
        &data.u_scalar[..n],
    );
    // qdd_i = (u_i - U_i · (iX_λ a_λ + c_i)) / D_i. Pass 2 left U_i in the parent's frame for
    // i > 1 (U_i · iX_λ a_λ = λX*_i U_i · a_λ) and u_i - U_i · c_i in data.u_scalar, so each
    // qdd_i needs only a_λ, and the motion transform of a is off the chain from one joint to the
    // next. For the first joint a'_1 = 1X_0 a_0: a_0 = -a_g is linear and c_1 = 0.
    let mut a = Motion::new(mat_tr_vec(&frames[0].r, &-model.gravity()), Vec3::zeros());
    let qdd_0 = (uss[0] - a.dot(&us[0])) * ds[0];
    qdd[0] = qdd_0;
    add_subspace(&mut a, joints[0].joint_type, qdd_0);
    for i in 1..n {
        let qdd_i = (uss[i] - a.dot(&us[i])) * ds[i];
        qdd[i] = qdd_i;
        a = frames[i].inv_act_motion(&a) + cs[i];
        add_subspace(&mut a, joints[i].joint_type, qdd_i);
    }
    Ok(())
}

/// Chains up to this long keep the articulated inertias in low-rank form ([`articulate_low_rank`]);
/// longer ones as 6x6 blocks ([`articulate_blocks`]), whose cost per joint does not grow with n.
const LOW_RANK_MAX: usize = 12;

/// Pass 2 with each `I^A_i` a 6x6 matrix in 3x3 blocks, moved to the parent by a congruence
/// ([`crate::spatial::Se3::act_articulated`]). Fills `data.u`, `data.d_inv`, `data.u_scalar` (as
/// [`crate::data::Data`] describes them).
#[inline(always)]
fn articulate_blocks(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    tau: &[f64],
    n: usize,
) -> Result<()> {
    // Kept as a separate copy for speed: pass 2 has two forms, this one for long chains and
    // `articulate_low_rank` for short ones (LOW_RANK_MAX), with the same signature and the same
    // pivot of each joint (D_i checked, u_i) but different inner loops, each written for the
    // chains it serves and inlined into the constant-n copies. Both are tested (tests/dynamics.rs):
    // against the RNEA and the CRBA route on short and long chains (aba_inverts_rnea), the short
    // form also against the reference ABA (fast_kernels_match_the_reference).
    let joints = &model.joints()[..n];
    let armatures = &model.armatures()[..n];
    let ideal = model.ideal_drives();
    for (ia, inertia) in data.abi[..n].iter_mut().zip(model.body_inertias()) {
        *ia = ArticulatedInertia::from_rigid(inertia);
    }
    {
        let frames = &data.parent_frames[..n];
        let (cs, ps, ias) = (&data.c[..n], &mut data.p_a[..n], &mut data.abi[..n]);
        let (us, ds, uss) = (
            &mut data.u[..n],
            &mut data.d_inv[..n],
            &mut data.u_scalar[..n],
        );
        for i in (0..n).rev() {
            let jt = joints[i].joint_type;
            let ia = &ias[i];
            // U = I^A S: the block column of the joint's axis.
            let u = match jt {
                JointType::Revolute => {
                    Force::new(ia.b.column(2).into_owned(), ia.c.column(2).into_owned())
                }
                JointType::Prismatic => {
                    Force::new(ia.a.column(2).into_owned(), ia.b.row(2).transpose())
                }
            };
            let d = project(jt, &u) + armatures[i];
            if !(d > 0.0 && d.is_finite()) {
                return Err(Error::Numerical {
                    reason: format!(
                        "articulated inertia of joint {i} is {d}, not positive: the bodies from \
                         joint {i} on are too light for double precision"
                    ),
                });
            }
            let friction = if ideal {
                0.0
            } else {
                joints[i].drive.friction(qd[i])
            };
            let u_i = tau[i] - friction - project(jt, &ps[i]);
            let inv_d = 1.0 / d;
            us[i] = u;
            ds[i] = inv_d;
            uss[i] = u_i;
            if i > 0 {
                // Remove what joint i absorbs, then hand the rest to the parent.
                let ia_rest = ia.sub_outer(&u, d);
                let pa = ps[i] + ia_rest.mul_motion(&cs[i]) + u * (u_i * inv_d);
                let x = &frames[i];
                // for pass 3: U_i in the parent's frame and u_i - U_i · c_i
                us[i] = x.act_force(&u);
                uss[i] = u_i - cs[i].dot(&u);
                let ia_parent = x.act_articulated(&ia_rest);
                let pa_parent = x.act_force(&pa);
                ias[i - 1] += ia_parent;
                ps[i - 1] += pa_parent;
            }
        }
    }
    Ok(())
}

/// Pass 2 with each articulated inertia kept as a rigid composite minus rank-one terms,
/// `I^A_i = I^c_i - sum_k y_k y_k^T / D_k`: in a chain, `I^A_i = I_i + λX*(I^A_{i+1} -
/// U_{i+1} U_{i+1}^T / D_{i+1}) X^-1`, so moving it to the parent frame needs only one rigid-body
/// inertia transform and one force transform per term (24 products), not a 6x6 congruence. The
/// terms grow by one a joint; for the short chains it is used on this is the cheaper form.
/// Fills `data.u`, `data.d_inv`, `data.u_scalar` as [`articulate_blocks`] does.
#[inline(always)]
fn articulate_low_rank(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    tau: &[f64],
    n: usize,
) -> Result<()> {
    // Kept as a separate copy for speed, beside `articulate_blocks` (see there): the short
    // chains' form, whose composite and terms stay in registers in the constant-n copies.
    let joints = &model.joints()[..n];
    let inertias = &model.body_inertias()[..n];
    let armatures = &model.armatures()[..n];
    let ideal = model.ideal_drives();
    let frames = &data.parent_frames[..n];
    let (cs, ps) = (&data.c[..n], &data.p_a[..n]);
    let (us, ds, uss) = (
        &mut data.u[..n],
        &mut data.d_inv[..n],
        &mut data.u_scalar[..n],
    );
    let (terms, weights) = (&mut data.terms[..n], &mut data.weights[..n]);
    let mut composite = RigidInertia::zero();
    let mut carried_p = Force::zero();
    let mut k = 0;
    for i in (0..n).rev() {
        let jt = joints[i].joint_type;
        composite += inertias[i];
        let pa = ps[i] + carried_p;
        // U = I^A S = I^c S - sum_k y_k (S^T y_k) / D_k.
        let mut u = inertia_times_subspace(&composite, jt);
        for (y, w) in terms[..k].iter().zip(&weights[..k]) {
            u -= *y * (w * project(jt, y));
        }
        let d = project(jt, &u) + armatures[i];
        if !(d > 0.0 && d.is_finite()) {
            return Err(not_positive(i, d));
        }
        let friction = if ideal {
            0.0
        } else {
            joints[i].drive.friction(qd[i])
        };
        let u_i = tau[i] - friction - project(jt, &pa);
        // 1 / D once: the divisions would sit on the dependency chains of both passes.
        let inv_d = 1.0 / d;
        us[i] = u;
        ds[i] = inv_d;
        uss[i] = u_i;
        if i > 0 {
            // p^a = p^A + I^a c + U u / D, with I^a = I^A - U U^T / D.
            let c = &cs[i];
            let cu = c.dot(&u);
            // for pass 3: u_i - U_i · c_i (U_i in the parent's frame is set below)
            uss[i] = u_i - cu;
            let mut ia_c = composite.mul_motion(c) - u * (cu * inv_d);
            for (y, w) in terms[..k].iter().zip(&weights[..k]) {
                ia_c -= *y * (w * c.dot(y));
            }
            let pa_rest = pa + ia_c + u * (u_i * inv_d);
            terms[k] = u;
            weights[k] = inv_d;
            k += 1;
            let x = &frames[i];
            if i == 1 {
                // The first joint is seen from here rather than moving everything into its frame:
                // with s = 1X_0 S_0 (its axis in this frame), S_0^T λX*_1 f = s · f, so
                // U_0 = I_0 S_0 + λX*_1 (I^a_1 s) and u_0 = tau_0 - S_0^T p_0 - s · p^a_1: one
                // force transform instead of one a term, an inertia transform and one more.
                let jt0 = joints[0].joint_type;
                let s = subspace_in_child(x, jt0);
                let mut ia_s = composite.mul_motion(&s);
                for (y, w) in terms[..k].iter().zip(&weights[..k]) {
                    ia_s -= *y * (w * s.dot(y));
                }
                us[1] = x.act_force(&u);
                let u0 = inertia_times_subspace(&inertias[0], jt0) + x.act_force(&ia_s);
                let d0 = project(jt0, &u0) + armatures[0];
                if !(d0 > 0.0 && d0.is_finite()) {
                    return Err(not_positive(0, d0));
                }
                let friction0 = if ideal {
                    0.0
                } else {
                    joints[0].drive.friction(qd[0])
                };
                us[0] = u0;
                ds[0] = 1.0 / d0;
                uss[0] = tau[0] - friction0 - project(jt0, &ps[0]) - s.dot(&pa_rest);
                return Ok(());
            }
            // Everything into the parent's frame.
            for y in terms[..k].iter_mut() {
                *y = x.act_force(y);
            }
            us[i] = terms[k - 1];
            composite = x.act_inertia(&composite);
            carried_p = x.act_force(&pa_rest);
        }
    }
    Ok(())
}

/// `X^-1 S`: the unit twist of the parent joint (along its z axis) in the coordinates of the child
/// frame `x` = `T_parent_child`: angular part `R^T z`, linear part `R^T (-p × z)` (revolute), or
/// linear part `R^T z` (prismatic).
#[inline(always)]
fn subspace_in_child(x: &Se3, jt: JointType) -> Motion {
    let r = &x.r;
    let z_in_child = Vec3::new(r[(2, 0)], r[(2, 1)], r[(2, 2)]);
    match jt {
        JointType::Revolute => {
            // -p × z = (-p_y, p_x, 0)
            let (a, b) = (-x.p[1], x.p[0]);
            let v = Vec3::new(
                r[(1, 0)].mul_add(b, r[(0, 0)] * a),
                r[(1, 1)].mul_add(b, r[(0, 1)] * a),
                r[(1, 2)].mul_add(b, r[(0, 2)] * a),
            );
            Motion::new(v, z_in_child)
        }
        JointType::Prismatic => Motion::new(z_in_child, Vec3::zeros()),
    }
}

#[cold]
#[inline(never)]
pub(crate) fn not_positive(i: usize, d: f64) -> Error {
    Error::Numerical {
        reason: format!(
            "articulated inertia of joint {i} is {d}, not positive: the bodies from joint {i} on \
             are too light for double precision"
        ),
    }
}
