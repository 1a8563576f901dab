//! The immutable robot model, built and validated by [`ModelBuilder`].
//!
//! A model is a serial chain of `n` joints. Joint i has a fixed placement in the *joint frame* of joint
//! i-1 (frame 0 for the first), a motion about (revolute) or along (prismatic) its own z axis, and a fixed
//! transform from its joint frame to its *link frame* (the DH frame i). With the modified DH convention the
//! two frames coincide; with the standard convention the link frame sits at the next joint; a URDF chain
//! puts it where the URDF's link frame is. Inertial parameters are given in link frames and stored in
//! joint frames, where the algorithms work.

use crate::dh::{Convention, DhRow};
use crate::error::{Error, Result};
use crate::spatial::{Mat3, RigidInertia, Se3, Vec3};

/// The kind of a joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum JointType {
    /// Rotation about the joint's z axis; the variable is an angle in rad.
    Revolute,
    /// Translation along the joint's z axis; the variable is a length in m (never wrapped).
    Prismatic,
}

/// Inertial parameters of one rigid body.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inertial {
    /// Mass, kg (> 0).
    pub mass: f64,
    /// Centre of mass, m.
    pub com: Vec3,
    /// Inertia tensor about the centre of mass, kg m^2 (symmetric positive definite).
    pub inertia: Mat3,
}

impl Inertial {
    /// A body of negligible mass used where none is given (kinematics-only models): 1e-9 kg at the
    /// origin with a tiny isotropic inertia, so dynamics stays well defined.
    pub fn negligible() -> Self {
        Inertial {
            mass: 1e-9,
            com: Vec3::zeros(),
            inertia: Mat3::identity() * 1e-12,
        }
    }

    /// The same body expressed in a frame whose pose in the current frame is `x`.
    pub fn expressed_in_parent_of(&self, x: &Se3) -> Inertial {
        Inertial {
            mass: self.mass,
            com: x.transform_point(&self.com),
            inertia: x.r * self.inertia * x.r.transpose(),
        }
    }

    /// Checks that the body is physical: finite, mass > 0, inertia symmetric positive definite and
    /// meeting the triangle inequality of its principal moments.
    pub fn validate(&self, what: &str) -> Result<()> {
        let bad = |reason: String| Error::InvalidModel {
            reason: format!("{what}: {reason}"),
        };
        if !self.mass.is_finite() || self.mass <= 0.0 {
            return Err(bad(format!("mass must be > 0 kg, got {}", self.mass)));
        }
        if self.com.iter().any(|v| !v.is_finite()) {
            return Err(bad(format!(
                "centre of mass is not finite: {:?}",
                self.com.as_slice()
            )));
        }
        let i = &self.inertia;
        if i.iter().any(|v| !v.is_finite()) {
            return Err(bad("inertia is not finite".to_string()));
        }
        let scale = i.abs().max().max(f64::MIN_POSITIVE);
        if (i - i.transpose()).abs().max() > 1e-9 * scale {
            return Err(bad(format!("inertia is not symmetric: {i}")));
        }
        let eig = nalgebra::SymmetricEigen::new(*i).eigenvalues;
        let mut p = [eig[0], eig[1], eig[2]];
        p.sort_by(f64::total_cmp);
        if p[0] <= 0.0 {
            return Err(bad(format!(
                "inertia must be positive definite; principal moments are {:?} kg m^2",
                p
            )));
        }
        if p[0] + p[1] < p[2] * (1.0 - 1e-9) {
            return Err(bad(format!(
                "principal moments {:?} kg m^2 break the triangle inequality I1 + I2 >= I3",
                p
            )));
        }
        Ok(())
    }
}

