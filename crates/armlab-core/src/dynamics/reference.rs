//! The book's algorithms written literally: FK, the RNEA, the CRBA and the ABA exactly as the
//! tables of Featherstone, *Rigid Body Dynamics Algorithms* (Springer, 2008), in his symbols, with
//! 6x6 spatial matrices and no optimisation. Never on a hot path: they allocate, form every matrix
//! and transform everything; the fast kernels ([`super::rnea()`], [`super::crba`], [`super::aba()`],
//! [`crate::kinematics::forward`]) are tested against them on random chains
//! (`tests/dynamics.rs`) and random trees (`tests/trees.rs`). A reader learns the algorithm here
//! and the optimisations from the header of each fast file.
//!
//! - FK: `^0T_i = ^0T_λ(i) X_T(i) X_J(q_i)` (Featherstone 2008, sec. 4.1-4.2, as 4x4 poses).
//! - RNEA: Table 5.1.   - CRBA: Table 6.2 (there `H` is the mass matrix `M`).   - ABA: Table 7.1.
//!
//! Symbols (bodies and joints numbered 1..n in the book, 0..n-1 here; the base is the book's body 0,
//! here `None`):
//!
//! - `λ(i)`: the parent of body i ([`lambda`], `Joint::parent`); a chain has `λ(i) = i - 1`; the
//!   loops are the book's tree loops, for the model's parent array (`λ(i) < i`, topological order);
//! - `N_B`: the number of bodies, `Model::nb()`. Every joint is a coordinate here: `q`, `q̇`, `q̈`,
//!   `τ` hold one value a joint and a mimic coupling is not applied (on a model with mimic joints
//!   these are the tables of the same tree with every joint free);
//! - `X_T(i)`: the tree transform, the fixed placement of joint i in body λ(i)
//!   (`Joint::placement`); `X_J(q_i)`: the joint transform, a rotation about (revolute) or a
//!   translation along (prismatic) the joint's z axis by `q_i + offset_i`;
//! - `^iX_λ(i) = X_J X_T`: the motion transform from λ(i)'s coordinates to i's, 6x6; forces go the
//!   other way by its transpose, `^λ(i)X*_i = (^iX_λ(i))^T`;
//! - `S_i`: the joint's motion subspace, a unit twist along or about z (6x1);
//! - `v_i`, `a_i`: spatial velocity and acceleration of body i; `f_i`: the net spatial force on it;
//!   `I_i`: its spatial inertia about its frame's origin; `a_g`: gravity, entering as the base
//!   acceleration `a_0 = -a_g`;
//! - `I^C_i`: the composite inertia of the subtree rooted at i (CRBA);
//! - `c_i = v_i × S_i q̇_i`: the velocity-product acceleration; `I^A_i`, `p^A_i`: the
//!   articulated-body inertia and bias force; `U_i = I^A_i S_i`, `D_i = S_i^T U_i`,
//!   `u_i = τ_i - S_i^T p^A_i` (ABA).
//!
//! Spatial vectors are linear first as everywhere in armlab (`[v; ω]`, `[f; n]`; the book puts the
//! angular part first): `v× = [ω× v×; 0 ω×]`, `v×* = -(v×)^T = [ω× 0; v× ω×]`. The joints are ideal
//! here (no friction or rotor armature) and there are no external forces: compare with
//! [`super::rnea_with`] (`drive = false`), the mass matrix less its armature diagonal, and models
//! with ideal drives for the ABA.

// The loops index by body number as the tables do (`for i = 1 to N_B`), not by iterator.
#![allow(clippy::needless_range_loop)]

use nalgebra::{DMatrix, Matrix4};

use crate::model::{JointType, Model};
use crate::spatial::{skew, Mat3, Mat6, Se3, Vec3, Vec6};

/// `λ(i)`: the parent body of body i, `None` for the base (`Joint::parent`).
pub fn lambda(model: &Model, i: usize) -> Option<usize> {
    model.parent(i)
}

/// `^BX_A` for the pose `(R, p)` of frame B in frame A: `[E  -E r×; 0  E]` with `E = R^T`,
/// `r = p` (Featherstone 2008, eq. 2.24, linear first).
pub fn motion_transform(x: &Se3) -> Mat6 {
    let e: Mat3 = x.r.transpose();
    let mut m = Mat6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&e);
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&(-e * skew(&x.p)));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&e);
    m
}

