//! Numeric inverse kinematics for any chain or tree and any named frame: damped least squares /
//! Levenberg-Marquardt.
//!
//! Source: J. Haviland and P. Corke, "Manipulator Differential Kinematics Part I", arXiv 2207.01796
//! (2022), sec. 6 (eqs. 47-52), the same scheme as Robotics Toolbox for Python's `ikine_LM`. Each
//! iteration solves
//!
//! ```text
//! (J^T W_e J + W_n) dq = J^T W_e e,      E = 1/2 e^T W_e e
//! ```
//!
//! with `e` the task error (see [`crate::ik::task`]), `J` its Jacobian, `W_e = diag(weights)` and the
//! damping `W_n` of one of three schemes:
//!
//! - Wampler (1986): `W_n = lambda I`, a constant;
//! - Chan and Lawrence (1988): `W_n = lambda E I`, vanishing at the solution (Gauss-Newton there);
//! - Sugihara (2011): `W_n = E I + lambda I` (`lambda ~ 0.001 l^2` for a typical link length l).
//!
//! Defaults: `lambda = 1` (Chan), `1e-4` (Wampler, Sugihara; about `0.001 l^2` for `l = 0.3 m`).
//!
//! armlab adds a backtracking safeguard: a step that does not lower `E` is halved up to four
//! times; when none helps, the attempt has reached a (local) least-squares minimum and stops. A
//! joint that sits on a limit the step would cross is held there and the step re-solved for the
//! others (an active set), so the rest of the arm keeps moving.
//! Joint limits are enforced after every step: revolute values are moved by whole turns into their
//! limits when that suffices and clamped otherwise; prismatic values (metres) are only ever clamped,
//! never wrapped. Attempts start from `q0` (or the middle of the limits) and then from seeded
//! random configurations within the limits, until one converges (or, with `all_solutions`, until
//! all attempts are used, collecting every distinct solution).
//!
//! Convergence: the norm of the task's linear slots is at most `tol_position` (m) and that of its
//! angular slots at most `tol_orientation` (rad).

use rayon::prelude::*;

use crate::data::Data;
use crate::error::{check_finite, check_len, Error, Result};
use crate::ik::task::Task;
use crate::ik::{
    fmt_q, frame_pose_at, into_limits, pose_residual, residual_norms, same_q,
    target_from_row_major, Candidate, IkResult, IkSolver, DEFAULT_TOL, DISTINCT_TOL,
};
use crate::kinematics::{self as kin, JacobianFrame};
use crate::math::cholesky_solve_in_place;
use crate::model::{JointType, Model};
use crate::spatial::Se3;

/// The damping scheme of the LM step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Damping {
    /// `W_n = lambda I` (Wampler 1986).
    Wampler,
    /// `W_n = lambda E I` (Chan and Lawrence 1988).
    Chan,
    /// `W_n = E I + lambda I` (Sugihara 2011).
    Sugihara,
}

impl Damping {
    /// Parses `"wampler"`, `"chan"` or `"sugihara"`.
    pub fn parse(name: &str) -> Result<Damping> {
        match name.trim().to_ascii_lowercase().as_str() {
            "wampler" => Ok(Damping::Wampler),
            "chan" => Ok(Damping::Chan),
            "sugihara" => Ok(Damping::Sugihara),
            other => Err(Error::InvalidArgument {
                what: "damping".to_string(),
                reason: format!("expected \"wampler\", \"chan\" or \"sugihara\", got {other:?}"),
            }),
        }
    }

    /// The default `lambda` of the scheme.
    pub fn default_lambda(self) -> f64 {
        match self {
            Damping::Wampler => 1e-4,
            Damping::Chan => 1.0,
            Damping::Sugihara => 1e-4,
        }
    }

    /// The name.
    pub fn name(self) -> &'static str {
        match self {
            Damping::Wampler => "wampler",
            Damping::Chan => "chan",
            Damping::Sugihara => "sugihara",
        }
    }
}