/// Drive parameters of one joint: friction and the motor's rotor inertia behind its gearbox.
///
/// The friction torque (or force) opposing motion at joint velocity `qd` is
///
/// ```text
/// tau_f(qd) = viscous qd + (coulomb + stribeck exp(-(qd / stribeck_velocity)^2)) tanh(qd / coulomb_velocity)
/// ```
///
/// a smooth Coulomb model with an optional Stribeck term (extra static friction that decays with
/// speed); it is odd in `qd` and zero at rest. The rotor adds the reflected inertia (armature)
/// `gear_ratio^2 rotor_inertia` to the joint's diagonal entry of the mass matrix.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Drive {
    /// Viscous friction coefficient, N s/m or N m s/rad (>= 0).
    pub viscous: f64,
    /// Coulomb friction level, N or N m (>= 0).
    pub coulomb: f64,
    /// Velocity scale of the smooth Coulomb model, m/s or rad/s (> 0).
    pub coulomb_velocity: f64,
    /// Extra static (Stribeck) friction at rest, N or N m (>= 0).
    pub stribeck: f64,
    /// Velocity over which the Stribeck term decays, m/s or rad/s (> 0).
    pub stribeck_velocity: f64,
    /// Rotor inertia at the motor side, kg m^2 (>= 0).
    pub rotor_inertia: f64,
    /// Gear ratio, motor speed over joint speed (> 0).
    pub gear_ratio: f64,
}

impl Default for Drive {
    /// No friction, no rotor: a bare rigid-body joint.
    fn default() -> Self {
        Drive {
            viscous: 0.0,
            coulomb: 0.0,
            coulomb_velocity: 1e-3,
            stribeck: 0.0,
            stribeck_velocity: 1e-2,
            rotor_inertia: 0.0,
            gear_ratio: 1.0,
        }
    }
}

impl Drive {
    /// The reflected rotor inertia `gear_ratio^2 rotor_inertia` (kg m^2, or kg for a prismatic joint).
    #[inline]
    pub fn armature(&self) -> f64 {
        self.gear_ratio * self.gear_ratio * self.rotor_inertia
    }

    /// The friction torque (or force) at joint velocity `qd`, with the sign of `qd` (it opposes motion
    /// when subtracted from the applied torque).
    #[inline]
    pub fn friction(&self, qd: f64) -> f64 {
        let mut f = self.viscous * qd;
        if self.coulomb != 0.0 || self.stribeck != 0.0 {
            let r = qd / self.stribeck_velocity;
            let level = self.coulomb + self.stribeck * (-r * r).exp();
            f += level * (qd / self.coulomb_velocity).tanh();
        }
        f
    }

    /// Whether the drive has neither friction nor rotor inertia.
    #[inline]
    pub fn is_ideal(&self) -> bool {
        self.viscous == 0.0 && self.coulomb == 0.0 && self.stribeck == 0.0 && self.armature() == 0.0
    }

    /// Checks every parameter: finite, coefficients >= 0, velocity scales and gear ratio > 0.
    pub fn validate(&self, what: &str) -> Result<()> {
        let nonneg = [
            ("viscous", self.viscous),
            ("coulomb", self.coulomb),
            ("stribeck", self.stribeck),
            ("rotor_inertia", self.rotor_inertia),
        ];
        for (name, v) in nonneg {
            if !v.is_finite() || v < 0.0 {
                return Err(Error::InvalidModel {
                    reason: format!("{what}: {name} must be finite and >= 0, got {v}"),
                });
            }
        }
        let positive = [
            ("coulomb_velocity", self.coulomb_velocity),
            ("stribeck_velocity", self.stribeck_velocity),
            ("gear_ratio", self.gear_ratio),
        ];
        for (name, v) in positive {
            if !v.is_finite() || v <= 0.0 {
                return Err(Error::InvalidModel {
                    reason: format!("{what}: {name} must be finite and > 0, got {v}"),
                });
            }
        }
        Ok(())
    }
}

/// One joint of a built model (all placements in joint frames).
#[derive(Debug, Clone, PartialEq)]
pub struct Joint {
    /// Revolute or prismatic.
    pub joint_type: JointType,
    /// Pose of this joint's frame (at zero motion) in the previous joint frame (frame 0 for the first).
    pub placement: Se3,
    /// Added to q before the motion, m or rad.
    pub offset: f64,
    /// Pose of the link frame in this joint frame.
    pub link_offset: Se3,
    /// Lower and upper limit of q, m or rad.
    pub limits: [f64; 2],
    /// Velocity limit, m/s or rad/s (infinite when unset).
    pub velocity_limit: f64,
    /// Effort limit, N or N m (infinite when unset).
    pub effort_limit: f64,
    /// Inertial parameters of the body carried by this joint, in the joint frame.
    pub body: Inertial,
    /// Friction and rotor inertia of the joint's drive.
    pub drive: Drive,
}

