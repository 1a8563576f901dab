//! Inverse kinematics: identities and property tests.
//!
//! - Closed form of the PRRR family: `fk(ik(T)) = T` for `T = fk(q)` with random `q`, and the
//!   configuration `q` itself among the solutions, on the bundled arm, on its standard-DH twin and on
//!   random members of the family (lengths, offsets, base height, tool rotation); position-only
//!   targets with theta4, theta3 or the tilt fixed; poses moved off the reachable set never succeed;
//!   the returned `q` always respects the limits; batches equal single solves.
//! - Numeric LM on random chains: every converged solution reproduces the target and respects the
//!   limits; on the PRRR arm it agrees with the closed form.
//!
//! Tolerance: 1e-9 m and rad (the solvers' default); round trips of the closed form reach ~1e-15.

use std::f64::consts::{FRAC_PI_2, PI};

use armlab_core::ik::prrr::{BatchOut, STATUS_LIMITS, STATUS_SUCCESS, STATUS_UNREACHABLE};
use armlab_core::ik::{
    self, tool_pose_at, Damping, LmSolver, PositionConstraint, PrrrArm, PrrrSolver, Task,
};
use armlab_core::spatial::{Se3, Vec3};
use armlab_core::{Convention, DhRow, JointSpec, JointType, Model, ModelBuilder};
use proptest::prelude::*;

mod common;
use common::row;

const TOL: f64 = 1e-9;

fn deg(v: f64) -> f64 {
    v.to_radians()
}

/// The bundled PRRR arm (python/armlab/models/prrr.toml): modified DH, l3 = d4 = d5 = 0.5 m,
/// l5 = 0.3 m, limits d1 [0, 0.6] m, theta2 [-170, 170], theta3 [-135, 15], theta4 [-180, 180] deg.
fn prrr() -> Model {
    use JointType::{Prismatic as P, Revolute as R};
    let rows = [
        row(0.0, 0.0, 0.0, 0.0, P),
        row(0.0, 0.0, 0.0, 0.0, R),
        row(0.5, -FRAC_PI_2, 0.0, 0.0, R),
        row(0.0, -FRAC_PI_2, 0.5, 0.0, R),
    ];
    let limits = [
        [0.0, 0.6],
        [deg(-170.0), deg(170.0)],
        [deg(-135.0), deg(15.0)],
        [-PI, PI],
    ];
    let mut b = ModelBuilder::new().tool(Se3::trans(0.3, 0.0, 0.5));
    for (r, l) in rows.iter().zip(limits) {
        let mut s = JointSpec::from_dh(r, Convention::Modified);
        s.limits = l;
        b = b.joint(s);
    }
    b.build().unwrap()
}

/// A member of the PRRR family: `p = [l3, d4, l5, d5, h, o1..o4, tool rx, tool rz]`, no limits.
fn family(p: &[f64; 11], limits: Option<[[f64; 2]; 4]>) -> Model {
    use JointType::{Prismatic as P, Revolute as R};
    let rows = [
        row(0.0, 0.0, 0.0, p[5], P),
        row(0.0, 0.0, p[4], p[6], R),
        row(p[0], -FRAC_PI_2, 0.0, p[7], R),
        row(0.0, -FRAC_PI_2, p[1], p[8], R),
    ];
    let tool = Se3::trans(p[2], 0.0, p[3])
        .mul(&Se3::rot_x(p[9]))
        .mul(&Se3::rot_z(p[10]));
    let mut b = ModelBuilder::new().tool(tool);
    for (i, r) in rows.iter().enumerate() {
        let mut s = JointSpec::from_dh(r, Convention::Modified);
        if let Some(l) = limits {
            s.limits = l[i];
        }
        b = b.joint(s);
    }
    b.build().unwrap()
}

fn pose_err(a: &Se3, b: &Se3) -> (f64, f64) {
    ik::residual_norms(&ik::pose_residual(a, b))
}

fn contains(solutions: &[Vec<f64>], q: &[f64], tol: f64) -> bool {
    solutions
        .iter()
        .any(|s| s.iter().zip(q).all(|(a, b)| (a - b).abs() <= tol))
}

/// Joint angle difference modulo whole turns.
fn turn_dist(a: f64, b: f64) -> f64 {
    ik::wrap_to_pi(a - b).abs()
}