/// Levenberg-Marquardt IK for any chain (an [`IkSolver`] for its task).
#[derive(Debug, Clone)]
pub struct LmSolver {
    /// What to meet.
    pub task: Task,
    /// The damping scheme.
    pub damping: Damping,
    /// Its constant (see [`Damping`]).
    pub lambda: f64,
    /// Iterations per attempt.
    pub max_iter: usize,
    /// Attempts in all (the first from `q0`, the rest from random configurations).
    pub attempts: usize,
    /// Seed of the random restarts.
    pub seed: u64,
    /// First starting configuration (default: the middle of the limits, 0 where unlimited).
    pub q0: Option<Vec<f64>>,
    /// Position tolerance, m.
    pub tol_position: f64,
    /// Orientation tolerance, rad.
    pub tol_orientation: f64,
    /// Use every attempt and collect every distinct solution (else stop at the first).
    pub all_solutions: bool,
    /// Enforce the joint limits (default true).
    pub joint_limits: bool,
    /// Joint names for the reason text.
    pub joint_names: Vec<String>,
    /// The frame of `model.frames()` the task is for (`None`: the tool). Only the coordinates on
    /// its support move; the others stay at their start (`q0`, or the middle of their limits).
    pub frame: Option<usize>,
}

impl LmSolver {
    /// A solver for `task` with the default settings: Chan damping (lambda 1), 100 iterations,
    /// 100 attempts, seed 0, tolerance 1e-9 m and 1e-9 rad, limits enforced.
    pub fn new(task: Task) -> Self {
        LmSolver {
            task,
            damping: Damping::Chan,
            lambda: Damping::Chan.default_lambda(),
            max_iter: 100,
            attempts: 100,
            seed: 0,
            q0: None,
            tol_position: DEFAULT_TOL,
            tol_orientation: DEFAULT_TOL,
            all_solutions: false,
            joint_limits: true,
            joint_names: Vec::new(),
            frame: None,
        }
    }

    /// The frame the task is for, an index of `model.frames()`.
    #[inline]
    fn frame_of(&self, model: &Model) -> usize {
        self.frame.unwrap_or(model.tool_frame())
    }

    /// Whether each coordinate moves the task's frame (it drives a joint on the frame's support).
    fn moving(&self, model: &Model) -> Vec<bool> {
        let mut out = vec![false; model.n()];
        if let Some(body) = model.frames()[self.frame_of(model)].joint {
            for &j in model.support(body) {
                out[model.couplings()[j].index] = true;
            }
        }
        out
    }

    /// Checks the settings against `model`.
    pub fn check(&self, model: &Model) -> Result<()> {
        let bad = |what: &str, reason: String| Error::InvalidArgument {
            what: what.to_string(),
            reason,
        };
        if !(self.lambda >= 0.0 && self.lambda.is_finite()) {
            return Err(bad(
                "lambda",
                format!("expected a finite value >= 0, got {}", self.lambda),
            ));
        }
        if self.lambda == 0.0 && self.damping != Damping::Chan && self.damping != Damping::Sugihara
        {
            return Err(bad(
                "lambda",
                "Wampler damping needs lambda > 0".to_string(),
            ));
        }
        for (what, v) in [
            ("tol_position", self.tol_position),
            ("tol_orientation", self.tol_orientation),
        ] {
            if !(v > 0.0 && v.is_finite()) {
                return Err(bad(
                    what,
                    format!("expected a finite tolerance > 0, got {v}"),
                ));
            }
        }
        if self.max_iter == 0 {
            return Err(bad("max_iter", "expected at least 1 iteration".to_string()));
        }
        if self.attempts == 0 {
            return Err(bad("attempts", "expected at least 1 attempt".to_string()));
        }
        if let Some(q0) = &self.q0 {
            check_len("q0", q0, model.n())?;
            check_finite("q0", q0)?;
        }
        if let Some(k) = self.frame {
            kin::check_frame(model, k)?;
        }
        Ok(())
    }

    /// The norms of the task's linear and of its angular slots meet their tolerances.
    fn converged(&self, e: &[f64; 6]) -> bool {
        let (mut lin, mut ang) = (0.0, 0.0);
        for k in self.task.active() {
            if Task::is_linear(k) {
                lin += e[k] * e[k];
            } else {
                ang += e[k] * e[k];
            }
        }
        lin.sqrt() <= self.tol_position && ang.sqrt() <= self.tol_orientation
    }

