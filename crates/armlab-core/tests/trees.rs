//! Dynamics of kinematic trees and mimic couplings: the tree kernels against Featherstone's tables
//! written literally, identities between the algorithms, the reduced system of mimic joints, the
//! chain path against the tree path, batches, bad input. Random trees (`common::trees`): each joint
//! hangs from the base or any earlier joint (branches at any depth), revolute or prismatic about
//! any axis, random bodies, drives, tool body, gravity and state; mimic trees add couplings (a
//! mimic of a mimic included).
//!
//! Tolerances, relative to the scale of the quantity compared (`scale = 1 + max |entry|`):
//! - 1e-12 for the same recursion in another order or exact identities with O(n) rounding (fast
//!   kernels against the reference, CRBA = RNEA columns, C qd + g = bias, the chain path against
//!   the tree path, the mimic model against G^T of the full tree, T = 1/2 qd' M qd);
//! - 1e-10 times cond(M) for results through a solve (ABA inverting RNEA, ABA = CRBA route);
//! - 1e-9 for derivatives by 6th-order central differences at h = 1e-3 (`Mdot - 2C` skew along qd,
//!   `dV/dq = g`; `dE/dt = qd . (tau - tau_f)` along the flow with h = 1e-3 / sqrt(1 + max |qdd|),
//!   plus the rounding floor 4e-15 |E| / h of evaluating E): truncation ~h^6, rounding ~1e-13;
//! - exact (bit for bit) for batches against single calls and for sparsity (zeros off the supports).

use armlab_core::batch;
use armlab_core::dynamics::{self as dyn_, reference};
use armlab_core::kinematics::{self as kin, JacobianFrame};
use armlab_core::{Data, Error, Model};
use proptest::prelude::*;

mod common;
use common::calls::*;
use common::numeric::{
    axpy, condition, congruence, derivative, dot, mat_vec, matrix, max_diff, scale,
};
use common::trees::{sample_tree, tree_strategy, tree_strategy_in, Build, Tree};

const IDEAL: Build = Build {
    mimic: false,
    drives: false,
};
const DRIVEN: Build = Build {
    mimic: false,
    drives: true,
};
const MIMIC: Build = Build {
    mimic: true,
    drives: true,
};

/// The model of `t` with mimic couplings or without (drives on), and its state cut to its `n`.
fn pick(t: &Tree, mimic: bool) -> (Model, Vec<f64>, Vec<f64>, Vec<f64>) {
    let model = t.model(if mimic { MIMIC } else { DRIVEN });
    let (q, qd, x) = state(t, &model);
    (model, q, qd, x)
}

// ------------------------------------------------------------------------------------------------
// the fast tree kernels against the book's tables (armlab_core::dynamics::reference)

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// FK, RNEA, CRBA and ABA of random trees agree with Featherstone's tables written literally
    /// (Tables 5.1, 6.2, 7.1 with λ(i)). The reference has ideal joints: the RNEA is compared
    /// without the drives, the mass matrix less its armature diagonal, the ABA on the same tree
    /// with ideal drives. 1e-12 for FK, RNEA and CRBA; for the ABA 1e-12 on the residual
    /// `RNEA_ref(q, qd, qdd) - tau` and 1e-10 cond(M) on `qdd`.
    #[test]
    fn tree_kernels_match_the_reference(t in tree_strategy()) {
        let model = t.model(DRIVEN);
        let nb = model.nb();
        let mut data = Data::new(&model);
        kin::forward(&model, &mut data, &t.q).unwrap();
        for (tf, tr) in data.joint_frames.iter().zip(reference::forward_kinematics(&model, &t.q)) {
            let d = (tf.to_matrix() - tr).abs().max();
            prop_assert!(d <= 1e-12 * (1.0 + tr.abs().max()), "FK differs by {d}");
        }
        let tau_ref = reference::rnea(&model, &t.q, &t.qd, &t.x);
        let tau = rigid_rnea(&model, &t.q, &t.qd, &t.x);
        prop_assert!(max_diff(&tau, &tau_ref) <= 1e-12 * scale(&tau_ref), "RNEA {tau:?} vs {tau_ref:?}");
        let m_ref = reference::crba(&model, &t.q);
        let mut m = mass(&model, &t.q);
        for (i, a) in model.armatures().iter().enumerate() {
            m[i * nb + i] -= a;
        }
        prop_assert!(max_diff(&m, m_ref.transpose().as_slice()) <= 1e-12 * scale(m_ref.as_slice()), "CRBA {m:?} vs {m_ref}");
        let ideal = t.model(IDEAL);
        let qdd = aba(&ideal, &t.q, &t.qd, &t.x, None);
        let qdd_ref = reference::aba(&ideal, &t.q, &t.qd, &t.x);
        let kappa = condition(&m, nb).max(1.0);
        prop_assert!(max_diff(&qdd, &qdd_ref) <= 1e-10 * kappa * scale(&qdd_ref), "ABA {qdd:?} vs {qdd_ref:?}");
        let residual: Vec<f64> = reference::rnea(&ideal, &t.q, &t.qd, &qdd).iter().zip(&t.x).map(|(a, b)| a - b).collect();
        prop_assert!(residual.iter().all(|r| r.abs() <= 1e-12 * scale(&t.x) * scale(&qdd)), "ABA residual {residual:?}");
    }
}