fn q_strategy() -> impl Strategy<Value = [f64; 4]> {
    (
        0.0f64..0.6,
        deg(-170.0)..deg(170.0),
        deg(-135.0)..deg(15.0),
        -PI..PI,
    )
        .prop_map(|(a, b, c, d)| [a, b, c, d])
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn prrr_round_trip_finds_the_source_configuration(q in q_strategy()) {
        let model = prrr();
        let solver = PrrrSolver::new(PrrrArm::from_model(&model).unwrap());
        let t = tool_pose_at(&model, &q);
        let r = solver.solve_pose(&model, &t).unwrap();
        prop_assert!(r.success, "{}", r.reason);
        prop_assert!(contains(&r.solutions, &q, 1e-7), "{:?} not in {:?}", q, r.solutions);
        for s in &r.solutions {
            let (pe, re) = pose_err(&tool_pose_at(&model, s), &t);
            prop_assert!(pe <= TOL && re <= TOL);
            prop_assert!(ik::within_limits(&model, s));
        }
    }

    #[test]
    fn prrr_moved_off_the_reachable_set_never_succeeds(
        q in q_strategy(), dx in -0.3f64..0.3, dy in -0.3f64..0.3
    ) {
        // Moving the target horizontally (orientation kept) leaves the 4-dimensional reachable
        // set unless the move is along the circle of O3, which a random move almost never is.
        let model = prrr();
        let solver = PrrrSolver::new(PrrrArm::from_model(&model).unwrap());
        let mut t = tool_pose_at(&model, &q);
        let shift = Vec3::new(dx, dy, 0.0);
        prop_assume!(shift.norm() > 1e-4);
        t.p += shift;
        let r = solver.solve_pose(&model, &t).unwrap();
        prop_assert!(!r.success, "{}", r.reason);
        prop_assert!(r.reason.contains("unreachable"), "{}", r.reason);
        prop_assert!(ik::within_limits(&model, &r.q));
        // The branch of q keeps the orientation and misses by the horizontal shift (to rounding,
        // which grows as 1 / sin(theta3) near the vertical roll axis).
        let best = r.candidates.iter().map(|c| c.position_error).fold(f64::INFINITY, f64::min);
        prop_assert!(best <= shift.norm() + 1e-9);
    }

    #[test]
    fn prrr_position_with_theta4_fixed(q in q_strategy()) {
        let model = prrr();
        let solver = PrrrSolver::new(PrrrArm::from_model(&model).unwrap());
        let p = tool_pose_at(&model, &q).p;
        let r = solver.solve_position(&model, &p, PositionConstraint::Theta4(q[3])).unwrap();
        prop_assert!(r.success, "{}", r.reason);
        prop_assert!(r.solutions.len() <= 4);
        prop_assert!(contains(&r.solutions, &q, 1e-6), "{:?} not in {:?}", q, r.solutions);
        for s in &r.solutions {
            prop_assert!((tool_pose_at(&model, s).p - p).norm() <= TOL);
            prop_assert!((s[3] - q[3]).abs() < 1e-12);
        }
    }

    #[test]
    fn prrr_position_with_theta3_or_tilt_fixed(q in q_strategy()) {
        let model = prrr();
        let solver = PrrrSolver::new(PrrrArm::from_model(&model).unwrap());
        let p = tool_pose_at(&model, &q).p;
        let r = solver.solve_position(&model, &p, PositionConstraint::Theta3(q[2])).unwrap();
        prop_assert!(r.success, "{}", r.reason);
        prop_assert!(r.solutions.len() <= 4);
        prop_assert!(contains(&r.solutions, &q, 1e-6), "{:?} not in {:?}", q, r.solutions);
        let tilt = PositionConstraint::Tilt(q[2].abs());
        let r2 = solver.solve_position(&model, &p, tilt).unwrap();
        prop_assert!(contains(&r2.solutions, &q, 1e-6));
        for s in r.solutions.iter().chain(&r2.solutions) {
            prop_assert!((tool_pose_at(&model, s).p - p).norm() <= TOL);
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(500))]

    #[test]
    fn family_members_are_recognised_and_solved(
        l3 in -1.0f64..1.0, d4 in -1.0f64..1.0, l5 in -0.5f64..0.5, d5 in -1.0f64..1.0,
        h in -1.0f64..1.0, o in prop::array::uniform4(-3.0f64..3.0),
        trx in -PI..PI, trz in -PI..PI, q in prop::array::uniform4(-3.0f64..3.0),
        standard in prop::bool::ANY,
    ) {
        let p = [l3, d4, l5, d5, h, o[0], o[1], o[2], o[3], trx, trz];
        let mut model = family(&p, None);
        if standard {
            // The same arm written as general placements in another frame layout: rebuild it from
            // standard-convention rows whose product equals the modified table.
            model = standard_twin(&p);
        }
        let arm = PrrrArm::from_model(&model).map_err(TestCaseError::fail)?;
        let solver = PrrrSolver::new(arm);
        let t = tool_pose_at(&model, &q);
        let r = solver.solve_pose(&model, &t).unwrap();
        prop_assert!(r.success, "{}", r.reason);
        // Unlimited revolute joints come back wrapped into (-pi, pi]; d1 is never wrapped.
        let found = r.solutions.iter().any(|s| {
            (s[0] - q[0]).abs() < 1e-7 && (1..4).all(|k| turn_dist(s[k], q[k]) < 1e-6)
        });
        // At a vertical roll axis with l3 = 0 a free joint takes a representative value instead;
        // within 1e-6 rad of vertical the orientation fixes theta2 only to ~1e-16 / sin(theta3).
        let free = r.candidates.iter().any(|c| c.note.contains("family"))
            || (q[2] + o[2]).sin().abs() < 1e-6;
        prop_assert!(found || free, "{:?} not in {:?}: {}", q, r.solutions, r.reason);
        for s in &r.solutions {
            let (pe, re) = pose_err(&tool_pose_at(&model, s), &t);
            prop_assert!(pe <= TOL && re <= TOL, "{pe} {re}");
        }
    }
}

