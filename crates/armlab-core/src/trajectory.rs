//! Joint-space references: what the controller is asked to follow.
//!
//! Every reference gives the desired position, velocity and acceleration of each joint at time t
//! (SI: m or rad, per second, per second squared). Sources: quintic (minimum-jerk) point-to-point
//! profiles and trapezoidal velocity profiles as in Lynch and Park (2017) sec. 9.2; clamped cubic
//! splines as in de Boor (1978) ch. IV; the linear chirp as in the swept-sine literature
//! (`sin(2 pi (f0 t + (f1 - f0) t^2 / (2 T)))`).

use std::f64::consts::PI;

use crate::error::{copy_small, zero_small, Error, Result};

/// A joint-space reference for n joints.
#[derive(Debug, Clone, PartialEq)]
pub enum Reference {
    /// Hold `q` forever.
    Constant {
        /// Target, (n,).
        q: Vec<f64>,
    },
    /// Joint i jumps from `from[i]` to `to[i]` at `times[i]` s (zero velocity and acceleration).
    Step {
        /// Step time of each joint, s.
        times: Vec<f64>,
        /// Value before the step.
        from: Vec<f64>,
        /// Value after the step.
        to: Vec<f64>,
    },
    /// Joint i moves at constant speed from `from[i]` at `t0[i]` to `to[i]` at `t1[i]`.
    Ramp {
        /// Start times, s.
        t0: Vec<f64>,
        /// End times, s (> t0).
        t1: Vec<f64>,
        /// Start values.
        from: Vec<f64>,
        /// End values.
        to: Vec<f64>,
    },
    /// `offset + amplitude sin(2 pi f t + phase)` per joint.
    Sine {
        /// Centre value.
        offset: Vec<f64>,
        /// Amplitude.
        amplitude: Vec<f64>,
        /// Frequency, Hz.
        frequency: Vec<f64>,
        /// Phase, rad.
        phase: Vec<f64>,
    },
    /// Linear chirp from `f0` to `f1` Hz over `duration` s (then the last frequency continues).
    Chirp {
        /// Centre value.
        offset: Vec<f64>,
        /// Amplitude.
        amplitude: Vec<f64>,
        /// Start frequency, Hz.
        f0: f64,
        /// End frequency, Hz.
        f1: f64,
        /// Sweep time, s.
        duration: f64,
    },
    /// Quintic (minimum-jerk) move from `from` at `t0` to `to` at `t1` with zero end velocity and
    /// acceleration (all joints together).
    Quintic {
        /// Start time, s.
        t0: f64,
        /// End time, s (> t0).
        t1: f64,
        /// Start configuration.
        from: Vec<f64>,
        /// End configuration.
        to: Vec<f64>,
    },
    /// Trapezoidal velocity profile per joint, starting at `t0`, limited by `vmax` and `amax` (a
    /// triangle when the move is too short to reach `vmax`).
    Trapezoid {
        /// Start time, s.
        t0: f64,
        /// Start configuration.
        from: Vec<f64>,
        /// End configuration.
        to: Vec<f64>,
        /// Speed limit per joint (> 0).
        vmax: Vec<f64>,
        /// Acceleration limit per joint (> 0).
        amax: Vec<f64>,
    },
    /// Cubic spline through waypoints at increasing `times`, with zero velocity at both ends
    /// (clamped), held at the last waypoint afterwards.
    Spline {
        /// Waypoint times, s (strictly increasing, at least 2).
        times: Vec<f64>,
        /// Waypoints, `times.len() * n` values row-major.
        points: Vec<f64>,
        /// Second derivatives at the knots (computed by [`Reference::spline`]).
        m: Vec<f64>,
    },
    /// Tabulated samples (from a Cartesian path solved by IK, say), linearly interpolated and held
    /// at both ends.
    Samples {
        /// Sample times, s (strictly increasing).
        times: Vec<f64>,
        /// Positions, `times.len() * n` row-major.
        q: Vec<f64>,
        /// Velocities, same layout.
        qd: Vec<f64>,
        /// Accelerations, same layout.
        qdd: Vec<f64>,
    },
}

fn bad(reason: String) -> Error {
    Error::InvalidArgument {
        what: "reference".to_string(),
        reason,
    }
}

fn all_finite(v: &[f64]) -> bool {
    v.iter().all(|x| x.is_finite())
}

