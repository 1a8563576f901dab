//! Identities and property tests of the dynamics on random chains (both DH conventions, random
//! masses, centres of mass and inertias that meet the triangle inequality, random gravity).
//!
//! Tolerances, all relative to the scale of the quantity compared (`scale = 1 + max |entry|`):
//! - 1e-12 for identities between two evaluations of the same recursion or algebraically exact
//!   ones computed by different algorithms with O(n) rounding (CRBA = RNEA columns, g = RNEA(q, 0, 0),
//!   C qd + g = RNEA(q, qd, 0), the tool wrench as `-J^T f`, energy `1/2 qd' M qd`, closed forms);
//! - 1e-10 for results that go through a solve (`ABA(RNEA(qdd)) = qdd`, `M^-1 M = I`, ABA = CRBA
//!   route), multiplied by the condition number of `M` where it enters (`M^-1 M`, `qdd`);
//! - 1e-9 for derivatives by 6th-order central differences at h = 1e-3 (`Mdot - 2C` skew,
//!   `dV/dq = g`; for `dE/dt = qd . tau` along the flow h = 1e-3 / sqrt(1 + max |qdd|)):
//!   truncation ~h^6 = 1e-18 times the 7th derivative, rounding ~1e-16/h = 1e-13 times the scale.
//!   For the energy the scale includes the rounding floor of evaluating E itself, 4e-15 |E| / h
//!   (|E| reaches 1e3 J on the random chains, so the floor is ~4e-9 J/s there).

use armlab_core::batch;
use armlab_core::dynamics::{self as dyn_, reference};
use armlab_core::kinematics::{self as kin, JacobianFrame};
use armlab_core::model::Drive;
use armlab_core::spatial::{Mat3, Se3, Vec3};
use armlab_core::{
    Convention, Data, DhRow, Error, Inertial, JointSpec, JointType, Model, ModelBuilder,
};
use nalgebra::{DMatrix, Rotation3, SymmetricEigen, Unit};
use proptest::prelude::*;

mod common;
use common::trees::drive_strategy;
use common::{row, row_strategy};

// ------------------------------------------------------------------------------------------------
// random chains

#[derive(Debug, Clone)]
struct Body {
    mass: f64,
    com: [f64; 3],
    /// Second moments A, B, C >= 0 of the mass about the principal axes: the principal moments
    /// are B + C, A + C, A + B, which always meet the triangle inequality.
    second: [f64; 3],
    /// Axis-angle of the principal axes.
    axis: [f64; 3],
    angle: f64,
}

impl Body {
    fn inertial(&self) -> Inertial {
        let [a, b, c] = self.second;
        let d = Mat3::from_diagonal(&Vec3::new(b + c, a + c, a + b));
        let axis = Vec3::new(self.axis[0], self.axis[1], self.axis[2] + 1e-3);
        let r = Rotation3::from_axis_angle(&Unit::new_normalize(axis), self.angle);
        let i = r.matrix() * d * r.matrix().transpose();
        Inertial {
            mass: self.mass,
            com: Vec3::new(self.com[0], self.com[1], self.com[2]),
            inertia: (i + i.transpose()) * 0.5,
        }
    }
}

fn body_strategy() -> impl Strategy<Value = Body> {
    (
        0.1f64..10.0,
        [-0.5f64..0.5, -0.5f64..0.5, -0.5f64..0.5],
        [0.001f64..0.3, 0.001f64..0.3, 0.001f64..0.3],
        [-1.0f64..1.0, -1.0f64..1.0, -1.0f64..1.0],
        -3.2f64..3.2,
    )
        .prop_map(|(mass, com, second, axis, angle)| Body {
            mass,
            com,
            second,
            axis,
            angle,
        })
}

/// A random chain and a random state `(q, qd, qdd or tau)`.
#[derive(Debug, Clone)]
struct Case {
    rows: Vec<DhRow>,
    bodies: Vec<Body>,
    modified: bool,
    tool: [f64; 3],
    gravity: [f64; 3],
    q: Vec<f64>,
    qd: Vec<f64>,
    x: Vec<f64>,
    wrench: [f64; 6],
}

impl Case {
    fn model(&self) -> Model {
        self.model_with(&[])
    }

    /// The chain with the given drives on its first joints (ideal drives on the rest).
    fn model_with(&self, drives: &[Drive]) -> Model {
        let conv = if self.modified {
            Convention::Modified
        } else {
            Convention::Standard
        };
        let mut b = ModelBuilder::new()
            .tool(Se3::rot_x(0.4).mul(&Se3::trans(self.tool[0], self.tool[1], self.tool[2])))
            .gravity(Vec3::new(self.gravity[0], self.gravity[1], self.gravity[2]));
        for (i, (r, body)) in self.rows.iter().zip(&self.bodies).enumerate() {
            let mut s = JointSpec::from_dh(r, conv);
            s.body = body.inertial();
            if let Some(d) = drives.get(i) {
                s.drive = *d;
            }
            b = b.joint(s);
        }
        b.build().expect("a valid random chain")
    }
}

fn case_strategy() -> impl Strategy<Value = Case> {
    case_strategy_in(1..8)
}

/// Random chains with a joint count in `joints`.
fn case_strategy_in(joints: std::ops::Range<usize>) -> impl Strategy<Value = Case> {
    joints.prop_flat_map(|n| {
        (
            prop::collection::vec(row_strategy(0.3), n),
            prop::collection::vec(body_strategy(), n),
            prop::bool::ANY,
            [-0.5f64..0.5, -0.5f64..0.5, -0.5f64..0.5],
            [-10.0f64..10.0, -10.0f64..10.0, -10.0f64..10.0],
            prop::collection::vec(-3.0f64..3.0, n),
            prop::collection::vec(-2.0f64..2.0, n),
            prop::collection::vec(-5.0f64..5.0, n),
            [
                -20.0f64..20.0,
                -20.0f64..20.0,
                -20.0f64..20.0,
                -5.0f64..5.0,
                -5.0f64..5.0,
                -5.0f64..5.0,
            ],
        )
            .prop_map(
                |(rows, bodies, modified, tool, gravity, q, qd, x, wrench)| Case {
                    rows,
                    bodies,
                    modified,
                    tool,
                    gravity,
                    q,
                    qd,
                    x,
                    wrench,
                },
            )
    })
}