    #[inline]
    fn cost(&self, e: &[f64; 6]) -> f64 {
        0.5 * (0..6)
            .map(|k| self.task.weights[k] * e[k] * e[k])
            .sum::<f64>()
    }

    /// The starting configuration of attempt `k`.
    fn start(
        &self,
        model: &Model,
        k: usize,
        q0: Option<&[f64]>,
        rng: &mut SplitMix,
        q: &mut [f64],
        moving: &[bool],
    ) {
        if k == 0 {
            match q0 {
                Some(q0) => q.copy_from_slice(q0),
                None => {
                    for (v, j) in q.iter_mut().zip(model.coordinates()) {
                        let [lo, hi] = j.limits;
                        *v = match (lo.is_finite(), hi.is_finite()) {
                            (true, true) => 0.5 * (lo + hi),
                            (true, false) => lo.max(0.0),
                            (false, true) => hi.min(0.0),
                            (false, false) => 0.0,
                        };
                    }
                }
            }
            return;
        }
        // A restart draws the coordinates that move the frame and keeps the others at the first
        // start (`moving` is false for them).
        if moving.iter().any(|m| !m) {
            self.start(model, 0, q0, rng, q, moving);
        }
        for (i, (v, j)) in q.iter_mut().zip(model.coordinates()).enumerate() {
            if !moving[i] {
                continue;
            }
            let span = match j.joint_type {
                JointType::Revolute => std::f64::consts::PI,
                JointType::Prismatic => 1.0,
            };
            let [lo, hi] = j.limits;
            let lo = if lo.is_finite() { lo } else { -span };
            let hi = if hi.is_finite() { hi } else { span };
            *v = lo + (hi - lo) * rng.next_f64();
        }
    }

    /// One attempt from `ws.q`: returns (converged, steps taken, final E).
    fn attempt(&self, model: &Model, target: &Se3, ws: &mut Workspace) -> (bool, usize, f64) {
        let n = model.n();
        if self.joint_limits {
            into_limits(model, &mut ws.q);
        }
        let mut e = self.error_at(model, target, &ws.q, &mut ws.data);
        let mut cost = self.cost(&e);
        for it in 0..self.max_iter {
            if self.converged(&e) {
                return (true, it, cost);
            }
            // J of the task at q (FK already in ws.data from error_at).
            let k = self.frame_of(model);
            let reached = kin::frame_pose(model, &ws.data, k);
            if k == model.tool_frame() {
                kin::jacobian_into(model, &ws.data, JacobianFrame::Base, &mut ws.j);
            } else {
                kin::frame_jacobian_into(model, &ws.data, k, JacobianFrame::Base, &mut ws.j);
            }
            self.task.jacobian_in_place(&reached, &mut ws.j, n);
            // A = J^T W J + W_n, g = J^T W e; joints held at a limit that the step would cross
            // are taken out (an active set), so the others can still move.
            let wn = match self.damping {
                Damping::Wampler => self.lambda,
                Damping::Chan => self.lambda * cost,
                Damping::Sugihara => cost + self.lambda,
            };
            ws.blocked.fill(false);
            let mut solved = false;
            for _ in 0..=n {
                if !self.lm_step(ws, &e, wn, n) {
                    break;
                }
                solved = true;
                if !self.joint_limits || !self.block_outward(model, ws) {
                    break;
                }
                solved = false;
            }
            if !solved {
                return (self.converged(&e), it, cost);
            }
            // Backtracking: halve a step that does not lower E.
            let mut step = 1.0;
            let mut accepted = false;
            for _ in 0..5 {
                for i in 0..n {
                    ws.q_try[i] = ws.q[i] + step * ws.dq[i];
                }
                if self.joint_limits {
                    into_limits(model, &mut ws.q_try);
                }
                let e_try = self.error_at(model, target, &ws.q_try, &mut ws.data);
                let c_try = self.cost(&e_try);
                if c_try < cost || self.converged(&e_try) {
                    ws.q.copy_from_slice(&ws.q_try);
                    e = e_try;
                    cost = c_try;
                    accepted = true;
                    break;
                }
                step *= 0.5;
            }
            if !accepted {
                // A least-squares minimum (or blocked by the limits): restore the FK of q.
                self.error_at(model, target, &ws.q, &mut ws.data);
                return (self.converged(&e), it + 1, cost);
            }
        }
        (self.converged(&e), self.max_iter, cost)
    }