/// `v×`, the spatial cross product for motions (Featherstone 2008, eq. 2.31, linear first).
pub fn crm(v: &Vec6) -> Mat6 {
    let (lin, ang) = (Vec3::new(v[0], v[1], v[2]), Vec3::new(v[3], v[4], v[5]));
    let mut m = Mat6::zeros();
    m.fixed_view_mut::<3, 3>(0, 0).copy_from(&skew(&ang));
    m.fixed_view_mut::<3, 3>(0, 3).copy_from(&skew(&lin));
    m.fixed_view_mut::<3, 3>(3, 3).copy_from(&skew(&ang));
    m
}

/// `v×* = -(v×)^T`, the spatial cross product for forces (Featherstone 2008, eq. 2.32).
pub fn crf(v: &Vec6) -> Mat6 {
    -crm(v).transpose()
}

/// `X_T(i)`: joint i's placement in its parent, `Joint::placement`.
fn x_t(model: &Model, i: usize) -> Se3 {
    model.joints()[i].placement
}

/// `X_J(q_i)`: the joint's motion by `q_i + offset_i` about or along its z axis, as a pose.
fn x_j(model: &Model, i: usize, q: f64) -> Se3 {
    let j = &model.joints()[i];
    match j.joint_type {
        JointType::Revolute => Se3::rot_z(q + j.offset),
        JointType::Prismatic => Se3::trans(0.0, 0.0, q + j.offset),
    }
}

/// `^iX_λ(i) = X_J X_T` (as motion transforms; the pose of frame i in λ(i) is `X_T · X_J`).
fn x_up(model: &Model, i: usize, q: f64) -> Mat6 {
    motion_transform(&x_t(model, i).mul(&x_j(model, i, q)))
}

/// `S_i`: `[0; z]` for a revolute joint, `[z; 0]` for a prismatic one.
pub fn s(model: &Model, i: usize) -> Vec6 {
    match model.joints()[i].joint_type {
        JointType::Revolute => Vec6::new(0.0, 0.0, 0.0, 0.0, 0.0, 1.0),
        JointType::Prismatic => Vec6::new(0.0, 0.0, 1.0, 0.0, 0.0, 0.0),
    }
}

/// `I_i`: body i's spatial inertia about its joint frame's origin (6x6).
fn inertia(model: &Model, i: usize) -> Mat6 {
    model.body_inertias()[i].to_matrix()
}

/// `-a_g`: gravity as the base's acceleration `[-g; 0]`.
fn a_0(model: &Model) -> Vec6 {
    let g = model.gravity();
    Vec6::new(-g[0], -g[1], -g[2], 0.0, 0.0, 0.0)
}

/// FK: `^0T_i = ^0T_λ(i) X_T(i) X_J(q_i)`, the pose of every joint frame in frame 0 (4x4); `q`
/// holds every joint's value (`N_B` of them).
pub fn forward_kinematics(model: &Model, q: &[f64]) -> Vec<Matrix4<f64>> {
    let mut t: Vec<Matrix4<f64>> = Vec::with_capacity(model.nb());
    for i in 0..model.nb() {
        let t_parent = match lambda(model, i) {
            Some(p) => t[p],
            None => Matrix4::identity(),
        };
        t.push(t_parent * x_t(model, i).to_matrix() * x_j(model, i, q[i]).to_matrix());
    }
    t
}

/// RNEA, Table 5.1: `τ = ID(q, q̇, q̈)` (rigid bodies, ideal joints, no external forces).
pub fn rnea(model: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
    let n = model.nb();
    let (mut x, mut v, mut a, mut f) = (
        vec![Mat6::zeros(); n],
        vec![Vec6::zeros(); n],
        vec![Vec6::zeros(); n],
        vec![Vec6::zeros(); n],
    );
    // v_0 = 0, a_0 = -a_g
    for i in 0..n {
        let s_i = s(model, i);
        x[i] = x_up(model, i, q[i]);
        let (v_l, a_l) = match lambda(model, i) {
            Some(p) => (v[p], a[p]),
            None => (Vec6::zeros(), a_0(model)),
        };
        // v_i = ^iX_λ v_λ + S_i q̇_i;  a_i = ^iX_λ a_λ + S_i q̈_i + v_i × S_i q̇_i
        v[i] = x[i] * v_l + s_i * qd[i];
        a[i] = x[i] * a_l + s_i * qdd[i] + crm(&v[i]) * s_i * qd[i];
        // f_i = I_i a_i + v_i ×* I_i v_i
        let i_i = inertia(model, i);
        f[i] = i_i * a[i] + crf(&v[i]) * i_i * v[i];
    }
    let mut tau = vec![0.0; n];
    for i in (0..n).rev() {
        // τ_i = S_i^T f_i;  f_λ += ^λX*_i f_i
        tau[i] = s(model, i).dot(&f[i]);
        if let Some(p) = lambda(model, i) {
            let f_i = f[i];
            f[p] += x[i].transpose() * f_i;
        }
    }
    tau
}