// ------------------------------------------------------------------------------------------------
// identities on random trees and random mimic trees, drives on

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// `M e_k = RNEA(q, 0, e_k) - RNEA(q, 0, 0)` (armature included: on the diagonal, or
    /// `G^T diag(armature) G` with mimic joints); M is symmetric (exactly), positive definite
    /// and, without mimic joints, exactly zero for two joints on different branches.
    #[test]
    fn crba_equals_rnea_columns(t in tree_strategy(), mimic in any::<bool>()) {
        let (model, q, _, _) = pick(&t, mimic);
        let n = model.n();
        let m = mass(&model, &q);
        let zero = vec![0.0; n];
        let g = rnea(&model, &q, &zero, &zero, None);
        for k in 0..n {
            let col: Vec<f64> = rnea(&model, &q, &zero, &unit(n, k), None).iter().zip(&g).map(|(a, b)| a - b).collect();
            let mk: Vec<f64> = (0..n).map(|i| m[i * n + k]).collect();
            prop_assert!(max_diff(&col, &mk) < 1e-12 * scale(&m), "column {k}: {col:?} vs {mk:?}");
        }
        for i in 0..n {
            for j in 0..n {
                prop_assert_eq!(m[i * n + j], m[j * n + i]);
                if !mimic && !supports(&model, i, j) && !supports(&model, j, i) {
                    prop_assert_eq!(m[i * n + j], 0.0, "M[{},{}] couples two branches", i, j);
                }
            }
        }
        prop_assert!(matrix(&m, n).cholesky().is_some(), "M is not positive definite");
    }

    /// `ABA(q, qd, RNEA(q, qd, qdd, f), f) = qdd` without and with the tool wrench, and the ABA
    /// equals the CRBA route `M^-1 (tau - b)` (1e-10 cond(M)).
    #[test]
    fn aba_inverts_rnea(t in tree_strategy(), mimic in any::<bool>()) {
        let (model, q, qd, qdd) = pick(&t, mimic);
        let kappa = condition(&mass(&model, &q), model.n()).max(1.0);
        for f in [None, Some(&t.wrench[..])] {
            let tau = rnea(&model, &q, &qd, &qdd, f);
            let back = aba(&model, &q, &qd, &tau, f);
            let tol = 1e-10 * kappa * scale(&qdd);
            prop_assert!(max_diff(&back, &qdd) < tol, "{} >= {tol}", max_diff(&back, &qdd));
            prop_assert!(max_diff(&fd_crba(&model, &q, &qd, &tau, f), &back) < tol);
        }
    }

    /// `g = RNEA(q, 0, 0)`, `C qd + g = bias = RNEA(q, qd, 0)` without friction.
    #[test]
    fn bias_is_coriolis_plus_gravity(t in tree_strategy(), mimic in any::<bool>()) {
        let (model, q, qd, _) = pick(&t, mimic);
        let zero = vec![0.0; model.n()];
        let g = gravity(&model, &q);
        let g0 = rigid_rnea(&model, &q, &zero, &zero);
        prop_assert!(max_diff(&g, &g0) < 1e-12 * scale(&g0));
        let b = bias(&model, &q, &qd);
        let b0 = rigid_rnea(&model, &q, &qd, &zero);
        prop_assert!(max_diff(&b, &b0) < 1e-12 * scale(&b0));
        let cm = coriolis(&model, &q, &qd);
        let cqd = axpy(&mat_vec(&cm, &qd), 1.0, &g);
        prop_assert!(max_diff(&cqd, &b0) < 1e-12 * scale(&b0).max(scale(&cm) * scale(&qd)));
    }

    /// `Mdot - 2C` is skew-symmetric and `C + C^T = Mdot` (Mdot by central differences along qd),
    /// and C is Christoffel-consistent: `C(q, x) y = C(q, y) x`.
    #[test]
    fn mdot_minus_2c_is_skew(t in tree_strategy(), mimic in any::<bool>()) {
        let (model, q, qd, x) = pick(&t, mimic);
        let n = model.n();
        let cm = coriolis(&model, &q, &qd);
        let mdot = derivative(1e-3, |s| mass(&model, &axpy(&q, s, &qd)));
        let tol = 1e-9 * scale(&mdot).max(scale(&cm));
        for i in 0..n {
            for k in 0..n {
                let s = (mdot[i * n + k] - 2.0 * cm[i * n + k]) + (mdot[k * n + i] - 2.0 * cm[k * n + i]);
                prop_assert!(s.abs() < tol, "(Mdot - 2C) + (.)^T [{i},{k}] = {s}");
                let sym = cm[i * n + k] + cm[k * n + i] - mdot[i * n + k];
                prop_assert!(sym.abs() < tol, "C + C^T - Mdot [{i},{k}] = {sym}");
            }
        }
        let cx = coriolis(&model, &q, &x);
        let (a, b) = (mat_vec(&cm, &x), mat_vec(&cx, &qd));
        prop_assert!(max_diff(&a, &b) < 1e-12 * scale(&a).max(scale(&cm)).max(scale(&cx)) * scale(&x) * scale(&qd));
    }

    /// `T = 1/2 qd' M qd` (1e-12) and `g = dV/dq` (1e-9).
    #[test]
    fn energies(t in tree_strategy(), mimic in any::<bool>()) {
        let (model, q, qd, _) = pick(&t, mimic);
        let n = model.n();
        let kin_e = kinetic(&model, &q, &qd);
        let want = 0.5 * dot(&qd, &mat_vec(&mass(&model, &q), &qd));
        prop_assert!((kin_e - want).abs() < 1e-12 * (1.0 + want.abs()), "T {kin_e} vs {want}");
        let g = gravity(&model, &q);
        for i in 0..n {
            let dv = derivative(1e-3, |s| vec![potential(&model, &axpy(&q, s, &unit(n, i)))]);
            prop_assert!((dv[0] - g[i]).abs() < 1e-9 * scale(&g), "dV/dq{i} {} vs g {}", dv[0], g[i]);
        }
    }

    /// Along the flow of the forward dynamics with constant torques, `dE/dt = qd . (tau - tau_f)`
    /// (E with the rotors' energy; `tau_f` the reduced friction `RNEA(q, qd, 0) - bias`).
    #[test]
    fn energy_balance(t in tree_strategy(), mimic in any::<bool>()) {
        let (model, q, qd, tau) = pick(&t, mimic);
        let zero = vec![0.0; model.n()];
        let qdd = aba(&model, &q, &qd, &tau, None);
        let friction = axpy(&rnea(&model, &q, &qd, &zero, None), -1.0, &bias(&model, &q, &qd));
        let h = 1e-3 / scale(&qdd).sqrt();
        let de = derivative(h, |s| vec![energy(&model, &axpy(&q, s, &qd), &axpy(&qd, s, &qdd))])[0];
        let power = dot(&qd, &axpy(&tau, -1.0, &friction));
        let s = 1.0 + power.abs() + qd.iter().zip(&qdd).map(|(a, b)| (a * b).abs()).sum::<f64>();
        let floor = 4e-15 * energy(&model, &q, &qd).abs() / h;
        prop_assert!((de - power).abs() < 1e-9 * s + floor, "dE/dt {de} vs qd.(tau - f) {power}");
    }

    /// The tool wrench acts on the tool's body (any body) as `-J^T f`, `J` the base Jacobian of
    /// the tool point (`J_full G` with mimic joints).
    #[test]
    fn tool_wrench_is_minus_jacobian_transpose(t in tree_strategy(), mimic in any::<bool>()) {
        let (model, q, qd, qdd) = pick(&t, mimic);
        let n = model.n();
        let with = rnea(&model, &q, &qd, &qdd, Some(&t.wrench));
        let without = rnea(&model, &q, &qd, &qdd, None);
        let mut d = Data::new(&model);
        kin::forward(&model, &mut d, &q).unwrap();
        let mut j = vec![0.0; 6 * n];
        kin::frame_jacobian_into(&model, &d, model.tool_frame(), JacobianFrame::Base, &mut j);
        for i in 0..n {
            let jtf: f64 = (0..6).map(|k| j[k * n + i] * t.wrench[k]).sum();
            let tol = 1e-12 * scale(&with).max(scale(&without)) * 20.0;
            prop_assert!((with[i] - (without[i] - jtf)).abs() < tol, "joint {i}");
        }
    }

    /// `M^-1 M = I` (1e-10 cond(M)).
    #[test]
    fn inverse_mass_matrix_inverts(t in tree_strategy(), mimic in any::<bool>()) {
        let (model, q, _, _) = pick(&t, mimic);
        let n = model.n();
        let m = mass(&model, &q);
        let p = matrix(&minv(&model, &q), n) * matrix(&m, n);
        let tol = 1e-10 * condition(&m, n).max(1.0);
        prop_assert!((p - nalgebra::DMatrix::identity(n, n)).abs().max() < tol);
    }
}

