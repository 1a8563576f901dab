//! Generators and small helpers shared by the integration tests: DH rows written in one line and
//! random rows for the property tests, random trees ([`trees`]), numerical helpers ([`numeric`])
//! and one-line calls of the dynamics ([`calls`]). Each test binary uses a part of them.
#![allow(dead_code)]

pub mod calls;
pub mod numeric;
pub mod trees;

use armlab_core::{DhRow, JointType};
use proptest::prelude::*;

/// The DH row `(a, alpha, d, offset, joint type)` with `theta = 0` (m and rad).
pub fn row(a: f64, alpha: f64, d: f64, offset: f64, joint_type: JointType) -> DhRow {
    DhRow {
        a,
        alpha,
        d,
        theta: 0.0,
        offset,
        joint_type,
    }
}

/// A random DH row: `a`, `d`, `offset` in [-1, 1] (m or rad), `alpha`, `theta` in [-3.2, 3.2] rad;
/// prismatic with probability `prismatic` (then `d` is the joint variable and set to 0, and `theta`
/// is kept), else revolute (then `theta` is the joint variable and set to 0).
pub fn row_strategy(prismatic: f64) -> impl Strategy<Value = DhRow> {
    (
        -1.0f64..1.0,
        -3.2f64..3.2,
        -1.0f64..1.0,
        -3.2f64..3.2,
        -1.0f64..1.0,
        prop::bool::weighted(prismatic),
    )
        .prop_map(|(a, alpha, d, theta, offset, prismatic)| DhRow {
            a,
            alpha,
            d: if prismatic { 0.0 } else { d },
            theta: if prismatic { theta } else { 0.0 },
            offset,
            joint_type: if prismatic {
                JointType::Prismatic
            } else {
                JointType::Revolute
            },
        })
}
