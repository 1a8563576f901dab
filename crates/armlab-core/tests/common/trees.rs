//! Random kinematic trees for the dynamics tests: branches at any depth (each joint hangs from the
//! base or from any earlier joint), revolute and prismatic joints with any axis (random placements
//! before and after each joint), random bodies whose inertias meet the triangle inequality, random
//! drives (friction and rotor inertia), the tool on any body, random gravity, and optionally mimic
//! couplings (a mimic of a mimic included).

use armlab_core::model::Drive;
use armlab_core::spatial::{Mat3, Se3, Vec3};
use armlab_core::{Inertial, JointSpec, JointType, Model, ModelBuilder};
use nalgebra::{Rotation3, Unit};
use proptest::prelude::*;

/// A random rigid transform: rotation by `angle` about `axis`, then a translation.
pub fn pose(axis: [f64; 3], angle: f64, p: [f64; 3]) -> Se3 {
    let a = Vec3::new(axis[0], axis[1], axis[2] + 1e-3);
    let r = Rotation3::from_axis_angle(&Unit::new_normalize(a), angle);
    Se3::new(*r.matrix(), Vec3::new(p[0], p[1], p[2]))
}

/// A random rotation (a pose with no translation).
fn rotation_strategy() -> impl Strategy<Value = Se3> {
    ([-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0], -3.2f64..3.2)
        .prop_map(|(axis, angle)| pose(axis, angle, [0.0; 3]))
}

/// A random pose: any rotation, a translation within `reach` (m) on each axis.
fn pose_strategy(reach: f64) -> impl Strategy<Value = Se3> {
    (
        [-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0],
        -3.2f64..3.2,
        [-reach..reach, -reach..reach, -reach..reach],
    )
        .prop_map(|(axis, angle, p)| pose(axis, angle, p))
}

/// A random body: mass in [0.1, 10] kg, centre of mass within 0.5 m, and an inertia from second
/// moments A, B, C >= 0 about random principal axes (principal moments B + C, A + C, A + B, which
/// always meet the triangle inequality).
pub fn body_strategy() -> impl Strategy<Value = Inertial> {
    (
        0.1f64..10.0,
        [-0.5f64..0.5, -0.5f64..0.5, -0.5f64..0.5],
        [0.001f64..0.3, 0.001f64..0.3, 0.001f64..0.3],
        rotation_strategy(),
    )
        .prop_map(|(mass, com, [a, b, c], axes)| {
            let d = Mat3::from_diagonal(&Vec3::new(b + c, a + c, a + b));
            let i = axes.r * d * axes.r.transpose();
            Inertial {
                mass,
                com: Vec3::new(com[0], com[1], com[2]),
                inertia: (i + i.transpose()) * 0.5,
            }
        })
}

/// A random drive: viscous, smooth Coulomb and Stribeck friction, a rotor behind a gearbox.
pub fn drive_strategy() -> impl Strategy<Value = Drive> {
    (
        0.0f64..5.0,
        0.0f64..3.0,
        1e-3f64..0.5,
        0.0f64..2.0,
        1e-3f64..1.0,
        0.0f64..1e-3,
        1.0f64..100.0,
    )
        .prop_map(
            |(viscous, coulomb, cv, stribeck, sv, rotor_inertia, gear_ratio)| Drive {
                viscous,
                coulomb,
                coulomb_velocity: cv,
                stribeck,
                stribeck_velocity: sv,
                rotor_inertia,
                gear_ratio,
            },
        )
}

/// One joint of a random tree.
#[derive(Debug, Clone)]
pub struct TreeJoint {
    /// `λ(i)`: `None` for the base.
    pub parent: Option<usize>,
    /// The joint's spec (placements, type, offset, body, drive).
    pub spec: JointSpec,
    /// `(source, multiplier, offset)` if the joint may be made a mimic.
    pub mimic: Option<(usize, f64, f64)>,
}

/// A random tree and a random state of every joint (`nb` values each; a model with mimic joints
/// reads the first `n`).
#[derive(Debug, Clone)]
pub struct Tree {
    pub joints: Vec<TreeJoint>,
    pub tool_joint: usize,
    pub tool: Se3,
    pub gravity: [f64; 3],
    pub q: Vec<f64>,
    pub qd: Vec<f64>,
    /// An acceleration or a torque.
    pub x: Vec<f64>,
    pub wrench: [f64; 6],
}

/// How to build a [`Tree`]'s model.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Build {
    /// Apply the mimic couplings.
    pub mimic: bool,
    /// Keep the random drives (else ideal joints).
    pub drives: bool,
}

impl Tree {
    /// The model, with or without the mimic couplings and the drives.
    pub fn model(&self, how: Build) -> Model {
        self.model_with_tool(how, self.tool_joint)
    }