// ------------------------------------------------------------------------------------------------
// mimic joints: the reduced system of the full tree

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// A mimic model is the same tree without the couplings (every joint free, the same drives)
    /// seen through `q_full = G q + b`: `tau = G^T tau_full(G q + b, G qd, G qdd)` with the drives
    /// and without and with the tool wrench; `g`, bias, `M = G^T M_full G`, `C = G^T C_full G`
    /// likewise; the energies are the full tree's at the full state (1e-12).
    #[test]
    fn mimic_is_the_reduced_full_tree(t in tree_strategy_in(2..10, false)) {
        let (red, full) = (t.model(MIMIC), t.model(DRIVEN));
        let (q, qd, qdd) = state(&t, &red);
        let (n, nb) = (red.n(), red.nb());
        let (mut qf, mut qdf, mut qddf) = (vec![0.0; nb], vec![0.0; nb], vec![0.0; nb]);
        red.expand(&q, &mut qf, true);
        red.expand(&qd, &mut qdf, false);
        red.expand(&qdd, &mut qddf, false);
        let reduce = |x: Vec<f64>| {
            let mut o = vec![0.0; n];
            red.reduce(&x, &mut o);
            o
        };
        let close = |a: &[f64], b: &[f64]| max_diff(a, b) <= 1e-12 * scale(a).max(scale(b));
        for f in [None, Some(&t.wrench[..])] {
            prop_assert!(close(&rnea(&red, &q, &qd, &qdd, f), &reduce(rnea(&full, &qf, &qdf, &qddf, f))));
        }
        prop_assert!(close(&gravity(&red, &q), &reduce(gravity(&full, &qf))));
        prop_assert!(close(&bias(&red, &q, &qd), &reduce(bias(&full, &qf, &qdf))));
        prop_assert!(close(&mass(&red, &q), &congruence(&red, &mass(&full, &qf))));
        prop_assert!(close(&coriolis(&red, &q, &qd), &congruence(&red, &coriolis(&full, &qf, &qdf))));
        let (t1, t2) = (kinetic(&red, &q, &qd), kinetic(&full, &qf, &qdf));
        prop_assert!((t1 - t2).abs() <= 1e-12 * (1.0 + t2.abs()));
        let (v1, v2) = (potential(&red, &q), potential(&full, &qf));
        prop_assert!((v1 - v2).abs() <= 1e-12 * (1.0 + v2.abs()));
    }
}

