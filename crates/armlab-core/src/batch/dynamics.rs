//! Batches of the dynamics: inputs of `N * n` values (row-major, one state a row), outputs of
//! `N * k` values, run by the driver of [`super`] with the `DYNAMICS` grain; the RNEA and
//! its special cases four states at a time by [`super::kernels`] for a chain and by
//! [`super::tree`] for every other model (trees, mimic joints). Every other batch runs
//! the per-state `*_unchecked` functions, which take the chain or the tree algorithm by
//! `Model::is_chain`; the algorithms and their sources are in [`crate::dynamics`].

use crate::data::Data;
use crate::dynamics::aba::aba_unchecked;
use crate::dynamics::check_result;
use crate::dynamics::coriolis::coriolis_unchecked;
use crate::dynamics::crba::crba_unchecked;
use crate::dynamics::energy::{kinetic_unchecked, potential_unchecked};
use crate::dynamics::minv::minv_unchecked;
use crate::dynamics::rnea::{add_drive, rnea_unchecked};
use crate::error::{Error, Result};
use crate::model::Model;
use crate::spatial::Force;

use super::kernels::rnea_lanes_unchecked;
use super::tree::rnea_tree_lanes_unchecked;
use super::{for_each_chunk, for_each_row, row, rows, DYNAMICS, LANES};

/// RNEA (or its special cases, `None` standing for zero `qd` or `qdd`) of the rows `first..` of a
/// batch into `out` (as many rows as it holds): [`LANES`] states at a time by the batch kernel
/// ([`rnea_lanes_unchecked`] for a chain, [`rnea_tree_lanes_unchecked`] for any other model), the
/// rest one by one; then the drives (if `drive`) and the check.
#[allow(clippy::too_many_arguments)]
fn rnea_rows(
    model: &Model,
    data: &mut Data,
    first: usize,
    qs: &[f64],
    qds: Option<&[f64]>,
    qdds: Option<&[f64]>,
    drive: bool,
    what: &str,
    out: &mut [f64],
) -> Result<()> {
    let n = model.n();
    let rows = out.len() / n;
    let chain = model.is_chain();
    let mut k = 0;
    while k < rows {
        let m = if rows - k >= LANES { LANES } else { 1 };
        let r = (first + k) * n..(first + k + m) * n;
        let (q, qd, qdd) = (
            &qs[r.clone()],
            qds.map(|x| &x[r.clone()]),
            qdds.map(|x| &x[r]),
        );
        let o = &mut out[k * n..(k + m) * n];
        if m == LANES {
            if chain {
                rnea_lanes_unchecked(model, data, q, qd, qdd, o);
            } else {
                rnea_tree_lanes_unchecked(model, data, q, qd, qdd, o);
            }
        } else {
            rnea_unchecked(model, data, q, qd, qdd, None, o);
        }
        if drive && !model.ideal_drives() {
            for (j, oj) in o.chunks_exact_mut(n).enumerate() {
                let rj = j * n..(j + 1) * n;
                add_drive(model, qd.map(|x| &x[rj.clone()]), qdd.map(|x| &x[rj]), oj);
            }
        }
        k += m;
    }
    check_result(what, out)
}

/// Tool wrenches of a batch: none, one for every state (6 values) or one per state (`N * 6`).
enum Wrenches<'a> {
    None,
    One(Force),
    PerRow(&'a [f64]),
}

impl Wrenches<'_> {
    fn get(&self, k: usize) -> Option<Force> {
        match self {
            Wrenches::None => None,
            Wrenches::One(f) => Some(*f),
            Wrenches::PerRow(w) => Some(Force::from_slice(&w[6 * k..6 * k + 6])),
        }
    }
}

fn wrenches(f_tool: Option<&[f64]>, count: usize) -> Result<Wrenches<'_>> {
    let Some(w) = f_tool else {
        return Ok(Wrenches::None);
    };
    if let Some(k) = w.iter().position(|v| !v.is_finite()) {
        return Err(Error::NonFinite {
            what: format!("f_tool[{}]", k / 6),
            index: k % 6,
            value: w[k],
        });
    }
    if w.len() == 6 {
        return Ok(Wrenches::One(Force::from_slice(w)));
    }
    if w.len() == 6 * count {
        return Ok(Wrenches::PerRow(w));
    }
    Err(Error::DimensionMismatch {
        what: "f_tool".to_string(),
        expected: format!("6 values or {count} rows of 6"),
        got: format!("{} values", w.len()),
    })
}

/// RNEA of a batch: `qs`, `qds`, `qdds` of `N * n` values; `f_tool` none, 6 values (every state) or
/// `N * 6`; `out` receives `N * n` torques, friction and rotor armature included (as [`crate::dynamics::rnea()`]).
pub fn rnea_batch(
    model: &Model,
    qs: &[f64],
    qds: &[f64],
    qdds: &[f64],
    f_tool: Option<&[f64]>,
    out: &mut [f64],
) -> Result<()> {
    rnea_batch_with(model, qs, qds, qdds, f_tool, out, true)
}

