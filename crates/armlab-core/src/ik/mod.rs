//! Inverse kinematics: analytic solvers for known arm families, numeric solvers behind one trait.
//!
//! - [`prrr`]: the closed form of the PRRR family (the flagship arm of the design report): every
//!   branch of a full-pose target, position-only targets with one more scalar fixed, batches.
//! - [`numeric`]: damped least squares / Levenberg-Marquardt for any chain, with the damping schemes
//!   of Wampler, Chan and Sugihara, task weights, joint limits and seeded random restarts.
//! - [`task`]: named tasks (full pose, position, position plus tool axis, any weighted subset of the
//!   six axes) and their error vectors and Jacobians.
//!
//! Every solver returns an [`IkResult`]: an IK that finds no exact solution is not an error, it says
//! so in `success`, the residual per task axis and the `reason`. Only bad input (a target that is not
//! a rigid transform, NaN, wrong sizes) is an [`Error`].
//!
//! Targets are tool poses `T_0_P` (frame 0 to the tool point P, as returned by forward kinematics).
//! Residuals are `target - reached` in base axes, linear first: `[p* - p; log(R* R^T)]` (m, rad).

pub mod numeric;
pub mod prrr;
pub mod task;

use std::f64::consts::{PI, TAU};

use crate::error::{Error, Result};
use crate::model::{JointType, Model};
use crate::spatial::{log_so3, Mat3, Se3, Vec3};

pub use numeric::{Damping, LmSolver};
pub use prrr::{PositionConstraint, PrrrArm, PrrrSolver};
pub use task::{Task, TaskKind};

/// Largest deviation of a target's rotation from orthonormality (`max |R^T R - I|`) and of its
/// bottom row from `[0 0 0 1]` that is accepted as a rigid transform.
pub const RIGID_TOL: f64 = 1e-9;

/// Default tolerance of a solution: position error in m and orientation error in rad.
pub const DEFAULT_TOL: f64 = 1e-9;

/// One configuration an IK solver considered, with what it reaches.
#[derive(Debug, Clone, PartialEq)]
pub struct Candidate {
    /// Joint values (m for prismatic, rad for revolute joints).
    pub q: Vec<f64>,
    /// `[p* - p; log(R* R^T)]` in base axes (m, rad), whatever the task.
    pub residual: [f64; 6],
    /// `|p* - p|`, m.
    pub position_error: f64,
    /// The angle of `R* R^T`, rad.
    pub orientation_error: f64,
    /// Every joint within its limits.
    pub within_limits: bool,
    /// The residual of the task is within the tolerance (limits aside).
    pub exact: bool,
    /// Which branch, in words (for example `"sin(theta3) > 0"`), and any note on it.
    pub note: String,
}

/// What an IK solver found.
#[derive(Debug, Clone, PartialEq)]
pub struct IkResult {
    /// The best configuration: the first exact solution within the limits when there is one;
    /// otherwise the nearest candidate moved into the joint limits.
    pub q: Vec<f64>,
    /// Every distinct exact solution within the joint limits.
    pub solutions: Vec<Vec<f64>>,
    /// Every configuration considered (branches, nearest candidates), exact or not.
    pub candidates: Vec<Candidate>,
    /// True only when `q` reproduces the target within the tolerance and respects the limits.
    pub success: bool,
    /// Iterations used (numeric solvers; 0 for closed forms).
    pub iterations: usize,
    /// The residual of `q` per task axis (named by `axes`), m or rad.
    pub residual: Vec<f64>,
    /// Names of the task axes of `residual` (`"x"`, `"y"`, `"z"`, `"rx"`, `"ry"`, `"rz"`, ...).
    pub axes: Vec<&'static str>,
    /// `|p* - p|` of `q`, m.
    pub position_error: f64,
    /// Rotation angle between the target and the reached orientation at `q`, rad.
    pub orientation_error: f64,
    /// What happened, in words and numbers.
    pub reason: String,
    /// The solver that produced the result.
    pub method: String,
}

/// An inverse-kinematics solver for full-pose targets.
pub trait IkSolver: Sync {
    /// A short name of the method (for example `"analytic PRRR"`).
    fn name(&self) -> String;
    /// Solves for the tool pose `target` (`T_0_P`).
    fn solve(&self, model: &Model, target: &Se3) -> Result<IkResult>;
}

/// The solver armlab uses for `model`: the closed form when the model is a PRRR-family arm, else
/// Levenberg-Marquardt on the full pose with default settings.
pub fn default_solver(model: &Model) -> Box<dyn IkSolver> {
    match PrrrArm::from_model(model) {
        Ok(arm) => Box::new(PrrrSolver::new(arm)),
        Err(_) => Box::new(LmSolver::new(Task::pose())),
    }
}