// ------------------------------------------------------------------------------------------------
// the chain path against the tree path

proptest! {
    #![proptest_config(ProptestConfig::with_cases(128))]

    /// A chain whose tool sits on an inner body takes the tree path (`is_chain()` is false); without
    /// a tool wrench it is the same mechanism as the chain with its tool on the last body, which
    /// takes the chain kernels: RNEA (drives on), g, bias, M, C, ABA, the CRBA route, M^-1 and the
    /// energies agree (1e-12; through a solve 1e-10 cond(M)).
    #[test]
    fn chains_on_the_tree_path_equal_the_chain_path(t in tree_strategy_in(2..9, true)) {
        let nb = t.joints.len();
        let chain = t.model_with_tool(DRIVEN, nb - 1);
        let tree = t.model_with_tool(DRIVEN, t.tool_joint.min(nb - 2));
        prop_assert!(chain.is_chain() && !tree.is_chain());
        let (q, qd, x) = (&t.q, &t.qd, &t.x);
        let close = |a: &[f64], b: &[f64]| max_diff(a, b) <= 1e-12 * scale(a).max(scale(b));
        prop_assert!(close(&rnea(&tree, q, qd, x, None), &rnea(&chain, q, qd, x, None)));
        prop_assert!(close(&gravity(&tree, q), &gravity(&chain, q)));
        prop_assert!(close(&bias(&tree, q, qd), &bias(&chain, q, qd)));
        let m = mass(&chain, q);
        prop_assert!(close(&mass(&tree, q), &m));
        prop_assert!(close(&coriolis(&tree, q, qd), &coriolis(&chain, q, qd)));
        let kappa = condition(&m, nb).max(1.0);
        let qdd = aba(&chain, q, qd, x, None);
        let tol = 1e-10 * kappa * scale(&qdd);
        prop_assert!(max_diff(&aba(&tree, q, qd, x, None), &qdd) <= tol);
        prop_assert!(max_diff(&fd_crba(&tree, q, qd, x, None), &qdd) <= tol);
        prop_assert!(max_diff(&minv(&tree, q), &minv(&chain, q)) <= 1e-10 * kappa * scale(&minv(&chain, q)));
        let (e1, e2) = (energy(&tree, q, qd), energy(&chain, q, qd));
        prop_assert!((e1 - e2).abs() <= 1e-12 * (1.0 + e2.abs()));
    }

    /// Two chains hanging from the base decouple: the tree of both has the block-diagonal mass
    /// matrix of the two chains (the blocks within 1e-12, the coupling blocks exactly zero), and its
    /// RNEA, C and ABA are the two chains' side by side.
    #[test]
    fn branches_from_the_base_are_separate_chains(
        a in tree_strategy_in(1..5, true),
        b in tree_strategy_in(1..5, true),
    ) {
        let (na, nb) = (a.joints.len(), b.joints.len());
        let b = Tree { gravity: a.gravity, ..b };
        let mut joined = a.clone();
        for j in &b.joints {
            let mut j = j.clone();
            j.parent = j.parent.map(|p| p + na);
            joined.joints.push(j);
        }
        joined.tool_joint = na - 1;
        let cat = |x: &[f64], y: &[f64]| [&x[..na], &y[..nb]].concat();
        let (q, qd, x) = (cat(&a.q, &b.q), cat(&a.qd, &b.qd), cat(&a.x, &b.x));
        let (ma, mb, mt) = (a.model_with_tool(DRIVEN, na - 1), b.model_with_tool(DRIVEN, nb - 1), joined.model(DRIVEN));
        let close = |u: &[f64], v: &[f64]| max_diff(u, v) <= 1e-12 * scale(u).max(scale(v));
        prop_assert!(close(&rnea(&mt, &q, &qd, &x, None), &cat(&rnea(&ma, &a.q, &a.qd, &a.x, None), &rnea(&mb, &b.q, &b.qd, &b.x, None))));
        let (m, m_a, m_b) = (mass(&mt, &q), mass(&ma, &a.q), mass(&mb, &b.q));
        let (c, c_a, c_b) = (coriolis(&mt, &q, &qd), coriolis(&ma, &a.q, &a.qd), coriolis(&mb, &b.q, &b.qd));
        let n = na + nb;
        for i in 0..n {
            for k in 0..n {
                let (want_m, want_c) = match (i < na, k < na) {
                    (true, true) => (m_a[i * na + k], c_a[i * na + k]),
                    (false, false) => (m_b[(i - na) * nb + k - na], c_b[(i - na) * nb + k - na]),
                    _ => (0.0, 0.0),
                };
                prop_assert!((m[i * n + k] - want_m).abs() <= 1e-12 * scale(&m));
                prop_assert!((c[i * n + k] - want_c).abs() <= 1e-12 * scale(&c));
                if (i < na) != (k < na) {
                    prop_assert_eq!(m[i * n + k], 0.0);
                    prop_assert_eq!(c[i * n + k], 0.0);
                }
            }
        }
        let qdd = aba(&mt, &q, &qd, &x, None);
        let want = cat(&aba(&ma, &a.q, &a.qd, &a.x, None), &aba(&mb, &b.q, &b.qd, &b.x, None));
        prop_assert!(max_diff(&qdd, &want) <= 1e-10 * condition(&m, n).max(1.0) * scale(&want));
    }
}

