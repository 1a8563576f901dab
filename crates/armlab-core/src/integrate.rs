//! Integrators of the joint-space state `x = (q, qd)` under efforts held constant over a step.
//!
//! - Semi-implicit (symplectic) Euler: `qd += h qdd(q, qd); q += h qd` (MuJoCo's default scheme).
//! - Classic fourth-order Runge-Kutta (Hairer, Norsett and Wanner 1993, sec. II.1).
//! - Dormand-Prince 5(4) with adaptive steps and the standard error control
//!   `err = sqrt(mean((e_i / (atol + rtol max(|x_i|, |x_new_i|)))^2))` and step factor
//!   `0.9 err^(-1/5)` clamped to [0.2, 5] (Hairer et al. sec. II.4, Table 5.2 coefficients).

use crate::error::{Error, Result};

/// The integration scheme.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Integrator {
    /// Semi-implicit Euler, one evaluation per step.
    SemiImplicitEuler,
    /// Classic RK4, four evaluations per step.
    Rk4,
    /// Adaptive Dormand-Prince 5(4) between output samples.
    Dopri5 {
        /// Relative tolerance.
        rtol: f64,
        /// Absolute tolerance.
        atol: f64,
    },
}

impl Integrator {
    /// Checks the tolerances of an adaptive scheme.
    pub fn validate(&self) -> Result<()> {
        if let Integrator::Dopri5 { rtol, atol } = self {
            if !(rtol.is_finite() && atol.is_finite() && *rtol > 0.0 && *atol > 0.0) {
                return Err(Error::InvalidArgument {
                    what: "integrator tolerances".into(),
                    reason: format!(
                        "expected rtol > 0 and atol > 0, got rtol = {rtol}, atol = {atol}"
                    ),
                });
            }
        }
        Ok(())
    }
}

/// Scratch vectors of the integrators (sized once for n joints; 2n state entries).
#[derive(Debug, Clone)]
pub struct IntegratorWork {
    k: [Vec<f64>; 7],
    x: Vec<f64>,
    y: Vec<f64>,
    err: Vec<f64>,
    /// Last accepted step of the adaptive scheme, s (0 before the first).
    pub h_last: f64,
    /// Number of derivative evaluations so far.
    pub evaluations: u64,
}

impl IntegratorWork {
    /// Work space for `n` joints.
    pub fn new(n: usize) -> Self {
        let z = || vec![0.0; 2 * n];
        IntegratorWork {
            k: [z(), z(), z(), z(), z(), z(), z()],
            x: z(),
            y: z(),
            err: z(),
            h_last: 0.0,
            evaluations: 0,
        }
    }
}

/// The state derivative: given `x = [q; qd]` writes `[qd; qdd]` into `dx`.
pub trait Derivative {
    /// Evaluates the derivative at state `x`.
    fn eval(&mut self, x: &[f64], dx: &mut [f64]) -> Result<()>;
}

impl<F: FnMut(&[f64], &mut [f64]) -> Result<()>> Derivative for F {
    fn eval(&mut self, x: &[f64], dx: &mut [f64]) -> Result<()> {
        self(x, dx)
    }
}