/// CRBA, Table 6.2: the joint-space inertia `H(q)` (the mass matrix `M`), ideal joints.
pub fn crba(model: &Model, q: &[f64]) -> DMatrix<f64> {
    let n = model.nb();
    let x: Vec<Mat6> = (0..n).map(|i| x_up(model, i, q[i])).collect();
    // I^C_i = I_i
    let mut i_c: Vec<Mat6> = (0..n).map(|i| inertia(model, i)).collect();
    let mut h = DMatrix::zeros(n, n);
    for i in (0..n).rev() {
        // I^C_λ += ^λX*_i I^C_i ^iX_λ
        if let Some(p) = lambda(model, i) {
            let i_c_i = i_c[i];
            i_c[p] += x[i].transpose() * i_c_i * x[i];
        }
        // F = I^C_i S_i;  H_ii = S_i^T F
        let mut f = i_c[i] * s(model, i);
        h[(i, i)] = s(model, i).dot(&f);
        // up the tree: F = ^λX*_j F;  j = λ(j);  H_ij = H_ji = F^T S_j
        let mut j = i;
        while let Some(p) = lambda(model, j) {
            f = x[j].transpose() * f;
            j = p;
            h[(i, j)] = f.dot(&s(model, j));
            h[(j, i)] = h[(i, j)];
        }
    }
    h
}

/// ABA, Table 7.1: `q̈ = FD(q, q̇, τ)` (rigid bodies, ideal joints, no external forces).
pub fn aba(model: &Model, q: &[f64], qd: &[f64], tau: &[f64]) -> Vec<f64> {
    let n = model.nb();
    let x: Vec<Mat6> = (0..n).map(|i| x_up(model, i, q[i])).collect();
    let (mut v, mut c) = (vec![Vec6::zeros(); n], vec![Vec6::zeros(); n]);
    let (mut i_a, mut p_a) = (vec![Mat6::zeros(); n], vec![Vec6::zeros(); n]);
    // pass 1: v_i = ^iX_λ v_λ + S_i q̇_i;  c_i = v_i × S_i q̇_i;  I^A_i = I_i;  p^A_i = v_i ×* I_i v_i
    for i in 0..n {
        let v_l = lambda(model, i).map_or(Vec6::zeros(), |p| v[p]);
        v[i] = x[i] * v_l + s(model, i) * qd[i];
        c[i] = crm(&v[i]) * s(model, i) * qd[i];
        i_a[i] = inertia(model, i);
        p_a[i] = crf(&v[i]) * i_a[i] * v[i];
    }
    // pass 2: U_i = I^A_i S_i;  D_i = S_i^T U_i;  u_i = τ_i - S_i^T p^A_i; hand the rest to λ(i)
    let (mut u_big, mut d, mut u) = (vec![Vec6::zeros(); n], vec![0.0; n], vec![0.0; n]);
    for i in (0..n).rev() {
        u_big[i] = i_a[i] * s(model, i);
        d[i] = s(model, i).dot(&u_big[i]);
        u[i] = tau[i] - s(model, i).dot(&p_a[i]);
        if let Some(p) = lambda(model, i) {
            // I^a = I^A_i - U_i D_i^-1 U_i^T;  p^a = p^A_i + I^a c_i + U_i D_i^-1 u_i
            let ia = i_a[i] - u_big[i] * u_big[i].transpose() / d[i];
            let pa = p_a[i] + ia * c[i] + u_big[i] * (u[i] / d[i]);
            // I^A_λ += ^λX*_i I^a ^iX_λ;  p^A_λ += ^λX*_i p^a
            i_a[p] += x[i].transpose() * ia * x[i];
            p_a[p] += x[i].transpose() * pa;
        }
    }
    // pass 3: a' = ^iX_λ a_λ + c_i;  q̈_i = D_i^-1 (u_i - U_i^T a');  a_i = a' + S_i q̈_i
    let mut a = vec![Vec6::zeros(); n];
    let mut qdd = vec![0.0; n];
    for i in 0..n {
        let a_l = lambda(model, i).map_or(a_0(model), |p| a[p]);
        let a_prime = x[i] * a_l + c[i];
        qdd[i] = (u[i] - u_big[i].dot(&a_prime)) / d[i];
        a[i] = a_prime + s(model, i) * qdd[i];
    }
    qdd
}