/// A random chain with random drives (friction and rotor inertia) on every joint.
fn driven_case_strategy() -> impl Strategy<Value = (Case, Vec<Drive>)> {
    case_strategy().prop_flat_map(|c| {
        let n = c.rows.len();
        (Just(c), prop::collection::vec(drive_strategy(), n))
    })
}

// ------------------------------------------------------------------------------------------------
// helpers

fn scale(x: &[f64]) -> f64 {
    1.0 + x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
}

fn rnea(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64], f: Option<&[f64]>) -> Vec<f64> {
    let mut d = Data::new(model);
    let mut tau = vec![0.0; model.n()];
    dyn_::rnea(model, &mut d, q, qd, qdd, f, &mut tau).unwrap();
    tau
}

fn mass(model: &Model, q: &[f64]) -> Vec<f64> {
    let n = model.n();
    let mut d = Data::new(model);
    let mut m = vec![0.0; n * n];
    dyn_::mass_matrix(model, &mut d, q, &mut m).unwrap();
    m
}

fn coriolis(model: &Model, q: &[f64], qd: &[f64]) -> Vec<f64> {
    let n = model.n();
    let mut d = Data::new(model);
    let mut c = vec![0.0; n * n];
    dyn_::coriolis_matrix(model, &mut d, q, qd, &mut c).unwrap();
    c
}

fn aba(model: &Model, q: &[f64], qd: &[f64], tau: &[f64], f: Option<&[f64]>) -> Vec<f64> {
    let mut d = Data::new(model);
    let mut qdd = vec![0.0; model.n()];
    dyn_::aba(model, &mut d, q, qd, tau, f, &mut qdd).unwrap();
    qdd
}

fn energy(model: &Model, q: &[f64], qd: &[f64]) -> f64 {
    let mut d = Data::new(model);
    dyn_::kinetic_energy(model, &mut d, q, qd).unwrap()
        + dyn_::potential_energy(model, &mut d, q).unwrap()
}

/// `x + s y`.
fn axpy(x: &[f64], s: f64, y: &[f64]) -> Vec<f64> {
    x.iter().zip(y).map(|(a, b)| a + s * b).collect()
}

/// Sixth-order central difference `f'(0)` of a vector function of one variable, step `h`:
/// `(45 (f(h) - f(-h)) - 9 (f(2h) - f(-2h)) + (f(3h) - f(-3h))) / (60 h)`.
fn derivative(h: f64, f: impl Fn(f64) -> Vec<f64>) -> Vec<f64> {
    let (p1, m1, p2, m2, p3, m3) = (
        f(h),
        f(-h),
        f(2.0 * h),
        f(-2.0 * h),
        f(3.0 * h),
        f(-3.0 * h),
    );
    (0..p1.len())
        .map(|k| (45.0 * (p1[k] - m1[k]) - 9.0 * (p2[k] - m2[k]) + (p3[k] - m3[k])) / (60.0 * h))
        .collect()
}

fn condition(m: &[f64], n: usize) -> f64 {
    let e = SymmetricEigen::new(DMatrix::from_row_slice(n, n, m)).eigenvalues;
    let (lo, hi) = e
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), v| (l.min(*v), h.max(*v)));
    hi / lo
}

// ------------------------------------------------------------------------------------------------
// identities with joint friction and rotor inertia

/// ABA(q, qd, RNEA(q, qd, qdd)) = qdd for the case's state on `model`, without and with the tool
/// wrench, and the ABA equals the CRBA route M^-1 (tau - b): 1e-10 times cond(M).
fn check_aba_inverts_rnea(model: &Model, c: &Case) -> Result<(), TestCaseError> {
    let n = model.n();
    let kappa = condition(&mass(model, &c.q), n);
    for f in [None, Some(&c.wrench[..])] {
        let tau = rnea(model, &c.q, &c.qd, &c.x, f);
        let qdd = aba(model, &c.q, &c.qd, &tau, f);
        let tol = 1e-10 * kappa.max(1.0) * scale(&c.x);
        prop_assert!(
            max_diff(&qdd, &c.x) < tol,
            "{} >= {tol}",
            max_diff(&qdd, &c.x)
        );
        let mut d = Data::new(model);
        let mut qdd2 = vec![0.0; n];
        dyn_::forward_dynamics_crba(model, &mut d, &c.q, &c.qd, &tau, f, &mut qdd2).unwrap();
        prop_assert!(max_diff(&qdd, &qdd2) < tol);
    }
    Ok(())
}

fn rigid_rnea(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
    let mut d = Data::new(model);
    let mut tau = vec![0.0; model.n()];
    dyn_::rnea_with(model, &mut d, q, qd, qdd, None, &mut tau, false).unwrap();
    tau
}

