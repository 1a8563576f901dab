//! Identities and property tests of the kinematics on random chains.
//!
//! - FK of the core equals the plain product of the DH matrices (both conventions).
//! - The geometric Jacobian equals central finite differences of FK (translation directly, rotation
//!   through the SO(3) logarithm): tolerance 1e-7 at step 1e-6 (O(h^2) truncation, ~1e-10 rounding).
//! - The tool-frame Jacobian is the base one rotated into tool axes.
//! - `Jdot qd` equals the finite difference of `J(q + h qd) qd` (tolerance 1e-6).
//! - Batches equal single calls exactly, on and off the parallel path.

use armlab_core::batch;
use armlab_core::kinematics::{self as kin, JacobianFrame};
use armlab_core::spatial::{log_so3, Se3, Vec3};
use armlab_core::{Convention, Data, DhRow, Inertial, JointSpec, JointType, Model, ModelBuilder};
use proptest::prelude::*;

mod common;
use common::{row, row_strategy};

fn chain_strategy() -> impl Strategy<Value = (Vec<DhRow>, bool, Vec<f64>, Vec<f64>, [f64; 3])> {
    (1usize..8).prop_flat_map(|n| {
        (
            prop::collection::vec(row_strategy(0.5), n),
            prop::bool::ANY,
            prop::collection::vec(-3.0f64..3.0, n),
            prop::collection::vec(-2.0f64..2.0, n),
            [-0.5f64..0.5, -0.5f64..0.5, -0.5f64..0.5],
        )
    })
}

fn build(rows: &[DhRow], conv: Convention, tool: [f64; 3]) -> Model {
    ModelBuilder::new()
        .dh(rows, conv)
        .tool(Se3::rot_x(0.3).mul(&Se3::trans(tool[0], tool[1], tool[2])))
        .build()
        .expect("valid chain")
}

fn conv_of(modified: bool) -> Convention {
    if modified {
        Convention::Modified
    } else {
        Convention::Standard
    }
}

fn fk(model: &Model, q: &[f64]) -> Se3 {
    let mut d = Data::new(model);
    kin::forward(model, &mut d, q).unwrap();
    kin::tool_pose(model, &d)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn fk_equals_dh_product((rows, modified, q, _qd, tool) in chain_strategy()) {
        let conv = conv_of(modified);
        let model = build(&rows, conv, tool);
        let mut t = Se3::identity();
        for (r, qi) in rows.iter().zip(&q) {
            t = t.mul(&r.transform(conv, *qi));
        }
        t = t.mul(model.tool());
        let got = fk(&model, &q);
        prop_assert!((got.r - t.r).abs().max() < 1e-12);
        prop_assert!((got.p - t.p).abs().max() < 1e-12);
    }

    #[test]
    fn jacobian_equals_finite_differences((rows, modified, q, _qd, tool) in chain_strategy()) {
        let model = build(&rows, conv_of(modified), tool);
        let n = model.n();
        let mut d = Data::new(&model);
        kin::forward(&model, &mut d, &q).unwrap();
        let mut j = vec![0.0; 6 * n];
        kin::jacobian_into(&model, &d, JacobianFrame::Base, &mut j);
        let h = 1e-6;
        for i in 0..n {
            let mut qp = q.clone();
            let mut qm = q.clone();
            qp[i] += h;
            qm[i] -= h;
            let (tp, tm) = (fk(&model, &qp), fk(&model, &qm));
            let v = (tp.p - tm.p) / (2.0 * h);
            let w = log_so3(&(tp.r * tm.r.transpose())) / (2.0 * h);
            for k in 0..3 {
                prop_assert!((j[k * n + i] - v[k]).abs() < 1e-7, "v[{k}] col {i}");
                prop_assert!((j[(k + 3) * n + i] - w[k]).abs() < 1e-7, "w[{k}] col {i}");
            }
        }
        // Tool-frame Jacobian = blockdiag(R^T, R^T) J.
        let mut jt = vec![0.0; 6 * n];
        kin::jacobian_into(&model, &d, JacobianFrame::Local, &mut jt);
        let rt = kin::tool_pose(&model, &d).r.transpose();
        for i in 0..n {
            let lin = rt * Vec3::new(j[i], j[n + i], j[2 * n + i]);
            let ang = rt * Vec3::new(j[3 * n + i], j[4 * n + i], j[5 * n + i]);
            for k in 0..3 {
                prop_assert!((jt[k * n + i] - lin[k]).abs() < 1e-13);
                prop_assert!((jt[(k + 3) * n + i] - ang[k]).abs() < 1e-13);
            }
        }
    }

    #[test]
    fn jacobian_dot_equals_finite_difference((rows, modified, q, qd, tool) in chain_strategy()) {
        let model = build(&rows, conv_of(modified), tool);
        let n = model.n();
        let mut d = Data::new(&model);
        let h = 1e-6;
        for frame in [JacobianFrame::Base, JacobianFrame::Local] {
            let got = kin::jacobian_dot_qd(&model, &mut d, &q, &qd, frame).unwrap();
            let jqd = |s: f64, d: &mut Data| {
                let qs: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + s * b).collect();
                kin::forward(&model, d, &qs).unwrap();
                let mut j = vec![0.0; 6 * n];
                kin::jacobian_into(&model, d, frame, &mut j);
                (0..6).map(|k| (0..n).map(|i| j[k * n + i] * qd[i]).sum::<f64>()).collect::<Vec<_>>()
            };
            let (p, m) = (jqd(h, &mut d), jqd(-h, &mut d));
            for k in 0..6 {
                let fd = (p[k] - m[k]) / (2.0 * h);
                prop_assert!((got[k] - fd).abs() < 1e-6 * (1.0 + fd.abs()), "{frame:?} k={k}: {} vs {fd}", got[k]);
            }
        }
    }

    /// Batches (four states at a time by the batch kernels of `armlab_core::batch`, the rest one by
    /// one) equal one-state calls bit for bit: 9 states, two groups of four and one left over.
    #[test]
    fn batch_equals_single((rows, modified, q, _qd, tool) in chain_strategy()) {
        let model = build(&rows, conv_of(modified), tool);
        let n = model.n();
        let count = 9;
        let qs: Vec<f64> = (0..count)
            .flat_map(|k| q.iter().enumerate().map(move |(i, v)| v + 0.7 * (k as f64 + i as f64).sin()))
            .collect();
        let mut out = vec![0.0; count * 16];
        batch::fk_batch(&model, &qs, &mut out).unwrap();
        let mut d = Data::new(&model);
        for frame in [JacobianFrame::Base, JacobianFrame::Local] {
            let mut jout = vec![0.0; count * 6 * n];
            batch::jacobian_batch(&model, &qs, frame, &mut jout).unwrap();
            for k in 0..count {
                let t = fk(&model, &qs[k * n..(k + 1) * n]);
                let mut m = [0.0; 16];
                t.write_row_major(&mut m);
                prop_assert_eq!(&out[k * 16..(k + 1) * 16], &m[..]);
                kin::forward(&model, &mut d, &qs[k * n..(k + 1) * n]).unwrap();
                let mut j = vec![0.0; 6 * n];
                kin::jacobian_into(&model, &d, frame, &mut j);
                prop_assert_eq!(&jout[k * 6 * n..(k + 1) * 6 * n], &j[..], "{:?} state {}", frame, k);
            }
        }
    }
}

