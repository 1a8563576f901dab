//! The AVX2 copies of the hot paths give the same results as the baseline copies, bit for bit, on
//! random chains and states (on a CPU without AVX2 both runs use the baseline).

use armlab_core::spatial::{Mat3, Se3, Vec3};
use armlab_core::{
    cpu, dynamics, kinematics, Convention, Data, DhRow, Inertial, JacobianFrame, JointSpec,
    JointType, Model, ModelBuilder,
};
use proptest::prelude::*;

fn chain(rows: &[(f64, f64, f64, bool)], seed: f64) -> Model {
    let mut b = ModelBuilder::new().tool(Se3::trans(0.1, 0.2, 0.3));
    for (i, &(a, alpha, d, prismatic)) in rows.iter().enumerate() {
        let row = DhRow {
            a,
            alpha,
            d,
            theta: 0.0,
            offset: 0.1 * i as f64,
            joint_type: if prismatic {
                JointType::Prismatic
            } else {
                JointType::Revolute
            },
        };
        let mut s = JointSpec::from_dh(&row, Convention::Modified);
        let k = 1.0 + 0.1 * (i as f64 + seed);
        s.body = Inertial {
            mass: 2.0 * k,
            com: Vec3::new(0.05 * k, -0.02, 0.1),
            inertia: Mat3::new(0.2, 0.01, 0.0, 0.01, 0.18, 0.02, 0.0, 0.02, 0.15) * k,
        };
        b = b.joint(s);
    }
    b.build().unwrap()
}

/// FK, Jacobian, RNEA, M, g and ABA of one state, and FK, Jacobian, RNEA and g of a batch of
/// four, as raw bits.
fn everything(model: &Model, q: &[f64], qd: &[f64], x: &[f64]) -> Vec<u64> {
    let n = model.n();
    let mut d = Data::new(model);
    let mut out = Vec::new();
    kinematics::forward(model, &mut d, q).unwrap();
    let mut t = [0.0; 16];
    kinematics::tool_pose(model, &d).write_row_major(&mut t);
    out.extend_from_slice(&t);
    let mut j = vec![0.0; 6 * n];
    kinematics::jacobian_into(model, &d, JacobianFrame::Base, &mut j);
    out.extend_from_slice(&j);
    let mut tau = vec![0.0; n];
    dynamics::rnea(
        model,
        &mut d,
        q,
        qd,
        x,
        Some(&[1.0, -2.0, 3.0, 0.1, 0.2, -0.3]),
        &mut tau,
    )
    .unwrap();
    out.extend_from_slice(&tau);
    let mut m = vec![0.0; n * n];
    dynamics::mass_matrix(model, &mut d, q, &mut m).unwrap();
    out.extend_from_slice(&m);
    dynamics::gravity(model, &mut d, q, &mut tau).unwrap();
    out.extend_from_slice(&tau);
    dynamics::aba(model, &mut d, q, qd, x, None, &mut tau).unwrap();
    out.extend_from_slice(&tau);
    // the batch kernels (four states side by side) on four nearby states
    let rows = |x: &[f64]| -> Vec<f64> {
        (0..4)
            .flat_map(|k| x.iter().map(move |v| v + 0.3 * k as f64))
            .collect()
    };
    let (qs, qds, xs) = (rows(q), rows(qd), rows(x));
    let mut t4 = vec![0.0; 64];
    armlab_core::batch::fk_batch(model, &qs, &mut t4).unwrap();
    out.extend_from_slice(&t4);
    let mut j4 = vec![0.0; 24 * n];
    armlab_core::batch::jacobian_batch(model, &qs, JacobianFrame::Local, &mut j4).unwrap();
    out.extend_from_slice(&j4);
    let mut tau4 = vec![0.0; 4 * n];
    armlab_core::batch::rnea_batch(model, &qs, &qds, &xs, None, &mut tau4).unwrap();
    out.extend_from_slice(&tau4);
    armlab_core::batch::gravity_batch(model, &qs, &mut tau4).unwrap();
    out.extend_from_slice(&tau4);
    out.iter().map(|v| v.to_bits()).collect()
}

proptest! {
    #[test]
    fn avx2_and_baseline_agree_bit_for_bit(
        rows in prop::collection::vec(
            (-0.5f64..0.5, -3.2f64..3.2, -0.5f64..0.5, prop::bool::ANY), 1..14),
        seed in 0.0f64..1.0,
        state in prop::collection::vec(-4.0f64..4.0, 42),
    ) {
        let model = chain(&rows, seed);
        let n = model.n();
        let (q, qd, x) = (&state[..n], &state[14..14 + n], &state[28..28 + n]);
        cpu::set_baseline_only(true);
        let baseline = everything(&model, q, qd, x);
        cpu::set_baseline_only(false);
        let fast = everything(&model, q, qd, x);
        prop_assert_eq!(baseline, fast);
    }
}