proptest! {
    /// RNEA = rigid-body RNEA + armature qdd + friction(qd), and the rigid part is the ideal chain's.
    #[test]
    fn drives_add_armature_and_friction(c in driven_case_strategy()) {
        let (c, drives) = c;
        let model = c.model_with(&drives);
        let ideal = c.model();
        let tau = rnea(&model, &c.q, &c.qd, &c.x, None);
        let rigid = rigid_rnea(&model, &c.q, &c.qd, &c.x);
        prop_assert_eq!(&rigid, &rnea(&ideal, &c.q, &c.qd, &c.x, None));
        for (i, d) in drives.iter().enumerate() {
            let want = rigid[i] + d.armature() * c.x[i] + d.friction(c.qd[i]);
            prop_assert!((tau[i] - want).abs() <= 1e-12 * scale(&tau));
            // Friction opposes motion: it has the sign of qd and vanishes at rest.
            prop_assert!(d.friction(c.qd[i]) * c.qd[i] >= 0.0);
            prop_assert_eq!(d.friction(0.0), 0.0);
        }
        // Gravity is unchanged.
        let (mut g, mut g0) = (vec![0.0; c.q.len()], vec![0.0; c.q.len()]);
        dyn_::gravity(&model, &mut Data::new(&model), &c.q, &mut g).unwrap();
        dyn_::gravity(&ideal, &mut Data::new(&ideal), &c.q, &mut g0).unwrap();
        prop_assert_eq!(g, g0);
    }

    /// CRBA = RNEA columns (armature on the diagonal), and M = M_rigid + diag(armature).
    #[test]
    fn crba_with_armature(c in driven_case_strategy()) {
        let (c, drives) = c;
        let model = c.model_with(&drives);
        let n = model.n();
        let m = mass(&model, &c.q);
        let m0 = mass(&c.model(), &c.q);
        let zero = vec![0.0; n];
        let g = rnea(&model, &c.q, &zero, &zero, None);
        for k in 0..n {
            let mut e = vec![0.0; n];
            e[k] = 1.0;
            let col: Vec<f64> = rnea(&model, &c.q, &zero, &e, None).iter().zip(&g).map(|(a, b)| a - b).collect();
            let mk: Vec<f64> = (0..n).map(|i| m[i * n + k]).collect();
            prop_assert!(max_diff(&col, &mk) < 1e-12 * scale(&m));
            for i in 0..n {
                let arm = if i == k { drives[i].armature() } else { 0.0 };
                prop_assert!((m[i * n + k] - m0[i * n + k] - arm).abs() < 1e-12 * scale(&m));
            }
        }
    }

    /// ABA(q, qd, RNEA(q, qd, qdd)) = qdd with friction and armature, by ABA and by the CRBA route.
    #[test]
    fn aba_inverts_rnea_with_drives(c in driven_case_strategy()) {
        let (c, drives) = c;
        let model = c.model_with(&drives);
        check_aba_inverts_rnea(&model, &c)?;
    }

    /// Along the flow of ABA with constant torques, dE/dt = qd . (tau - friction), E including the
    /// rotors' 1/2 armature qd^2; and T = 1/2 qd' M qd with M carrying the armature.
    #[test]
    fn energy_balance_with_drives(c in driven_case_strategy()) {
        let (c, drives) = c;
        let model = c.model_with(&drives);
        let n = model.n();
        let m = mass(&model, &c.q);
        let t = dyn_::kinetic_energy(&model, &mut Data::new(&model), &c.q, &c.qd).unwrap();
        let t2: f64 = 0.5 * (0..n).map(|i| (0..n).map(|k| c.qd[i] * m[i * n + k] * c.qd[k]).sum::<f64>()).sum::<f64>();
        prop_assert!((t - t2).abs() < 1e-12 * (1.0 + t2.abs()));
        let tau = &c.x;
        let qdd = aba(&model, &c.q, &c.qd, tau, None);
        let h = 1e-3 / scale(&qdd).sqrt();
        let de = derivative(h, |t| {
            vec![energy(&model, &axpy(&c.q, t, &c.qd), &axpy(&c.qd, t, &qdd))]
        })[0];
        let power: f64 = (0..n).map(|i| c.qd[i] * (tau[i] - drives[i].friction(c.qd[i]))).sum();
        let s = 1.0 + power.abs() + c.qd.iter().zip(&qdd).map(|(a, b)| (a * b).abs()).sum::<f64>();
        let floor = 4e-15 * energy(&model, &c.q, &c.qd).abs() / h;
        prop_assert!((de - power).abs() < 1e-9 * s + floor, "dE/dt {de} vs qd.(tau - f) {power}");
    }
}

/// Drive parameters are validated, naming the joint and the parameter.
#[test]
fn bad_drive_parameters_are_rejected() {
    let dh = row(0.3, 0.0, 0.0, 0.0, JointType::Revolute);
    type Spoil = fn(&mut Drive);
    let bad: [(&str, Spoil); 7] = [
        ("viscous", |d| d.viscous = -1.0),
        ("coulomb", |d| d.coulomb = f64::NAN),
        ("coulomb_velocity", |d| d.coulomb_velocity = 0.0),
        ("stribeck", |d| d.stribeck = f64::INFINITY),
        ("stribeck_velocity", |d| d.stribeck_velocity = -1e-3),
        ("rotor_inertia", |d| d.rotor_inertia = -1e-6),
        ("gear_ratio", |d| d.gear_ratio = 0.0),
    ];
    for (name, spoil) in bad {
        let mut s = JointSpec::from_dh(&dh, Convention::Modified);
        spoil(&mut s.drive);
        match ModelBuilder::new().joint(s).build() {
            Err(Error::InvalidModel { reason }) => {
                assert!(
                    reason.contains("joint 0") && reason.contains(name),
                    "{reason}"
                )
            }
            other => panic!("{name}: expected InvalidModel, got {other:?}"),
        }
    }
}