fn prrr() -> Model {
    let fr = std::f64::consts::FRAC_PI_2;
    let rows = [
        row(0.0, 0.0, 0.0, 0.0, JointType::Prismatic),
        row(0.0, 0.0, 0.0, 0.0, JointType::Revolute),
        row(0.5, -fr, 0.0, 0.0, JointType::Revolute),
        row(0.0, -fr, 0.5, 0.0, JointType::Revolute),
    ];
    ModelBuilder::new()
        .dh(&rows, Convention::Modified)
        .tool(Se3::trans(0.3, 0.0, 0.5))
        .build()
        .unwrap()
}

#[test]
fn prrr_tool_position_closed_form() {
    // The position column of T_0_P for the PRRR table, with s = l3 - (d4 + d5) sin t3 + l5 cos t3 cos t4:
    // x = cos t2 s + l5 sin t2 sin t4, y = sin t2 s - l5 cos t2 sin t4, z = d1 - (d4 + d5) cos t3
    // - l5 cos t4 sin t3 (the SymPy tests derive it independently from the same table).
    let model = prrr();
    let q: [f64; 4] = [0.3, 0.4, -0.7, 1.1];
    let (d1, t2, t3, t4) = (q[0], q[1], q[2], q[3]);
    let (l3, d4, d5, l5): (f64, f64, f64, f64) = (0.5, 0.5, 0.5, 0.3);
    let s = l3 - (d4 + d5) * t3.sin() + l5 * t3.cos() * t4.cos();
    let x = t2.cos() * s + l5 * t2.sin() * t4.sin();
    let y = t2.sin() * s - l5 * t2.cos() * t4.sin();
    let z = d1 - (d4 + d5) * t3.cos() - l5 * t4.cos() * t3.sin();
    let p = fk(&model, &q).p;
    assert!((p - Vec3::new(x, y, z)).norm() < 1e-14, "{p:?}");
}

#[test]
fn batch_parallel_path_equals_serial() {
    let model = prrr();
    let count = 10_000; // above the parallel threshold
    let qs: Vec<f64> = (0..count * 4)
        .map(|k| ((k * 7919) % 1000) as f64 * 1e-3 - 0.5)
        .collect();
    let mut out = vec![0.0; count * 16];
    batch::fk_batch(&model, &qs, &mut out).unwrap();
    for k in (0..count).step_by(997) {
        let mut m = [0.0; 16];
        fk(&model, &qs[k * 4..(k + 1) * 4]).write_row_major(&mut m);
        assert_eq!(&out[k * 16..(k + 1) * 16], &m[..]);
    }
}

