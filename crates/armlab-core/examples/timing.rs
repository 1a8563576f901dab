//! Rough timings of the core's hot paths on a PRRR-like chain (for profiling; benchmarks with
//! ratios against peers live in bench/, criterion benchmarks in benches/core.rs). Run:
//! cargo run -p armlab-core --release --example timing
use std::time::Instant;

use armlab_core::control::{Derivative, Pd};
use armlab_core::simulate::{simulate, RigidBody, SimOptions};
use armlab_core::spatial::{Mat3, Se3, Vec3};
use armlab_core::trajectory::Reference;
use armlab_core::{
    dynamics, kinematics, Convention, Data, DhRow, Inertial, JointSpec, JointType, ModelBuilder,
};

#[path = "plain/mod.rs"]
mod plain;
use plain::{plain_joints, plain_rnea};

fn main() {
    let fr = std::f64::consts::FRAC_PI_2;
    let rows = [
        (0.0, 0.0, 0.0, JointType::Prismatic),
        (0.0, 0.0, 0.0, JointType::Revolute),
        (0.5, -fr, 0.0, JointType::Revolute),
        (0.0, -fr, 0.5, JointType::Revolute),
    ];
    let mut b = ModelBuilder::new().tool(Se3::trans(0.3, 0.0, 0.5));
    for (a, alpha, d, jt) in rows {
        let row = DhRow {
            a,
            alpha,
            d,
            theta: 0.0,
            offset: 0.0,
            joint_type: jt,
        };
        let mut s = JointSpec::from_dh(&row, Convention::Modified);
        s.body = Inertial {
            mass: 3.0,
            com: Vec3::new(0.1, 0.05, -0.1),
            inertia: Mat3::from_diagonal(&Vec3::new(0.1, 0.12, 0.05)),
        };
        b = b.joint(s);
    }
    let model = b.build().unwrap();
    let mut data = Data::new(&model);
    let q = [0.3, 0.5, -0.4, 0.2];
    let qd = [0.1, 0.2, -0.3, 0.4];
    let mut out = [0.0; 4];
    // `timing OP N` runs only OP (fk, jacobian, rnea, rnea_batch200, gravity, aba, fd_crba, crba,
    // crba6, rnea6, aba6 (a six-joint arm), plain_rnea, simulate, simulate_rk4), N times: for instruction counts under callgrind (bench/instructions.sh).
    let args: Vec<String> = std::env::args().collect();
    let only = args.get(1).cloned();
    let n: usize = args
        .get(2)
        .and_then(|s| s.parse().ok())
        .unwrap_or(1_000_000);
    let wanted = |name: &str| only.as_deref().is_none_or(|o| o == name);
    let time = |name: &str, f: &mut dyn FnMut()| {
        if !wanted(name) {
            return;
        }
        let t0 = Instant::now();
        for _ in 0..n {
            f();
        }
        println!(
            "{name}: {:.1} ns",
            t0.elapsed().as_nanos() as f64 / n as f64
        );
    };
    time("fk", &mut || {
        kinematics::forward(&model, &mut data, &q).unwrap();
        std::hint::black_box(kinematics::tool_pose(&model, &data));
    });
    let mut jac = [0.0; 24];
    time("jacobian", &mut || {
        kinematics::forward(&model, &mut data, &q).unwrap();
        kinematics::jacobian_into(&model, &data, kinematics::JacobianFrame::Base, &mut jac);
    });
    time("rnea", &mut || {
        dynamics::rnea(&model, &mut data, &q, &qd, &qd, None, &mut out).unwrap()
    });
    // a batch of 200 states on the calling thread (the batch kernel, armlab_core::batch); printed per
    // call of 200 states
    let q200: Vec<f64> = (0..800).map(|k| (k as f64 * 0.37).sin() * 2.0).collect();
    let mut out200 = vec![0.0; 800];
    time("rnea_batch200", &mut || {
        armlab_core::batch::rnea_batch(&model, &q200, &q200, &q200, None, &mut out200).unwrap()
    });
    time("gravity", &mut || {
        dynamics::gravity(&model, &mut data, &q, &mut out).unwrap()
    });
    time("aba", &mut || {
        dynamics::aba(&model, &mut data, &q, &qd, &qd, None, &mut out).unwrap()
    });
    time("fd_crba", &mut || {
        dynamics::forward_dynamics_crba(&model, &mut data, &q, &qd, &qd, None, &mut out).unwrap()
    });
    plain::assert_agrees(&model, &q, &qd, &qd);
    let (plain, g) = plain_joints(&model);
    time("plain_rnea", &mut || {
        plain_rnea(&plain, g, &q, &qd, &qd, &mut out)
    });
    let mut m = [0.0; 16];
    time("crba", &mut || {
        dynamics::mass_matrix(&model, &mut data, &q, &mut m).unwrap()
    });
    // a six-joint chain shaped like the PUMA 560 (Craig's modified DH table)
    let puma = six_joint_model();
    let mut d6 = Data::new(&puma);
    let (q6, qd6) = (
        [0.3, -0.5, 0.4, 0.2, -0.7, 1.1],
        [0.1, 0.2, -0.3, 0.4, 0.5, -0.6],
    );
    let (mut t6, mut m6) = ([0.0; 6], [0.0; 36]);
    time("crba6", &mut || {
        dynamics::mass_matrix(&puma, &mut d6, &q6, &mut m6).unwrap()
    });
    time("rnea6", &mut || {
        dynamics::rnea(&puma, &mut d6, &q6, &qd6, &qd6, None, &mut t6).unwrap()
    });
    time("aba6", &mut || {
        dynamics::aba(&puma, &mut d6, &q6, &qd6, &qd6, None, &mut t6).unwrap()
    });
    let mut opts = SimOptions::new(4);
    opts.hard_stop = armlab_core::simulate::HardStop::None;
    let reference = Reference::Constant {
        q: vec![0.4, 0.5, -0.5, 0.5],
    };
    // one run is 5000 steps; with `timing simulate N`, N / 5000 runs (N steps)
    let runs = if only.is_some() {
        (n / 5000).max(1)
    } else {
        20
    };
    for (op, integrator) in [
        (
            "simulate",
            armlab_core::integrate::Integrator::SemiImplicitEuler,
        ),
        ("simulate_rk4", armlab_core::integrate::Integrator::Rk4),
    ] {
        if !wanted(op) {
            continue;
        }
        opts.integrator = integrator;
        let t0 = Instant::now();
        for _ in 0..runs {
            let mut pd = Pd::new(
                vec![3e3, 50.0, 20.0, 15.0],
                vec![200.0, 5.0, 5.0, 1.0],
                Derivative::Velocity,
            )
            .unwrap();
            std::hint::black_box(
                simulate(
                    &model, &RigidBody, &mut pd, &reference, &q, &[0.0; 4], &opts,
                )
                .unwrap(),
            );
        }
        println!(
            "{op} 5 s at 1 kHz ({integrator:?}): {:.2} ms",
            t0.elapsed().as_secs_f64() * 1e3 / runs as f64
        );
    }
    if only.is_some() {
        return;
    }
    let count = 100_000;
    let qs: Vec<f64> = (0..count * 4)
        .map(|k| ((k * 7919) % 1000) as f64 * 1e-3 - 0.5)
        .collect();
    let mut frames = vec![0.0; count * 16];
    let t0 = Instant::now();
    for _ in 0..20 {
        armlab_core::batch::fk_batch(&model, &qs, &mut frames).unwrap();
    }
    println!(
        "fk batch of {count} into a ready buffer: {:.1} ns per state",
        t0.elapsed().as_nanos() as f64 / (20 * count) as f64
    );
}

