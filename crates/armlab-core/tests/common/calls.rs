//! One call of each dynamics entry point with a fresh workspace, unwrapped: the property tests'
//! shorthand.

use armlab_core::dynamics as dyn_;
use armlab_core::{Data, Model};

use super::trees::Tree;

pub fn rnea(m: &Model, q: &[f64], qd: &[f64], qdd: &[f64], f: Option<&[f64]>) -> Vec<f64> {
    let mut tau = vec![0.0; m.n()];
    dyn_::rnea(m, &mut Data::new(m), q, qd, qdd, f, &mut tau).unwrap();
    tau
}

pub fn rigid_rnea(m: &Model, q: &[f64], qd: &[f64], qdd: &[f64]) -> Vec<f64> {
    let mut tau = vec![0.0; m.n()];
    dyn_::rnea_with(m, &mut Data::new(m), q, qd, qdd, None, &mut tau, false).unwrap();
    tau
}

pub fn mass(m: &Model, q: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; m.n() * m.n()];
    dyn_::mass_matrix(m, &mut Data::new(m), q, &mut out).unwrap();
    out
}

pub fn coriolis(m: &Model, q: &[f64], qd: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; m.n() * m.n()];
    dyn_::coriolis_matrix(m, &mut Data::new(m), q, qd, &mut out).unwrap();
    out
}

pub fn gravity(m: &Model, q: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; m.n()];
    dyn_::gravity(m, &mut Data::new(m), q, &mut out).unwrap();
    out
}

pub fn bias(m: &Model, q: &[f64], qd: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; m.n()];
    dyn_::bias(m, &mut Data::new(m), q, qd, &mut out).unwrap();
    out
}

pub fn aba(m: &Model, q: &[f64], qd: &[f64], tau: &[f64], f: Option<&[f64]>) -> Vec<f64> {
    let mut qdd = vec![0.0; m.n()];
    dyn_::aba(m, &mut Data::new(m), q, qd, tau, f, &mut qdd).unwrap();
    qdd
}

pub fn fd_crba(m: &Model, q: &[f64], qd: &[f64], tau: &[f64], f: Option<&[f64]>) -> Vec<f64> {
    let mut qdd = vec![0.0; m.n()];
    dyn_::forward_dynamics_crba(m, &mut Data::new(m), q, qd, tau, f, &mut qdd).unwrap();
    qdd
}

pub fn minv(m: &Model, q: &[f64]) -> Vec<f64> {
    let mut out = vec![0.0; m.n() * m.n()];
    dyn_::inverse_mass_matrix(m, &mut Data::new(m), q, &mut out).unwrap();
    out
}

pub fn kinetic(m: &Model, q: &[f64], qd: &[f64]) -> f64 {
    dyn_::kinetic_energy(m, &mut Data::new(m), q, qd).unwrap()
}

pub fn potential(m: &Model, q: &[f64]) -> f64 {
    dyn_::potential_energy(m, &mut Data::new(m), q).unwrap()
}

pub fn energy(m: &Model, q: &[f64], qd: &[f64]) -> f64 {
    kinetic(m, q, qd) + potential(m, q)
}

/// The tree's state cut to the model's `n` coordinates: `(q, qd, x)`.
pub fn state(t: &Tree, m: &Model) -> (Vec<f64>, Vec<f64>, Vec<f64>) {
    let n = m.n();
    (t.q[..n].to_vec(), t.qd[..n].to_vec(), t.x[..n].to_vec())
}

/// `e_k` of length n.
pub fn unit(n: usize, k: usize) -> Vec<f64> {
    let mut e = vec![0.0; n];
    e[k] = 1.0;
    e
}

/// Whether joint `j` is on the support of joint `i` (an ancestor of i, or i itself).
pub fn supports(m: &Model, i: usize, j: usize) -> bool {
    m.support(i).contains(&j)
}