/// A one-joint pendulum at rest with viscous friction: tau = (I + armature) qdd + b qd, and the
/// smooth Coulomb model saturates at the Coulomb level far from rest.
#[test]
fn single_joint_drive_closed_form() {
    let dh = row(0.0, 0.0, 0.0, 0.0, JointType::Revolute);
    let mut s = JointSpec::from_dh(&dh, Convention::Modified);
    s.body = Inertial {
        mass: 2.0,
        com: Vec3::zeros(),
        inertia: Mat3::from_diagonal(&Vec3::new(0.1, 0.1, 0.2)),
    };
    s.drive = Drive {
        viscous: 0.5,
        coulomb: 1.5,
        rotor_inertia: 1e-4,
        gear_ratio: 50.0,
        ..Drive::default()
    };
    let model = ModelBuilder::new().joint(s).build().unwrap();
    let tau = rnea(&model, &[0.3], &[2.0], &[3.0], None);
    let want = (0.2 + 0.25) * 3.0 + 0.5 * 2.0 + 1.5 * (2.0f64 / 1e-3).tanh();
    assert!((tau[0] - want).abs() < 1e-12, "{} vs {want}", tau[0]);
    assert!((mass(&model, &[0.3])[0] - 0.45).abs() < 1e-15);
    let qdd = aba(&model, &[0.3], &[2.0], &tau, None);
    assert!((qdd[0] - 3.0).abs() < 1e-12);
}

