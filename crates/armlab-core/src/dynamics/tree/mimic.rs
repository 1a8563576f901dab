//! The dynamics of a tree model as the reduced system of its independent coordinates: the entry
//! points that the dispatch of `crate::dynamics` calls for every model that is not a plain chain.
//!
//! **Convention** (that of Pinocchio 3's mimic joints; see `crate::model`). A mimic joint follows
//! another, `q_j = multiplier q_s + offset`, so every joint's value is `q_full = G q + b` with `G`
//! the `nb x n` coupling matrix (`Model::couplings`: one non-zero entry a row) and `b` the offsets;
//! rates and accelerations map by `G` alone (`Model::expand`). The constraint is holonomic and
//! linear, so the equations of motion of `q` are those of the full tree projected by `G^T`
//! (Featherstone 2008, ch. 8, implicit constraints `q = γ(y)`, `q̇ = G ẏ`, with `G` constant):
//!
//! ```text
//! tau = G^T tau_full(G q + b, G qd, G qdd)          (Model::reduce)
//! M   = G^T M_full G,   C = G^T C_full G,   g = G^T g_full,   C qd + g = G^T bias_full
//! ```
//!
//! - the drives are per full joint (`Joint::drive`): friction `tau_f(qd_full)` and armature act on
//!   the full joints and are reduced with the rest, so `M` holds `G^T diag(armature) G` and the
//!   friction torque is `G^T tau_f(G qd)` (`crate::dynamics::rnea::add_drive`);
//! - the tool wrench acts on the full tree; reduced, it is `-J^T f_tool` with `J = J_full G`;
//! - forward dynamics solves `(G^T M_full G) qdd = tau - G^T (bias_full + tau_f - J_full^T f_tool)`
//!   by the Cholesky factor of the reduced `M` (`crate::dynamics::minv`), and `M^-1` likewise: the
//!   articulated-body algorithm does not apply to coupled joints;
//! - the energies are those of the full state, `T = 1/2 qd_full^T M_full qd_full = 1/2 qd^T M qd`
//!   and `V(q_full)`.
//!
//! A tree without mimic joints has `G = 1`, `b = 0`: its inputs go to the tree kernels as they are.
//! The full state lives in `data.q_full`, `data.qd_full`, `data.qdd_full`, the full torque in
//! `data.tau_full` and the full matrices in `data.mass_full`, taken out of `Data` for the call and
//! put back (no allocation). These entry points are never inlined into the chain's entry points,
//! which stay as lean as before the dispatch.

use crate::data::Data;
use crate::error::Result;
use crate::model::Model;
use crate::spatial::Force;

use super::aba::aba_full;
use super::coriolis::coriolis_full;
use super::crba::crba_full;
use super::energy::{kinetic_full, potential_full};
use super::rnea::rnea_full;

/// The full-state buffers, out of `Data` while a kernel borrows it.
struct Full {
    q: Vec<f64>,
    qd: Vec<f64>,
    qdd: Vec<f64>,
    tau: Vec<f64>,
    matrix: Vec<f64>,
}

impl Full {
    /// Takes the buffers out of `data` and fills `q_full = G q + b` and, when given, `G qd`, `G qdd`.
    fn expand(
        model: &Model,
        data: &mut Data,
        q: &[f64],
        qd: Option<&[f64]>,
        qdd: Option<&[f64]>,
    ) -> Full {
        let mut full = Full {
            q: std::mem::take(&mut data.q_full),
            qd: std::mem::take(&mut data.qd_full),
            qdd: std::mem::take(&mut data.qdd_full),
            tau: std::mem::take(&mut data.tau_full),
            matrix: std::mem::take(&mut data.mass_full),
        };
        model.expand(q, &mut full.q, true);
        if let Some(qd) = qd {
            model.expand(qd, &mut full.qd, false);
        }
        if let Some(qdd) = qdd {
            model.expand(qdd, &mut full.qdd, false);
        }
        full
    }

    /// Puts the buffers back.
    fn restore(self, data: &mut Data) {
        data.q_full = self.q;
        data.qd_full = self.qd;
        data.qdd_full = self.qdd;
        data.tau_full = self.tau;
        data.mass_full = self.matrix;
    }
}

