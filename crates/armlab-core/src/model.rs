//! The immutable robot model, built and validated by [`ModelBuilder`].
//!
//! A model is a **kinematic tree** of moving joints with a fixed base (Featherstone 2008, sec. 4.1.2).
//! Joint i carries body i; its parent `λ(i)` is an earlier joint (or the base), so the joints are in
//! topological order and a serial chain is the tree with `λ(i) = i - 1`. Joint i has a fixed placement
//! in the *joint frame* of `λ(i)` (frame 0 for the base), a motion about (revolute) or along
//! (prismatic) its own z axis, and a fixed transform from its joint frame to its *link frame* (the DH
//! frame i). With the modified DH convention the two frames coincide; with the standard convention the
//! link frame sits at the next joint; a URDF puts it where the URDF's link frame is. Inertial
//! parameters are given in link frames and stored in joint frames, where the algorithms work.
//!
//! **Named frames.** Every frame has a name, in this order (the order of `fk_all`): the base (frame
//! 0), the link frame of each joint's body, the tool, then any extra frame fixed to a body or to the
//! base (a merged fixed joint's frame, a flange, a camera, a fingertip site).
//!
//! **Mimic joints.** A joint may be coupled to another, `q_j = multiplier q_s + offset` (URDF
//! `<mimic>`, an MJCF joint equality); it is then not a coordinate of its own. The model's `n()`
//! independent coordinates `q` give all `nb()` joint values as `q_full = G q + b`, with `G` the
//! `nb x n` coupling matrix (one non-zero entry a row) and `b` the offsets; velocities and
//! accelerations map by `G` alone. The dynamics are those of the reduced system: `tau = G^T
//! tau_full`, `M = G^T M_full G`, `C = G^T C_full G`, `g = G^T g_full`, Jacobians `J = J_full G`,
//! as in Pinocchio 3's mimic joints. A mimic of a mimic is resolved to the independent joint at the
//! end of the chain of couplings.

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
    /// Mass, kg (>= 0).
    pub mass: f64,
    /// Centre of mass, m.
    pub com: Vec3,
    /// Inertia tensor about the centre of mass, kg m^2 (symmetric positive semi-definite, meeting
    /// the triangle inequality, unless the builder accepts it as given).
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

    /// Checks that the body is physical: finite, mass >= 0 (zero-mass bodies and point masses are
    /// allowed; whether the mass matrix stays positive definite is [`ModelBuilder::build`]'s check),
    /// inertia symmetric, positive semi-definite and meeting the triangle inequality of its
    /// principal moments (each to 1e-9 of the largest moment).
    pub fn validate(&self, what: &str) -> Result<()> {
        self.validate_finite(what)?;
        let bad = |reason: String| Error::InvalidModel {
            reason: format!(
                "{what}: {reason}; correct the inertial, or accept it as given \
                 (ModelBuilder::accept_inertia)"
            ),
        };
        let eig = nalgebra::SymmetricEigen::new(self.inertia).eigenvalues;
        let mut p = [eig[0], eig[1], eig[2]];
        p.sort_by(f64::total_cmp);
        let tol = 1e-9 * p[0].abs().max(p[2].abs());
        if p[0] < -tol {
            return Err(bad(format!(
                "inertia must be positive semi-definite; principal moments are {p:?} kg m^2"
            )));
        }
        if p[0] + p[1] < p[2] - tol {
            return Err(bad(format!(
                "principal moments {p:?} kg m^2 break the triangle inequality I1 + I2 >= I3"
            )));
        }
        Ok(())
    }

    /// Checks what every body needs, physical or not: finite values, mass >= 0, a symmetric inertia.
    pub fn validate_finite(&self, what: &str) -> Result<()> {
        let bad = |reason: String| Error::InvalidModel {
            reason: format!("{what}: {reason}"),
        };
        if !self.mass.is_finite() || self.mass < 0.0 {
            return Err(bad(format!("mass must be >= 0 kg, got {}", self.mass)));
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
    /// `λ(i)`: the joint whose body this joint's body hangs from (`None`: the base).
    pub parent: Option<usize>,
    /// Pose of this joint's frame (at zero motion) in the parent's joint frame (frame 0 for the base).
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

/// How one joint's value follows from the independent coordinates: `q_full[j] = multiplier
/// q[index] + offset` (an independent joint: `multiplier = 1`, `offset = 0`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Coupling {
    /// The independent coordinate this joint follows.
    pub index: usize,
    /// `dq_j / dq_index`.
    pub multiplier: f64,
    /// m or rad.
    pub offset: f64,
    /// Whether the joint is a mimic (not a coordinate of its own).
    pub mimic: bool,
}

/// A named frame fixed to a body (or to the base).
#[derive(Debug, Clone, PartialEq)]
pub struct Frame {
    /// Its name (unique in the model).
    pub name: String,
    /// The joint whose body carries it (`None`: the base).
    pub joint: Option<usize>,
    /// Its pose in that joint's frame (frame 0 for the base).
    pub placement: Se3,
    /// Its pose in that body's link frame (frame 0 for the base), as given.
    pub in_link: Se3,
}

/// An immutable, validated kinematic tree (a serial chain is the tree with `λ(i) = i - 1`).
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    joints: Vec<Joint>,
    /// Each joint's body as a spatial inertia in its joint frame (from `Joint::body`, cached).
    inertias: Vec<RigidInertia>,
    /// Each joint's reflected rotor inertia (`Drive::armature`, cached).
    armatures: Vec<f64>,
    /// Whether every drive is ideal (no friction, no rotor inertia).
    ideal_drives: bool,
    /// Tool pose in the joint frame of `tool_joint`.
    tool_in_joint: Se3,
    /// Tool pose in the link frame of `tool_joint`, as given.
    tool_in_link: Se3,
    /// The joint whose body carries the tool.
    tool_joint: usize,
    gravity: Vec3,
    /// Every named frame: base, link frames, tool, extras.
    frames: Vec<Frame>,
    /// Each joint's coupling to the independent coordinates.
    couplings: Vec<Coupling>,
    /// The joint of each independent coordinate.
    independent: Vec<usize>,
    /// For each joint, its support: the joints from the base to it, root first (Featherstone's
    /// `κ(i)`), it included.
    supports: Vec<Vec<usize>>,
    /// `λ(i) = i - 1` for every joint, no mimic joint and the tool on the last body: the chain fast
    /// paths apply.
    chain: bool,
}