// ------------------------------------------------------------------------------------------------
// batches, the random trees themselves, bad input

/// Every batch entry point on `spread.len()` states around `(q, qd, x)` equals the one-state
/// calls bit for bit: RNEA with and without drives, with one wrench and one a row, g, bias, M,
/// M^-1, C, ABA (a wrench a row), the energies.
fn check_batches(m: &Model, t: &Tree, spread: &[f64]) -> Result<(), TestCaseError> {
    let (q, qd, x) = state(t, m);
    let (n, rows) = (m.n(), spread.len());
    let shift = |v: &[f64], k: usize, s: f64| -> Vec<f64> {
        v.iter()
            .enumerate()
            .map(|(i, a)| a + s * (1.0 + (i + k) as f64).sin())
            .collect()
    };
    let (mut qs, mut qds, mut xs, mut ws) = (vec![], vec![], vec![], vec![]);
    for (k, s) in spread.iter().enumerate() {
        qs.extend(shift(&q, k, *s));
        qds.extend(shift(&qd, k, 0.5 * s));
        xs.extend(shift(&x, k, 2.0 * s));
        ws.extend(shift(&t.wrench, k, *s));
    }
    let v = |w: usize| vec![0.0; rows * w];
    let (mut tau, mut rigid, mut one_w, mut row_w) = (v(n), v(n), v(n), v(n));
    let (mut g, mut b, mut qdd, mut kin_e, mut pot_e) = (v(n), v(n), v(n), v(1), v(1));
    let (mut mm, mut mi, mut cm) = (v(n * n), v(n * n), v(n * n));
    batch::rnea_batch(m, &qs, &qds, &xs, None, &mut tau).unwrap();
    batch::rnea_batch_with(m, &qs, &qds, &xs, None, &mut rigid, false).unwrap();
    batch::rnea_batch(m, &qs, &qds, &xs, Some(&t.wrench), &mut one_w).unwrap();
    batch::rnea_batch(m, &qs, &qds, &xs, Some(&ws), &mut row_w).unwrap();
    batch::gravity_batch(m, &qs, &mut g).unwrap();
    batch::bias_batch(m, &qs, &qds, &mut b).unwrap();
    batch::mass_matrix_batch(m, &qs, &mut mm).unwrap();
    batch::inverse_mass_matrix_batch(m, &qs, &mut mi).unwrap();
    batch::coriolis_batch(m, &qs, &qds, &mut cm).unwrap();
    batch::aba_batch(m, &qs, &qds, &xs, Some(&ws), &mut qdd).unwrap();
    batch::kinetic_energy_batch(m, &qs, &qds, &mut kin_e).unwrap();
    batch::potential_energy_batch(m, &qs, &mut pot_e).unwrap();
    let mut d = Data::new(m);
    let (mut o, mut om) = (vec![0.0; n], vec![0.0; n * n]);
    for k in 0..rows {
        let (r, rm) = (k * n..(k + 1) * n, k * n * n..(k + 1) * n * n);
        let (q, qd, x, w) = (
            &qs[r.clone()],
            &qds[r.clone()],
            &xs[r.clone()],
            &ws[6 * k..6 * k + 6],
        );
        dyn_::rnea(m, &mut d, q, qd, x, None, &mut o).unwrap();
        prop_assert_eq!(&tau[r.clone()], &o[..]);
        dyn_::rnea_with(m, &mut d, q, qd, x, None, &mut o, false).unwrap();
        prop_assert_eq!(&rigid[r.clone()], &o[..]);
        dyn_::rnea(m, &mut d, q, qd, x, Some(&t.wrench), &mut o).unwrap();
        prop_assert_eq!(&one_w[r.clone()], &o[..]);
        dyn_::rnea(m, &mut d, q, qd, x, Some(w), &mut o).unwrap();
        prop_assert_eq!(&row_w[r.clone()], &o[..]);
        dyn_::gravity(m, &mut d, q, &mut o).unwrap();
        prop_assert_eq!(&g[r.clone()], &o[..]);
        dyn_::bias(m, &mut d, q, qd, &mut o).unwrap();
        prop_assert_eq!(&b[r.clone()], &o[..]);
        dyn_::aba(m, &mut d, q, qd, x, Some(w), &mut o).unwrap();
        prop_assert_eq!(&qdd[r.clone()], &o[..]);
        dyn_::mass_matrix(m, &mut d, q, &mut om).unwrap();
        prop_assert_eq!(&mm[rm.clone()], &om[..]);
        dyn_::inverse_mass_matrix(m, &mut d, q, &mut om).unwrap();
        prop_assert_eq!(&mi[rm.clone()], &om[..]);
        dyn_::coriolis_matrix(m, &mut d, q, qd, &mut om).unwrap();
        prop_assert_eq!(&cm[rm], &om[..]);
        prop_assert_eq!(kin_e[k], dyn_::kinetic_energy(m, &mut d, q, qd).unwrap());
        prop_assert_eq!(pot_e[k], dyn_::potential_energy(m, &mut d, q).unwrap());
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    /// Batches of 9 states (two groups of four and one left over, the chain's lane grouping) on
    /// trees and mimic trees equal single calls bit for bit.
    #[test]
    fn batches_equal_single_calls_exactly(
        t in tree_strategy(),
        mimic in any::<bool>(),
        spread in prop::collection::vec(-4.0f64..4.0, 9),
    ) {
        check_batches(&t.model(if mimic { MIMIC } else { DRIVEN }), &t, &spread)?;
    }
}

/// 600 states run on the parallel path (several workers, each its own workspace) and still equal
/// single calls bit for bit, on a tree and on a mimic tree.
#[test]
fn parallel_batches_equal_single_calls() {
    let spread: Vec<f64> = (0..600).map(|k| (k as f64 * 0.37).sin() * 3.0).collect();
    for mimic in [false, true] {
        let t = sample_tree(6..9, mimic);
        let model = t.model(if mimic { MIMIC } else { DRIVEN });
        assert!(!model.is_chain() && model.has_mimic() == mimic);
        check_batches(&model, &t, &spread).unwrap();
    }
}

/// The four-state tree kernel (`batch::tree`): `rows` states around the tree's state by RNEA (with
/// and without the drives), g and bias in one batch each, and the same states by single calls, as
/// bits (so signed zeros count too).
fn lane_kernel_bits(m: &Model, t: &Tree, rows: usize) -> (Vec<u64>, Vec<u64>) {
    let (q, qd, x) = state(t, m);
    let n = m.n();
    let rowwise = |v: &[f64], s: f64| -> Vec<f64> {
        (0..rows)
            .flat_map(|k| {
                v.iter()
                    .enumerate()
                    .map(move |(i, a)| a + s * ((k * n + i) as f64 * 0.61).sin())
            })
            .collect()
    };
    let (qs, qds, xs) = (rowwise(&q, 1.5), rowwise(&qd, 0.8), rowwise(&x, 3.0));
    let mut batched = vec![0.0; 4 * rows * n];
    let (tau, rest) = batched.split_at_mut(rows * n);
    let (rigid, rest) = rest.split_at_mut(rows * n);
    let (g, b) = rest.split_at_mut(rows * n);
    batch::rnea_batch(m, &qs, &qds, &xs, None, tau).unwrap();
    batch::rnea_batch_with(m, &qs, &qds, &xs, None, rigid, false).unwrap();
    batch::gravity_batch(m, &qs, g).unwrap();
    batch::bias_batch(m, &qs, &qds, b).unwrap();
    let mut single = vec![0.0; 4 * rows * n];
    let mut d = Data::new(m);
    for k in 0..rows {
        let r = k * n..(k + 1) * n;
        let (q, qd, x) = (&qs[r.clone()], &qds[r.clone()], &xs[r.clone()]);
        let o = |part: usize| (part * rows + k) * n..(part * rows + k + 1) * n;
        dyn_::rnea(m, &mut d, q, qd, x, None, &mut single[o(0)]).unwrap();
        dyn_::rnea_with(m, &mut d, q, qd, x, None, &mut single[o(1)], false).unwrap();
        dyn_::gravity(m, &mut d, q, &mut single[o(2)]).unwrap();
        dyn_::bias(m, &mut d, q, qd, &mut single[o(3)]).unwrap();
    }
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
    (bits(&batched), bits(&single))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(96))]

    /// The four-state tree kernel equals single calls bit for bit on random trees and random
    /// mimic trees (mimics of mimics, several joints on one coordinate), for batches of `4k + r`
    /// rows (every remainder, so the one-state tail runs too) on the serial path.
    #[test]
    fn tree_lane_kernel_equals_single_calls(
        t in tree_strategy(),
        mimic in any::<bool>(),
        groups in 1usize..4,
        rest in 0usize..4,
    ) {
        let m = t.model(if mimic { MIMIC } else { DRIVEN });
        let (batched, single) = lane_kernel_bits(&m, &t, 4 * groups + rest);
        prop_assert_eq!(batched, single);
    }
}

