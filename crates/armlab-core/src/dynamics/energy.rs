//! Kinetic and potential energy of the chain (any other model: `tree/energy.rs`, on the full state
//! of `tree/mimic.rs`).
//!
//! Source: Featherstone, *Rigid Body Dynamics Algorithms* (2008), sec. 2.13: the kinetic energy of
//! a body with twist `v` and spatial inertia `I` is `1/2 v^T I v`; summed over the bodies it equals
//! `1/2 qd^T M(q) qd` (with the rotors' `1/2 armature_i qd_i^2` added, as `M` carries the
//! armature). The potential energy is that of every body's mass in the uniform gravity
//! field `g` of frame 0, `V = -sum_i m_i g · c_i` with `c_i` the centre of mass in frame 0 (so its
//! zero is a body at the frame-0 origin), and `g(q) = dV/dq` (Spong, Hutchinson and Vidyasagar 2006, ch. 7).

use crate::data::Data;
use crate::error::Result;
use crate::model::Model;
use crate::spatial::Motion;

use super::{along, check_inputs, check_result, place_joints, place_parent_frames};

/// Kinetic energy `T = 1/2 qd^T M(q) qd` (J), the rotors' `1/2 armature qd^2` included.
pub fn kinetic_energy(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> Result<f64> {
    check_inputs(model, data, &[("q", q), ("qd", qd)])?;
    let t = kinetic_unchecked(model, data, q, qd);
    check_result("kinetic energy", &[t])?;
    Ok(t)
}

/// Potential energy `V = -sum_i m_i g · c_i(q)` (J), zero for masses at the frame-0 origin.
pub fn potential_energy(model: &Model, data: &mut Data, q: &[f64]) -> Result<f64> {
    check_inputs(model, data, &[("q", q)])?;
    let v = potential_unchecked(model, data, q);
    check_result("potential energy", &[v])?;
    Ok(v)
}

/// [`kinetic_energy`] without checks (a model that is not a chain: `super::tree::kinetic`).
#[inline(always)]
pub(crate) fn kinetic_unchecked(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    if model.is_chain() {
        kinetic_chain(model, data, q, qd)
    } else {
        super::tree::kinetic(model, data, q, qd)
    }
}

/// [`kinetic_unchecked`] of a chain.
fn kinetic_chain(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    place_parent_frames(model, data, q);
    let mut v = Motion::zero();
    let mut t = 0.0;
    for (i, j) in model.joints().iter().enumerate() {
        // v_i = iX_λ v_λ + S_i qd_i;  T += 1/2 v_i · I_i v_i.
        v = data.parent_frames[i].inv_act_motion(&v) + along(j.joint_type, qd[i]);
        t += 0.5 * v.dot(&model.body_inertias()[i].mul_motion(&v));
        t += 0.5 * j.drive.armature() * qd[i] * qd[i];
    }
    t
}

/// [`potential_energy`] without checks (a model that is not a chain: `super::tree::potential`).
#[inline(always)]
pub(crate) fn potential_unchecked(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    if model.is_chain() {
        potential_chain(model, data, q)
    } else {
        super::tree::potential(model, data, q)
    }
}

/// [`potential_unchecked`] of a chain.
fn potential_chain(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    place_joints(model, data, q);
    let g = model.gravity();
    model
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| -j.body.mass * g.dot(&data.joint_frames[i].transform_point(&j.body.com)))
        .sum()
}