/// The family member of `p` built as the standard DH convention sees it: standard rows
/// `(d, theta offset, a, alpha)` shifted by one, which moves the link frames but not the tool.
fn standard_twin(p: &[f64; 11]) -> Model {
    use JointType::{Prismatic as P, Revolute as R};
    let rows = [
        row(0.0, 0.0, 0.0, p[5], P),
        row(p[0], -FRAC_PI_2, p[4], p[6], R),
        row(0.0, -FRAC_PI_2, 0.0, p[7], R),
        row(0.0, 0.0, p[1], p[8], R),
    ];
    let tool = Se3::trans(p[2], 0.0, p[3])
        .mul(&Se3::rot_x(p[9]))
        .mul(&Se3::rot_z(p[10]));
    ModelBuilder::new()
        .dh(&rows, Convention::Standard)
        .tool(tool)
        .build()
        .unwrap()
}

#[test]
fn standard_twin_equals_the_modified_table() {
    let p = [0.5, 0.5, 0.3, 0.5, 0.1, 0.0, 0.2, -0.3, 0.4, 0.5, -0.6];
    let a = family(&p, None);
    let b = standard_twin(&p);
    for q in [[0.1, 0.2, 0.3, 0.4], [-0.5, 2.0, -1.0, 3.0]] {
        let (pe, re) = pose_err(&tool_pose_at(&a, &q), &tool_pose_at(&b, &q));
        assert!(pe < 1e-14 && re < 1e-14);
    }
}

#[test]
fn bundled_parameters_are_read_back() {
    let arm = PrrrArm::from_model(&prrr()).unwrap();
    assert!((arm.l3 - 0.5).abs() < 1e-15);
    assert!((arm.d4 - 0.5).abs() < 1e-15);
    assert!((arm.l5 - 0.3).abs() < 1e-15);
    assert!((arm.d5() - 0.5).abs() < 1e-15);
    assert!(arm.h.abs() < 1e-15);
    for o in arm.offsets {
        assert!(o.abs() < 1e-15, "{:?}", arm.offsets);
    }
}