    /// [`Tree::model`] with the tool on the body of `tool_joint`.
    pub fn model_with_tool(&self, how: Build, tool_joint: usize) -> Model {
        let g = Vec3::new(self.gravity[0], self.gravity[1], self.gravity[2]);
        let mut b = ModelBuilder::new()
            .gravity(g)
            .tool(self.tool)
            .tool_on(tool_joint);
        for j in &self.joints {
            let mut s = j.spec.clone();
            if !how.drives {
                s.drive = Drive::default();
            }
            b = b.joint_on(s, j.parent);
        }
        if how.mimic {
            for (i, j) in self.joints.iter().enumerate() {
                if let Some((source, m, o)) = j.mimic {
                    b = b.mimic(i, source, m, o);
                }
            }
        }
        b.build().expect("a valid random tree")
    }

    /// The number of independent coordinates with the mimic couplings applied.
    pub fn n_mimic(&self) -> usize {
        self.joints.iter().filter(|j| j.mimic.is_none()).count()
    }
}

/// A random joint `i`: its parent drawn from the base and the joints before it (`chain`: the
/// previous joint), a mimic of an earlier joint or of any joint that is not a mimic with
/// probability `p_mimic` (never joint 0, so one coordinate at least).
fn joint_strategy(i: usize, chain: bool) -> impl Strategy<Value = (TreeJoint, bool, f64)> {
    (
        0..=i,
        pose_strategy(0.5),
        pose_strategy(0.5),
        prop::bool::weighted(0.3),
        -1.0f64..1.0,
        body_strategy(),
        drive_strategy(),
        (
            prop::bool::weighted(0.35),
            0.0f64..1.0,
            -2.0f64..2.0,
            -1.0f64..1.0,
        ),
    )
        .prop_map(
            move |(p, pre, post, prismatic, offset, body, drive, mimic)| {
                let parent = if chain {
                    i.checked_sub(1)
                } else if p == 0 {
                    None
                } else {
                    Some(p - 1)
                };
                let joint_type = if prismatic {
                    JointType::Prismatic
                } else {
                    JointType::Revolute
                };
                let spec = JointSpec {
                    joint_type,
                    pre,
                    post,
                    offset,
                    limits: [f64::NEG_INFINITY, f64::INFINITY],
                    velocity_limit: f64::INFINITY,
                    effort_limit: f64::INFINITY,
                    body,
                    drive,
                };
                let (is_mimic, u, m, o) = mimic;
                let j = TreeJoint {
                    parent,
                    spec,
                    mimic: Some((0, m, o)),
                };
                (j, is_mimic && i > 0, u)
            },
        )
}

/// Random trees of `joints` joints (a chain when `chain`), with their mimic choices resolved: a
/// mimic joint follows an earlier joint or any later joint that is not a mimic, so the couplings
/// never loop.
pub fn tree_strategy_in(
    joints: std::ops::Range<usize>,
    chain: bool,
) -> impl Strategy<Value = Tree> {
    joints.prop_flat_map(move |nb| {
        let js: Vec<_> = (0..nb).map(|i| joint_strategy(i, chain)).collect();
        (
            js,
            0..nb,
            pose_strategy(0.5),
            [-10.0f64..10.0, -10.0f64..10.0, -10.0f64..10.0],
            prop::collection::vec(-3.0f64..3.0, nb),
            prop::collection::vec(-2.0f64..2.0, nb),
            prop::collection::vec(-5.0f64..5.0, nb),
            [
                -20.0f64..20.0,
                -20.0f64..20.0,
                -20.0f64..20.0,
                -5.0f64..5.0,
                -5.0f64..5.0,
                -5.0f64..5.0,
            ],
        )
            .prop_map(|(js, tool_joint, tool, gravity, q, qd, x, wrench)| {
                let flags: Vec<bool> = js.iter().map(|j| j.1).collect();
                let joints = js
                    .into_iter()
                    .enumerate()
                    .map(|(i, (mut j, is_mimic, u))| {
                        let sources: Vec<usize> = (0..flags.len())
                            .filter(|&k| k != i && (k < i || !flags[k]))
                            .collect();
                        j.mimic = match (is_mimic, j.mimic) {
                            (true, Some((_, m, o))) if !sources.is_empty() => {
                                let k =
                                    ((u * sources.len() as f64) as usize).min(sources.len() - 1);
                                Some((sources[k], m, o))
                            }
                            _ => None,
                        };
                        j
                    })
                    .collect();
                Tree {
                    joints,
                    tool_joint,
                    tool,
                    gravity,
                    q,
                    qd,
                    x,
                    wrench,
                }
            })
    })
}

/// Random trees of 1 to 9 joints.
pub fn tree_strategy() -> impl Strategy<Value = Tree> {
    tree_strategy_in(1..10, false)
}

/// A random tree from a fixed seed: the first of `joints` joints with a mimic coupling that leaves
/// `n < nb` when `mimic`.
pub fn sample_tree(joints: std::ops::Range<usize>, mimic: bool) -> Tree {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    loop {
        let t = tree_strategy_in(joints.clone(), false)
            .new_tree(&mut runner)
            .unwrap()
            .current();
        if !mimic || t.n_mimic() < t.joints.len() {
            return t;
        }
    }
}
