//! Criterion benchmarks of the core's hot paths against a plain hand-written RNEA loop of the same
//! chain (the practical limit of this machine), on the PRRR-like chain of the timing example and on
//! a PUMA 560-like 6R chain. Ratios against peers (Pinocchio, MuJoCo, RTB) live in bench/.
//!
//! Run: cargo bench -p armlab-core --bench core [-- FILTER] [-- --warm-up-time 1 --measurement-time 2]
//! (`make bench` runs it with the short times). Each chain's plain loop is first checked against
//! `dynamics::rnea` to 1e-9 and its ABA against its RNEA: a timing of a wrong answer is worthless.
use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};

use armlab_core::control::{Derivative, Pd};
use armlab_core::integrate::Integrator;
use armlab_core::simulate::{simulate, HardStop, RigidBody, SimOptions};
use armlab_core::spatial::{Mat3, Se3, Vec3};
use armlab_core::trajectory::Reference;
use armlab_core::{
    dynamics, kinematics, Convention, Data, DhRow, Inertial, JacobianFrame, JointSpec, JointType,
    Model, ModelBuilder,
};

#[path = "../examples/plain/mod.rs"]
mod plain;
use plain::{plain_joints, plain_rnea};

/// One chain to time: the model, a state, and the PD step simulated for 5 s.
struct Chain {
    name: &'static str,
    model: Model,
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    kp: Vec<f64>,
    kd: Vec<f64>,
    q0: Vec<f64>,
    goal: Vec<f64>,
}

/// A modified-DH row `(a, alpha, d, offset, type)` with a body `(mass, com, principal moments)`.
type Link = (f64, f64, f64, f64, JointType, f64, [f64; 3], [f64; 3]);

fn build(links: &[Link], tool: Se3) -> Model {
    let mut b = ModelBuilder::new().tool(tool);
    for &(a, alpha, d, offset, joint_type, mass, com, moments) in links {
        let row = DhRow {
            a,
            alpha,
            d,
            theta: 0.0,
            offset,
            joint_type,
        };
        let mut s = JointSpec::from_dh(&row, Convention::Modified);
        s.body = Inertial {
            mass,
            com: Vec3::from(com),
            inertia: Mat3::from_diagonal(&Vec3::from(moments)),
        };
        b = b.joint(s);
    }
    b.build().unwrap()
}

/// The chain, state and simulation of crates/armlab-core/examples/timing.rs.
fn prrr_like() -> Chain {
    let (body, com, moments) = (3.0, [0.1, 0.05, -0.1], [0.1, 0.12, 0.05]);
    let (p, r) = (JointType::Prismatic, JointType::Revolute);
    let links = [
        (0.0, 0.0, 0.0, 0.0, p, body, com, moments),
        (0.0, 0.0, 0.0, 0.0, r, body, com, moments),
        (0.5, -FRAC_PI_2, 0.0, 0.0, r, body, com, moments),
        (0.0, -FRAC_PI_2, 0.5, 0.0, r, body, com, moments),
    ];
    Chain {
        name: "prrr",
        model: build(&links, Se3::trans(0.3, 0.0, 0.5)),
        q: vec![0.3, 0.5, -0.4, 0.2],
        qd: vec![0.1, 0.2, -0.3, 0.4],
        qdd: vec![0.5, -0.3, 0.2, -0.1],
        kp: vec![3e3, 50.0, 20.0, 15.0],
        kd: vec![200.0, 5.0, 5.0, 1.0],
        q0: vec![0.3, 0.5, -0.4, 0.2],
        goal: vec![0.4, 0.5, -0.5, 0.5],
    }
}

/// The geometry, inertias and PD gains of python/armlab/models/puma560.toml (Craig's modified DH
/// frames, Armstrong, Khatib and Burdick's inertial data), without the base offset; a step from the
/// zero pose to 'nominal'.
fn puma_like() -> Chain {
    let r = JointType::Revolute;
    let links = [
        (0.0, 0.0, 0.0, PI, r, 1.0, [0.0; 3], [0.35, 0.35, 0.35]),
        (
            0.0,
            -FRAC_PI_2,
            0.0,
            PI,
            r,
            17.4,
            [0.068, 0.006, 0.2275],
            [0.13, 0.524, 0.539],
        ),
        (
            0.4318,
            0.0,
            0.15005,
            0.0,
            r,
            4.8,
            [0.0, 0.07, 0.014],
            [0.069, 0.015, 0.083],
        ),
        (
            0.0203,
            -FRAC_PI_2,
            0.4318,
            0.0,
            r,
            0.82,
            [0.0, 0.0, -0.019],
            [0.0018, 0.0018, 0.0013],
        ),
        (
            0.0,
            FRAC_PI_2,
            0.0,
            0.0,
            r,
            0.34,
            [0.0; 3],
            [0.0003, 0.0003, 0.0004],
        ),
        (
            0.0,
            -FRAC_PI_2,
            0.0,
            0.0,
            r,
            0.09,
            [0.0, 0.0, 0.032],
            [0.00015, 0.00015, 0.00004],
        ),
    ];
    Chain {
        name: "puma",
        model: build(&links, Se3::identity()),
        q: vec![0.1, 0.8, -2.9, 0.3, 0.7, -0.2],
        qd: vec![0.3, -0.2, 0.4, -0.5, 0.6, 0.7],
        qdd: vec![-0.4, 0.5, 0.3, 0.8, -0.6, 0.2],
        kp: vec![1100.0, 820.0, 130.0, 0.7, 0.26, 0.016],
        kd: vec![110.0, 82.0, 13.0, 0.07, 0.026, 0.0016],
        q0: vec![0.0; 6],
        goal: vec![0.0, FRAC_PI_4, -PI, 0.0, FRAC_PI_4, 0.0],
    }
}