/// Reads a row-major 4x4 target (16 values) and checks it is a rigid transform: finite, rotation
/// orthonormal with determinant +1 and bottom row `[0 0 0 1]`, both to [`RIGID_TOL`].
pub fn target_from_row_major(what: &str, m: &[f64]) -> Result<Se3> {
    if m.len() != 16 {
        return Err(Error::DimensionMismatch {
            what: what.to_string(),
            expected: "a 4x4 matrix (16 values)".to_string(),
            got: format!("{} values", m.len()),
        });
    }
    if let Some(k) = m.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFinite {
            what: format!("{what}[{}]", k / 4),
            index: k % 4,
            value: m[k],
        });
    }
    let bottom = [m[12], m[13], m[14], m[15]];
    let bottom_err = (bottom[0].abs())
        .max(bottom[1].abs())
        .max(bottom[2].abs())
        .max((bottom[3] - 1.0).abs());
    if bottom_err > RIGID_TOL {
        return Err(Error::InvalidArgument {
            what: what.to_string(),
            reason: format!(
                "not a rigid transform: the bottom row must be [0, 0, 0, 1], got {bottom:?}"
            ),
        });
    }
    let r = Mat3::new(m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]);
    let dev = (r.transpose() * r - Mat3::identity()).abs().max();
    let det = r.determinant();
    if dev > RIGID_TOL || det <= 0.0 {
        let why = if det <= 0.0 && dev <= 1e-6 {
            format!("det R = {det:.6}: a reflection, not a rotation")
        } else {
            format!("max |R^T R - I| = {dev:.3e} (tolerance {RIGID_TOL:.0e}), det R = {det:.6}")
        };
        return Err(Error::InvalidArgument {
            what: what.to_string(),
            reason: format!(
                "not a rigid transform: the upper-left 3x3 block is not a rotation: {why}"
            ),
        });
    }
    Ok(Se3::new(r, Vec3::new(m[3], m[7], m[11])))
}

/// Tool pose `T_0_P` of `model` at `q` without a workspace (the product of the joint transforms;
/// the same operations as `kinematics::forward_unchecked` followed by `tool_pose`).
#[inline]
pub fn tool_pose_at(model: &Model, q: &[f64]) -> Se3 {
    if !model.is_chain() {
        return frame_pose_at(model, q, model.tool_frame());
    }
    let mut t = Se3::identity();
    for (j, &qi) in model.joints().iter().zip(q) {
        let u = t.mul(&j.placement);
        let v = qi + j.offset;
        t = match j.joint_type {
            JointType::Revolute => u.mul_rot_z(v),
            JointType::Prismatic => u.mul_trans_z(v),
        };
    }
    t.mul(model.tool_in_joint_frame())
}

/// Pose `T_0_F` of frame `k` of `model.frames()` at `q` (the independent coordinates) without a
/// workspace: the joint transforms along the frame's support, base to body. `k` must be a valid
/// frame index.
pub fn frame_pose_at(model: &Model, q: &[f64], k: usize) -> Se3 {
    let f = &model.frames()[k];
    let Some(body) = f.joint else {
        return f.placement;
    };
    let mut t = Se3::identity();
    for &i in model.support(body) {
        let (j, c) = (&model.joints()[i], model.couplings()[i]);
        let u = t.mul(&j.placement);
        let v = c.multiplier * q[c.index] + c.offset + j.offset;
        t = match j.joint_type {
            JointType::Revolute => u.mul_rot_z(v),
            JointType::Prismatic => u.mul_trans_z(v),
        };
    }
    t.mul(&f.placement)
}

/// The pose residual `[p* - p; log(R* R^T)]` (m, rad, base axes) of a reached pose.
#[inline]
pub fn pose_residual(reached: &Se3, target: &Se3) -> [f64; 6] {
    let dp = target.p - reached.p;
    let w = rotation_residual(&(target.r * reached.r.transpose()));
    [dp[0], dp[1], dp[2], w[0], w[1], w[2]]
}

/// `log(R)` (the rotation vector, rad) as [`log_so3`], with a fast path for the small rotations of
/// near-exact solutions: for `sin/cos < 1e-3` the angle is `atan(x) = x - x^3/3` (relative error
/// below `x^4 / 5 = 2e-13`), with no call to `atan2`.
#[inline]
pub fn rotation_residual(r: &Mat3) -> Vec3 {
    let c = 0.5 * (r.trace() - 1.0);
    let w = Vec3::new(
        r[(2, 1)] - r[(1, 2)],
        r[(0, 2)] - r[(2, 0)],
        r[(1, 0)] - r[(0, 1)],
    );
    let s = 0.5 * w.norm();
    if c > 0.5 && s < 1e-3 * c {
        if s == 0.0 {
            return Vec3::zeros();
        }
        let x = s / c;
        let angle = x * (1.0 - x * x / 3.0);
        return w * (0.5 * angle / s);
    }
    log_so3(r)
}