    /// Solves the damped step into `ws.dq` for the joints not in `ws.blocked` (theirs is 0).
    fn lm_step(&self, ws: &mut Workspace, e: &[f64; 6], wn: f64, n: usize) -> bool {
        let w = &self.task.weights;
        for ridge in [0.0, 1e-12] {
            for r in 0..n {
                if ws.blocked[r] {
                    ws.g[r] = 0.0;
                    for c in 0..n {
                        ws.a[r * n + c] = if r == c { 1.0 } else { 0.0 };
                        ws.a[c * n + r] = ws.a[r * n + c];
                    }
                    continue;
                }
                ws.g[r] = (0..6).map(|k| w[k] * ws.j[k * n + r] * e[k]).sum();
                for c in 0..=r {
                    let s: f64 = if ws.blocked[c] {
                        0.0
                    } else {
                        (0..6)
                            .map(|k| w[k] * ws.j[k * n + r] * ws.j[k * n + c])
                            .sum()
                    };
                    ws.a[r * n + c] = s;
                    ws.a[c * n + r] = s;
                }
                // A tiny ridge (relative to the diagonal) only when A is singular even with the
                // damping (E = 0 and J rank-deficient).
                ws.a[r * n + r] += wn + ridge * (1.0 + ws.a[r * n + r].abs());
            }
            if cholesky_solve(&mut ws.a, &ws.g, &mut ws.dq, n) {
                return true;
            }
        }
        false
    }

    /// Marks the joints that sit on a limit and that the step `ws.dq` would push further out
    /// (revolute joints only when no whole turn brings them back); true when any was added.
    fn block_outward(&self, model: &Model, ws: &mut Workspace) -> bool {
        let mut added = false;
        for (i, j) in model.coordinates().enumerate() {
            if ws.blocked[i] {
                continue;
            }
            let [lo, hi] = j.limits;
            let (q, dq) = (ws.q[i], ws.dq[i]);
            let v = q + dq;
            let at_lo = q <= lo + 1e-12 * (1.0 + lo.abs()) && dq < 0.0;
            let at_hi = q >= hi - 1e-12 * (1.0 + hi.abs()) && dq > 0.0;
            if !(at_lo || at_hi) || (v >= lo && v <= hi) {
                continue;
            }
            if j.joint_type == JointType::Revolute
                && crate::ik::revolute_values(v, lo, hi, &mut [0.0]) > 0
            {
                continue;
            }
            ws.blocked[i] = true;
            added = true;
        }
        added
    }

    /// Task error at `q`, leaving the forward kinematics of `q` in `data`.
    #[inline]
    fn error_at(&self, model: &Model, target: &Se3, q: &[f64], data: &mut Data) -> [f64; 6] {
        kin::forward_unchecked(model, data, q);
        let reached = kin::frame_pose(model, data, self.frame_of(model));
        self.task.error(&reached, target)
    }

    /// Runs the attempts; the core of [`LmSolver::solve_with`] (no text).
    fn run(
        &self,
        model: &Model,
        target: &Se3,
        q0: Option<&[f64]>,
        ws: &mut Workspace,
        rng: &mut SplitMix,
    ) -> Outcome {
        let n = model.n();
        let mut out = Outcome {
            solutions: Vec::new(),
            best_q: vec![0.0; n],
            best_cost: f64::INFINITY,
            iterations: 0,
            attempts_used: 0,
            first_success_attempt: None,
        };
        let moving = self.moving(model);
        for k in 0..self.attempts {
            self.start(model, k, q0, rng, &mut ws.q, &moving);
            let (ok, it, cost) = self.attempt(model, target, ws);
            out.iterations += it;
            out.attempts_used = k + 1;
            let within = !self.joint_limits || crate::ik::within_limits(model, &ws.q);
            if ok && within {
                if !out.solutions.iter().any(|s| same_q(s, &ws.q, DISTINCT_TOL)) {
                    out.solutions.push(ws.q.clone());
                }
                if out.first_success_attempt.is_none() {
                    out.first_success_attempt = Some(k);
                }
                if !self.all_solutions {
                    break;
                }
            } else if cost < out.best_cost {
                out.best_cost = cost;
                out.best_q.copy_from_slice(&ws.q);
            }
        }
        out
    }