fn bench_chain(c: &mut Criterion, ch: &Chain) {
    let model = &ch.model;
    let n = model.n();
    let (q, qd, qdd) = (&ch.q[..], &ch.qd[..], &ch.qdd[..]);
    let mut data = Data::new(model);

    // correctness first: the plain loop against the core, and ABA as the inverse of RNEA
    plain::assert_agrees(model, q, qd, qdd);
    let mut tau = vec![0.0; n];
    dynamics::rnea(model, &mut data, q, qd, qdd, None, &mut tau).unwrap();
    let mut acc = vec![0.0; n];
    dynamics::aba(model, &mut data, q, qd, &tau, None, &mut acc).unwrap();
    let diff = acc
        .iter()
        .zip(qdd)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(diff < 1e-9, "{}: ABA(RNEA(qdd)) - qdd = {diff}", ch.name);

    let (joints, g) = plain_joints(model);
    let mut out = vec![0.0; n];
    let mut jac = vec![0.0; 6 * n];
    let mut m = vec![0.0; n * n];
    let mut group = c.benchmark_group(ch.name);
    group.bench_function("fk", |b| {
        b.iter(|| {
            kinematics::forward(model, &mut data, black_box(q)).unwrap();
            kinematics::tool_pose(model, &data)
        })
    });
    group.bench_function("jacobian", |b| {
        b.iter(|| {
            kinematics::forward(model, &mut data, black_box(q)).unwrap();
            kinematics::jacobian_into(model, &data, JacobianFrame::Base, &mut jac);
            black_box(&jac);
        })
    });
    group.bench_function("rnea", |b| {
        b.iter(|| {
            dynamics::rnea(model, &mut data, black_box(q), qd, qdd, None, &mut out).unwrap();
            black_box(&out);
        })
    });
    group.bench_function("rnea_plain_loop", |b| {
        b.iter(|| {
            plain_rnea(&joints, g, black_box(q), qd, qdd, &mut out);
            black_box(&out);
        })
    });
    group.bench_function("crba", |b| {
        b.iter(|| {
            dynamics::mass_matrix(model, &mut data, black_box(q), &mut m).unwrap();
            black_box(&m);
        })
    });
    group.bench_function("aba", |b| {
        b.iter(|| {
            dynamics::aba(model, &mut data, black_box(q), qd, &tau, None, &mut out).unwrap();
            black_box(&out);
        })
    });
    group.bench_function("gravity", |b| {
        b.iter(|| {
            dynamics::gravity(model, &mut data, black_box(q), &mut out).unwrap();
            black_box(&out);
        })
    });

    let mut opts = SimOptions::new(n);
    opts.integrator = Integrator::SemiImplicitEuler;
    opts.hard_stop = HardStop::None;
    let reference = Reference::Constant { q: ch.goal.clone() };
    let run = || {
        let mut pd = Pd::new(ch.kp.clone(), ch.kd.clone(), Derivative::Velocity).unwrap();
        simulate(
            model,
            &RigidBody,
            &mut pd,
            &reference,
            black_box(&ch.q0),
            &vec![0.0; n],
            &opts,
        )
        .unwrap()
    };
    let traj = run();
    assert!(
        traj.q[traj.q.len() - n..].iter().all(|v| v.is_finite()),
        "{}: the simulation diverged",
        ch.name
    );
    group.sample_size(10);
    group.bench_function("simulate_5s_1khz_euler_pd", |b| b.iter(run));
    group.finish();
}

fn benches(c: &mut Criterion) {
    for ch in [prrr_like(), puma_like()] {
        bench_chain(c, &ch);
    }
}

criterion_group!(core, benches);
criterion_main!(core);