/// RNEA of a batch: `qs`, `qds`, `qdds` of `N * n` values; `f_tool` none, 6 values (every state) or
/// `N * 6`; `out` receives `N * n` torques; `drive` adds the joints' friction and rotor armature
/// (as [`crate::dynamics::rnea()`]) or leaves the rigid-body torque alone (as [`crate::dynamics::rnea_with()`]).
pub fn rnea_batch_with(
    model: &Model,
    qs: &[f64],
    qds: &[f64],
    qdds: &[f64],
    f_tool: Option<&[f64]>,
    out: &mut [f64],
    drive: bool,
) -> Result<()> {
    let count = rows(model, &[("q", qs), ("qd", qds), ("qdd", qdds)])?;
    let w = wrenches(f_tool, count)?;
    let n = model.n();
    if let Wrenches::None = w {
        return for_each_chunk(model, count, out, n, DYNAMICS, |data, first, o| {
            rnea_rows(
                model,
                data,
                first,
                qs,
                Some(qds),
                Some(qdds),
                drive,
                "tau",
                o,
            )
        });
    }
    for_each_row(model, count, out, n, DYNAMICS, |data, k, o| {
        let fk = w.get(k);
        let (q, qd, qdd) = (row(qs, n, k), row(qds, n, k), row(qdds, n, k));
        rnea_unchecked(model, data, q, Some(qd), Some(qdd), fk.as_ref(), o);
        if drive {
            add_drive(model, Some(qd), Some(qdd), o);
        }
        check_result("tau", o)
    })
}

/// `C qd + g` of a batch into `out` (`N * n`).
pub fn bias_batch(model: &Model, qs: &[f64], qds: &[f64], out: &mut [f64]) -> Result<()> {
    let count = rows(model, &[("q", qs), ("qd", qds)])?;
    for_each_chunk(model, count, out, model.n(), DYNAMICS, |data, first, o| {
        rnea_rows(model, data, first, qs, Some(qds), None, false, "bias", o)
    })
}

/// `g(q)` of a batch into `out` (`N * n`).
pub fn gravity_batch(model: &Model, qs: &[f64], out: &mut [f64]) -> Result<()> {
    let count = rows(model, &[("q", qs)])?;
    for_each_chunk(model, count, out, model.n(), DYNAMICS, |data, first, o| {
        rnea_rows(model, data, first, qs, None, None, false, "g", o)
    })
}

/// `M(q)` of a batch into `out` (`N * n * n`, each row-major).
pub fn mass_matrix_batch(model: &Model, qs: &[f64], out: &mut [f64]) -> Result<()> {
    let count = rows(model, &[("q", qs)])?;
    let n = model.n();
    for_each_row(model, count, out, n * n, DYNAMICS, |data, k, o| {
        crba_unchecked(model, data, row(qs, n, k), o);
        check_result("M", o)
    })
}

/// `M(q)^-1` of a batch into `out` (`N * n * n`).
pub fn inverse_mass_matrix_batch(model: &Model, qs: &[f64], out: &mut [f64]) -> Result<()> {
    let count = rows(model, &[("q", qs)])?;
    let n = model.n();
    for_each_row(model, count, out, n * n, DYNAMICS, |data, k, o| {
        minv_unchecked(model, data, row(qs, n, k), o)?;
        check_result("M^-1", o)
    })
}

/// `C(q, qd)` of a batch into `out` (`N * n * n`).
pub fn coriolis_batch(model: &Model, qs: &[f64], qds: &[f64], out: &mut [f64]) -> Result<()> {
    let count = rows(model, &[("q", qs), ("qd", qds)])?;
    let n = model.n();
    for_each_row(model, count, out, n * n, DYNAMICS, |data, k, o| {
        coriolis_unchecked(model, data, row(qs, n, k), row(qds, n, k), o);
        check_result("C", o)
    })
}

/// ABA of a batch: `qdd` into `out` (`N * n`); `f_tool` as in [`rnea_batch`].
pub fn aba_batch(
    model: &Model,
    qs: &[f64],
    qds: &[f64],
    taus: &[f64],
    f_tool: Option<&[f64]>,
    out: &mut [f64],
) -> Result<()> {
    let count = rows(model, &[("q", qs), ("qd", qds), ("tau", taus)])?;
    let w = wrenches(f_tool, count)?;
    let n = model.n();
    for_each_row(model, count, out, n, DYNAMICS, |data, k, o| {
        let fk = w.get(k);
        let (q, qd, tau) = (row(qs, n, k), row(qds, n, k), row(taus, n, k));
        aba_unchecked(model, data, q, qd, tau, fk.as_ref(), o)?;
        check_result("qdd", o)
    })
}

/// Kinetic energies of a batch into `out` (`N` values, J).
pub fn kinetic_energy_batch(model: &Model, qs: &[f64], qds: &[f64], out: &mut [f64]) -> Result<()> {
    let count = rows(model, &[("q", qs), ("qd", qds)])?;
    let n = model.n();
    for_each_row(model, count, out, 1, DYNAMICS, |data, k, o| {
        o[0] = kinetic_unchecked(model, data, row(qs, n, k), row(qds, n, k));
        check_result("kinetic energy", o)
    })
}

/// Potential energies of a batch into `out` (`N` values, J).
pub fn potential_energy_batch(model: &Model, qs: &[f64], out: &mut [f64]) -> Result<()> {
    let count = rows(model, &[("q", qs)])?;
    let n = model.n();
    for_each_row(model, count, out, 1, DYNAMICS, |data, k, o| {
        o[0] = potential_unchecked(model, data, row(qs, n, k));
        check_result("potential energy", o)
    })
}