impl Model {
    /// Number of independent coordinates (the length of `q`): the joints that are not mimics.
    #[inline]
    pub fn n(&self) -> usize {
        self.independent.len()
    }
    /// Number of moving joints (bodies), mimics included: `n()` when there is no mimic joint.
    #[inline]
    pub fn nb(&self) -> usize {
        self.joints.len()
    }
    /// The moving joints in topological order (each after its parent).
    #[inline]
    pub fn joints(&self) -> &[Joint] {
        &self.joints
    }
    /// Whether the model is a plain serial chain (`λ(i) = i - 1`, no mimic, tool on the last body),
    /// for which the chain fast paths are taken.
    #[inline]
    pub fn is_chain(&self) -> bool {
        self.chain
    }
    /// `λ(i)` of joint `i` (`None`: the base).
    #[inline]
    pub fn parent(&self, i: usize) -> Option<usize> {
        self.joints[i].parent
    }
    /// The support of joint `i`: the joints from the base to it, root first, it included.
    #[inline]
    pub fn support(&self, i: usize) -> &[usize] {
        &self.supports[i]
    }
    /// Each joint's coupling to the independent coordinates (identity for independent joints).
    #[inline]
    pub fn couplings(&self) -> &[Coupling] {
        &self.couplings
    }
    /// The joint index of each independent coordinate.
    #[inline]
    pub fn independent(&self) -> &[usize] {
        &self.independent
    }
    /// The joint of each independent coordinate (its limits, drive and type are the coordinate's):
    /// `joints()` itself when there is no mimic joint.
    #[inline]
    pub fn coordinates(&self) -> impl ExactSizeIterator<Item = &Joint> + '_ {
        self.independent.iter().map(|&j| &self.joints[j])
    }
    /// Whether some joint is a mimic of another.
    #[inline]
    pub fn has_mimic(&self) -> bool {
        self.independent.len() != self.joints.len()
    }
    /// `q_full = G q + b`: every joint's value from the independent coordinates (`n()` values) into
    /// `full` (`nb()` values); with `offsets = false`, `G q` (velocities, accelerations).
    #[inline]
    pub fn expand(&self, q: &[f64], full: &mut [f64], offsets: bool) {
        for (f, c) in full.iter_mut().zip(&self.couplings) {
            *f = c.multiplier * q[c.index] + if offsets { c.offset } else { 0.0 };
        }
    }
    /// `G^T x_full`: a joint-space force or torque on every joint (`nb()` values) reduced onto the
    /// independent coordinates (`n()` values, overwritten).
    #[inline]
    pub fn reduce(&self, full: &[f64], out: &mut [f64]) {
        out.iter_mut().for_each(|v| *v = 0.0);
        for (f, c) in full.iter().zip(&self.couplings) {
            out[c.index] += c.multiplier * f;
        }
    }
    /// Every named frame, in `fk_all` order: the base, the link frame of each joint, the tool, then
    /// the extra frames.
    #[inline]
    pub fn frames(&self) -> &[Frame] {
        &self.frames
    }
    /// Index (in [`Model::frames`]) of the tool frame: `nb() + 1`.
    #[inline]
    pub fn tool_frame(&self) -> usize {
        self.joints.len() + 1
    }
    /// The index of the frame named `name`; an error listing the frames when there is none.
    pub fn frame_index(&self, name: &str) -> Result<usize> {
        if let Some(k) = self.frames.iter().position(|f| f.name == name) {
            return Ok(k);
        }
        let names: Vec<&str> = self.frames.iter().map(|f| f.name.as_str()).collect();
        Err(Error::InvalidArgument {
            what: "frame".to_string(),
            reason: format!(
                "no frame named {name:?}; the model's frames are {}",
                names.join(", ")
            ),
        })
    }
    /// The joint whose body carries the tool.
    #[inline]
    pub fn tool_joint(&self) -> usize {
        self.tool_joint
    }
    /// Tool pose in the joint frame of [`Model::tool_joint`].
    #[inline]
    pub fn tool_in_joint_frame(&self) -> &Se3 {
        &self.tool_in_joint
    }
    /// Tool pose in the link frame of [`Model::tool_joint`] (`T_n_P` for a chain).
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