/// An immutable, validated serial-chain model.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    joints: Vec<Joint>,
    /// Each joint's body as a spatial inertia in its joint frame (from `Joint::body`, cached).
    inertias: Vec<RigidInertia>,
    /// Each joint's reflected rotor inertia (`Drive::armature`, cached).
    armatures: Vec<f64>,
    /// Whether every drive is ideal (no friction, no rotor inertia).
    ideal_drives: bool,
    /// Tool pose in the last joint frame.
    tool_in_joint: Se3,
    /// Tool pose in the last link frame, as given.
    tool_in_link: Se3,
    gravity: Vec3,
}

impl Model {
    /// Number of joints.
    #[inline]
    pub fn n(&self) -> usize {
        self.joints.len()
    }
    /// The joints, base to tip.
    #[inline]
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// Tool pose in the last joint frame.
    #[inline]
    pub fn tool_in_joint_frame(&self) -> &Se3 {
        &self.tool_in_joint
    }
    /// Tool pose in the last link frame (`T_n_P`).
    #[inline]
    pub fn tool(&self) -> &Se3 {
        &self.tool_in_link
    }
    /// Gravity in frame 0, m/s^2.
    #[inline]
    pub fn gravity(&self) -> Vec3 {
        self.gravity
    }
    /// The spatial inertia of each joint's body in its joint frame (from [`Joint::body`]).
    #[inline]
    pub fn body_inertias(&self) -> &[RigidInertia] {
        &self.inertias
    }
    /// Each joint's reflected rotor inertia [`Drive::armature`] (kg m^2 or kg).
    #[inline]
    pub fn armatures(&self) -> &[f64] {
        &self.armatures
    }
    /// Whether no joint has friction or rotor inertia.
    #[inline]
    pub fn ideal_drives(&self) -> bool {
        self.ideal_drives
    }
}

/// What a user gives for one joint: placements relative to the *link* frames.
#[derive(Debug, Clone, PartialEq)]
pub struct JointSpec {
    /// Revolute or prismatic.
    pub joint_type: JointType,
    /// Pose of the joint frame (at zero motion) in the previous link frame.
    pub pre: Se3,
    /// Pose of this link frame in the joint frame.
    pub post: Se3,
    /// Added to q before the motion.
    pub offset: f64,
    /// `[min, max]` of q.
    pub limits: [f64; 2],
    /// Velocity limit (`f64::INFINITY` when unset).
    pub velocity_limit: f64,
    /// Effort limit (`f64::INFINITY` when unset).
    pub effort_limit: f64,
    /// Inertial parameters in the link frame.
    pub body: Inertial,
    /// Friction and rotor inertia (ideal by default).
    pub drive: Drive,
}

impl JointSpec {
    /// A joint from a DH row, with no limits, a negligible body and an ideal drive.
    pub fn from_dh(row: &DhRow, convention: Convention) -> JointSpec {
        let (pre, post) = row.split(convention);
        JointSpec {
            joint_type: row.joint_type,
            pre,
            post,
            offset: row.offset,
            limits: [f64::NEG_INFINITY, f64::INFINITY],
            velocity_limit: f64::INFINITY,
            effort_limit: f64::INFINITY,
            body: Inertial::negligible(),
            drive: Drive::default(),
        }
    }
}

/// Builds and validates a [`Model`].
#[derive(Debug, Clone, Default)]
pub struct ModelBuilder {
    joints: Vec<JointSpec>,
    tool: Option<Se3>,
    gravity: Option<Vec3>,
}