/// The four-state tree kernel on the parallel path (several workers, chunks of four-state groups
/// and a tail of 1 to 3 rows), on trees and mimic trees with and without drives, equals single
/// calls bit for bit; and its AVX2 copy gives the baseline copy's bits.
#[test]
fn parallel_tree_lane_kernel_equals_single_calls() {
    for (joints, mimic) in [(3..6, false), (6..10, false), (4..10, true), (6..10, true)] {
        let t = sample_tree(joints, mimic);
        let ideal = Build {
            mimic,
            drives: false,
        };
        for how in [if mimic { MIMIC } else { DRIVEN }, ideal] {
            let m = t.model(how);
            assert!(!m.is_chain() && m.has_mimic() == mimic);
            for rows in [1029, 1030, 1031, 1032] {
                let (batched, single) = lane_kernel_bits(&m, &t, rows);
                assert_eq!(batched, single, "{rows} rows");
            }
            armlab_core::cpu::set_baseline_only(true);
            let (baseline, _) = lane_kernel_bits(&m, &t, 517);
            armlab_core::cpu::set_baseline_only(false);
            assert_eq!(baseline, lane_kernel_bits(&m, &t, 517).0);
        }
    }
}

/// The generator makes what the properties need, in a fair share of its trees: branch points
/// (below the first joint too), prismatic joints, mimic joints and mimics of mimics.
#[test]
fn random_trees_branch_and_couple() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut deep_branch, mut prismatic, mut mimic, mut mimic_of_mimic) = (0, 0, 0, 0);
    for _ in 0..300 {
        let t = tree_strategy().new_tree(&mut runner).unwrap().current();
        let m = t.model(MIMIC);
        let children = |p: Option<usize>| t.joints.iter().filter(|j| j.parent == p).count();
        deep_branch +=
            (0..t.joints.len()).any(|i| m.support(i).len() >= 2 && children(Some(i)) >= 2) as usize;
        prismatic += t
            .joints
            .iter()
            .any(|j| j.spec.joint_type == armlab_core::JointType::Prismatic)
            as usize;
        mimic += m.has_mimic() as usize;
        mimic_of_mimic += t
            .joints
            .iter()
            .any(|j| j.mimic.is_some_and(|(s, _, _)| t.joints[s].mimic.is_some()))
            as usize;
    }
    let counts = (deep_branch, prismatic, mimic, mimic_of_mimic);
    assert!(
        deep_branch > 30 && prismatic > 100 && mimic > 100 && mimic_of_mimic > 20,
        "{counts:?}"
    );
}