/// Where a joint hangs: the previous joint (a chain), the base, or a given earlier joint.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ParentSpec {
    Previous,
    Base,
    Joint(usize),
}

/// Builds and validates a [`Model`].
#[derive(Debug, Clone, Default)]
pub struct ModelBuilder {
    joints: Vec<JointSpec>,
    parents: Vec<ParentSpec>,
    tool: Option<Se3>,
    tool_joint: Option<usize>,
    gravity: Option<Vec3>,
    names: Option<(String, Vec<String>, String)>,
    frames: Vec<(String, Option<usize>, Se3)>,
    mimics: Vec<(usize, usize, f64, f64)>,
    accept_inertia: bool,
}

impl ModelBuilder {
    /// An empty builder (gravity defaults to `[0, 0, -9.81]`, tool to identity on the last body).
    pub fn new() -> Self {
        Self::default()
    }
    /// Appends a joint hanging from the previous one (the base for the first): a chain.
    pub fn joint(mut self, spec: JointSpec) -> Self {
        self.joints.push(spec);
        self.parents.push(ParentSpec::Previous);
        self
    }
    /// Appends a joint of a tree hanging from joint `parent` (`None`: the base), which must come
    /// before it; `spec.pre` is then the pose of the joint frame in the parent's *link* frame (frame
    /// 0 for the base).
    pub fn joint_on(mut self, spec: JointSpec, parent: Option<usize>) -> Self {
        self.joints.push(spec);
        self.parents
            .push(parent.map_or(ParentSpec::Base, ParentSpec::Joint));
        self
    }
    /// Appends DH rows with no limits and negligible bodies.
    pub fn dh(mut self, rows: &[DhRow], convention: Convention) -> Self {
        for r in rows {
            self = self.joint(JointSpec::from_dh(r, convention));
        }
        self
    }
    /// Sets the tool pose in the last link frame (or that of [`ModelBuilder::tool_on`]).
    pub fn tool(mut self, tool: Se3) -> Self {
        self.tool = Some(tool);
        self
    }
    /// Puts the tool on the body of joint `joint` (default: the last joint).
    pub fn tool_on(mut self, joint: usize) -> Self {
        self.tool_joint = Some(joint);
        self
    }
    /// Sets gravity in frame 0, m/s^2.
    pub fn gravity(mut self, g: Vec3) -> Self {
        self.gravity = Some(g);
        self
    }
    /// Names the base frame, the link frame of every joint (one name each) and the tool frame
    /// (default `"base"`, `"link1"`, `"link2"`, ..., `"tool"`).
    pub fn frame_names(mut self, base: String, links: Vec<String>, tool: String) -> Self {
        self.names = Some((base, links, tool));
        self
    }
    /// Adds an extra named frame fixed to the body of `joint` (`None`: the base), its pose
    /// `in_link` given in that body's link frame (frame 0 for the base).
    pub fn frame(mut self, name: String, joint: Option<usize>, in_link: Se3) -> Self {
        self.frames.push((name, joint, in_link));
        self
    }
    /// Couples joint `joint` to joint `source`: `q_joint = multiplier q_source + offset`.
    pub fn mimic(mut self, joint: usize, source: usize, multiplier: f64, offset: f64) -> Self {
        self.mimics.push((joint, source, multiplier, offset));
        self
    }