    /// Solves for `target` and explains the answer.
    pub fn solve_with(&self, model: &Model, target: &Se3) -> Result<IkResult> {
        self.check(model)?;
        let mut ws = Workspace::new(model);
        let mut rng = SplitMix::new(self.seed);
        let out = self.run(model, target, self.q0.as_deref(), &mut ws, &mut rng);
        Ok(self.result(model, target, out))
    }

    fn result(&self, model: &Model, target: &Se3, out: Outcome) -> IkResult {
        let names = &self.joint_names;
        let success = !out.solutions.is_empty();
        // With a q0, the solution nearest to it comes first.
        let mut solutions = out.solutions;
        if let Some(q0) = &self.q0 {
            let dist = |s: &Vec<f64>| -> f64 { s.iter().zip(q0).map(|(a, b)| (a - b).abs()).sum() };
            solutions.sort_by(|a, b| dist(a).total_cmp(&dist(b)));
        }
        let q = if success {
            solutions[0].clone()
        } else {
            out.best_q.clone()
        };
        let frame = self.frame_of(model);
        let reached = frame_pose_at(model, &q, frame);
        let e = self.task.error(&reached, target);
        let full = pose_residual(&reached, target);
        let (pe, re_full) = residual_norms(&full);
        let re = match self.task.kind {
            crate::ik::TaskKind::Position => 0.0,
            _ => re_full,
        };
        let active: Vec<usize> = self.task.active().collect();
        let residual: Vec<f64> = active.iter().map(|&k| e[k]).collect();
        let axes = self.task.axis_names();
        let mut candidates: Vec<Candidate> = solutions
            .iter()
            .map(|s| {
                let t = frame_pose_at(model, s, frame);
                let r = pose_residual(&t, target);
                let (p, o) = residual_norms(&r);
                Candidate {
                    q: s.clone(),
                    residual: r,
                    position_error: p,
                    orientation_error: o,
                    within_limits: crate::ik::within_limits(model, s),
                    exact: true,
                    note: "converged".to_string(),
                }
            })
            .collect();
        if !success {
            candidates.push(Candidate {
                q: q.clone(),
                residual: full,
                position_error: pe,
                orientation_error: re_full,
                within_limits: crate::ik::within_limits(model, &q),
                exact: false,
                note: "the best attempt (lowest cost)".to_string(),
            });
        }
        let task = self.task.describe();
        let reason = if success {
            format!(
                "converged: {} distinct solution{} of the {task} task within the joint limits \
                 ({} attempt{}, {} iterations in all; the first solution came from attempt {}).",
                solutions.len(),
                if solutions.len() == 1 { "" } else { "s" },
                out.attempts_used,
                if out.attempts_used == 1 { "" } else { "s" },
                out.iterations,
                out.first_success_attempt.map_or(0, |k| k + 1)
            )
        } else {
            let per_axis = axes
                .iter()
                .zip(&residual)
                .map(|(a, v)| format!("{a} {v:.3e}"))
                .collect::<Vec<_>>()
                .join(", ");
            let dof = active.len();
            let hint = if dof > model.n() {
                format!(
                    " A {}-joint arm reaches only a {}-dimensional set of the {dof} task \
                     components, so most such targets are unreachable; the best attempt is a \
                     weighted least-squares compromise.",
                    model.n(),
                    model.n()
                )
            } else {
                " The target may be outside the workspace or the joint limits, or every attempt \
                 stopped at a local minimum."
                    .to_string()
            };
            format!(
                "not converged: no configuration within the joint limits meets the {task} task to \
                 {:.0e} m / {:.0e} rad after {} attempts ({} iterations). The best reaches q = ({}) \
                 with residual {per_axis} (position error {pe:.3e} m{}).{hint}",
                self.tol_position,
                self.tol_orientation,
                out.attempts_used,
                out.iterations,
                fmt_q(model, &q, names),
                if self.task.kind == crate::ik::TaskKind::Position {
                    String::new()
                } else {
                    format!(", orientation error {re_full:.3e} rad")
                }
            )
        };
        IkResult {
            q,
            solutions,
            candidates,
            success,
            iterations: out.iterations,
            residual,
            axes,
            position_error: pe,
            orientation_error: re,
            reason,
            method: format!(
                "numeric LM ({}, lambda {})",
                self.damping.name(),
                self.lambda
            ),
        }
    }