#[test]
fn other_arms_are_not_recognised() {
    use JointType::{Prismatic as P, Revolute as R};
    // The PRRR table with one change each.
    let prrr_rows = [
        row(0.0, 0.0, 0.0, 0.0, P),
        row(0.0, 0.0, 0.0, 0.0, R),
        row(0.5, -FRAC_PI_2, 0.0, 0.0, R),
        row(0.0, -FRAC_PI_2, 0.5, 0.0, R),
    ];
    type Change = fn(&mut [DhRow]);
    let changes: [(&str, Change); 5] = [
        ("lateral offset d3", |r| r[2].d = 0.2),
        ("tilted joint 3", |r| r[2].alpha = -1.0),
        ("joint 4 offset from joint 3 (a3)", |r| r[3].a = 0.1),
        ("RPRR", |r| (r[0].joint_type, r[1].joint_type) = (R, P)),
        ("column off z0", |r| r[0].a = 0.2),
    ];
    for (what, change) in changes {
        let mut rows = prrr_rows;
        change(&mut rows);
        let model = ModelBuilder::new()
            .dh(&rows, Convention::Modified)
            .build()
            .unwrap();
        assert!(
            PrrrArm::from_model(&model).is_err(),
            "{what} was recognised"
        );
    }
}

#[test]
fn worked_example_of_the_report_is_unreachable() {
    // R = [[0,0,-1],[0,-1,0],[-1,0,0]], p = (0.3, 0.1, 0.2) m.
    let model = prrr();
    let solver = PrrrSolver::new(PrrrArm::from_model(&model).unwrap());
    let r = armlab_core::spatial::Mat3::new(0.0, 0.0, -1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 0.0);
    let t = Se3::new(r, Vec3::new(0.3, 0.1, 0.2));
    let res = solver.solve_pose(&model, &t).unwrap();
    assert!(!res.success);
    assert!(res.solutions.is_empty());
    // Two branches meet the orientation exactly; their tool points sit at (-0.5, 0) and (-1.5, 0).
    let exact_orient: Vec<_> = res
        .candidates
        .iter()
        .filter(|c| c.orientation_error < 1e-12)
        .collect();
    assert!(exact_orient.len() >= 2);
    let mut misses: Vec<f64> = exact_orient
        .iter()
        .map(|c| c.residual[0].hypot(c.residual[1]))
        .collect();
    misses.sort_by(f64::total_cmp);
    assert!((misses[0] - 0.8f64.hypot(0.1)).abs() < 1e-12, "{misses:?}");
    assert!(res.reason.contains("unreachable"), "{}", res.reason);
    assert!(ik::within_limits(&model, &res.q));
}

#[test]
fn vertical_roll_axis_is_solved() {
    let model = prrr();
    let solver = PrrrSolver::new(PrrrArm::from_model(&model).unwrap());
    for q in [
        [0.3, 0.4, 0.0, -1.0],
        [0.1, -2.0, 0.0, 2.5],
        [0.5, 0.0, 0.0, 0.0],
    ] {
        let t = tool_pose_at(&model, &q);
        let r = solver.solve_pose(&model, &t).unwrap();
        assert!(r.success, "{}", r.reason);
        assert!(contains(&r.solutions, &q, 1e-9), "{q:?} {:?}", r.solutions);
        assert!(r.reason.contains("vertical"), "{}", r.reason);
    }
    // Near the singularity theta2 comes from the position.
    for s in [1e-13, 1e-10, 1e-8, 1e-6, 1e-4] {
        let q = [0.3, 1.0, -s, 0.7];
        let t = tool_pose_at(&model, &q);
        let r = solver.solve_pose(&model, &t).unwrap();
        assert!(r.success, "{s}: {}", r.reason);
        assert!(
            contains(&r.solutions, &q, 1e-6),
            "{s}: {q:?} {:?}",
            r.solutions
        );
    }
}