    /// With `true`, takes every body's inertia as given: only finite values, mass >= 0 and symmetry
    /// are checked, not positive semi-definiteness nor the triangle inequality (published data
    /// that is not physical), nor whether the mass matrix is positive definite (published data
    /// with a point mass on its last joint's axis: M is then singular, and forward dynamics of it
    /// are not defined).
    pub fn accept_inertia(mut self, accept: bool) -> Self {
        self.accept_inertia = accept;
        self
    }

    /// Validates everything and builds the model.
    pub fn build(self) -> Result<Model> {
        let nb = self.joints.len();
        if nb == 0 {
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
        let tool_joint = self.tool_joint.unwrap_or(nb - 1);
        if tool_joint >= nb {
            return Err(Error::InvalidModel {
                reason: format!("the tool is on joint {tool_joint}, but the model has {nb} joints"),
            });
        }
        let parents = resolve_parents(&self.parents)?;
        let mut joints: Vec<Joint> = Vec::with_capacity(nb);
        for (i, s) in self.joints.iter().enumerate() {
            check_joint(i, s, self.accept_inertia)?;
            let parent_post = parents[i].map_or(Se3::identity(), |p| joints[p].link_offset);
            joints.push(Joint {
                joint_type: s.joint_type,
                parent: parents[i],
                placement: parent_post.mul(&s.pre),
                offset: s.offset,
                link_offset: s.post,
                limits: s.limits,
                velocity_limit: s.velocity_limit,
                effort_limit: s.effort_limit,
                body: s.body.expressed_in_parent_of(&s.post),
                drive: s.drive,
            });
        }
        let (couplings, independent) = resolve_mimics(nb, &self.mimics)?;
        let frames = build_frames(&joints, self.names, &self.frames, tool_joint, &tool_in_link)?;
        let supports = (0..nb)
            .map(|i| {
                let mut s = vec![i];
                while let Some(p) = parents[*s.last().unwrap_or(&i)] {
                    s.push(p);
                }
                s.reverse();
                s
            })
            .collect();
        let chain = (0..nb).all(|i| parents[i] == i.checked_sub(1))
            && independent.len() == nb
            && tool_joint == nb - 1;
        let inertias: Vec<RigidInertia> = joints
            .iter()
            .map(|j| RigidInertia::new(j.body.mass, &j.body.com, &j.body.inertia))
            .collect();
        let armatures = joints.iter().map(|j| j.drive.armature()).collect();
        let ideal_drives = joints.iter().all(|j| j.drive.is_ideal());
        let tool_in_joint = joints[tool_joint].link_offset.mul(&tool_in_link);
        if !self.accept_inertia {
            check_mass_matrix(&joints, &inertias, &couplings, &frames)?;
        }
        Ok(Model {
            joints,
            inertias,
            armatures,
            ideal_drives,
            tool_in_joint,
            tool_in_link,
            tool_joint,
            gravity,
            frames,
            couplings,
            independent,
            supports,
            chain,
        })
    }
}

/// Checks one joint's values (placements, offset, limits, body, drive); with `accept_inertia` the
/// body's inertia is taken as given.
fn check_joint(i: usize, s: &JointSpec, accept_inertia: bool) -> Result<()> {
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
    let what = format!("link {}", i + 1);
    if accept_inertia {
        s.body.validate_finite(&what)?;
    } else {
        s.body.validate(&what)?;
    }
    s.drive.validate(&format!("joint {i}"))
}

/// Checks that the mass matrix is positive definite where the model's structure decides it: the
/// diagonal entry of each coordinate, `M_cc = sum_j G_jc^2 (S_j^T Ic_j S_j + armature_j)` over the
/// joints that follow it (Ic_j the composite inertia of joint j's subtree, Featherstone 2008, Table
/// 6.2), must be positive. It is evaluated at one fixed, generic configuration (`q_c = 0.37 + 0.61
/// c`): an entry that vanishes there vanishes for every configuration but a set of measure zero,
/// so this finds the bodies that move nothing (a massless leaf link on a revolute joint, a point
/// mass on its joint's axis), not configurations where an arm is singular.
fn check_mass_matrix(
    joints: &[Joint],
    inertias: &[RigidInertia],
    couplings: &[Coupling],
    frames: &[Frame],
) -> Result<()> {
    let nb = joints.len();
    // composite inertias in each joint frame, leaves first (children come after their parents)
    let mut ic: Vec<RigidInertia> = inertias.to_vec();
    for i in (0..nb).rev() {
        let c = &couplings[i];
        let q = c.multiplier * (0.37 + 0.61 * c.index as f64) + c.offset + joints[i].offset;
        let x = match joints[i].joint_type {
            JointType::Revolute => joints[i].placement.mul_rot_z(q),
            JointType::Prismatic => joints[i].placement.mul_trans_z(q),
        };
        if let Some(p) = joints[i].parent {
            let moved = x.act_inertia(&ic[i]);
            let sum = &mut ic[p];
            sum.mass += moved.mass;
            sum.h += moved.h;
            sum.ibar += moved.ibar;
        }
    }
    let ncoord = couplings.iter().map(|c| c.index + 1).max().unwrap_or(0);
    let mut diag = vec![0.0; ncoord];
    for (i, j) in joints.iter().enumerate() {
        let d = match j.joint_type {
            JointType::Revolute => ic[i].ibar[(2, 2)],
            JointType::Prismatic => ic[i].mass,
        } + j.drive.armature();
        let m = couplings[i].multiplier;
        diag[couplings[i].index] += m * m * d;
    }
    let scale = diag.iter().fold(0.0f64, |a, &d| a.max(d.abs()));
    for (i, c) in couplings.iter().enumerate() {
        if c.mimic || diag[c.index] > 1e-12 * scale {
            continue;
        }
        return Err(Error::InvalidModel {
            reason: format!(
                "joint {i} (link {:?}): the body it moves and every body it carries have no mass \
                 and no inertia about its axis (mass matrix entry {:e}), so the mass matrix is not \
                 positive definite; give that link a mass or an inertia about the joint's axis, \
                 or make the joint fixed",
                frames[i + 1].name,
                diag[c.index]
            ),
        });
    }
    Ok(())
}

/// `λ(i)` of every joint; each parent must come before its child (so there is no cycle and one
/// root, the base).
fn resolve_parents(specs: &[ParentSpec]) -> Result<Vec<Option<usize>>> {
    specs
        .iter()
        .enumerate()
        .map(|(i, p)| match *p {
            ParentSpec::Previous => Ok(i.checked_sub(1)),
            ParentSpec::Base => Ok(None),
            ParentSpec::Joint(p) if p < i => Ok(Some(p)),
            ParentSpec::Joint(p) => Err(Error::InvalidModel {
                reason: format!(
                    "joint {i}: its parent, joint {p}, must come before it (joints in topological \
                     order: a parent before its children, so the tree has no cycle)"
                ),
            }),
        })
        .collect()
}

/// Each joint's coupling to the independent coordinates, and the joint of each coordinate. A
/// mimic of a mimic is followed to its independent joint; a loop of couplings is an error.
fn resolve_mimics(
    nb: usize,
    mimics: &[(usize, usize, f64, f64)],
) -> Result<(Vec<Coupling>, Vec<usize>)> {
    let bad = |reason: String| Error::InvalidModel { reason };
    let mut direct: Vec<Option<(usize, f64, f64)>> = vec![None; nb];
    for &(j, s, m, o) in mimics {
        if j >= nb || s >= nb {
            return Err(bad(format!(
                "mimic joint {j} of joint {s}: the model has joints 0..{}",
                nb - 1
            )));
        }
        if j == s {
            return Err(bad(format!("joint {j} cannot mimic itself")));
        }
        if !m.is_finite() || !o.is_finite() {
            return Err(bad(format!(
                "mimic joint {j}: multiplier and offset must be finite, got {m} and {o}"
            )));
        }
        if direct[j].is_some() {
            return Err(bad(format!("joint {j} has two mimic couplings")));
        }
        direct[j] = Some((s, m, o));
    }
    // Follow each coupling to an independent joint: q_j = m (m_s q_t + o_s) + o = (m m_s) q_t + ...
    let mut resolved: Vec<(usize, f64, f64)> = Vec::with_capacity(nb);
    for j in 0..nb {
        let (mut target, mut mult, mut off) = (j, 1.0, 0.0);
        let mut steps = 0;
        while let Some((s, m, o)) = direct[target] {
            off += mult * o;
            mult *= m;
            target = s;
            steps += 1;
            if steps > nb {
                return Err(bad(format!(
                    "joint {j}: its mimic couplings form a loop (each joint in it mimics the next)"
                )));
            }
        }
        resolved.push((target, mult, off));
    }
    let independent: Vec<usize> = (0..nb).filter(|&j| direct[j].is_none()).collect();
    let mut index = vec![usize::MAX; nb];
    for (k, &j) in independent.iter().enumerate() {
        index[j] = k;
    }
    let couplings = resolved
        .iter()
        .enumerate()
        .map(|(j, &(t, m, o))| Coupling {
            index: index[t],
            multiplier: m,
            offset: o,
            mimic: direct[j].is_some(),
        })
        .collect();
    Ok((couplings, independent))
}

/// The named frames in `fk_all` order, their placements moved into joint frames; names unique.
fn build_frames(
    joints: &[Joint],
    names: Option<(String, Vec<String>, String)>,
    extras: &[(String, Option<usize>, Se3)],
    tool_joint: usize,
    tool: &Se3,
) -> Result<Vec<Frame>> {
    let nb = joints.len();
    let (base, links, tool_name) = names.unwrap_or_else(|| {
        let links = (1..=nb).map(|i| format!("link{i}")).collect();
        ("base".to_string(), links, "tool".to_string())
    });
    if links.len() != nb {
        return Err(Error::InvalidModel {
            reason: format!(
                "frame names: expected one link frame name per joint ({nb}), got {}",
                links.len()
            ),
        });
    }
    let id = Se3::identity();
    let mut frames = vec![Frame {
        name: base,
        joint: None,
        placement: id,
        in_link: id,
    }];
    for (i, (name, j)) in links.into_iter().zip(joints).enumerate() {
        frames.push(Frame {
            name,
            joint: Some(i),
            placement: j.link_offset,
            in_link: id,
        });
    }
    frames.push(Frame {
        name: tool_name,
        joint: Some(tool_joint),
        placement: joints[tool_joint].link_offset.mul(tool),
        in_link: *tool,
    });
    for (name, joint, in_link) in extras {
        check_rigid(&format!("frame {name:?}"), in_link)?;
        let placement = match joint {
            None => *in_link,
            Some(j) if *j < nb => joints[*j].link_offset.mul(in_link),
            Some(j) => {
                return Err(Error::InvalidModel {
                    reason: format!(
                        "frame {name:?} is on joint {j}, but the model has joints 0..{}",
                        nb - 1
                    ),
                })
            }
        };
        frames.push(Frame {
            name: name.clone(),
            joint: *joint,
            placement,
            in_link: *in_link,
        });
    }
    for (k, f) in frames.iter().enumerate() {
        if f.name.is_empty() {
            return Err(Error::InvalidModel {
                reason: format!("frame {k} has an empty name"),
            });
        }
        if frames[..k].iter().any(|g| g.name == f.name) {
            return Err(Error::InvalidModel {
                reason: format!(
                    "two frames are named {:?}; frame names must be unique",
                    f.name
                ),
            });
        }
    }
    Ok(frames)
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