// ------------------------------------------------------------------------------------------------
// identities on random chains

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// CRBA column i equals RNEA(q, 0, e_i) - g(q).
    #[test]
    fn crba_equals_rnea_columns(c in case_strategy()) {
        let model = c.model();
        let n = model.n();
        let m = mass(&model, &c.q);
        let zero = vec![0.0; n];
        let g = rnea(&model, &c.q, &zero, &zero, None);
        let tol = 1e-12 * scale(&m);
        for i in 0..n {
            let mut e = zero.clone();
            e[i] = 1.0;
            let col = rnea(&model, &c.q, &zero, &e, None);
            for k in 0..n {
                prop_assert!((m[k * n + i] - (col[k] - g[k])).abs() < tol, "M[{k},{i}]");
            }
        }
    }

    /// The batch kernels (several states side by side, `armlab_core::batch`) give what one-state
    /// calls give, bit for bit: RNEA with and without drives, g and C qd + g, on 9 states (two
    /// groups of four and one left over) of a random chain whose first joints have drives.
    #[test]
    fn batch_kernels_equal_single_calls_exactly(
        c in case_strategy(),
        drives in prop::collection::vec(drive_strategy(), 0..3),
        spread in prop::collection::vec(-4.0f64..4.0, 9),
    ) {
        let model = c.model_with(&drives);
        let n = model.n();
        let rows = spread.len();
        let shift = |x: &[f64], k: usize, s: f64| -> Vec<f64> {
            x.iter().enumerate().map(|(i, v)| v + s * (1.0 + (i + k) as f64).sin()).collect()
        };
        let mut qs = Vec::new();
        let mut qds = Vec::new();
        let mut xs = Vec::new();
        for (k, s) in spread.iter().enumerate() {
            qs.extend(shift(&c.q, k, *s));
            qds.extend(shift(&c.qd, k, 0.5 * s));
            xs.extend(shift(&c.x, k, 2.0 * s));
        }
        let mut tau = vec![0.0; rows * n];
        let mut rigid = vec![0.0; rows * n];
        let mut g = vec![0.0; rows * n];
        let mut b = vec![0.0; rows * n];
        batch::rnea_batch(&model, &qs, &qds, &xs, None, &mut tau).unwrap();
        batch::rnea_batch_with(&model, &qs, &qds, &xs, None, &mut rigid, false).unwrap();
        batch::gravity_batch(&model, &qs, &mut g).unwrap();
        batch::bias_batch(&model, &qs, &qds, &mut b).unwrap();
        let mut d = Data::new(&model);
        let mut one = vec![0.0; n];
        for k in 0..rows {
            let r = k * n..(k + 1) * n;
            let (q, qd, x) = (&qs[r.clone()], &qds[r.clone()], &xs[r.clone()]);
            dyn_::rnea(&model, &mut d, q, qd, x, None, &mut one).unwrap();
            prop_assert_eq!(&tau[r.clone()], &one[..]);
            dyn_::rnea_with(&model, &mut d, q, qd, x, None, &mut one, false).unwrap();
            prop_assert_eq!(&rigid[r.clone()], &one[..]);
            dyn_::gravity(&model, &mut d, q, &mut one).unwrap();
            prop_assert_eq!(&g[r.clone()], &one[..]);
            dyn_::bias(&model, &mut d, q, qd, &mut one).unwrap();
            prop_assert_eq!(&b[r.clone()], &one[..]);
        }
    }

    /// M is symmetric (exactly: both halves are written from one value) and positive definite.
    #[test]
    fn mass_matrix_is_symmetric_positive_definite(c in case_strategy()) {
        let model = c.model();
        let n = model.n();
        let m = mass(&model, &c.q);
        for i in 0..n {
            for k in 0..n {
                prop_assert_eq!(m[i * n + k], m[k * n + i]);
            }
        }
        let e = SymmetricEigen::new(DMatrix::from_row_slice(n, n, &m)).eigenvalues;
        prop_assert!(e.iter().all(|v| *v > 0.0), "eigenvalues {e:?}");
    }

    /// ABA(q, qd, RNEA(q, qd, qdd)) = qdd, and the same with a tool wrench; ABA equals the CRBA
    /// route M^-1 (tau - b). Short chains and long ones (past the ABA's low-rank form, which serves
    /// up to 12 joints).
    #[test]
    fn aba_inverts_rnea(c in prop_oneof![case_strategy(), case_strategy_in(13..17)]) {
        let model = c.model();
        check_aba_inverts_rnea(&model, &c)?;
    }

    /// Mdot - 2C is skew-symmetric and C + C^T = Mdot (Mdot by central differences along qd).
    #[test]
    fn mdot_minus_2c_is_skew(c in case_strategy()) {
        let model = c.model();
        let n = model.n();
        let cm = coriolis(&model, &c.q, &c.qd);
        let mdot = derivative(1e-3, |t| mass(&model, &axpy(&c.q, t, &c.qd)));
        let tol = 1e-9 * scale(&mdot).max(scale(&cm));
        for i in 0..n {
            for k in 0..n {
                let s = (mdot[i * n + k] - 2.0 * cm[i * n + k]) + (mdot[k * n + i] - 2.0 * cm[k * n + i]);
                prop_assert!(s.abs() < tol, "(Mdot - 2C) + (.)^T [{i},{k}] = {s}");
                let sym = cm[i * n + k] + cm[k * n + i] - mdot[i * n + k];
                prop_assert!(sym.abs() < tol, "C + C^T - Mdot [{i},{k}] = {sym}");
            }
        }
    }

    /// The Christoffel symbols are symmetric in their last two indices: C(q, x) y = C(q, y) x.
    /// With C + C^T = Mdot this singles out the Christoffel-consistent C among all factorisations.
    #[test]
    fn coriolis_is_christoffel(c in case_strategy()) {
        let model = c.model();
        let n = model.n();
        let (x, y) = (&c.qd, &c.x);
        let cx = coriolis(&model, &c.q, x);
        let cy = coriolis(&model, &c.q, y);
        let a: Vec<f64> = (0..n).map(|i| (0..n).map(|k| cx[i * n + k] * y[k]).sum()).collect();
        let b: Vec<f64> = (0..n).map(|i| (0..n).map(|k| cy[i * n + k] * x[k]).sum()).collect();
        prop_assert!(max_diff(&a, &b) < 1e-12 * scale(&a).max(scale(&cx)).max(scale(&cy)) * scale(x) * scale(y));
    }

    /// g = RNEA(q, 0, 0) and C qd + g = RNEA(q, qd, 0) = bias.
    #[test]
    fn gravity_and_bias_are_rnea(c in case_strategy()) {
        let model = c.model();
        let n = model.n();
        let zero = vec![0.0; n];
        let mut d = Data::new(&model);
        let mut g = vec![0.0; n];
        dyn_::gravity(&model, &mut d, &c.q, &mut g).unwrap();
        let g0 = rnea(&model, &c.q, &zero, &zero, None);
        prop_assert!(max_diff(&g, &g0) < 1e-12 * scale(&g0));
        let mut b = vec![0.0; n];
        dyn_::bias(&model, &mut d, &c.q, &c.qd, &mut b).unwrap();
        let b0 = rnea(&model, &c.q, &c.qd, &zero, None);
        prop_assert!(max_diff(&b, &b0) < 1e-12 * scale(&b0));
        let cm = coriolis(&model, &c.q, &c.qd);
        let cqd: Vec<f64> = (0..n).map(|i| (0..n).map(|k| cm[i * n + k] * c.qd[k]).sum::<f64>() + g[i]).collect();
        prop_assert!(max_diff(&cqd, &b0) < 1e-12 * scale(&b0).max(scale(&cm) * scale(&c.qd)));
    }

    /// g = dV/dq and kinetic energy = 1/2 qd' M qd.
    #[test]
    fn energies(c in case_strategy()) {
        let model = c.model();
        let n = model.n();
        let mut d = Data::new(&model);
        let mut g = vec![0.0; n];
        dyn_::gravity(&model, &mut d, &c.q, &mut g).unwrap();
        for i in 0..n {
            let mut e = vec![0.0; n];
            e[i] = 1.0;
            let dv = derivative(1e-3, |t| {
                let mut d = Data::new(&model);
                vec![dyn_::potential_energy(&model, &mut d, &axpy(&c.q, t, &e)).unwrap()]
            });
            prop_assert!((dv[0] - g[i]).abs() < 1e-9 * scale(&g), "dV/dq{i} {} vs g {}", dv[0], g[i]);
        }
        let m = mass(&model, &c.q);
        let t = dyn_::kinetic_energy(&model, &mut d, &c.q, &c.qd).unwrap();
        let t2: f64 = 0.5 * (0..n).map(|i| (0..n).map(|k| c.qd[i] * m[i * n + k] * c.qd[k]).sum::<f64>()).sum::<f64>();
        prop_assert!((t - t2).abs() < 1e-12 * (1.0 + t2.abs()));
    }

    /// Along the flow of ABA with constant torques, dE/dt = qd . tau (plus the tool wrench's power
    /// f . v_P, here without).
    #[test]
    fn energy_balance(c in case_strategy()) {
        let model = c.model();
        let tau = &c.x;
        let qdd = aba(&model, &c.q, &c.qd, tau, None);
        // A shorter step for large accelerations keeps the path where the formula's truncation is small.
        let h = 1e-3 / scale(&qdd).sqrt();
        let de = derivative(h, |t| {
            vec![energy(&model, &axpy(&c.q, t, &c.qd), &axpy(&c.qd, t, &qdd))]
        })[0];
        let power: f64 = c.qd.iter().zip(tau).map(|(a, b)| a * b).sum();
        let s = 1.0 + power.abs() + c.qd.iter().zip(&qdd).map(|(a, b)| (a * b).abs()).sum::<f64>();
        let floor = 4e-15 * energy(&model, &c.q, &c.qd).abs() / h;
        prop_assert!((de - power).abs() < 1e-9 * s + floor, "dE/dt {de} vs qd.tau {power}");
    }

    /// M^-1 M = I.
    #[test]
    fn inverse_mass_matrix_inverts(c in case_strategy()) {
        let model = c.model();
        let n = model.n();
        let m = mass(&model, &c.q);
        let mut d = Data::new(&model);
        let mut mi = vec![0.0; n * n];
        dyn_::inverse_mass_matrix(&model, &mut d, &c.q, &mut mi).unwrap();
        let tol = 1e-10 * condition(&m, n).max(1.0);
        for i in 0..n {
            for k in 0..n {
                let p: f64 = (0..n).map(|j| mi[i * n + j] * m[j * n + k]).sum();
                let e = if i == k { 1.0 } else { 0.0 };
                prop_assert!((p - e).abs() < tol, "(M^-1 M)[{i},{k}] = {p}");
            }
        }
    }

    /// The tool wrench enters as -J^T f (J the base Jacobian of the tool point, linear rows first).
    #[test]
    fn tool_wrench_is_minus_jacobian_transpose(c in case_strategy()) {
        let model = c.model();
        let n = model.n();
        let with = rnea(&model, &c.q, &c.qd, &c.x, Some(&c.wrench));
        let without = rnea(&model, &c.q, &c.qd, &c.x, None);
        let mut d = Data::new(&model);
        kin::forward(&model, &mut d, &c.q).unwrap();
        let mut j = vec![0.0; 6 * n];
        kin::jacobian_into(&model, &d, JacobianFrame::Base, &mut j);
        for i in 0..n {
            let jtf: f64 = (0..6).map(|k| j[k * n + i] * c.wrench[k]).sum();
            prop_assert!((with[i] - (without[i] - jtf)).abs() < 1e-12 * scale(&with).max(scale(&without)) * 20.0);
        }
    }
}