    /// Solves a batch of targets (`N * 16` values, row-major) in parallel. `q0s` holds `n` values
    /// (one start for all) or `N * n` (one per target), or is empty. Target i uses the random
    /// stream `seed + i`, so results do not depend on the number of threads.
    pub fn solve_batch(
        &self,
        model: &Model,
        targets: &[f64],
        q0s: &[f64],
        out: NumericBatchOut<'_>,
    ) -> Result<()> {
        let n = model.n();
        let mut probe = self.clone();
        probe.q0 = None;
        probe.check(model)?;
        if targets.len() % 16 != 0 {
            return Err(Error::DimensionMismatch {
                what: "T_target".to_string(),
                expected: "a multiple of 16 values ((N, 4, 4))".to_string(),
                got: format!("{} values", targets.len()),
            });
        }
        let count = targets.len() / 16;
        if !(q0s.is_empty() || q0s.len() == n || q0s.len() == n * count) {
            return Err(Error::DimensionMismatch {
                what: "q0".to_string(),
                expected: format!("{n} values or {count} rows of {n}"),
                got: format!("{} values", q0s.len()),
            });
        }
        check_finite("q0", q0s)?;
        let mut parsed = Vec::with_capacity(count);
        for (i, m) in targets.chunks_exact(16).enumerate() {
            parsed.push(target_from_row_major(&format!("T_target[{i}]"), m)?);
        }
        let ok = out.q.len() == count * n
            && out.success.len() == count
            && out.position_error.len() == count
            && out.orientation_error.len() == count
            && out.iterations.len() == count
            && out.count.len() == count;
        if !ok {
            return Err(Error::DimensionMismatch {
                what: "batch outputs".to_string(),
                expected: format!("buffers for {count} targets"),
                got: "buffers of other sizes".to_string(),
            });
        }
        let rows: Vec<_> = out
            .q
            .chunks_mut(n)
            .zip(out.success.iter_mut())
            .zip(out.position_error.iter_mut())
            .zip(out.orientation_error.iter_mut())
            .zip(out.iterations.iter_mut())
            .zip(out.count.iter_mut())
            .enumerate()
            .collect();
        type Row<'r> = (
            usize,
            (
                (
                    (((&'r mut [f64], &'r mut bool), &'r mut f64), &'r mut f64),
                    &'r mut u32,
                ),
                &'r mut u32,
            ),
        );
        let work = |ws: &mut Workspace, (i, (((((q, su), pe), re), it), co)): Row<'_>| {
            let q0 = match q0s.len() {
                0 => None,
                l if l == n => Some(q0s),
                _ => Some(&q0s[i * n..(i + 1) * n]),
            };
            let mut rng = SplitMix::new(self.seed.wrapping_add(i as u64));
            let o = self.run(model, &parsed[i], q0, ws, &mut rng);
            // As in a single solve: the first solution, or the one nearest q0 when there is one.
            let dist = |s: &[f64]| -> f64 {
                q0.map_or(0.0, |q0| s.iter().zip(q0).map(|(a, b)| (a - b).abs()).sum())
            };
            let best = o
                .solutions
                .iter()
                .min_by(|a, b| dist(a).total_cmp(&dist(b)))
                .unwrap_or(&o.best_q);
            q.copy_from_slice(best);
            let r = pose_residual(
                &frame_pose_at(model, best, self.frame_of(model)),
                &parsed[i],
            );
            let (p, w) = residual_norms(&r);
            *su = !o.solutions.is_empty();
            *pe = p;
            *re = w;
            *it = o.iterations as u32;
            *co = o.solutions.len() as u32;
        };
        if count < 64 {
            let mut ws = Workspace::new(model);
            for row in rows {
                work(&mut ws, row);
            }
        } else {
            rows.into_par_iter()
                .for_each_init(|| Workspace::new(model), |ws, row| work(ws, row));
        }
        Ok(())
    }
}