/// Norm of the linear part (m) and of the angular part (rad) of a pose residual.
#[inline]
pub fn residual_norms(e: &[f64; 6]) -> (f64, f64) {
    (
        (e[0] * e[0] + e[1] * e[1] + e[2] * e[2]).sqrt(),
        (e[3] * e[3] + e[4] * e[4] + e[5] * e[5]).sqrt(),
    )
}

/// `v` wrapped into `(-pi, pi]`.
#[inline]
pub fn wrap_to_pi(v: f64) -> f64 {
    let r = (v + PI).rem_euclid(TAU) - PI;
    if r <= -PI {
        r + TAU
    } else {
        r
    }
}

/// Values within this distance of a limit count as on it (they are then set exactly to the limit).
const LIMIT_SLACK: f64 = 1e-12;

/// The values `v + 2 pi k` of a revolute joint that lie within `[lo, hi]`, written into `out`
/// (at most `out.len()`); returns how many. When none does, writes the one nearest to the range and
/// returns 0. Infinite limits give the one value wrapped into `(-pi, pi]` (two-sided) or into the
/// first turn from the finite limit (one-sided).
pub fn revolute_values(v: f64, lo: f64, hi: f64, out: &mut [f64]) -> usize {
    debug_assert!(!out.is_empty());
    match (lo.is_finite(), hi.is_finite()) {
        (false, false) => {
            out[0] = wrap_to_pi(v);
            return 1;
        }
        (true, false) => {
            out[0] = lo + (v - lo).rem_euclid(TAU);
            return 1;
        }
        (false, true) => {
            out[0] = hi - (hi - v).rem_euclid(TAU);
            return 1;
        }
        (true, true) => {}
    }
    // The common case: v inside and the range narrower than a turn on both sides of it.
    if v >= lo && v <= hi && v - TAU < lo - LIMIT_SLACK && v + TAU > hi + LIMIT_SLACK {
        out[0] = v;
        return 1;
    }
    let kmin = ((lo - LIMIT_SLACK - v) / TAU).ceil();
    let kmax = ((hi + LIMIT_SLACK - v) / TAU).floor();
    if kmin <= kmax {
        let mut count = 0;
        let mut k = kmin;
        while k <= kmax && count < out.len() {
            out[count] = (v + TAU * k).clamp(lo, hi);
            count += 1;
            k += 1.0;
        }
        return count;
    }
    // No representative inside: the nearest one below lo or above hi.
    let below = v + TAU * kmax; // < lo
    let above = v + TAU * kmin; // > hi
    out[0] = if lo - below <= above - hi {
        below
    } else {
        above
    };
    0
}

/// `q` moved into the limits: revolute joints by whole turns when that suffices, else (and for
/// prismatic joints, which are never wrapped) clamped to the nearest limit.
pub fn into_limits(model: &Model, q: &mut [f64]) {
    for (j, v) in model.coordinates().zip(q.iter_mut()) {
        let [lo, hi] = j.limits;
        match j.joint_type {
            JointType::Prismatic => *v = v.clamp(lo, hi),
            JointType::Revolute => {
                if *v >= lo && *v <= hi && (lo.is_finite() || hi.is_finite()) {
                    continue;
                }
                let mut out = [0.0];
                if revolute_values(*v, lo, hi, &mut out) == 0 {
                    *v = out[0].clamp(lo, hi);
                } else {
                    *v = out[0];
                }
            }
        }
    }
}

/// True when every joint of `q` is within its limits.
pub fn within_limits(model: &Model, q: &[f64]) -> bool {
    model
        .coordinates()
        .zip(q)
        .all(|(j, &v)| v >= j.limits[0] && v <= j.limits[1])
}

/// The joints of `q` outside their limits, in words (`"theta3 = 1.5708 rad (90 deg) is above its
/// upper limit 0.261799 rad (15 deg) by 1.309 rad (75 deg)"`).
pub fn limit_violations(model: &Model, q: &[f64], names: &[String]) -> Vec<String> {
    let mut out = Vec::new();
    for (i, (j, &v)) in model.coordinates().zip(q).enumerate() {
        let [lo, hi] = j.limits;
        let (side, bound, by) = if v < lo {
            ("below its lower", lo, lo - v)
        } else if v > hi {
            ("above its upper", hi, v - hi)
        } else {
            continue;
        };
        let name = joint_name(names, i);
        out.push(match j.joint_type {
            JointType::Prismatic => {
                format!("{name} = {v:.6} m is {side} limit {bound:.6} m by {by:.6} m")
            }
            JointType::Revolute => format!(
                "{name} = {} is {side} limit {} by {}",
                fmt_angle(v),
                fmt_angle(bound),
                fmt_angle(by)
            ),
        });
    }
    out
}