// ------------------------------------------------------------------------------------------------
// closed forms

/// A planar 2R arm (standard DH, a1, a2, gravity along -y0): the textbook mass matrix, Coriolis
/// matrix and gravity (Spong, Hutchinson and Vidyasagar 2006, sec. 7.4.1).
#[test]
fn planar_2r_matches_the_closed_form() {
    let (l1, l2, lc1, lc2, m1, m2, i1, i2, g0) = (1.1, 0.8, 0.45, 0.35, 3.0, 2.0, 0.2, 0.1, 9.81);
    let rows = [
        row(l1, 0.0, 0.0, 0.0, JointType::Revolute),
        row(l2, 0.0, 0.0, 0.0, JointType::Revolute),
    ];
    let mut b = ModelBuilder::new().gravity(Vec3::new(0.0, -g0, 0.0));
    for (r, (m, lc, izz, l)) in rows.iter().zip([(m1, lc1, i1, l1), (m2, lc2, i2, l2)]) {
        let mut s = JointSpec::from_dh(r, Convention::Standard);
        // Standard DH: link frame i is at the far end of link i; the CoM is lc from the joint.
        s.body = Inertial {
            mass: m,
            com: Vec3::new(lc - l, 0.0, 0.0),
            inertia: Mat3::from_diagonal(&Vec3::new(izz * 0.5, izz * 0.5 + 1e-3, izz)),
        };
        b = b.joint(s);
    }
    let model = b.build().unwrap();
    let (q, qd): ([f64; 2], [f64; 2]) = ([0.7, -1.3], [0.9, -0.4]);
    let (c1, c2, c12) = (q[0].cos(), q[1].cos(), (q[0] + q[1]).cos());
    let s2 = q[1].sin();
    let m11 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i1 + i2;
    let m12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
    let m22 = m2 * lc2 * lc2 + i2;
    let m = mass(&model, &q);
    assert!(max_diff(&m, &[m11, m12, m12, m22]) < 1e-12, "{m:?}");
    let h = -m2 * l1 * lc2 * s2;
    let cm = coriolis(&model, &q, &qd);
    let c_ref = [h * qd[1], h * (qd[0] + qd[1]), -h * qd[0], 0.0];
    assert!(max_diff(&cm, &c_ref) < 1e-12, "{cm:?} vs {c_ref:?}");
    let g_ref = [
        (m1 * lc1 + m2 * l1) * g0 * c1 + m2 * lc2 * g0 * c12,
        m2 * lc2 * g0 * c12,
    ];
    let mut d = Data::new(&model);
    let mut g = [0.0; 2];
    dyn_::gravity(&model, &mut d, &q, &mut g).unwrap();
    assert!(max_diff(&g, &g_ref) < 1e-12, "{g:?} vs {g_ref:?}");
}

/// A single prismatic joint lifting a body against gravity: tau = m (qdd + 9.81) along z.
#[test]
fn prismatic_lift() {
    let dh = row(0.0, 0.0, 0.0, 0.0, JointType::Prismatic);
    let mut s = JointSpec::from_dh(&dh, Convention::Modified);
    s.body = Inertial {
        mass: 4.0,
        com: Vec3::new(0.3, -0.2, 0.1),
        inertia: Mat3::identity() * 0.05,
    };
    let model = ModelBuilder::new().joint(s).build().unwrap();
    let tau = rnea(&model, &[0.2], &[1.5], &[2.0], None);
    assert!((tau[0] - 4.0 * (2.0 + 9.81)).abs() < 1e-12);
    // A payload of 1.5 kg hanging at the tool: f_tool = m_p g.
    let tau = rnea(
        &model,
        &[0.2],
        &[0.0],
        &[0.0],
        Some(&[0.0, 0.0, -1.5 * 9.81, 0.0, 0.0, 0.0]),
    );
    assert!((tau[0] - 5.5 * 9.81).abs() < 1e-12);
}

// ------------------------------------------------------------------------------------------------
// batches and errors

fn prrr_like() -> Model {
    let deg = std::f64::consts::PI / 180.0;
    let rows = [
        (0.0, 0.0, 0.0, JointType::Prismatic),
        (0.0, 0.0, 0.0, JointType::Revolute),
        (0.5, -90.0 * deg, 0.0, JointType::Revolute),
        (0.0, -90.0 * deg, 0.5, JointType::Revolute),
    ];
    let mut b = ModelBuilder::new().tool(Se3::trans(0.3, 0.0, 0.5));
    for (k, (a, alpha, d, jt)) in rows.into_iter().enumerate() {
        let dh = row(a, alpha, d, 0.0, jt);
        let mut s = JointSpec::from_dh(&dh, Convention::Modified);
        s.body = Inertial {
            mass: 1.0 + k as f64,
            com: Vec3::new(0.1 * k as f64, 0.05, -0.2),
            inertia: Mat3::from_diagonal(&Vec3::new(0.1, 0.12, 0.15)),
        };
        b = b.joint(s);
    }
    b.build().unwrap()
}

