//! Kinematics of trees and mimic couplings: identities and property tests on random trees.
//!
//! - FK of every frame equals the product of the joint transforms along its support, written here
//!   independently of the core (a walk up the parents, composed base first).
//! - The Jacobian of every frame, in base and in local axes, equals central finite differences of
//!   FK (step 1e-6, tolerance 1e-7: O(h^2) truncation and ~1e-10 rounding); columns of joints off
//!   the frame's support are exactly zero.
//! - `Jdot qd` of every frame equals the finite difference of `J(q + h qd) qd` (tolerance 1e-6).
//! - A mimic model equals the same tree without the coupling at `q_full = G q + b`; its Jacobian is
//!   `J_full G` (1e-12).
//! - Batches equal single calls exactly; bad frames and bad trees are errors, never panics.

use armlab_core::batch;
use armlab_core::kinematics::{self as kin, JacobianFrame};
use armlab_core::spatial::{log_so3, Se3};
use armlab_core::{Data, Inertial, JointSpec, JointType, Model, ModelBuilder};
use proptest::prelude::*;

/// One random joint: parent (an index below it, or the base), placement, type, offset.
#[derive(Debug, Clone)]
struct J {
    parent: Option<usize>,
    pre: Se3,
    post: Se3,
    prismatic: bool,
    offset: f64,
}

fn pose(v: &[f64]) -> Se3 {
    Se3::rot_z(v[0])
        .mul(&Se3::rot_x(v[1]))
        .mul(&Se3::rot_z(v[2]))
        .mul(&Se3::trans(v[3], v[4], v[5]))
}

fn tree_strategy() -> impl Strategy<Value = (Vec<J>, Vec<f64>, Vec<f64>)> {
    (1usize..8).prop_flat_map(|nb| {
        let joints = (0..nb)
            .map(|i| {
                (
                    0..=i,
                    prop::collection::vec(-1.5f64..1.5, 6),
                    prop::collection::vec(-1.5f64..1.5, 6),
                    prop::bool::weighted(0.3),
                    -1.0f64..1.0,
                )
                    .prop_map(move |(p, a, b, prismatic, offset)| J {
                        // p == i stands for the base
                        parent: if p == i { None } else { Some(p) },
                        pre: pose(&a),
                        post: pose(&b),
                        prismatic,
                        offset,
                    })
            })
            .collect::<Vec<_>>();
        (
            joints,
            prop::collection::vec(-2.0f64..2.0, nb),
            prop::collection::vec(-2.0f64..2.0, nb),
        )
    })
}

fn spec(j: &J) -> JointSpec {
    JointSpec {
        joint_type: if j.prismatic {
            JointType::Prismatic
        } else {
            JointType::Revolute
        },
        pre: j.pre,
        post: j.post,
        offset: j.offset,
        limits: [f64::NEG_INFINITY, f64::INFINITY],
        velocity_limit: f64::INFINITY,
        effort_limit: f64::INFINITY,
        body: Inertial::negligible(),
        drive: Default::default(),
    }
}

/// The tree with a tool on `tool_on` and an extra frame on every body and on the base.
fn build(joints: &[J], tool_on: usize, mimic: Option<(usize, usize, f64, f64)>) -> Model {
    let mut b = ModelBuilder::new()
        .tool(Se3::rot_x(0.3).mul(&Se3::trans(0.1, -0.2, 0.3)))
        .tool_on(tool_on);
    for j in joints {
        b = b.joint_on(spec(j), j.parent);
    }
    b = b.frame("on base".into(), None, Se3::trans(0.2, 0.0, 0.1));
    for i in 0..joints.len() {
        b = b.frame(
            format!("site {i}"),
            Some(i),
            Se3::rot_z(0.7).mul(&Se3::trans(0.05, 0.1, 0.0)),
        );
    }
    if let Some((j, s, m, o)) = mimic {
        b = b.mimic(j, s, m, o);
    }
    b.build().expect("valid tree")
}

/// `T_0_F` of frame `k` written independently: walk up the parents, then compose base first.
fn fk_by_hand(joints: &[J], model: &Model, q_full: &[f64], k: usize) -> Se3 {
    let f = &model.frames()[k];
    let Some(body) = f.joint else {
        return f.in_link;
    };
    let mut path = vec![body];
    while let Some(p) = joints[*path.last().unwrap()].parent {
        path.push(p);
    }
    let mut t = Se3::identity();
    for &i in path.iter().rev() {
        let j = &joints[i];
        let v = q_full[i] + j.offset;
        let motion = if j.prismatic {
            Se3::trans(0.0, 0.0, v)
        } else {
            Se3::rot_z(v)
        };
        // joint frame i in its parent's link frame, moved, then link frame i
        t = t.mul(&j.pre).mul(&motion).mul(&j.post);
    }
    t.mul(&f.in_link)
}

fn poses(model: &Model, q: &[f64]) -> Vec<Se3> {
    let mut d = Data::new(model);
    kin::forward(model, &mut d, q).unwrap();
    (0..model.frames().len())
        .map(|k| kin::frame_pose(model, &d, k))
        .collect()
}

