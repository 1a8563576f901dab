//! The joint-space mass matrix `M(q)` by the composite-rigid-body algorithm (CRBA). The kernel here
//! is that of a serial chain; every other model goes to `tree/crba.rs` (branch-induced sparsity),
//! with mimic joints reduced as `tree/mimic.rs` describes.
//!
//! Source: Featherstone, *Rigid Body Dynamics Algorithms* (2008), Table 6.2, in its symbols (`H` is
//! the book's name for `M`), with spatial vectors linear first:
//!
//! ```text
//! I^c_i = I_i                                         for every body
//! for i = n..1:   I^c_λ += λX*_i I^c_i iX_λ          (if i has a parent)
//!                 F = I^c_i S_i;   H_ii = S_i^T F
//!                 j = i
//!                 while j has a parent:  F = λX*_j F;  j = λ(j);  H_ij = H_ji = S_j^T F
//! ```
//!
//! The composite inertia of a rigid subtree is itself a rigid-body inertia, so `I^c` is kept as
//! (mass, first moment, rotational inertia) and moved between frames by `Se3::act_inertia`; in a
//! chain it is carried from each body to its parent, never stored.
//! Each joint's rotor adds its reflected inertia (armature, `gear_ratio^2 rotor_inertia`) to `H_ii`.
//!
//! Optimisations relative to the book-literal [`super::reference::crba`]:
//! - `I^c` is a rigid-body inertia (10 numbers) moved by `Se3::act_inertia`, not a 6x6 congruence;
//!   in a chain it is carried from child to parent, never stored per body;
//! - `F = I^c_i S_i` and `S^T F` are written out for an axis along z (`inertia_times_subspace`,
//!   `project`);
//! - the last step of each column down to the first joint only forms the component that joint
//!   takes (`project_through`), and `H_00` adds what the subtree adds to it without moving the whole
//!   composite into the first frame (`projected_through`);
//! - constant-`n` copies for the common chain lengths and an AVX2/FMA copy, as in the RNEA.

use crate::data::Data;
use crate::error::Result;
use crate::model::Model;

use crate::model::JointType;
use crate::spatial::{Force, RigidInertia, Se3, Vec3};

use super::{check_inputs, check_out, check_result, inertia_times_subspace, place_frames, project};

/// The mass matrix `M(q)` (n x n, row-major, symmetric positive definite; kg, kg m or kg m^2),
/// rotor armature included on the diagonal, into `out` (`n * n` values).
pub fn mass_matrix(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) -> Result<()> {
    check_inputs(model, data, &[("q", q)])?;
    check_out("out", out, model.n() * model.n())?;
    crba_unchecked(model, data, q, out);
    check_result("M", out)
}

/// [`mass_matrix`] without checks: the chain kernel below for a chain, the tree algorithm
/// (`super::tree::crba`) for any other model.
#[inline(always)]
pub(crate) fn crba_unchecked(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) {
    if model.is_chain() {
        crba_chain_unchecked(model, data, q, out)
    } else {
        super::tree::crba(model, data, q, out)
    }
}

crate::cpu::multiversion! {
/// [`crba_unchecked`] of a chain (`model.is_chain()`).
fn crba_chain_unchecked(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) {
    crate::cpu::with_const_n!(model.n(), n => crba_n(model, data, q, out, n))
}
}

/// The body of [`crba_unchecked`] for a chain of `n = model.n()` joints.
#[inline(always)]
fn crba_n(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64], n: usize) {
    let joints = &model.joints()[..n];
    let armatures = &model.armatures()[..n];
    let inertias = &model.body_inertias()[..n];
    place_frames(model, &mut data.parent_frames[..n], &q[..n]);
    let frames = &data.parent_frames[..n];
    let out = &mut out[..n * n];
    // The composite inertia of the subtree from body i on, carried from tip to base:
    // I^c_i = I_i + λX*_{i+1} I^c_{i+1} iX_λ (in a chain each body has one child).
    let mut composite = RigidInertia::zero();
    // What the subtree from body 1 on adds to H_00 (found without moving the whole composite).
    let mut h00_from_children = 0.0;
    for i in (0..n).rev() {
        if i == 0 {
            // H_00 = S_0^T (I_0 + λX*_1 I^c_1 iX_λ) S_0.
            let jt = joints[0].joint_type;
            let own = project(jt, &inertia_times_subspace(&inertias[0], jt));
            out[0] = own + h00_from_children + armatures[0];
            break;
        }
        composite += inertias[i];
        // F = I^c_i S_i; H_ii = S_i^T F.
        let mut f = inertia_times_subspace(&composite, joints[i].joint_type);
        out[i * n + i] = project(joints[i].joint_type, &f) + armatures[i];
        // Carry F down to each ancestor k: H_ik = H_ki = S_k^T F (the last step only the
        // component S_k picks).
        for k in (0..i).rev() {
            let h = if k == 0 {
                project_through(&frames[1], &f, joints[0].joint_type)
            } else {
                f = frames[k + 1].act_force(&f);
                project(joints[k].joint_type, &f)
            };
            out[i * n + k] = h;
            out[k * n + i] = h;
        }
        if i > 1 {
            composite = frames[i].act_inertia(&composite);
        } else {
            h00_from_children = projected_through(&frames[1], &composite, joints[0].joint_type);
        }
    }
}

/// `S^T (X* I X^-1) S`: a rigid-body inertia moved by `X` (into the parent's frame) and seen by
/// the parent's joint. For a prismatic joint it is the total mass (a translation does not change
/// it). For a revolute one it is the zz entry of `Ibar_A` (see `Se3::act_inertia`):
/// `r_2^T Ibar r_2 - 2 p_z h'_z - m p_z^2 + 2 h'·p + m p·p`, with `r_2` the last row of `R` and
/// `h' = R h`.
#[inline(always)]
fn projected_through(x: &Se3, i: &RigidInertia, jt: JointType) -> f64 {
    match jt {
        JointType::Prismatic => i.mass,
        JointType::Revolute => {
            let r2 = Vec3::new(x.r[(2, 0)], x.r[(2, 1)], x.r[(2, 2)]);
            let hr = x.r * i.h;
            let p = &x.p;
            r2.dot(&(i.ibar * r2)) - 2.0 * p[2] * hr[2] - i.mass * p[2] * p[2]
                + 2.0 * hr.dot(p)
                + i.mass * p.dot(p)
        }
    }
}

/// `S^T (X* f)`: the component of a force moved by `X` (into the parent's frame) that the parent's
/// joint takes, without forming the rest: the z moment `(R n)_z + (p × R f)_z` (revolute) or the
/// z force `(R f)_z` (prismatic).
#[inline(always)]
fn project_through(x: &Se3, f: &Force, jt: JointType) -> f64 {
    let r = &x.r;
    let row = |k: usize, v: &Vec3| r[(k, 0)] * v[0] + r[(k, 1)] * v[1] + r[(k, 2)] * v[2];
    match jt {
        JointType::Revolute => row(2, &f.n) + x.p[0] * row(1, &f.f) - x.p[1] * row(0, &f.f),
        JointType::Prismatic => row(2, &f.f),
    }
}