impl Reference {
    /// A clamped cubic spline through `points` (`times.len() * n`, row-major) at `times`.
    pub fn spline(times: Vec<f64>, points: Vec<f64>) -> Result<Reference> {
        let k = times.len();
        if k < 2 || points.len() % k != 0 {
            return Err(bad(format!(
                "spline: expected at least 2 times and times.len() * n points, got {k} times and {} values",
                points.len()
            )));
        }
        if !all_finite(&times) || !all_finite(&points) || times.windows(2).any(|w| w[1] <= w[0]) {
            return Err(bad(
                "spline: times must be finite and strictly increasing, points finite".into(),
            ));
        }
        let n = points.len() / k;
        // Clamped end conditions (zero slope): solve the tridiagonal system for the knot second
        // derivatives m_j of each joint (de Boor 1978, ch. IV), by the Thomas algorithm.
        let mut m = vec![0.0; k * n];
        let h: Vec<f64> = times.windows(2).map(|w| w[1] - w[0]).collect();
        let (mut sub, mut diag, mut sup, mut rhs) =
            (vec![0.0; k], vec![0.0; k], vec![0.0; k], vec![0.0; k]);
        for j in 0..n {
            let y = |i: usize| points[i * n + j];
            for i in 0..k {
                let (hl, hr) = (
                    if i > 0 { h[i - 1] } else { 0.0 },
                    if i + 1 < k { h[i] } else { 0.0 },
                );
                sub[i] = hl;
                sup[i] = hr;
                diag[i] = 2.0 * (hl + hr);
                let sl = if i > 0 { (y(i) - y(i - 1)) / hl } else { 0.0 };
                let sr = if i + 1 < k {
                    (y(i + 1) - y(i)) / hr
                } else {
                    0.0
                };
                rhs[i] = 6.0 * (sr - sl);
            }
            // forward sweep
            for i in 1..k {
                let w = sub[i] / diag[i - 1];
                diag[i] -= w * sup[i - 1];
                rhs[i] -= w * rhs[i - 1];
            }
            // back substitution
            let mut next = 0.0;
            for i in (0..k).rev() {
                let v = (rhs[i] - if i + 1 < k { sup[i] * next } else { 0.0 }) / diag[i];
                m[i * n + j] = v;
                next = v;
            }
        }
        Ok(Reference::Spline { times, points, m })
    }

    /// Number of joints the reference is for.
    pub fn n(&self) -> usize {
        match self {
            Reference::Constant { q } => q.len(),
            Reference::Step { to, .. } | Reference::Ramp { to, .. } => to.len(),
            Reference::Sine { offset, .. } | Reference::Chirp { offset, .. } => offset.len(),
            Reference::Quintic { to, .. } | Reference::Trapezoid { to, .. } => to.len(),
            Reference::Spline { times, points, .. } => points.len() / times.len().max(1),
            Reference::Samples { times, q, .. } => q.len() / times.len().max(1),
        }
    }