fn jacobian(model: &Model, q: &[f64], k: usize, axes: JacobianFrame) -> Vec<f64> {
    let mut d = Data::new(model);
    kin::forward(model, &mut d, q).unwrap();
    let mut j = vec![0.0; 6 * model.n()];
    kin::frame_jacobian_into(model, &d, k, axes, &mut j);
    j
}

/// Central differences of FK of frame `k` (base axes; linear rows the origin, angular rows the
/// SO(3) logarithm), rotated into the frame's axes for `Local`.
fn fd_jacobian(model: &Model, q: &[f64], k: usize, axes: JacobianFrame) -> Vec<f64> {
    let (n, h) = (model.n(), 1e-6);
    let r = poses(model, q)[k].r;
    let mut out = vec![0.0; 6 * n];
    for c in 0..n {
        let (mut qp, mut qm) = (q.to_vec(), q.to_vec());
        qp[c] += h;
        qm[c] -= h;
        let (tp, tm) = (poses(model, &qp)[k], poses(model, &qm)[k]);
        let mut v = (tp.p - tm.p) / (2.0 * h);
        let mut w = log_so3(&(tp.r * tm.r.transpose())) / (2.0 * h);
        if axes == JacobianFrame::Local {
            v = r.transpose() * v;
            w = r.transpose() * w;
        }
        for i in 0..3 {
            out[i * n + c] = v[i];
            out[(i + 3) * n + c] = w[i];
        }
    }
    out
}

fn close(a: &[f64], b: &[f64], tol: f64) -> bool {
    a.iter()
        .zip(b)
        .all(|(x, y)| (x - y).abs() <= tol * (1.0 + y.abs()))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn fk_of_every_frame_equals_the_product_along_its_support((joints, q, _qd) in tree_strategy()) {
        let nb = joints.len();
        let model = build(&joints, nb - 1, None);
        let got = poses(&model, &q);
        for (k, t) in got.iter().enumerate() {
            let want = fk_by_hand(&joints, &model, &q, k);
            prop_assert!((t.r - want.r).abs().max() < 1e-12, "frame {k} rotation");
            prop_assert!((t.p - want.p).abs().max() < 1e-12, "frame {k} position");
        }
    }

    #[test]
    fn jacobians_of_every_frame_equal_finite_differences((joints, q, _qd) in tree_strategy()) {
        let nb = joints.len();
        let model = build(&joints, nb / 2, None);
        for k in 0..model.frames().len() {
            for axes in [JacobianFrame::Base, JacobianFrame::Local] {
                let j = jacobian(&model, &q, k, axes);
                prop_assert!(close(&j, &fd_jacobian(&model, &q, k, axes), 1e-7), "frame {k} {axes:?}");
            }
            // columns off the support are exactly zero
            let j = jacobian(&model, &q, k, JacobianFrame::Base);
            let support = model.frames()[k].joint.map(|b| model.support(b).to_vec()).unwrap_or_default();
            for c in (0..nb).filter(|c| !support.contains(c)) {
                prop_assert!((0..6).all(|r| j[r * nb + c] == 0.0), "frame {k} column {c}");
            }
        }
    }

    #[test]
    fn jdot_qd_of_every_frame_equals_finite_differences((joints, q, qd) in tree_strategy()) {
        let nb = joints.len();
        let model = build(&joints, nb - 1, None);
        let mut d = Data::new(&model);
        let h = 1e-6;
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + h * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - h * b).collect();
        for k in 0..model.frames().len() {
            for axes in [JacobianFrame::Base, JacobianFrame::Local] {
                let got = kin::frame_jacobian_dot_qd(&model, &mut d, &q, &qd, k, axes).unwrap();
                let (jp, jm) = (jacobian(&model, &qp, k, axes), jacobian(&model, &qm, k, axes));
                let want: Vec<f64> = (0..6)
                    .map(|r| (0..nb).map(|c| (jp[r * nb + c] - jm[r * nb + c]) * qd[c]).sum::<f64>() / (2.0 * h))
                    .collect();
                prop_assert!(close(&got, &want, 1e-6), "frame {k} {axes:?}: {got:?} vs {want:?}");
            }
        }
    }

    #[test]
    fn a_mimic_model_is_the_full_tree_at_g_q_plus_b(
        (joints, q, _qd) in tree_strategy().prop_filter("two joints", |(j, _, _)| j.len() >= 2),
        mult in -2.0f64..2.0,
        off in -0.5f64..0.5,
    ) {
        let nb = joints.len();
        let (mimic, source) = (nb - 1, 0);
        let full = build(&joints, nb - 1, None);
        let reduced = build(&joints, nb - 1, Some((mimic, source, mult, off)));
        prop_assert_eq!(reduced.n(), nb - 1);
        prop_assert!(!reduced.is_chain());
        let qr: Vec<f64> = q[..nb - 1].to_vec();
        let mut qf = qr.clone();
        qf.push(mult * qr[source] + off);
        let (a, b) = (poses(&reduced, &qr), poses(&full, &qf));
        for k in 0..a.len() {
            prop_assert!((a[k].p - b[k].p).abs().max() < 1e-12 && (a[k].r - b[k].r).abs().max() < 1e-12);
        }
        for k in 0..a.len() {
            let jr = jacobian(&reduced, &qr, k, JacobianFrame::Base);
            let jf = jacobian(&full, &qf, k, JacobianFrame::Base);
            for r in 0..6 {
                for c in 0..nb - 1 {
                    let mut want = jf[r * nb + c];
                    if c == source {
                        want += mult * jf[r * nb + mimic];
                    }
                    prop_assert!((jr[r * (nb - 1) + c] - want).abs() < 1e-12, "frame {k} J[{r}, {c}]");
                }
            }
        }
    }

    #[test]
    fn tree_batches_equal_single_calls((joints, q, _qd) in tree_strategy()) {
        let nb = joints.len();
        let model = build(&joints, nb - 1, None);
        let qs: Vec<f64> = (0..5).flat_map(|r| q.iter().map(move |v| v + 0.1 * r as f64)).collect();
        let frames = model.frames().len();
        let mut all = vec![0.0; 5 * frames * 16];
        batch::fk_all_batch(&model, &qs, &mut all).unwrap();
        let mut one = vec![0.0; 5 * 6 * nb];
        batch::frame_jacobian_batch(&model, &qs, 2, JacobianFrame::Local, &mut one).unwrap();
        let mut tool = vec![0.0; 5 * 16];
        batch::fk_batch(&model, &qs, &mut tool).unwrap();
        for r in 0..5 {
            let qr = &qs[r * nb..(r + 1) * nb];
            let p = poses(&model, qr);
            for (k, t) in p.iter().enumerate() {
                let mut m = [0.0; 16];
                t.write_row_major(&mut m);
                prop_assert_eq!(&all[(r * frames + k) * 16..(r * frames + k + 1) * 16], &m[..]);
            }
            let mut m = [0.0; 16];
            p[model.tool_frame()].write_row_major(&mut m);
            prop_assert_eq!(&tool[r * 16..(r + 1) * 16], &m[..]);
            prop_assert_eq!(&one[r * 6 * nb..(r + 1) * 6 * nb], &jacobian(&model, qr, 2, JacobianFrame::Local)[..]);
        }
    }
}