#[test]
fn l3_zero_gives_a_family_at_the_vertical_axis() {
    let p = [0.0, 0.5, 0.3, 0.5, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let model = family(&p, None);
    let solver = PrrrSolver::new(PrrrArm::from_model(&model).unwrap());
    let t = tool_pose_at(&model, &[0.2, 0.9, 0.0, 0.4]);
    let r = solver.solve_pose(&model, &t).unwrap();
    assert!(r.success, "{}", r.reason);
    assert!(r.reason.contains("representative"), "{}", r.reason);
    // theta2 - theta4 is what matters: 0.9 - 0.4.
    let s = &r.solutions[0];
    assert!(turn_dist(s[1] - s[3], 0.5) < 1e-12, "{s:?}");
}

#[test]
fn limits_are_reported_and_respected() {
    let model = prrr();
    let solver = PrrrSolver::new(PrrrArm::from_model(&model).unwrap());
    // theta3 = +60 deg is outside [-135, 15] deg; d1 = 0.8 m outside [0, 0.6] m.
    for q in [[0.3, 0.5, deg(60.0), 0.2], [0.8, 0.5, -0.5, 0.2]] {
        let t = tool_pose_at(&model, &q);
        let r = solver.solve_pose(&model, &t).unwrap();
        assert!(!r.success);
        assert!(r.reason.contains("limit"), "{}", r.reason);
        assert!(ik::within_limits(&model, &r.q));
        assert!(r.candidates.iter().any(|c| c.exact && !c.within_limits));
    }
}

/// The output buffers of `PrrrSolver::solve_pose_batch` for `n` targets, with 4 slots of solutions.
struct PrrrBatch {
    q: Vec<f64>,
    success: Vec<bool>,
    pe: Vec<f64>,
    re: Vec<f64>,
    count: Vec<u32>,
    status: Vec<u8>,
    sol: Vec<f64>,
}

impl PrrrBatch {
    fn new(n: usize) -> Self {
        PrrrBatch {
            q: vec![0.0; 4 * n],
            success: vec![false; n],
            pe: vec![0.0; n],
            re: vec![0.0; n],
            count: vec![0; n],
            status: vec![0; n],
            sol: vec![0.0; n * 4 * 4],
        }
    }

    /// The buffers as a `BatchOut`, with or without the solutions.
    fn out(&mut self, solutions: bool) -> BatchOut<'_> {
        BatchOut {
            q: &mut self.q,
            success: &mut self.success,
            position_error: &mut self.pe,
            orientation_error: &mut self.re,
            count: &mut self.count,
            status: &mut self.status,
            solutions: solutions.then_some(&mut self.sol[..]),
            slots: if solutions { 4 } else { 0 },
        }
    }
}

#[test]
fn batch_equals_single_solves() {
    let model = prrr();
    let solver = PrrrSolver::new(PrrrArm::from_model(&model).unwrap());
    let n = 6000;
    let mut targets = Vec::with_capacity(16 * n);
    let mut rng = ik::numeric::SplitMix::new(3);
    let mut qs = Vec::new();
    for i in 0..n {
        let q = [
            -0.2 + 1.0 * rng.next_f64(),
            -3.0 + 6.0 * rng.next_f64(),
            -2.6 + 3.2 * rng.next_f64(),
            -3.0 + 6.0 * rng.next_f64(),
        ];
        let mut t = tool_pose_at(&model, &q);
        if i % 3 == 0 {
            t.p.x += 0.01;
        }
        let mut m = [0.0; 16];
        t.write_row_major(&mut m);
        targets.extend_from_slice(&m);
        qs.push(q);
    }
    let mut o = PrrrBatch::new(n);
    solver
        .solve_pose_batch(&model, &targets, o.out(true))
        .unwrap();
    let mut seen = [0usize; 3];
    for i in 0..n {
        let t = ik::target_from_row_major("T", &targets[16 * i..16 * i + 16]).unwrap();
        let r = solver.solve_pose(&model, &t).unwrap();
        assert_eq!(r.success, o.success[i]);
        assert_eq!(r.q, o.q[4 * i..4 * i + 4].to_vec());
        assert_eq!(r.solutions.len(), o.count[i] as usize);
        assert_eq!(r.position_error, o.pe[i]);
        seen[o.status[i] as usize] += 1;
        if i % 3 == 0 {
            assert_eq!(o.status[i], STATUS_UNREACHABLE);
        }
        for (k, s) in r.solutions.iter().enumerate().take(4) {
            assert_eq!(s[..], o.sol[16 * i + 4 * k..16 * i + 4 * k + 4]);
        }
    }
    assert!(seen[STATUS_SUCCESS as usize] > 0 && seen[STATUS_LIMITS as usize] > 0);
    // A bad target names its row.
    targets[16 * 17 + 12] = 1.0;
    let err = solver
        .solve_pose_batch(&model, &targets, o.out(false))
        .unwrap_err();
    assert!(err.to_string().contains("T_target[17]"), "{err}");
}

