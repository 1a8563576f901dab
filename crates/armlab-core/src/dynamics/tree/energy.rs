//! Kinetic and potential energy of a kinematic tree, on every joint.
//!
//! Source: Featherstone, *Rigid Body Dynamics Algorithms* (2008), sec. 2.13: the kinetic energy of
//! a body with twist `v_i` and spatial inertia `I_i` is `1/2 v_i^T I_i v_i`, each `v_i` from its
//! parent's (`v_i = iX_λ(i) v_λ(i) + S_i qd_i`, Table 5.1), plus each rotor's
//! `1/2 armature_i qd_i^2`; the potential energy is `V = -sum_i m_i g · c_i` with `c_i` the centre
//! of mass in frame 0 (Spong, Hutchinson and Vidyasagar 2006, ch. 7). The chain's copies are in
//! `crate::dynamics::energy`.

use crate::data::Data;
use crate::model::Model;
use crate::spatial::Motion;

use super::super::{along, place_frames};
use super::place_tree_joints;

/// `T = sum_i 1/2 v_i · I_i v_i + 1/2 armature_i qd_i^2` at the full state (`nb` values each).
pub(crate) fn kinetic_full(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    place_frames(model, &mut data.parent_frames, q);
    let mut t = 0.0;
    for (i, j) in model.joints().iter().enumerate() {
        // v_i = iX_λ v_λ + S_i qd_i;  T += 1/2 v_i · I_i v_i.
        let v_l = j.parent.map_or(Motion::zero(), |p| data.v[p]);
        let v = data.parent_frames[i].inv_act_motion(&v_l) + along(j.joint_type, qd[i]);
        data.v[i] = v;
        t += 0.5 * v.dot(&model.body_inertias()[i].mul_motion(&v));
        t += 0.5 * j.drive.armature() * qd[i] * qd[i];
    }
    t
}

/// `V = -sum_i m_i g · c_i(q)` at the full state `q` (`nb` values).
pub(crate) fn potential_full(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    place_tree_joints(model, data, q);
    let g = model.gravity();
    model
        .joints()
        .iter()
        .enumerate()
        .map(|(i, j)| -j.body.mass * g.dot(&data.joint_frames[i].transform_point(&j.body.com)))
        .sum()
}
