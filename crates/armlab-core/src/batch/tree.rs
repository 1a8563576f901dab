//! The four-state RNEA of a kinematic tree: `crate::dynamics::tree::rnea` (Featherstone 2008,
//! Table 5.1 with the parent `λ(i)` of every body; mimic joints reduced as `tree/mimic.rs`
//! states) on [`LANES`] states side by side, with the arithmetic of [`super::lanes`].
//!
//! It has the structure of the chain's `super::kernels::rnea_lanes_unchecked`, and differs from
//! it only where a tree must, as the one-state tree kernel differs from the chain's: each body
//! reads its parent's velocity and acceleration from `data.v4`, `data.a4` (base: at rest,
//! accelerating by `-a_g`) instead of a register, and adds its force into its parent's slot of
//! `data.f4` (children in reverse topological order, as the one-state backward pass does) instead
//! of carrying it. `g(q)` has the one-state kernel's own pass (`a_i = R_i^T a_λ(i)`,
//! `f_i = [m a_i; h × a_i]`).
//!
//! A model with mimic joints is folded into the loads and the stores: joint `i`'s value of each
//! state is read as `multiplier q_k + offset` of its coordinate `k` (and `multiplier qd_k + 0`,
//! `multiplier qdd_k + 0`), the operations of `Model::expand`; its torques are kept in `data.tau4`
//! and reduced afterwards as `Model::reduce` does (`tau_k = 0 + sum_i multiplier_i tau_i` over the
//! joints `i` of coordinate `k`, ascending). Every operation, the fused multiply-adds included,
//! is the one-state kernel's in the same order, so a batch gives the one-state results bit for
//! bit (the tests check it); only every number is an [`F4`].

use crate::data::Data;
use crate::model::Model;

use super::lanes::{
    cross3_fused, inertia_mul_motion, parent_frame4, scale3, splat3, Force4, Motion4, F4,
};
#[cfg(doc)]
use super::LANES;

crate::cpu::multiversion! {
/// `crate::dynamics::tree::rnea` of [`LANES`] states at once, without a tool wrench and without
/// the drives: `q`, and `qd`, `qdd` unless `None` (zeros), are [`LANES`] rows of `n` values (the
/// independent coordinates); `tau` receives [`LANES`] rows of `n` torques. Uses `data.frames4`,
/// `data.v4`, `data.a4`, `data.f4` and, with mimic joints, `data.tau4`.
pub(crate) fn rnea_tree_lanes_unchecked(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    tau: &mut [f64],
) {
    if model.has_mimic() {
        rnea_tree4::<true>(model, data, q, qd, qdd, tau);
    } else {
        rnea_tree4::<false>(model, data, q, qd, qdd, tau);
    }
}
}

/// The body of [`rnea_tree_lanes_unchecked`], with (`MIMIC`) or without the coupling `G q + b`.
#[inline(always)]
fn rnea_tree4<const MIMIC: bool>(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    tau: &mut [f64],
) {
    let nb = model.nb();
    let frames = &mut data.frames4[..nb];
    for (i, (x, j)) in frames.iter_mut().zip(model.joints()).enumerate() {
        *x = parent_frame4(j, load::<MIMIC>(model, q, i, true));
    }
    // One forward pass per case, so that no branch on the inputs is left in the loop.
    match (qd, qdd) {
        (Some(qd), Some(qdd)) => forward_pass4::<true, true, MIMIC>(model, data, qd, qdd),
        (Some(qd), None) => forward_pass4::<true, false, MIMIC>(model, data, qd, qd),
        (None, Some(qdd)) => forward_pass4::<false, true, MIMIC>(model, data, qdd, qdd),
        (None, None) => gravity_forward_pass4(model, data),
    }
    backward_pass4::<MIMIC>(model, data, tau);
    if MIMIC {
        reduce4(model, data, tau);
    }
}

/// Joint `i`'s value of [`LANES`] rows of `n` independent coordinates: the value itself, or with
/// mimic joints `multiplier x_k + offset` (`offsets`, positions) or `multiplier x_k + 0` (rates,
/// accelerations), as `Model::expand` computes it.
#[inline(always)]
fn load<const MIMIC: bool>(model: &Model, x: &[f64], i: usize, offsets: bool) -> F4 {
    let n = model.n();
    if MIMIC {
        let c = &model.couplings()[i];
        let b = if offsets { c.offset } else { 0.0 };
        F4::splat(c.multiplier) * F4::gather(x, n, c.index) + F4::splat(b)
    } else {
        F4::gather(x, n, i)
    }
}