/// The name of joint `i` (`q{i+1}` when no names are given).
pub(crate) fn joint_name(names: &[String], i: usize) -> String {
    names
        .get(i)
        .cloned()
        .unwrap_or_else(|| format!("q{}", i + 1))
}

/// An angle as `"1.5708 rad (90 deg)"`.
pub(crate) fn fmt_angle(v: f64) -> String {
    format!("{v:.6} rad ({:.4} deg)", v.to_degrees())
}

/// A joint vector in words with units (`"d1 = 0.5 m, theta2 = 0 rad, ..."`).
pub(crate) fn fmt_q(model: &Model, q: &[f64], names: &[String]) -> String {
    model
        .coordinates()
        .zip(q)
        .enumerate()
        .map(|(i, (j, v))| {
            let unit = match j.joint_type {
                JointType::Prismatic => "m",
                JointType::Revolute => "rad",
            };
            format!("{} = {v:.6} {unit}", joint_name(names, i))
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// True when `a` and `b` are the same configuration to `tol` (max-norm, m or rad).
pub(crate) fn same_q(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.iter().zip(b).all(|(x, y)| (x - y).abs() <= tol)
}

/// Two solutions closer than this (max-norm, m or rad) count as one.
pub const DISTINCT_TOL: f64 = 1e-6;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn revolute_values_enumerates_turns() {
        let mut out = [0.0; 8];
        // One representative inside [-pi, pi) for a generic value.
        assert_eq!(revolute_values(7.0, -PI, PI, &mut out), 1);
        assert!((out[0] - (7.0 - TAU)).abs() < 1e-15);
        // Both ends of [-pi, pi] for +-pi.
        assert_eq!(revolute_values(PI, -PI, PI, &mut out), 2);
        assert_eq!((out[0], out[1]), (-PI, PI));
        // Three turns inside a wide range.
        assert_eq!(revolute_values(0.5, -7.0, 7.0, &mut out), 3);
        // None inside a narrow range: the nearest, outside.
        assert_eq!(revolute_values(3.0, -1.0, 1.0, &mut out), 0);
        assert!((out[0] - 3.0).abs() < 1e-15);
        assert_eq!(revolute_values(4.0, -1.0, 1.0, &mut out), 0);
        assert!((out[0] - (4.0 - TAU)).abs() < 1e-15);
    }

    #[test]
    fn rotation_residual_matches_log() {
        for &angle in &[0.0, 1e-12, 1e-8, 1e-5, 9e-4, 1.2e-3, 0.3, 2.0, 3.1] {
            let axis = Vec3::new(0.3, -0.5, 0.8).normalize();
            let r =
                nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(axis), angle);
            let a = rotation_residual(r.matrix());
            let b = log_so3(r.matrix());
            assert!(
                (a - b).norm() <= 1e-15 + 1e-12 * angle,
                "{angle}: {a:?} {b:?}"
            );
            assert!((a - axis * angle).norm() <= 1e-15 + 1e-12 * angle);
        }
    }

    #[test]
    fn wrap_to_pi_range() {
        for v in [-10.0, -PI, -3.0, 0.0, 3.0, PI, 10.0] {
            let w = wrap_to_pi(v);
            assert!(w > -PI && w <= PI);
            assert!(((v - w) / TAU - ((v - w) / TAU).round()).abs() < 1e-12);
        }
    }

    #[test]
    fn bad_targets_are_rejected_with_reasons() {
        let mut m = [0.0; 16];
        for i in 0..4 {
            m[5 * i] = 1.0;
        }
        assert!(target_from_row_major("T", &m).is_ok());
        let mut b = m;
        b[12] = 0.5;
        let e = target_from_row_major("T", &b).unwrap_err().to_string();
        assert!(e.contains("bottom row"), "{e}");
        let mut b = m;
        b[0] = 2.0;
        let e = target_from_row_major("T", &b).unwrap_err().to_string();
        assert!(e.contains("not a rotation"), "{e}");
        let mut b = m;
        b[0] = -1.0;
        let e = target_from_row_major("T", &b).unwrap_err().to_string();
        assert!(e.contains("reflection"), "{e}");
        let mut b = m;
        b[6] = f64::NAN;
        assert!(matches!(
            target_from_row_major("T", &b),
            Err(Error::NonFinite { index: 2, .. })
        ));
        assert!(matches!(
            target_from_row_major("T", &m[..12]),
            Err(Error::DimensionMismatch { .. })
        ));
    }
}