#[test]
fn bad_trees_and_frames_are_errors_not_panics() {
    let j = J {
        parent: None,
        pre: Se3::identity(),
        post: Se3::identity(),
        prismatic: false,
        offset: 0.0,
    };
    // a parent that comes after its child (a cycle or an unknown joint)
    let r = ModelBuilder::new()
        .joint_on(spec(&j), Some(1))
        .joint(spec(&j))
        .build();
    assert!(format!("{:?}", r.unwrap_err()).contains("must come before it"));
    // a mimic loop, a self mimic, a mimic of a missing joint
    let two = || {
        ModelBuilder::new()
            .joint(spec(&j))
            .joint(spec(&j))
            .joint(spec(&j))
    };
    let loop_ = two().mimic(1, 2, 1.0, 0.0).mimic(2, 1, 1.0, 0.0).build();
    assert!(format!("{:?}", loop_.unwrap_err()).contains("loop"));
    assert!(two().mimic(1, 1, 1.0, 0.0).build().is_err());
    assert!(two().mimic(1, 7, 1.0, 0.0).build().is_err());
    assert!(two().mimic(1, 0, f64::NAN, 0.0).build().is_err());
    // duplicate frame names, a frame on a missing joint, a tool on a missing joint
    assert!(two()
        .frame("tool".into(), None, Se3::identity())
        .build()
        .is_err());
    assert!(two()
        .frame("x".into(), Some(9), Se3::identity())
        .build()
        .is_err());
    assert!(two().tool_on(3).build().is_err());
    // a mimic of a mimic resolves to the independent joint: q2 = 2 (3 q0 + 1) + 0.5
    let m = two()
        .mimic(1, 0, 3.0, 1.0)
        .mimic(2, 1, 2.0, 0.5)
        .build()
        .unwrap();
    assert_eq!(m.n(), 1);
    let c = m.couplings()[2];
    assert_eq!((c.index, c.multiplier, c.offset), (0, 6.0, 2.5));
    // frames by name; unknown names and indices are errors naming the frames
    let e = m.frame_index("wrist").unwrap_err();
    assert!(format!("{e}").contains("link1, link2, link3, tool"));
    assert!(kin::check_frame(&m, 99).is_err());
    let mut d = Data::new(&m);
    assert!(
        kin::frame_jacobian_dot_qd(&m, &mut d, &[0.0], &[0.0], 99, JacobianFrame::Base).is_err()
    );
    let mut out = vec![0.0; 16];
    assert!(batch::frame_batch(&m, &[0.0], 99, &mut out).is_err());
}