/// The forward pass of [`LANES`] states: each body's velocity, acceleration and net force
/// (`data.v4`, `data.a4`, `data.f4`) from its parent's, base to tips. With `VEL = false` the
/// velocities are zero (`qd` is not read), with `ACC = false` so is `qdd` (the one-state kernel
/// adds `S 0`, and so does this one).
#[inline(always)]
fn forward_pass4<const VEL: bool, const ACC: bool, const MIMIC: bool>(
    model: &Model,
    data: &mut Data,
    qd: &[f64],
    qdd: &[f64],
) {
    let nb = model.nb();
    let a_0 = Motion4 {
        v: splat3(&-model.gravity()),
        ..Motion4::default()
    };
    let joints = &model.joints()[..nb];
    let inertias = &model.body_inertias()[..nb];
    let frames = &data.frames4[..nb];
    let vs = &mut data.v4[..nb];
    let accs = &mut data.a4[..nb];
    let forces = &mut data.f4[..nb];
    for i in 0..nb {
        let (x, j, inertia) = (&frames[i], &joints[i], &inertias[i]);
        let jt = j.joint_type;
        let qddi = if ACC {
            load::<MIMIC>(model, qdd, i, false)
        } else {
            F4::zero()
        };
        // The parent's motion (the base: at rest, accelerating by -a_g).
        let (v_l, a_l) = match j.parent {
            Some(p) => (vs[p], accs[p]),
            None => (Motion4::default(), a_0),
        };
        let mut a = x.inv_act_motion(&a_l);
        a.add_subspace(jt, qddi);
        if VEL {
            // v_i = iX_λ v_λ + S qd_i;  a_i = iX_λ a_λ + S qdd_i + v_i × S qd_i (the carried v
            // stands for v_i in the product, as in the one-state kernel).
            let qdi = load::<MIMIC>(model, qd, i, false);
            let mut v = x.inv_act_motion(&v_l);
            a = a + v.cross_subspace(jt, qdi);
            v.add_subspace(jt, qdi);
            forces[i] =
                inertia_mul_motion(inertia, &a) + v.cross_force(&inertia_mul_motion(inertia, &v));
            vs[i] = v;
        } else {
            forces[i] = inertia_mul_motion(inertia, &a);
        }
        accs[i] = a;
    }
}

/// The forward pass of `g(q)` on [`LANES`] states: `a_i = R_i^T a_λ(i)` (gravity alone, kept in
/// `data.a4[i].v`) and `f_i = [m a_i; h × a_i]`.
#[inline(always)]
fn gravity_forward_pass4(model: &Model, data: &mut Data) {
    let nb = model.nb();
    let minus_g = splat3(&-model.gravity());
    let joints = &model.joints()[..nb];
    let inertias = &model.body_inertias()[..nb];
    let frames = &data.frames4[..nb];
    let accs = &mut data.a4[..nb];
    let forces = &mut data.f4[..nb];
    for i in 0..nb {
        let a_l = joints[i].parent.map_or(minus_g, |p| accs[p].v);
        let a = frames[i].r.tr_mul_fused(&a_l);
        let inertia = &inertias[i];
        forces[i] = Force4 {
            f: scale3(&a, inertia.mass),
            n: cross3_fused(&splat3(&inertia.h), &a),
        };
        accs[i].v = a;
    }
}

/// Tips to base on [`LANES`] states: `tau_i = S_i^T f_i` (into `tau`, rows of `n = nb` values, or
/// `data.tau4` with mimic joints) and `f_λ(i) += λ(i)X*_i f_i`.
#[inline(always)]
fn backward_pass4<const MIMIC: bool>(model: &Model, data: &mut Data, tau: &mut [f64]) {
    let nb = model.nb();
    let joints = &model.joints()[..nb];
    let frames = &data.frames4[..nb];
    let forces = &mut data.f4[..nb];
    let tau4 = &mut data.tau4[..nb];
    for i in (0..nb).rev() {
        let f = forces[i];
        let t = f.project(joints[i].joint_type);
        if MIMIC {
            tau4[i] = t;
        } else {
            t.scatter(tau, nb, i);
        }
        if let Some(p) = joints[i].parent {
            forces[p] = forces[p] + frames[i].act_force(&f);
        }
    }
}

/// `tau = G^T tau_full` of [`LANES`] states, from `data.tau4` into rows of `n` values, in the
/// order of `Model::reduce`.
#[inline(always)]
fn reduce4(model: &Model, data: &Data, tau: &mut [f64]) {
    let n = model.n();
    tau[..super::LANES * n].iter_mut().for_each(|v| *v = 0.0);
    for (t, c) in data.tau4[..model.nb()].iter().zip(model.couplings()) {
        let sum = F4::gather(tau, n, c.index) + F4::splat(c.multiplier) * *t;
        sum.scatter(tau, n, c.index);
    }
}