    /// Checks sizes (all n) and values (finite; increasing times; positive limits).
    pub fn validate(&self, n: usize) -> Result<()> {
        let same = |name: &str, v: &[f64]| -> Result<()> {
            if v.len() != n {
                return Err(Error::DimensionMismatch {
                    what: format!("reference {name}"),
                    expected: format!("{n} values"),
                    got: format!("{} values", v.len()),
                });
            }
            if !all_finite(v) {
                return Err(bad(format!("{name} must be finite, got {v:?}")));
            }
            Ok(())
        };
        match self {
            Reference::Constant { q } => same("q", q),
            Reference::Step { times, from, to } => {
                same("times", times)?;
                same("from", from)?;
                same("to", to)
            }
            Reference::Ramp { t0, t1, from, to } => {
                same("t0", t0)?;
                same("t1", t1)?;
                same("from", from)?;
                same("to", to)?;
                if t0.iter().zip(t1).any(|(a, b)| b <= a) {
                    return Err(bad("ramp: every t1 must be > t0".into()));
                }
                Ok(())
            }
            Reference::Sine {
                offset,
                amplitude,
                frequency,
                phase,
            } => {
                same("offset", offset)?;
                same("amplitude", amplitude)?;
                same("frequency", frequency)?;
                same("phase", phase)
            }
            Reference::Chirp {
                offset,
                amplitude,
                f0,
                f1,
                duration,
            } => {
                same("offset", offset)?;
                same("amplitude", amplitude)?;
                if !(f0.is_finite() && f1.is_finite() && *f0 >= 0.0 && *f1 >= 0.0) {
                    return Err(bad(format!(
                        "chirp: frequencies must be >= 0 Hz, got {f0}, {f1}"
                    )));
                }
                if !(duration.is_finite() && *duration > 0.0) {
                    return Err(bad(format!(
                        "chirp: duration must be > 0 s, got {duration}"
                    )));
                }
                Ok(())
            }
            Reference::Quintic { t0, t1, from, to } => {
                same("from", from)?;
                same("to", to)?;
                if !(t0.is_finite() && t1.is_finite() && t1 > t0) {
                    return Err(bad(format!(
                        "quintic: expected t1 > t0, got t0 = {t0}, t1 = {t1}"
                    )));
                }
                Ok(())
            }
            Reference::Trapezoid {
                t0,
                from,
                to,
                vmax,
                amax,
            } => {
                same("from", from)?;
                same("to", to)?;
                same("vmax", vmax)?;
                same("amax", amax)?;
                if !t0.is_finite() || vmax.iter().chain(amax).any(|v| *v <= 0.0) {
                    return Err(bad("trapezoid: vmax and amax must be > 0, t0 finite".into()));
                }
                Ok(())
            }
            Reference::Spline { times, points, m } => {
                if times.len() < 2 || points.len() != times.len() * n || m.len() != points.len() {
                    return Err(Error::DimensionMismatch {
                        what: "reference spline points".into(),
                        expected: format!("{} x {n} values", times.len()),
                        got: format!("{} values", points.len()),
                    });
                }
                Ok(())
            }
            Reference::Samples { times, q, qd, qdd } => {
                let k = times.len();
                if k < 1 || q.len() != k * n || qd.len() != k * n || qdd.len() != k * n {
                    return Err(Error::DimensionMismatch {
                        what: "reference samples".into(),
                        expected: format!("{k} x {n} values each for q, qd, qdd"),
                        got: format!("{}, {}, {} values", q.len(), qd.len(), qdd.len()),
                    });
                }
                if !all_finite(times) || !all_finite(q) || !all_finite(qd) || !all_finite(qdd) {
                    return Err(bad("samples must be finite".into()));
                }
                if times.windows(2).any(|w| w[1] <= w[0]) {
                    return Err(bad("sample times must be strictly increasing".into()));
                }
                Ok(())
            }
        }
    }

