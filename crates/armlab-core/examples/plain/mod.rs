//! The plain hand-written RNEA loop the core is measured against (the practical limit of this
//! machine), shared by the timing example (`#[path = "plain/mod.rs"] mod plain;`) and the criterion
//! benchmarks in benches/core.rs (`#[path = "../examples/plain/mod.rs"] mod plain;`). A folder
//! without a main.rs, so cargo does not take it for an example of its own.

use armlab_core::{dynamics, Data, JointType, Model};

type V3 = [f64; 3];
type M3 = [[f64; 3]; 3];

fn cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
fn scale(a: V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}
fn mul(m: &M3, v: V3) -> V3 {
    [
        m[0][0] * v[0] + m[0][1] * v[1] + m[0][2] * v[2],
        m[1][0] * v[0] + m[1][1] * v[1] + m[1][2] * v[2],
        m[2][0] * v[0] + m[2][1] * v[1] + m[2][2] * v[2],
    ]
}
fn mul_t(m: &M3, v: V3) -> V3 {
    [
        m[0][0] * v[0] + m[1][0] * v[1] + m[2][0] * v[2],
        m[0][1] * v[0] + m[1][1] * v[1] + m[2][1] * v[2],
        m[0][2] * v[0] + m[1][2] * v[1] + m[2][2] * v[2],
    ]
}

/// One joint of the hand-written reference, in plain arrays.
pub struct PlainJoint {
    prismatic: bool,
    r0: M3,
    p0: V3,
    offset: f64,
    mass: f64,
    com: V3,
    inertia: M3,
}

/// The plain compiled loop the core is measured against: Craig's (2005, sec. 6.5) recursive
/// Newton-Euler in joint frames, fixed-size arrays, no library, for chains of up to 8 joints.
pub fn plain_rnea(js: &[PlainJoint], g: V3, q: &[f64], qd: &[f64], qdd: &[f64], tau: &mut [f64]) {
    let n = js.len();
    let (mut rot, mut pos) = ([[[0.0; 3]; 3]; 8], [[0.0; 3]; 8]);
    let (mut f, mut nn) = ([[0.0; 3]; 8], [[0.0; 3]; 8]);
    let (mut w, mut wd, mut vd) = ([0.0; 3], [0.0; 3], scale(g, -1.0));
    let z = [0.0, 0.0, 1.0];
    for i in 0..n {
        let j = &js[i];
        // R = R0 RotZ(theta) for a revolute joint; p = p0 + R0 z d for a prismatic one
        let (r, p) = if j.prismatic {
            (
                j.r0,
                add(
                    j.p0,
                    scale([j.r0[0][2], j.r0[1][2], j.r0[2][2]], q[i] + j.offset),
                ),
            )
        } else {
            let (s, c) = (q[i] + j.offset).sin_cos();
            let mut r = j.r0;
            for row in r.iter_mut() {
                let (x, y) = (row[0], row[1]);
                row[0] = x * c + y * s;
                row[1] = y * c - x * s;
            }
            (r, j.p0)
        };
        rot[i] = r;
        pos[i] = p;
        // outward: velocities and accelerations in joint frame i
        let vd_parent = add(vd, add(cross(wd, p), cross(w, cross(w, p))));
        let (w_in, wd_in) = (mul_t(&r, w), mul_t(&r, wd));
        vd = mul_t(&r, vd_parent);
        if j.prismatic {
            w = w_in;
            wd = wd_in;
            vd = add(vd, add(scale(cross(w, z), 2.0 * qd[i]), scale(z, qdd[i])));
        } else {
            w = add(w_in, scale(z, qd[i]));
            wd = add(add(wd_in, scale(cross(w_in, z), qd[i])), scale(z, qdd[i]));
        }
        let vc = add(vd, add(cross(wd, j.com), cross(w, cross(w, j.com))));
        f[i] = scale(vc, j.mass);
        nn[i] = add(mul(&j.inertia, wd), cross(w, mul(&j.inertia, w)));
    }
    // inward: forces and moments, tip to base
    let (mut fc, mut nc) = ([0.0; 3], [0.0; 3]);
    for i in (0..n).rev() {
        let j = &js[i];
        let (fi, ni) = if i + 1 < n {
            let (rn, pn) = (&rot[i + 1], pos[i + 1]);
            let rf = mul(rn, fc);
            (
                add(rf, f[i]),
                add(
                    add(nn[i], mul(rn, nc)),
                    add(cross(j.com, f[i]), cross(pn, rf)),
                ),
            )
        } else {
            (f[i], add(nn[i], cross(j.com, f[i])))
        };
        tau[i] = if j.prismatic { fi[2] } else { ni[2] };
        fc = fi;
        nc = ni;
    }
}

/// The model's joints in plain arrays (placements, offsets and bodies in joint frames), and its
/// gravity, for [`plain_rnea`] (which has no friction or rotor inertia: ideal drives only).
pub fn plain_joints(model: &Model) -> (Vec<PlainJoint>, V3) {
    assert!(
        model.n() <= 8,
        "the plain loop handles chains of up to 8 joints"
    );
    let joints = model
        .joints()
        .iter()
        .map(|j| PlainJoint {
            prismatic: j.joint_type == JointType::Prismatic,
            r0: std::array::from_fn(|a| std::array::from_fn(|b| j.placement.r[(a, b)])),
            p0: std::array::from_fn(|a| j.placement.p[a]),
            offset: j.offset,
            mass: j.body.mass,
            com: std::array::from_fn(|a| j.body.com[a]),
            inertia: std::array::from_fn(|a| std::array::from_fn(|b| j.body.inertia[(a, b)])),
        })
        .collect();
    let g = model.gravity();
    (joints, [g[0], g[1], g[2]])
}

/// Panics unless [`plain_rnea`] and the core's `dynamics::rnea` agree to 1e-9 at `(q, qd, qdd)`:
/// a timing of a wrong answer is worthless.
pub fn assert_agrees(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) {
    let n = model.n();
    let (joints, g) = plain_joints(model);
    let (mut reference, mut out) = (vec![0.0; n], vec![0.0; n]);
    plain_rnea(&joints, g, q, qd, qdd, &mut reference);
    dynamics::rnea(model, &mut Data::new(model), q, qd, qdd, None, &mut out).unwrap();
    let diff = reference
        .iter()
        .zip(&out)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max);
    assert!(diff < 1e-9, "plain loop and core disagree by {diff}");
}