impl ModelBuilder {
    /// An empty builder (gravity defaults to `[0, 0, -9.81]`, tool to identity).
    pub fn new() -> Self {
        Self::default()
    }
    /// Appends a joint.
    pub fn joint(mut self, spec: JointSpec) -> Self {
        self.joints.push(spec);
        self
    }
    /// Appends DH rows with no limits and negligible bodies.
    pub fn dh(mut self, rows: &[DhRow], convention: Convention) -> Self {
        self.joints
            .extend(rows.iter().map(|r| JointSpec::from_dh(r, convention)));
        self
    }
    /// Sets the tool pose in the last link frame.
    pub fn tool(mut self, tool: Se3) -> Self {
        self.tool = Some(tool);
        self
    }
    /// Sets gravity in frame 0, m/s^2.
    pub fn gravity(mut self, g: Vec3) -> Self {
        self.gravity = Some(g);
        self
    }

    /// Validates everything and builds the model.
    pub fn build(self) -> Result<Model> {
        if self.joints.is_empty() {
            return Err(Error::InvalidModel {
                reason: "a model needs at least one joint".to_string(),
            });
        }
        let gravity = self.gravity.unwrap_or(Vec3::new(0.0, 0.0, -9.81));
        if gravity.iter().any(|v| !v.is_finite()) {
            return Err(Error::InvalidModel {
                reason: format!("gravity must be finite, got {:?}", gravity.as_slice()),
            });
        }
        let tool_in_link = self.tool.unwrap_or_default();
        check_rigid("tool", &tool_in_link)?;
        let mut joints = Vec::with_capacity(self.joints.len());
        let mut prev_post = Se3::identity();
        for (i, s) in self.joints.iter().enumerate() {
            check_rigid(&format!("joint {i} placement"), &s.pre)?;
            check_rigid(&format!("joint {i} link offset"), &s.post)?;
            if !s.offset.is_finite() {
                return Err(Error::InvalidModel {
                    reason: format!("joint {i}: offset must be finite, got {}", s.offset),
                });
            }
            let [lo, hi] = s.limits;
            if lo.is_nan() || hi.is_nan() || lo >= hi {
                return Err(Error::InvalidModel {
                    reason: format!("joint {i}: limits must satisfy min < max, got [{lo}, {hi}]"),
                });
            }
            for (name, v) in [("velocity", s.velocity_limit), ("effort", s.effort_limit)] {
                if v.is_nan() || v <= 0.0 {
                    return Err(Error::InvalidModel {
                        reason: format!("joint {i}: {name} limit must be > 0, got {v}"),
                    });
                }
            }
            s.body.validate(&format!("link {}", i + 1))?;
            s.drive.validate(&format!("joint {i}"))?;
            joints.push(Joint {
                joint_type: s.joint_type,
                placement: prev_post.mul(&s.pre),
                offset: s.offset,
                link_offset: s.post,
                limits: s.limits,
                velocity_limit: s.velocity_limit,
                effort_limit: s.effort_limit,
                body: s.body.expressed_in_parent_of(&s.post),
                drive: s.drive,
            });
            prev_post = s.post;
        }
        let inertias = joints
            .iter()
            .map(|j| RigidInertia::new(j.body.mass, &j.body.com, &j.body.inertia))
            .collect();
        let armatures = joints.iter().map(|j| j.drive.armature()).collect();
        let ideal_drives = joints.iter().all(|j| j.drive.is_ideal());
        Ok(Model {
            joints,
            inertias,
            armatures,
            ideal_drives,
            tool_in_joint: prev_post.mul(&tool_in_link),
            tool_in_link,
            gravity,
        })
    }
}

fn check_rigid(what: &str, t: &Se3) -> Result<()> {
    let finite = t.r.iter().chain(t.p.iter()).all(|v| v.is_finite());
    let ortho = (t.r.transpose() * t.r - Mat3::identity()).abs().max() <= 1e-9;
    if !finite || !ortho || t.r.determinant() <= 0.0 {
        return Err(Error::InvalidModel {
            reason: format!(
                "{what} is not a rigid transform (rotation must be orthonormal, det +1)"
            ),
        });
    }
    Ok(())
}