// ------------------------------------------------------------------------------------------------
// numeric

fn random_chain(rows: &[(f64, f64, f64, f64, bool)], limited: bool) -> Model {
    let mut b = ModelBuilder::new().tool(Se3::trans(0.1, 0.0, 0.2));
    for &(a, alpha, d, offset, prismatic) in rows {
        let jt = if prismatic {
            JointType::Prismatic
        } else {
            JointType::Revolute
        };
        let r = row(a, alpha, if prismatic { 0.0 } else { d }, offset, jt);
        let mut s = JointSpec::from_dh(&r, Convention::Modified);
        if limited {
            s.limits = if prismatic { [-0.5, 0.5] } else { [-2.5, 2.5] };
        }
        b = b.joint(s);
    }
    b.build().unwrap()
}

/// Condition number of the 3 x n position rows of the geometric Jacobian at `q`.
fn position_jacobian_condition(model: &Model, q: &[f64]) -> f64 {
    let n = model.n();
    let mut data = armlab_core::Data::new(model);
    armlab_core::kinematics::forward(model, &mut data, q).unwrap();
    let mut j = vec![0.0; 6 * n];
    armlab_core::kinematics::jacobian_into(model, &data, armlab_core::JacobianFrame::Base, &mut j);
    let m = nalgebra::DMatrix::from_row_slice(3, n, &j[..3 * n]);
    let s = m.singular_values();
    let max = s.max();
    let min = s
        .iter()
        .take(3.min(n))
        .cloned()
        .fold(f64::INFINITY, f64::min);
    max / min
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn numeric_solutions_reproduce_the_target_on_random_chains(
        rows in prop::collection::vec(
            (-1.0f64..1.0, -PI..PI, -1.0f64..1.0, -1.0f64..1.0, prop::bool::weighted(0.2)), 6),
        frac in prop::collection::vec(0.02f64..0.98, 6),
        limited in prop::bool::ANY,
        damping in prop::sample::select(vec![Damping::Chan, Damping::Sugihara, Damping::Wampler]),
    ) {
        let model = random_chain(&rows, limited);
        // A configuration inside the limits (+-2.5 rad, +-0.5 m) makes the target reachable.
        let q: Vec<f64> = rows.iter().zip(&frac).map(|(r, f)| {
            if r.4 { -0.5 + f } else { -2.5 + 5.0 * f }
        }).collect();
        let t = tool_pose_at(&model, &q);
        let mut s = LmSolver::new(Task::pose());
        s.damping = damping;
        s.lambda = damping.default_lambda();
        let r = s.solve_with(&model, &t).unwrap();
        for sol in &r.solutions {
            let (pe, re) = pose_err(&tool_pose_at(&model, sol), &t);
            prop_assert!(pe <= TOL && re <= TOL);
            prop_assert!(ik::within_limits(&model, sol));
        }
        prop_assert!(ik::within_limits(&model, &r.q));
        prop_assert_eq!(r.success, !r.solutions.is_empty());
        // The position task of a 6-joint chain is redundant: LM must find it whenever the
        // position Jacobian at q is well conditioned (degenerate random chains aside).
        let pos = LmSolver::new(Task::position()).solve_with(&model, &t).unwrap();
        if position_jacobian_condition(&model, &q) < 1e3 {
            prop_assert!(pos.success, "{}", pos.reason);
        }
        if pos.success {
            prop_assert!((tool_pose_at(&model, &pos.q).p - t.p).norm() <= TOL);
        }
        prop_assert!(ik::within_limits(&model, &pos.q));
    }

    #[test]
    fn numeric_agrees_with_the_closed_form_on_prrr(q in q_strategy()) {
        let model = prrr();
        let t = tool_pose_at(&model, &q);
        let exact = PrrrSolver::new(PrrrArm::from_model(&model).unwrap())
            .solve_pose(&model, &t)
            .unwrap();
        let num = LmSolver::new(Task::pose()).solve_with(&model, &t).unwrap();
        prop_assert!(num.success, "{}", num.reason);
        prop_assert!(contains(&exact.solutions, &num.q, 1e-6), "{:?} vs {:?}", num.q, exact.solutions);
    }
}