/// `G^T A_full G`: an `nb x nb` joint-space matrix (row-major) reduced onto the independent
/// coordinates, into `out` (`n x n`, row-major, overwritten); `symmetric` (the mass matrix) makes
/// the two halves equal exactly, as the CRBA's are.
fn reduce_matrix(model: &Model, full: &[f64], out: &mut [f64], symmetric: bool) {
    let (n, nb) = (model.n(), model.nb());
    out[..n * n].iter_mut().for_each(|x| *x = 0.0);
    // (G^T A G)_kl = sum_ab G_ak A_ab G_bl, G with one entry (the multiplier) a row.
    for (a, ca) in model.couplings().iter().enumerate() {
        for (b, cb) in model.couplings().iter().enumerate() {
            out[ca.index * n + cb.index] += ca.multiplier * cb.multiplier * full[a * nb + b];
        }
    }
    // The sums of (k, l) and (l, k) ran in different orders: average their rounding.
    if symmetric {
        for k in 0..n {
            for l in 0..k {
                let m = 0.5 * (out[k * n + l] + out[l * n + k]);
                out[k * n + l] = m;
                out[l * n + k] = m;
            }
        }
    }
}

/// The rigid-body torque of a tree (`tau = G^T tau_full`, `n` values; `None` for `qd` or `qdd`
/// means zeros), with an optional tool wrench.
#[inline(never)]
pub(crate) fn rnea(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: Option<&[f64]>,
    qdd: Option<&[f64]>,
    f_tool: Option<&Force>,
    tau: &mut [f64],
) {
    if !model.has_mimic() {
        return rnea_full(model, data, q, qd, qdd, f_tool, tau);
    }
    let mut full = Full::expand(model, data, q, qd, qdd);
    let (qd_f, qdd_f) = (qd.map(|_| &full.qd[..]), qdd.map(|_| &full.qdd[..]));
    rnea_full(model, data, &full.q, qd_f, qdd_f, f_tool, &mut full.tau);
    model.reduce(&full.tau, tau);
    full.restore(data);
}

/// The mass matrix of a tree, `G^T M_full G` (`n x n`, row-major), armature included.
#[inline(never)]
pub(crate) fn crba(model: &Model, data: &mut Data, q: &[f64], out: &mut [f64]) {
    if !model.has_mimic() {
        return crba_full(model, data, q, out);
    }
    let mut full = Full::expand(model, data, q, None, None);
    crba_full(model, data, &full.q, &mut full.matrix);
    reduce_matrix(model, &full.matrix, out, true);
    full.restore(data);
}

/// The Coriolis matrix of a tree, `G^T C_full(G q + b, G qd) G` (`n x n`, row-major).
#[inline(never)]
pub(crate) fn coriolis(model: &Model, data: &mut Data, q: &[f64], qd: &[f64], out: &mut [f64]) {
    if !model.has_mimic() {
        return coriolis_full(model, data, q, qd, out);
    }
    let mut full = Full::expand(model, data, q, Some(qd), None);
    coriolis_full(model, data, &full.q, &full.qd, &mut full.matrix);
    reduce_matrix(model, &full.matrix, out, false);
    full.restore(data);
}

/// Forward dynamics of a tree, drives included: the articulated-body algorithm without mimic
/// joints, else the Cholesky solve of the reduced system.
#[inline(never)]
pub(crate) fn aba(
    model: &Model,
    data: &mut Data,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
    f_tool: Option<&Force>,
    qdd: &mut [f64],
) -> Result<()> {
    if !model.has_mimic() {
        return aba_full(model, data, q, qd, tau, f_tool, qdd);
    }
    crate::dynamics::minv::forward_dynamics_unchecked(model, data, q, qd, tau, f_tool, qdd)
}

/// The kinetic energy of a tree, on the full state (J).
#[inline(never)]
pub(crate) fn kinetic(model: &Model, data: &mut Data, q: &[f64], qd: &[f64]) -> f64 {
    if !model.has_mimic() {
        return kinetic_full(model, data, q, qd);
    }
    let full = Full::expand(model, data, q, Some(qd), None);
    let t = kinetic_full(model, data, &full.q, &full.qd);
    full.restore(data);
    t
}

/// The potential energy of a tree, on the full state (J).
#[inline(never)]
pub(crate) fn potential(model: &Model, data: &mut Data, q: &[f64]) -> f64 {
    if !model.has_mimic() {
        return potential_full(model, data, q);
    }
    let full = Full::expand(model, data, q, None, None);
    let v = potential_full(model, data, &full.q);
    full.restore(data);
    v
}