/// Wrong sizes, a workspace of another model, the full joint count where the coordinates are
/// expected, non-finite and overflowing inputs: errors, never panics.
#[test]
fn bad_input_is_an_error_not_a_panic() {
    let t = sample_tree(5..9, true);
    let model = t.model(MIMIC);
    let (n, nb) = (model.n(), model.nb());
    assert!(n < nb);
    let dim = |e: armlab_core::Result<()>| matches!(e, Err(Error::DimensionMismatch { .. }));
    let (ok, full) = (vec![0.1; n], vec![0.1; nb]);
    let (mut out, mut outm, mut out_full) = (vec![0.0; n], vec![0.0; n * n], vec![0.0; nb]);
    // A workspace sized for n moving joints (another model) is refused by every entry point.
    let other = sample_tree(n..n + 1, false).model(DRIVEN);
    let mut wrong = Data::new(&other);
    let w = &mut wrong;
    assert!(dim(dyn_::rnea(&model, w, &ok, &ok, &ok, None, &mut out)));
    assert!(dim(dyn_::gravity(&model, w, &ok, &mut out)));
    assert!(dim(dyn_::bias(&model, w, &ok, &ok, &mut out)));
    assert!(dim(dyn_::mass_matrix(&model, w, &ok, &mut outm)));
    assert!(dim(dyn_::coriolis_matrix(&model, w, &ok, &ok, &mut outm)));
    assert!(dim(dyn_::aba(&model, w, &ok, &ok, &ok, None, &mut out)));
    assert!(dim(dyn_::forward_dynamics_crba(
        &model, w, &ok, &ok, &ok, None, &mut out
    )));
    assert!(dim(dyn_::inverse_mass_matrix(&model, w, &ok, &mut outm)));
    assert!(dyn_::kinetic_energy(&model, w, &ok, &ok).is_err());
    assert!(dyn_::potential_energy(&model, w, &ok).is_err());
    // nb values (every joint) where the n coordinates are expected; outputs of the wrong size.
    let mut d = Data::new(&model);
    assert!(dim(dyn_::rnea(
        &model, &mut d, &full, &ok, &ok, None, &mut out
    )));
    assert!(dim(dyn_::rnea(
        &model,
        &mut d,
        &ok,
        &ok,
        &ok,
        None,
        &mut out_full
    )));
    assert!(dim(dyn_::aba(
        &model, &mut d, &ok, &full, &ok, None, &mut out
    )));
    assert!(dim(dyn_::mass_matrix(&model, &mut d, &ok, &mut out)));
    assert!(dim(dyn_::rnea(
        &model,
        &mut d,
        &ok,
        &ok,
        &ok,
        Some(&[1.0; 5]),
        &mut out
    )));
    assert!(dyn_::kinetic_energy(&model, &mut d, &full, &full).is_err());
    // Non-finite and overflowing inputs.
    let mut nan = ok.clone();
    nan[n - 1] = f64::NAN;
    let e = dyn_::coriolis_matrix(&model, &mut d, &ok, &nan, &mut outm);
    assert!(matches!(e, Err(Error::NonFinite { .. })), "{e:?}");
    let huge = vec![1e200; n];
    let e = dyn_::rnea(&model, &mut d, &ok, &huge, &ok, None, &mut out);
    assert!(matches!(e, Err(Error::Numerical { .. })), "{e:?}");
    // Batches: rows of nb values, a short output, a wrench of the wrong length.
    let qs = vec![0.1; 3 * nb];
    let mut ob = vec![0.0; 3 * nb];
    if (3 * nb) % n != 0 {
        assert!(batch::rnea_batch(&model, &qs, &qs, &qs, None, &mut ob).is_err());
    }
    let qs = vec![0.1; 3 * n];
    assert!(batch::aba_batch(&model, &qs, &qs, &qs, None, &mut ob[..3 * n - 1]).is_err());
    assert!(batch::rnea_batch(&model, &qs, &qs, &qs, Some(&[0.0; 7]), &mut ob[..3 * n]).is_err());
    // The workspace still works after all that.
    dyn_::rnea(&model, &mut d, &ok, &ok, &ok, None, &mut out).unwrap();
}

/// The AVX2 copies of the tree kernels give the baseline copies' results bit for bit (RNEA with
/// the tool wrench, M, C, ABA, on trees and mimic trees; on a CPU without AVX2 both runs use the
/// baseline). The switch is global, but the two copies agree by design, so the other tests of this
/// binary running meanwhile see the same numbers.
#[test]
fn avx2_and_baseline_agree_on_trees() {
    let results = |m: &Model, t: &Tree| -> Vec<u64> {
        let (q, qd, x) = state(t, m);
        let mut all = rnea(m, &q, &qd, &x, Some(&t.wrench));
        all.extend(mass(m, &q));
        all.extend(coriolis(m, &q, &qd));
        all.extend(aba(m, &q, &qd, &x, Some(&t.wrench)));
        all.iter().map(|v| v.to_bits()).collect()
    };
    for (joints, mimic) in [(3..6, false), (6..10, false), (4..10, true)] {
        let t = sample_tree(joints, mimic);
        let m = t.model(if mimic { MIMIC } else { DRIVEN });
        armlab_core::cpu::set_baseline_only(true);
        let baseline = results(&m, &t);
        armlab_core::cpu::set_baseline_only(false);
        assert_eq!(baseline, results(&m, &t));
    }
}