// Dormand-Prince 5(4) tableau (the nodes c are implicit: the system is autonomous within a step).
const A: [[f64; 6]; 7] = [
    [0.0; 6],
    [1.0 / 5.0, 0.0, 0.0, 0.0, 0.0, 0.0],
    [3.0 / 40.0, 9.0 / 40.0, 0.0, 0.0, 0.0, 0.0],
    [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0, 0.0, 0.0, 0.0],
    [
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
        0.0,
        0.0,
    ],
    [
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
        0.0,
    ],
    [
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];
// 5th-order weights are A[6]; the difference to the embedded 4th-order solution:
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// Advances `x` (length 2n: q then qd) by `h` seconds.
pub fn step<D: Derivative>(
    scheme: Integrator,
    f: &mut D,
    x: &mut [f64],
    h: f64,
    w: &mut IntegratorWork,
) -> Result<()> {
    step_from(scheme, f, x, None, h, w)
}

/// [`step`] with the derivative at the start of the step already known (`dx0 = f(x)`, as the
/// simulation has it from recording the sample): saves one evaluation per step.
pub fn step_from<D: Derivative>(
    scheme: Integrator,
    f: &mut D,
    x: &mut [f64],
    dx0: Option<&[f64]>,
    h: f64,
    w: &mut IntegratorWork,
) -> Result<()> {
    let m = x.len();
    let n = m / 2;
    let first = |f: &mut D, x: &[f64], out: &mut [f64], evals: &mut u64| -> Result<()> {
        match dx0 {
            Some(d) => crate::error::copy_small(out, d),
            None => {
                f.eval(x, out)?;
                *evals += 1;
            }
        }
        Ok(())
    };
    match scheme {
        Integrator::SemiImplicitEuler => {
            first(f, x, &mut w.k[0], &mut w.evaluations)?;
            for i in 0..n {
                x[n + i] += h * w.k[0][n + i];
                x[i] += h * x[n + i];
            }
            Ok(())
        }
        Integrator::Rk4 => {
            let [k1, k2, k3, k4, ..] = &mut w.k;
            let (k1, k2, k3, k4) = (&mut k1[..m], &mut k2[..m], &mut k3[..m], &mut k4[..m]);
            let y = &mut w.y[..m];
            // y = x + c k, element by element (zipped: no bound checks in the loop)
            let stage = |y: &mut [f64], x: &[f64], c: f64, k: &[f64]| {
                for ((y, x), k) in y.iter_mut().zip(x).zip(k) {
                    *y = x + c * k;
                }
            };
            first(f, x, k1, &mut w.evaluations)?;
            stage(y, x, 0.5 * h, k1);
            f.eval(y, k2)?;
            stage(y, x, 0.5 * h, k2);
            f.eval(y, k3)?;
            stage(y, x, h, k3);
            f.eval(y, k4)?;
            w.evaluations += 3;
            for (i, x) in x.iter_mut().enumerate() {
                *x += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
            }
            Ok(())
        }
        Integrator::Dopri5 { rtol, atol } => dopri5(f, x, h, rtol, atol, w),
    }
}

/// Integrates over exactly `span` seconds with adaptive Dormand-Prince steps.
#[allow(clippy::needless_range_loop)] // the tableau loops read clearer with indices
fn dopri5<D: Derivative>(
    f: &mut D,
    x: &mut [f64],
    span: f64,
    rtol: f64,
    atol: f64,
    w: &mut IntegratorWork,
) -> Result<()> {
    let m = x.len();
    let mut done = 0.0;
    let mut h = if w.h_last > 0.0 {
        w.h_last.min(span)
    } else {
        span
    };
    let mut steps = 0u32;
    while done < span {
        steps += 1;
        if steps > 100_000 {
            return Err(Error::Numerical {
                reason: format!("adaptive integrator needed more than 100000 steps for {span} s (stiff or diverging)"),
            });
        }
        let last = h >= span - done;
        if last {
            h = span - done;
        }
        w.x.copy_from_slice(x);
        f.eval(&w.x, &mut w.k[0])?;
        for s in 1..7 {
            for i in 0..m {
                let mut acc = 0.0;
                for (j, a) in A[s].iter().enumerate().take(s) {
                    acc += a * w.k[j][i];
                }
                w.y[i] = w.x[i] + h * acc;
            }
            f.eval(&w.y, &mut w.k[s])?;
        }
        w.evaluations += 7;
        // w.y now holds the 5th-order solution (stage 7 is evaluated at it: FSAL).
        let mut sum = 0.0;
        for i in 0..m {
            let mut e = 0.0;
            for (j, c) in E.iter().enumerate() {
                e += c * w.k[j][i];
            }
            w.err[i] = h * e;
            let sc = atol + rtol * w.x[i].abs().max(w.y[i].abs());
            sum += (w.err[i] / sc).powi(2);
        }
        let err = (sum / m as f64).sqrt();
        if !err.is_finite() {
            return Err(Error::Numerical {
                reason: "adaptive integrator: the state became non-finite".into(),
            });
        }
        let factor = if err == 0.0 {
            5.0
        } else {
            (0.9 * err.powf(-0.2)).clamp(0.2, 5.0)
        };
        if err <= 1.0 {
            x.copy_from_slice(&w.y);
            done += h;
            if !last {
                w.h_last = h;
            }
            h *= factor;
        } else {
            h *= factor.min(1.0);
            if h < 1e-14 * span.max(1e-300) {
                return Err(Error::Numerical {
                    reason: format!("adaptive integrator: step size underflow (h = {h:e} s)"),
                });
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A harmonic oscillator qdd = -w^2 q against its exact solution.
    fn oscillator(scheme: Integrator, h: f64, steps: usize) -> f64 {
        let w2 = 4.0;
        let mut f = |x: &[f64], dx: &mut [f64]| -> Result<()> {
            dx[0] = x[1];
            dx[1] = -w2 * x[0];
            Ok(())
        };
        let mut x = [1.0, 0.0];
        let mut w = IntegratorWork::new(1);
        for _ in 0..steps {
            step(scheme, &mut f, &mut x, h, &mut w).unwrap();
        }
        let t = h * steps as f64;
        (x[0] - (2.0 * t).cos()).abs()
    }

    #[test]
    fn orders_of_accuracy() {
        // Halving h divides the error by ~2 (Euler), ~16 (RK4).
        let e1 = oscillator(Integrator::SemiImplicitEuler, 1e-3, 1000);
        let e2 = oscillator(Integrator::SemiImplicitEuler, 5e-4, 2000);
        assert!((e1 / e2 - 2.0).abs() < 0.2, "{}", e1 / e2);
        let r1 = oscillator(Integrator::Rk4, 1e-2, 100);
        let r2 = oscillator(Integrator::Rk4, 5e-3, 200);
        assert!((r1 / r2 - 16.0).abs() < 1.5, "{}", r1 / r2);
        let d = oscillator(
            Integrator::Dopri5 {
                rtol: 1e-10,
                atol: 1e-12,
            },
            0.1,
            10,
        );
        assert!(d < 1e-8, "{d}");
    }

    #[test]
    fn bad_tolerances_are_rejected() {
        assert!(Integrator::Dopri5 {
            rtol: 0.0,
            atol: 1e-9
        }
        .validate()
        .is_err());
        assert!(Integrator::Dopri5 {
            rtol: f64::NAN,
            atol: 1e-9
        }
        .validate()
        .is_err());
    }
}