#[test]
fn bad_input_is_an_error_not_a_panic() {
    let model = prrr();
    let mut d = Data::new(&model);
    assert!(matches!(
        kin::forward(&model, &mut d, &[0.0; 3]),
        Err(armlab_core::Error::DimensionMismatch { .. })
    ));
    assert!(matches!(
        kin::forward(&model, &mut d, &[0.0, f64::NAN, 0.0, 0.0]),
        Err(armlab_core::Error::NonFinite { index: 1, .. })
    ));
    let mut out = vec![0.0; 16];
    assert!(batch::fk_batch(&model, &[0.0; 5], &mut out).is_err());
    assert!(batch::fk_batch(&model, &[0.0; 8], &mut out).is_err()); // out too small
}

#[test]
fn builder_rejects_non_physical_bodies() {
    let dh = row(0.0, 0.0, 0.0, 0.0, JointType::Revolute);
    let mut spec = JointSpec::from_dh(&dh, Convention::Modified);
    let diag = |a, b, c| armlab_core::spatial::Mat3::from_diagonal(&Vec3::new(a, b, c));
    let unphysical = [
        Inertial {
            mass: 1.0,
            com: Vec3::zeros(),
            inertia: diag(1.0, 1.0, 3.0), // I1 + I2 < I3
        },
        Inertial {
            mass: 1.0,
            com: Vec3::zeros(),
            inertia: diag(1.0, -1.0, 1.0), // not positive semi-definite
        },
    ];
    for body in unphysical {
        spec.body = body;
        let r = ModelBuilder::new().joint(spec.clone()).build();
        assert!(
            matches!(&r, Err(armlab_core::Error::InvalidModel { reason }) if reason.contains("accept_inertia")),
            "{body:?}: {r:?}"
        );
        // taken as given on request
        let m = ModelBuilder::new()
            .joint(spec.clone())
            .accept_inertia(true)
            .build();
        assert!(m.is_ok(), "{body:?}");
    }
    let broken = [
        Inertial {
            mass: -1.0,
            ..Inertial::negligible()
        },
        Inertial {
            mass: f64::NAN,
            ..Inertial::negligible()
        },
    ];
    for body in broken {
        spec.body = body;
        for accept in [false, true] {
            let r = ModelBuilder::new()
                .joint(spec.clone())
                .accept_inertia(accept)
                .build();
            assert!(matches!(r, Err(armlab_core::Error::InvalidModel { .. })));
        }
    }
    spec.body = Inertial::negligible();
    spec.limits = [1.0, 1.0];
    assert!(ModelBuilder::new().joint(spec).build().is_err());
    assert!(ModelBuilder::new().build().is_err());
}

/// Zero-mass bodies and point masses are accepted wherever the mass matrix stays positive definite;
/// a joint that moves no mass and no inertia is an error naming its link and saying what to do.
#[test]
fn builder_accepts_massless_bodies_while_the_mass_matrix_is_positive_definite() {
    let revolute = |a: f64, body: Inertial| {
        let mut s = JointSpec::from_dh(
            &row(a, 0.0, 0.0, 0.0, JointType::Revolute),
            Convention::Modified,
        );
        s.body = body;
        s
    };
    let none = Inertial {
        mass: 0.0,
        com: Vec3::zeros(),
        inertia: armlab_core::spatial::Mat3::zeros(),
    };
    let point = |x: f64| Inertial {
        mass: 2.0,
        com: Vec3::new(x, 0.0, 0.0),
        inertia: armlab_core::spatial::Mat3::zeros(),
    };
    // a massless first link carrying a point mass off both axes: M is positive definite
    let ok = ModelBuilder::new()
        .joint(revolute(0.0, none))
        .joint(revolute(0.5, point(0.3)))
        .build()
        .expect("a massless link with a massive child");
    let mut d = Data::new(&ok);
    let mut m = vec![0.0; 4];
    armlab_core::dynamics::crba::mass_matrix(&ok, &mut d, &[0.2, -0.4], &mut m).expect("crba");
    assert!(m[0] > 0.0 && m[0] * m[3] - m[1] * m[2] > 0.0, "{m:?}");
    // a massless leaf link, and a point mass on its joint's axis: no inertia about the axis
    for leaf in [none, point(0.0)] {
        let r = ModelBuilder::new()
            .joint(revolute(0.0, point(0.4)))
            .joint(revolute(0.5, leaf))
            .build();
        match r {
            Err(armlab_core::Error::InvalidModel { reason }) => {
                assert!(reason.contains("joint 1 (link \"link2\")"), "{reason}");
                assert!(reason.contains("make the joint fixed"), "{reason}");
            }
            other => panic!("expected an error, got {other:?}"),
        }
    }
    // taken as given on request (M is then singular)
    let given = ModelBuilder::new()
        .joint(revolute(0.0, point(0.4)))
        .joint(revolute(0.5, none))
        .accept_inertia(true)
        .build();
    assert!(given.is_ok());
    // a rotor behind the leaf joint keeps M positive definite
    let mut s = revolute(0.5, none);
    s.drive.rotor_inertia = 1e-4;
    assert!(ModelBuilder::new()
        .joint(revolute(0.0, point(0.4)))
        .joint(s)
        .build()
        .is_ok());
}