#[test]
fn batches_equal_single_calls() {
    let model = prrr_like();
    let n = model.n();
    for count in [0usize, 1, 7, 1000] {
        let gen = |seed: f64| -> Vec<f64> {
            (0..count * n)
                .map(|k| ((k as f64 + 1.0) * seed).sin() * 2.0)
                .collect()
        };
        let (qs, qds, xs) = (gen(0.37), gen(1.91), gen(2.73));
        let wr: Vec<f64> = (0..count * 6)
            .map(|k| (k as f64 * 0.7).cos() * 3.0)
            .collect();
        let mut tau = vec![0.0; count * n];
        batch::rnea_batch(&model, &qs, &qds, &xs, Some(&wr), &mut tau).unwrap();
        let mut qdd = vec![0.0; count * n];
        batch::aba_batch(&model, &qs, &qds, &tau, Some(&wr), &mut qdd).unwrap();
        let mut ms = vec![0.0; count * n * n];
        batch::mass_matrix_batch(&model, &qs, &mut ms).unwrap();
        let mut mis = vec![0.0; count * n * n];
        batch::inverse_mass_matrix_batch(&model, &qs, &mut mis).unwrap();
        let mut cs = vec![0.0; count * n * n];
        batch::coriolis_batch(&model, &qs, &qds, &mut cs).unwrap();
        let mut gs = vec![0.0; count * n];
        batch::gravity_batch(&model, &qs, &mut gs).unwrap();
        let mut bs = vec![0.0; count * n];
        batch::bias_batch(&model, &qs, &qds, &mut bs).unwrap();
        let mut ts = vec![0.0; count];
        batch::kinetic_energy_batch(&model, &qs, &qds, &mut ts).unwrap();
        let mut vs = vec![0.0; count];
        batch::potential_energy_batch(&model, &qs, &mut vs).unwrap();
        let mut d = Data::new(&model);
        for k in 0..count {
            let r = k * n..(k + 1) * n;
            let rr = k * n * n..(k + 1) * n * n;
            let (q, qd, x) = (&qs[r.clone()], &qds[r.clone()], &xs[r.clone()]);
            let w = &wr[6 * k..6 * k + 6];
            assert_eq!(&tau[r.clone()], &rnea(&model, q, qd, x, Some(w))[..]);
            assert_eq!(
                &qdd[r.clone()],
                &aba(&model, q, qd, &tau[r.clone()], Some(w))[..]
            );
            assert!(max_diff(&qdd[r.clone()], x) < 1e-10);
            assert_eq!(&ms[rr.clone()], &mass(&model, q)[..]);
            assert_eq!(&cs[rr.clone()], &coriolis(&model, q, qd)[..]);
            let mut mi = vec![0.0; n * n];
            dyn_::inverse_mass_matrix(&model, &mut d, q, &mut mi).unwrap();
            assert_eq!(&mis[rr.clone()], &mi[..]);
            let mut g = vec![0.0; n];
            dyn_::gravity(&model, &mut d, q, &mut g).unwrap();
            assert_eq!(&gs[r.clone()], &g[..]);
            dyn_::bias(&model, &mut d, q, qd, &mut g).unwrap();
            assert_eq!(&bs[r.clone()], &g[..]);
            assert_eq!(ts[k], dyn_::kinetic_energy(&model, &mut d, q, qd).unwrap());
            assert_eq!(vs[k], dyn_::potential_energy(&model, &mut d, q).unwrap());
        }
    }
    // One wrench for every state.
    let qs = vec![0.1; 300 * n];
    let mut a = vec![0.0; 300 * n];
    let w = [1.0, 2.0, 3.0, 0.1, 0.2, 0.3];
    batch::rnea_batch(&model, &qs, &qs, &qs, Some(&w), &mut a).unwrap();
    assert_eq!(
        &a[..n],
        &rnea(&model, &qs[..n], &qs[..n], &qs[..n], Some(&w))[..]
    );
    assert_eq!(&a[299 * n..], &a[..n]);
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let model = prrr_like();
    let n = model.n();
    let mut d = Data::new(&model);
    let ok = vec![0.1; n];
    let mut out = vec![0.0; n];
    let mut outm = vec![0.0; n * n];
    let short = vec![0.1; n - 1];
    let mut nan = ok.clone();
    nan[2] = f64::NAN;
    let e = dyn_::rnea(&model, &mut d, &short, &ok, &ok, None, &mut out);
    assert!(matches!(e, Err(Error::DimensionMismatch { .. })));
    let e = dyn_::rnea(&model, &mut d, &ok, &nan, &ok, None, &mut out);
    assert!(matches!(e, Err(Error::NonFinite { index: 2, .. })), "{e:?}");
    let e = dyn_::rnea(&model, &mut d, &ok, &ok, &ok, Some(&[1.0; 5]), &mut out);
    assert!(matches!(e, Err(Error::DimensionMismatch { .. })));
    let e = dyn_::aba(&model, &mut d, &ok, &ok, &nan, None, &mut out);
    assert!(matches!(e, Err(Error::NonFinite { .. })));
    let e = dyn_::mass_matrix(&model, &mut d, &ok, &mut out);
    assert!(matches!(e, Err(Error::DimensionMismatch { .. })));
    let e = dyn_::coriolis_matrix(&model, &mut d, &ok, &short, &mut outm);
    assert!(matches!(e, Err(Error::DimensionMismatch { .. })));
    let e = dyn_::inverse_mass_matrix(&model, &mut d, &nan, &mut outm);
    assert!(matches!(e, Err(Error::NonFinite { .. })));
    assert!(dyn_::kinetic_energy(&model, &mut d, &ok, &short).is_err());
    assert!(dyn_::potential_energy(&model, &mut d, &nan).is_err());
    // A workspace of another model.
    let other = ModelBuilder::new()
        .dh(
            &[row(1.0, 0.0, 0.0, 0.0, JointType::Revolute)],
            Convention::Standard,
        )
        .build()
        .unwrap();
    let mut wrong = Data::new(&other);
    let e = dyn_::gravity(&model, &mut wrong, &ok, &mut out);
    assert!(matches!(e, Err(Error::DimensionMismatch { .. })));
    // Overflowing inputs give a numerical error.
    let huge = vec![1e200; n];
    let e = dyn_::rnea(&model, &mut d, &ok, &huge, &ok, None, &mut out);
    assert!(matches!(e, Err(Error::Numerical { .. })), "{e:?}");
    // Batches: ragged rows, mismatched rows, bad wrench rows, NaN rows.
    let mut o = vec![0.0; 2 * n];
    let qs = vec![0.1; 2 * n];
    assert!(batch::rnea_batch(&model, &qs[..2 * n - 1], &qs, &qs, None, &mut o).is_err());
    assert!(batch::rnea_batch(&model, &qs, &qs[..n], &qs, None, &mut o).is_err());
    assert!(batch::rnea_batch(&model, &qs, &qs, &qs, Some(&[0.0; 7]), &mut o).is_err());
    assert!(batch::rnea_batch(&model, &qs, &qs, &qs, None, &mut o[..n]).is_err());
    let mut qn = qs.clone();
    qn[n + 1] = f64::INFINITY;
    let e = batch::aba_batch(&model, &qs, &qn, &qs, None, &mut o);
    assert!(matches!(e, Err(Error::NonFinite { index: 1, .. })), "{e:?}");
    let big = vec![1e200; 1000 * n];
    let mut ob = vec![0.0; 1000 * n];
    let e = batch::bias_batch(&model, &big[..1000 * n], &big, &mut ob);
    assert!(matches!(e, Err(Error::Numerical { .. })), "{e:?}");
}