    /// Writes the reference at time `t` (s) into `q`, `qd`, `qdd` (n values each).
    pub fn eval(&self, t: f64, q: &mut [f64], qd: &mut [f64], qdd: &mut [f64]) {
        let n = q.len();
        match self {
            Reference::Constant { q: target } => {
                copy_small(q, target);
                zero_small(qd);
                zero_small(qdd);
            }
            Reference::Step { times, from, to } => {
                for i in 0..n {
                    q[i] = if t >= times[i] { to[i] } else { from[i] };
                }
                zero_small(qd);
                zero_small(qdd);
            }
            Reference::Ramp { t0, t1, from, to } => {
                for i in 0..n {
                    let rate = (to[i] - from[i]) / (t1[i] - t0[i]);
                    if t <= t0[i] {
                        (q[i], qd[i]) = (from[i], 0.0);
                    } else if t >= t1[i] {
                        (q[i], qd[i]) = (to[i], 0.0);
                    } else {
                        (q[i], qd[i]) = (from[i] + rate * (t - t0[i]), rate);
                    }
                    qdd[i] = 0.0;
                }
            }
            Reference::Sine {
                offset,
                amplitude,
                frequency,
                phase,
            } => {
                for i in 0..n {
                    let w = 2.0 * PI * frequency[i];
                    let (s, c) = (w * t + phase[i]).sin_cos();
                    q[i] = offset[i] + amplitude[i] * s;
                    qd[i] = amplitude[i] * w * c;
                    qdd[i] = -amplitude[i] * w * w * s;
                }
            }
            Reference::Chirp {
                offset,
                amplitude,
                f0,
                f1,
                duration,
            } => {
                // phase(t) = 2 pi (f0 t + k t^2 / 2), k = (f1 - f0) / T, for t <= T; then f1 continues.
                let k = (f1 - f0) / duration;
                let (ph, dph, ddph) = if t <= *duration {
                    (
                        2.0 * PI * (f0 * t + 0.5 * k * t * t),
                        2.0 * PI * (f0 + k * t),
                        2.0 * PI * k,
                    )
                } else {
                    let p_end = 2.0 * PI * (f0 * duration + 0.5 * k * duration * duration);
                    (p_end + 2.0 * PI * f1 * (t - duration), 2.0 * PI * f1, 0.0)
                };
                let (s, c) = ph.sin_cos();
                for i in 0..n {
                    q[i] = offset[i] + amplitude[i] * s;
                    qd[i] = amplitude[i] * c * dph;
                    qdd[i] = amplitude[i] * (c * ddph - s * dph * dph);
                }
            }
            Reference::Quintic { t0, t1, from, to } => {
                // s(tau) = 10 tau^3 - 15 tau^4 + 6 tau^5 (Lynch & Park eq. 9.9 with zero end rates).
                let big_t = t1 - t0;
                let tau = ((t - t0) / big_t).clamp(0.0, 1.0);
                let s = tau * tau * tau * (10.0 - 15.0 * tau + 6.0 * tau * tau);
                let ds = 30.0 * tau * tau * (1.0 - tau) * (1.0 - tau) / big_t;
                let dds = 60.0 * tau * (1.0 - tau) * (1.0 - 2.0 * tau) / (big_t * big_t);
                for i in 0..n {
                    let d = to[i] - from[i];
                    q[i] = from[i] + d * s;
                    qd[i] = d * ds;
                    qdd[i] = d * dds;
                }
            }
            Reference::Trapezoid {
                t0,
                from,
                to,
                vmax,
                amax,
            } => {
                for i in 0..n {
                    let (p, v, a) = trapezoid(t - t0, to[i] - from[i], vmax[i], amax[i]);
                    q[i] = from[i] + p;
                    qd[i] = v;
                    qdd[i] = a;
                }
            }
            Reference::Spline { times, points, m } => {
                let k = times.len();
                let tc = t.clamp(times[0], times[k - 1]);
                let seg = match times.iter().position(|&x| x > tc) {
                    Some(0) => 0,
                    Some(j) => j - 1,
                    None => k - 2,
                };
                let (ta, tb) = (times[seg], times[seg + 1]);
                let h = tb - ta;
                let (a, b) = ((tb - tc) / h, (tc - ta) / h);
                let held = t < times[0] || t > times[k - 1];
                for j in 0..n {
                    let (ya, yb) = (points[seg * n + j], points[(seg + 1) * n + j]);
                    let (ma, mb) = (m[seg * n + j], m[(seg + 1) * n + j]);
                    q[j] = a * ya
                        + b * yb
                        + ((a * a * a - a) * ma + (b * b * b - b) * mb) * h * h / 6.0;
                    if held {
                        qd[j] = 0.0;
                        qdd[j] = 0.0;
                    } else {
                        qd[j] = (yb - ya) / h - (3.0 * a * a - 1.0) * h * ma / 6.0
                            + (3.0 * b * b - 1.0) * h * mb / 6.0;
                        qdd[j] = a * ma + b * mb;
                    }
                }
            }
            Reference::Samples {
                times,
                q: qs,
                qd: qds,
                qdd: qdds,
            } => {
                let k = times.len();
                if k == 1 || t <= times[0] {
                    q.copy_from_slice(&qs[..n]);
                    qd.copy_from_slice(&qds[..n]);
                    qdd.copy_from_slice(&qdds[..n]);
                    return;
                }
                if t >= times[k - 1] {
                    q.copy_from_slice(&qs[(k - 1) * n..]);
                    qd.copy_from_slice(&qds[(k - 1) * n..]);
                    qdd.copy_from_slice(&qdds[(k - 1) * n..]);
                    return;
                }
                let j = times.partition_point(|&x| x <= t) - 1;
                let w = (t - times[j]) / (times[j + 1] - times[j]);
                for i in 0..n {
                    let lerp = |v: &[f64]| v[j * n + i] * (1.0 - w) + v[(j + 1) * n + i] * w;
                    q[i] = lerp(qs);
                    qd[i] = lerp(qds);
                    qdd[i] = lerp(qdds);
                }
            }
        }
    }
}