#[test]
fn numeric_never_succeeds_on_unreachable_targets() {
    let model = prrr();
    let t = tool_pose_at(&model, &[0.3, 0.5, -0.7, 0.2]);
    let mut off = t;
    off.p.x += 0.05;
    let r = LmSolver::new(Task::pose())
        .solve_with(&model, &off)
        .unwrap();
    assert!(!r.success);
    assert!(r.reason.contains("4-dimensional"), "{}", r.reason);
    assert!(r.position_error > 1e-3);
    // Out of reach even for the position.
    let far = Se3::trans(5.0, 0.0, 0.0);
    let r = LmSolver::new(Task::position())
        .solve_with(&model, &far)
        .unwrap();
    assert!(!r.success);
    assert!(ik::within_limits(&model, &r.q));
}

#[test]
fn position_axis_task_meets_the_tool_axis() {
    let model = prrr();
    let q = [0.3, 0.5, -0.7, 0.2];
    let t = tool_pose_at(&model, &q);
    let r = LmSolver::new(Task::position_axis())
        .solve_with(&model, &t)
        .unwrap();
    assert!(r.success, "{}", r.reason);
    let reached = tool_pose_at(&model, &r.q);
    assert!((reached.p - t.p).norm() < TOL);
    assert!((reached.r.column(2) - t.r.column(2)).norm() < 1e-8);
    assert_eq!(r.axes, vec!["x", "y", "z", "axis_x", "axis_y", "axis_z"]);
}

#[test]
fn numeric_all_solutions_collects_the_planar_elbow_branches() {
    // Planar 2R (standard DH, 1 m links): a position target has two elbow branches.
    let rows = [
        row(1.0, 0.0, 0.0, 0.0, JointType::Revolute),
        row(1.0, 0.0, 0.0, 0.0, JointType::Revolute),
    ];
    let model = ModelBuilder::new()
        .dh(&rows, Convention::Standard)
        .build()
        .unwrap();
    let t = tool_pose_at(&model, &[0.3, 1.1]);
    let mut s = LmSolver::new(Task::axes([1.0, 1.0, 0.0, 0.0, 0.0, 0.0]).unwrap());
    s.all_solutions = true;
    s.attempts = 30;
    let r = s.solve_with(&model, &t).unwrap();
    assert_eq!(r.solutions.len(), 2, "{:?}", r.solutions);
    assert!(contains(&r.solutions, &[0.3, 1.1], 1e-7));
    assert!(contains(&r.solutions, &[0.3 + 1.1, -1.1], 1e-7));
}

#[test]
fn numeric_batch_is_deterministic_and_equals_single_solves() {
    let model = prrr();
    let n = 100;
    let mut targets = Vec::new();
    let mut rng = ik::numeric::SplitMix::new(11);
    for _ in 0..n {
        let q = [
            0.6 * rng.next_f64(),
            -2.9 + 5.8 * rng.next_f64(),
            -2.3 + 2.5 * rng.next_f64(),
            -3.0 + 6.0 * rng.next_f64(),
        ];
        let mut m = [0.0; 16];
        tool_pose_at(&model, &q).write_row_major(&mut m);
        targets.extend_from_slice(&m);
    }
    let solver = LmSolver::new(Task::pose());
    let run = || {
        let mut q = vec![0.0; 4 * n];
        let mut su = vec![false; n];
        let mut pe = vec![0.0; n];
        let mut re = vec![0.0; n];
        let mut it = vec![0u32; n];
        let mut co = vec![0u32; n];
        solver
            .solve_batch(
                &model,
                &targets,
                &[],
                ik::numeric::NumericBatchOut {
                    q: &mut q,
                    success: &mut su,
                    position_error: &mut pe,
                    orientation_error: &mut re,
                    iterations: &mut it,
                    count: &mut co,
                },
            )
            .unwrap();
        (q, su)
    };
    let (a, sa) = run();
    let (b, _) = run();
    assert_eq!(a, b);
    assert!(sa.iter().all(|&s| s));
    for i in [0, 17, 99] {
        let t = ik::target_from_row_major("T", &targets[16 * i..16 * i + 16]).unwrap();
        let mut s = solver.clone();
        s.seed = i as u64;
        let r = s.solve_with(&model, &t).unwrap();
        assert_eq!(r.q, a[4 * i..4 * i + 4].to_vec());
    }
}