/// Kinematics-only models (negligible bodies) still have well-defined dynamics.
#[test]
fn negligible_bodies_stay_finite() {
    let rows: Vec<DhRow> = (0..6)
        .map(|k| row(0.3, 0.5 * k as f64, 0.1, 0.0, JointType::Revolute))
        .collect();
    let model = ModelBuilder::new()
        .dh(&rows, Convention::Modified)
        .build()
        .unwrap();
    let q = [0.1, 0.2, 0.3, -0.4, 0.5, -0.6];
    let tau = rnea(&model, &q, &q, &q, None);
    let qdd = aba(&model, &q, &q, &tau, None);
    assert!(qdd.iter().all(|v| v.is_finite()));
}

// ------------------------------------------------------------------------------------------------
// the fast kernels against the book-literal reference (armlab_core::dynamics::reference)

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// FK, RNEA, CRBA and ABA on random chains (random joint types, DH placements in either
    /// convention, masses, centres of mass, inertias, gravity and states) agree with Featherstone's
    /// tables written literally. Tolerances, relative to `scale = 1 + max |entry|` of the reference
    /// result: 1e-12 for FK, RNEA and CRBA (the same products, in another order); for the ABA, whose
    /// rounding is amplified by the conditioning of the articulated inertias, 1e-12 on the
    /// residual `RNEA_ref(q, qd, qdd) - tau` and 1e-10 times `cond(M)` on `qdd` itself.
    #[test]
    fn fast_kernels_match_the_reference(c in case_strategy()) {
        let model = c.model();
        let n = model.n();
        // FK: every joint frame T_0_Ji
        let mut data = Data::new(&model);
        kin::forward(&model, &mut data, &c.q).unwrap();
        for (t, t_ref) in data.joint_frames.iter().zip(reference::forward_kinematics(&model, &c.q)) {
            let d = (t.to_matrix() - t_ref).abs().max();
            prop_assert!(d <= 1e-12 * (1.0 + t_ref.abs().max()), "FK differs by {d}");
        }
        // RNEA (rigid bodies: the reference has ideal joints)
        let tau_ref = reference::rnea(&model, &c.q, &c.qd, &c.x);
        let tau = rigid_rnea(&model, &c.q, &c.qd, &c.x);
        prop_assert!(max_diff(&tau, &tau_ref) <= 1e-12 * scale(&tau_ref), "RNEA {tau:?} vs {tau_ref:?}");
        // CRBA
        let m_ref = reference::crba(&model, &c.q);
        let m = mass(&model, &c.q);
        prop_assert!(max_diff(&m, m_ref.transpose().as_slice()) <= 1e-12 * scale(m_ref.as_slice()), "CRBA {m:?} vs {m_ref}");
        // ABA
        let mut qdd = vec![0.0; n];
        dyn_::aba(&model, &mut data, &c.q, &c.qd, &c.x, None, &mut qdd).unwrap();
        let qdd_ref = reference::aba(&model, &c.q, &c.qd, &c.x);
        let kappa = condition(&m, n).max(1.0);
        prop_assert!(max_diff(&qdd, &qdd_ref) <= 1e-10 * kappa * scale(&qdd_ref), "ABA {qdd:?} vs {qdd_ref:?}");
        let residual: Vec<f64> = reference::rnea(&model, &c.q, &c.qd, &qdd).iter().zip(&c.x).map(|(t, x)| t - x).collect();
        prop_assert!(residual.iter().all(|r| r.abs() <= 1e-12 * scale(&c.x) * scale(&qdd)), "ABA residual {residual:?}");
    }
}