/// Where a numeric batch writes its results.
#[derive(Debug)]
pub struct NumericBatchOut<'a> {
    /// `N * n` joint values.
    pub q: &'a mut [f64],
    /// `N` flags.
    pub success: &'a mut [bool],
    /// `N` position errors, m.
    pub position_error: &'a mut [f64],
    /// `N` orientation errors, rad (of the full pose, whatever the task).
    pub orientation_error: &'a mut [f64],
    /// `N` iteration counts.
    pub iterations: &'a mut [u32],
    /// `N` numbers of distinct solutions found.
    pub count: &'a mut [u32],
}

struct Outcome {
    solutions: Vec<Vec<f64>>,
    best_q: Vec<f64>,
    best_cost: f64,
    iterations: usize,
    attempts_used: usize,
    first_success_attempt: Option<usize>,
}

impl IkSolver for LmSolver {
    fn name(&self) -> String {
        format!("numeric LM ({})", self.damping.name())
    }

    fn solve(&self, model: &Model, target: &Se3) -> Result<IkResult> {
        self.solve_with(model, target)
    }
}

/// Scratch space of one solve (allocated once, reused by every iteration and attempt).
struct Workspace {
    data: Data,
    j: Vec<f64>,
    a: Vec<f64>,
    g: Vec<f64>,
    dq: Vec<f64>,
    q: Vec<f64>,
    q_try: Vec<f64>,
    blocked: Vec<bool>,
}

impl Workspace {
    fn new(model: &Model) -> Self {
        let n = model.n();
        Workspace {
            data: Data::new(model),
            j: vec![0.0; 6 * n],
            a: vec![0.0; n * n],
            g: vec![0.0; n],
            dq: vec![0.0; n],
            q: vec![0.0; n],
            q_try: vec![0.0; n],
            blocked: vec![false; n],
        }
    }
}

/// Solves `A x = b` for symmetric positive definite `A` (n x n, row-major, overwritten by its
/// Cholesky factor). Returns false when `A` is not positive definite.
fn cholesky_solve(a: &mut [f64], b: &[f64], x: &mut [f64], n: usize) -> bool {
    for j in 0..n {
        let mut d = a[j * n + j];
        for k in 0..j {
            d -= a[j * n + k] * a[j * n + k];
        }
        if d.is_nan() || d <= 0.0 {
            return false;
        }
        let d = d.sqrt();
        a[j * n + j] = d;
        for i in j + 1..n {
            let mut s = a[i * n + j];
            for k in 0..j {
                s -= a[i * n + k] * a[j * n + k];
            }
            a[i * n + j] = s / d;
        }
    }
    x[..n].copy_from_slice(&b[..n]);
    cholesky_solve_in_place(a, n, x);
    true
}

/// SplitMix64 (Steele, Lea and Flood 2014): a small seeded generator for the restarts.
#[derive(Debug, Clone)]
pub struct SplitMix(u64);

impl SplitMix {
    /// A generator from `seed`.
    pub fn new(seed: u64) -> Self {
        SplitMix(seed ^ 0x5851_F42D_4C95_7F2D)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }

    /// A uniform value in `[0, 1)`.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cholesky_solves_spd() {
        let mut a = vec![4.0, 2.0, 0.6, 2.0, 5.0, 1.0, 0.6, 1.0, 3.0];
        let a0 = a.clone();
        let b = [1.0, -2.0, 0.5];
        let mut x = [0.0; 3];
        assert!(cholesky_solve(&mut a, &b, &mut x, 3));
        for r in 0..3 {
            let s: f64 = (0..3).map(|c| a0[r * 3 + c] * x[c]).sum();
            assert!((s - b[r]).abs() < 1e-14);
        }
        let mut bad = vec![1.0, 2.0, 2.0, 1.0];
        assert!(!cholesky_solve(&mut bad, &[1.0, 1.0], &mut [0.0; 2], 2));
    }

    #[test]
    fn splitmix_is_uniform_enough() {
        let mut r = SplitMix::new(7);
        let mean: f64 = (0..10000).map(|_| r.next_f64()).sum::<f64>() / 10000.0;
        assert!((mean - 0.5).abs() < 0.02);
    }
}