/// Position, velocity, acceleration at time `t` of a rest-to-rest trapezoidal move of length `d`.
fn trapezoid(t: f64, d: f64, vmax: f64, amax: f64) -> (f64, f64, f64) {
    let dist = d.abs();
    let sign = d.signum();
    if dist == 0.0 || t <= 0.0 {
        return (0.0, 0.0, 0.0);
    }
    // Accelerate to v_peak, cruise, decelerate (a triangle when vmax is not reached).
    let t_acc_full = vmax / amax;
    let (v_peak, t_acc, t_cruise) = if amax * t_acc_full * t_acc_full >= dist {
        let ta = (dist / amax).sqrt();
        (amax * ta, ta, 0.0)
    } else {
        (
            vmax,
            t_acc_full,
            (dist - amax * t_acc_full * t_acc_full) / vmax,
        )
    };
    let total = 2.0 * t_acc + t_cruise;
    let (p, v, a) = if t < t_acc {
        (0.5 * amax * t * t, amax * t, amax)
    } else if t < t_acc + t_cruise {
        (
            0.5 * amax * t_acc * t_acc + v_peak * (t - t_acc),
            v_peak,
            0.0,
        )
    } else if t < total {
        let r = total - t;
        (dist - 0.5 * amax * r * r, amax * r, -amax)
    } else {
        (dist, 0.0, 0.0)
    };
    (sign * p, sign * v, sign * a)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn numeric_rates(r: &Reference, t: f64, n: usize) -> (Vec<f64>, Vec<f64>) {
        let h = 1e-6;
        let (mut qp, mut qm, mut q0) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        let (mut a, mut b, mut c) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
        r.eval(t + h, &mut qp, &mut a, &mut c);
        r.eval(t - h, &mut qm, &mut b, &mut c);
        r.eval(t, &mut q0, &mut c, &mut vec![0.0; n]);
        let v: Vec<f64> = (0..n).map(|i| (qp[i] - qm[i]) / (2.0 * h)).collect();
        let acc: Vec<f64> = (0..n).map(|i| (a[i] - b[i]) / (2.0 * h)).collect();
        (v, acc)
    }

    #[test]
    fn rates_are_derivatives_of_positions() {
        let refs = vec![
            Reference::Quintic {
                t0: 0.5,
                t1: 2.0,
                from: vec![0.0, 1.0],
                to: vec![1.0, -1.0],
            },
            Reference::Sine {
                offset: vec![0.1, 0.0],
                amplitude: vec![0.5, 0.2],
                frequency: vec![0.7, 2.0],
                phase: vec![0.1, 0.0],
            },
            Reference::Chirp {
                offset: vec![0.0, 1.0],
                amplitude: vec![0.3, 0.1],
                f0: 0.2,
                f1: 3.0,
                duration: 4.0,
            },
            Reference::Trapezoid {
                t0: 0.2,
                from: vec![0.0, 0.0],
                to: vec![1.0, -0.1],
                vmax: vec![1.0, 1.0],
                amax: vec![2.0, 2.0],
            },
            Reference::spline(
                vec![0.0, 1.0, 2.5, 3.0],
                vec![0.0, 0.0, 1.0, 0.5, -0.5, 2.0, 0.0, 0.0],
            )
            .unwrap(),
        ];
        for r in &refs {
            for &t in &[0.3, 0.77, 1.33, 2.21, 2.9] {
                let n = r.n();
                let (mut q, mut qd, mut qdd) = (vec![0.0; n], vec![0.0; n], vec![0.0; n]);
                r.eval(t, &mut q, &mut qd, &mut qdd);
                let (v, a) = numeric_rates(r, t, n);
                for i in 0..n {
                    assert!((qd[i] - v[i]).abs() < 1e-6, "{r:?} t={t} qd");
                    assert!(
                        (qdd[i] - a[i]).abs() < 1e-4,
                        "{r:?} t={t} qdd {} {}",
                        qdd[i],
                        a[i]
                    );
                }
            }
        }
    }

    #[test]
    fn point_to_point_moves_end_at_rest_on_target() {
        let q = Reference::Quintic {
            t0: 0.0,
            t1: 1.0,
            from: vec![0.0],
            to: vec![2.0],
        };
        let t = Reference::Trapezoid {
            t0: 0.0,
            from: vec![0.0],
            to: vec![2.0],
            vmax: vec![1.0],
            amax: vec![4.0],
        };
        for r in [q, t] {
            let (mut a, mut b, mut c) = ([0.0], [0.0], [0.0]);
            r.eval(10.0, &mut a, &mut b, &mut c);
            assert!((a[0] - 2.0).abs() < 1e-12 && b[0] == 0.0 && c[0] == 0.0);
        }
    }

    #[test]
    fn spline_passes_through_its_waypoints_at_rest_at_the_ends() {
        let r = Reference::spline(vec![0.0, 1.0, 3.0], vec![0.0, 1.0, -1.0]).unwrap();
        for (t, want) in [(0.0, 0.0), (1.0, 1.0), (3.0, -1.0)] {
            let (mut a, mut b, mut c) = ([0.0], [0.0], [0.0]);
            r.eval(t, &mut a, &mut b, &mut c);
            assert!((a[0] - want).abs() < 1e-12, "t={t}: {}", a[0]);
        }
        let (mut a, mut b, mut c) = ([0.0], [0.0], [0.0]);
        r.eval(1e-9, &mut a, &mut b, &mut c);
        assert!(b[0].abs() < 1e-6);
        assert!(Reference::spline(vec![0.0, 0.0], vec![0.0, 1.0]).is_err());
    }
}