/// Six revolute joints in Craig's modified DH table of the PUMA 560 (alpha_{i-1}, a_{i-1}, d_i),
/// with made-up but physical inertias.
fn six_joint_model() -> armlab_core::Model {
    let h = std::f64::consts::FRAC_PI_2;
    let rows = [
        (0.0, 0.0, 0.0),
        (-h, 0.0, 0.0),
        (0.0, 0.4318, 0.15005),
        (-h, 0.0203, 0.4318),
        (h, 0.0, 0.0),
        (-h, 0.0, 0.0),
    ];
    let mut b = ModelBuilder::new().tool(Se3::trans(0.0, 0.0, 0.06));
    for (k, (alpha, a, d)) in rows.into_iter().enumerate() {
        let row = DhRow {
            a,
            alpha,
            d,
            theta: 0.0,
            offset: 0.0,
            joint_type: JointType::Revolute,
        };
        let mut s = JointSpec::from_dh(&row, Convention::Modified);
        let m = 6.0 - k as f64;
        s.body = Inertial {
            mass: m,
            com: Vec3::new(0.02 * k as f64, -0.01, 0.05),
            inertia: Mat3::from_diagonal(&Vec3::new(0.05 * m, 0.04 * m, 0.03 * m)),
        };
        b = b.joint(s);
    }
    b.build().unwrap()
}
