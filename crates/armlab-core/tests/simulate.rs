//! The closed loop on a plant with a known answer: decoupled joints with constant inertia
//! (`qdd_i = tau_i / I_i`) under PD control follow the analytic second-order step response.

use armlab_core::control::{Derivative, Pd, Pid};
use armlab_core::integrate::Integrator;
use armlab_core::simulate::{simulate, simulate_batch, HardStop, Job, Plant, SimOptions};
use armlab_core::trajectory::Reference;
use armlab_core::{Convention, Data, JointSpec, JointType, Model, ModelBuilder};

mod common;
use common::row;

/// Decoupled joints of constant inertias `i` under constant loads `load`:
/// `qdd_k = (tau_k - load_k) / i_k`.
fn inertias(i: &[f64], load: &[f64]) -> impl Plant {
    let (i, load) = (i.to_vec(), load.to_vec());
    move |_: &Model, _: &mut Data, _: &[f64], _: &[f64], tau: &[f64], qdd: &mut [f64]| {
        for k in 0..tau.len() {
            qdd[k] = (tau[k] - load[k]) / i[k];
        }
        Ok(())
    }
}

/// A step of one joint from 0 to `to` at time `at`.
fn step(at: f64, to: f64) -> Reference {
    Reference::Step {
        times: vec![at],
        from: vec![0.0],
        to: vec![to],
    }
}

fn model(n: usize, limits: [f64; 2], effort: f64) -> Model {
    let dh = row(0.1, 0.0, 0.0, 0.0, JointType::Revolute);
    let mut b = ModelBuilder::new();
    for _ in 0..n {
        let mut s = JointSpec::from_dh(&dh, Convention::Modified);
        s.limits = limits;
        s.effort_limit = effort;
        b = b.joint(s);
    }
    b.build().unwrap()
}

/// Underdamped step response of I qdd + kd qd + kp q = kp r, from rest at 0.
fn analytic(t: f64, i: f64, kp: f64, kd: f64, r: f64) -> f64 {
    let wn = (kp / i).sqrt();
    let z = kd / (2.0 * (kp * i).sqrt());
    let wd = wn * (1.0 - z * z).sqrt();
    r * (1.0 - (-z * wn * t).exp() * ((wd * t).cos() + z * wn / wd * (wd * t).sin()))
}

/// The exact sampled-data response: an inertia under a zero-order-held PD law is the linear
/// recursion x+ = Phi x + Gamma u with Phi = [[1, h], [0, 1]], Gamma = [h^2 / 2I, h / I].
fn zoh_exact(steps: usize, h: f64, i: f64, kp: f64, kd: f64, r: f64) -> Vec<f64> {
    let (mut q, mut v) = (0.0, 0.0);
    let mut out = vec![q];
    for _ in 0..steps {
        let u = kp * (r - q) - kd * v;
        q += h * v + h * h / (2.0 * i) * u;
        v += h / i * u;
        out.push(q);
    }
    out
}

#[test]
fn pd_step_matches_the_exact_sampled_data_solution() {
    let (i, kp, kd, r) = (0.5, 200.0, 6.0, 0.3);
    let m = model(1, [-10.0, 10.0], f64::INFINITY);
    let plant = inertias(&[i], &[0.0]);
    let reference = Reference::Constant { q: vec![r] };
    let exact = zoh_exact(2000, 1e-3, i, kp, kd, r);
    // RK4 and Dormand-Prince integrate a constant acceleration exactly: only rounding remains.
    for integrator in [
        Integrator::Rk4,
        Integrator::Dopri5 {
            rtol: 1e-11,
            atol: 1e-13,
        },
    ] {
        let mut pd = Pd::new(vec![kp], vec![kd], Derivative::ErrorRate).unwrap();
        let mut opts = SimOptions::new(1);
        opts.duration = 2.0;
        opts.integrator = integrator;
        let traj = simulate(&m, &plant, &mut pd, &reference, &[0.0], &[0.0], &opts).unwrap();
        assert_eq!(traj.t.len(), 2001);
        let worst = traj
            .q
            .iter()
            .zip(&exact)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        assert!(worst < 1e-12, "{integrator:?}: {worst}");
    }
}

#[test]
fn pd_step_converges_to_the_continuous_solution() {
    // As dt -> 0 the sampled loop approaches I qdd + kd qd + kp q = kp r; the error is O(dt).
    let (i, kp, kd, r) = (0.5, 200.0, 6.0, 0.3);
    let m = model(1, [-10.0, 10.0], f64::INFINITY);
    let plant = inertias(&[i], &[0.0]);
    let reference = Reference::Constant { q: vec![r] };
    let err = |dt: f64, integrator: Integrator| {
        let mut pd = Pd::new(vec![kp], vec![kd], Derivative::ErrorRate).unwrap();
        let mut opts = SimOptions::new(1);
        opts.duration = 1.0;
        opts.dt = dt;
        opts.integrator = integrator;
        let traj = simulate(&m, &plant, &mut pd, &reference, &[0.0], &[0.0], &opts).unwrap();
        traj.t
            .iter()
            .zip(&traj.q)
            .map(|(t, q)| (q - analytic(*t, i, kp, kd, r)).abs())
            .fold(0.0, f64::max)
    };
    for integrator in [Integrator::Rk4, Integrator::SemiImplicitEuler] {
        let (e1, e2) = (err(1e-3, integrator), err(1e-4, integrator));
        assert!(
            e2 < 3e-4 && (e1 / e2 - 10.0).abs() < 1.5,
            "{integrator:?}: {e1} {e2}"
        );
    }
}

#[test]
fn derivative_modes_differ_only_as_documented() {
    let m = model(1, [-10.0, 10.0], f64::INFINITY);
    let plant = inertias(&[1.0], &[0.0]);
    let reference = step(0.1, 1.0);
    let mut opts = SimOptions::new(1);
    opts.duration = 0.2;
    let run = |d: Derivative| {
        let mut pd = Pd::new(vec![100.0], vec![10.0], d).unwrap();
        simulate(&m, &plant, &mut pd, &reference, &[0.0], &[0.0], &opts).unwrap()
    };
    let (rate, diff, vel) = (
        run(Derivative::ErrorRate),
        run(Derivative::ErrorDifference),
        run(Derivative::Velocity),
    );
    // A step reference has zero velocity: ErrorRate and Velocity are the same law here.
    assert_eq!(rate.q, vel.q);
    // The discrete derivative of the error kicks at the step sample: kd * 1 / dt = 10000.
    let k = 100;
    assert!(
        (diff.tau[k] - (100.0 + 10.0 * 1.0 / 1e-3)).abs() < 1e-9,
        "{}",
        diff.tau[k]
    );
    assert!((rate.tau[k] - 100.0).abs() < 1e-12);
}

#[test]
fn effort_limits_and_hard_stops() {
    let m = model(1, [-0.5, 0.5], 5.0);
    let plant = inertias(&[1.0], &[0.0]);
    let reference = Reference::Constant { q: vec![2.0] }; // beyond the upper limit
    let mut opts = SimOptions::new(1);
    opts.duration = 3.0;
    let mut pd = Pd::new(vec![100.0], vec![20.0], Derivative::Velocity).unwrap();
    let traj = simulate(&m, &plant, &mut pd, &reference, &[0.0], &[0.0], &opts).unwrap();
    assert!(traj.tau.iter().all(|t| t.abs() <= 5.0));
    assert!(traj.q.iter().all(|q| *q <= 0.5));
    assert!((traj.q.last().unwrap() - 0.5).abs() < 1e-12);
    opts.hard_stop = HardStop::Spring {
        stiffness: 1e4,
        damping: 100.0,
    };
    let mut pd = Pd::new(vec![100.0], vec![20.0], Derivative::Velocity).unwrap();
    let spring = simulate(&m, &plant, &mut pd, &reference, &[0.0], &[0.0], &opts).unwrap();
    // The stop spring balances the saturated effort: 5 N m / 1e4 N m/rad beyond the limit.
    assert!(
        (spring.q.last().unwrap() - (0.5 + 5.0 / 1e4)).abs() < 1e-6,
        "{}",
        spring.q.last().unwrap()
    );
}

#[test]
fn divergence_is_reported_with_time_and_joint() {
    let m = model(2, [-1e9, 1e9], f64::INFINITY);
    let plant = inertias(&[1.0, 1.0], &[0.0, 0.0]);
    let reference = Reference::Constant { q: vec![0.0, 1.0] };
    let mut opts = SimOptions::new(2);
    opts.integrator = Integrator::SemiImplicitEuler;
    opts.dt = 0.01;
    // kp dt^2 > 4: semi-implicit Euler is unstable for joint 2.
    let mut pd = Pd::new(vec![1.0, 1e5], vec![0.0, 0.0], Derivative::Velocity).unwrap();
    let err = simulate(
        &m,
        &plant,
        &mut pd,
        &reference,
        &[0.0, 0.0],
        &[0.0, 0.0],
        &opts,
    )
    .unwrap_err();
    let msg = err.to_string();
    assert!(msg.contains("diverged") && msg.contains("joint 2"), "{msg}");
}

#[test]
fn noise_is_seeded_and_delay_shifts_the_response() {
    let m = model(1, [-10.0, 10.0], f64::INFINITY);
    let plant = inertias(&[1.0], &[0.0]);
    let reference = step(0.0, 0.2);
    let mut opts = SimOptions::new(1);
    opts.duration = 0.5;
    opts.noise_q = vec![1e-3];
    let run = |o: &SimOptions| {
        let mut pd = Pd::new(vec![50.0], vec![5.0], Derivative::Velocity).unwrap();
        simulate(&m, &plant, &mut pd, &reference, &[0.0], &[0.0], o).unwrap()
    };
    assert_eq!(run(&opts).q, run(&opts).q);
    let mut other = opts.clone();
    other.seed = 1;
    assert_ne!(run(&opts).q, run(&other).q);
    // A pure delay of d control samples with no noise: the first d efforts are computed from q0.
    let mut delayed = SimOptions::new(1);
    delayed.duration = 0.05;
    delayed.delay = 3;
    let mut pd = Pd::new(vec![50.0], vec![0.0], Derivative::Velocity).unwrap();
    let tr = simulate(&m, &plant, &mut pd, &reference, &[0.0], &[0.0], &delayed).unwrap();
    assert_eq!(&tr.tau[..4], &[10.0, 10.0, 10.0, 10.0]);
    assert!(tr.tau[4] < 10.0);
}

#[test]
fn zero_order_hold_at_a_slower_control_rate() {
    let m = model(1, [-10.0, 10.0], f64::INFINITY);
    let plant = inertias(&[1.0], &[0.0]);
    let reference = Reference::Constant { q: vec![1.0] };
    let mut opts = SimOptions::new(1);
    opts.duration = 0.1;
    opts.control_every = 10;
    let mut pd = Pd::new(vec![20.0], vec![2.0], Derivative::Velocity).unwrap();
    let tr = simulate(&m, &plant, &mut pd, &reference, &[0.0], &[0.0], &opts).unwrap();
    for k in 0..10 {
        assert_eq!(tr.tau[k], tr.tau[0]);
    }
    assert_ne!(tr.tau[10], tr.tau[9]);
}

#[test]
fn pid_removes_a_constant_disturbance_and_batches_match_single_runs() {
    // A constant load torque (gravity-like) on an inertia: PD leaves an offset, PID removes it.
    let loaded = inertias(&[1.0], &[5.0]);
    let m = model(1, [-10.0, 10.0], f64::INFINITY);
    let reference = Reference::Constant { q: vec![1.0] };
    let mut opts = SimOptions::new(1);
    opts.duration = 20.0;
    let mut pd = Pd::new(vec![50.0], vec![10.0], Derivative::Velocity).unwrap();
    let a = simulate(&m, &loaded, &mut pd, &reference, &[0.0], &[0.0], &opts).unwrap();
    assert!((a.q.last().unwrap() - (1.0 - 5.0 / 50.0)).abs() < 1e-6);
    let mut pid = Pid::new(
        vec![50.0],
        vec![40.0],
        vec![10.0],
        vec![f64::INFINITY],
        Derivative::Velocity,
    )
    .unwrap();
    let b = simulate(&m, &loaded, &mut pid, &reference, &[0.0], &[0.0], &opts).unwrap();
    assert!(
        (b.q.last().unwrap() - 1.0).abs() < 1e-6,
        "{}",
        b.q.last().unwrap()
    );
    let mut jobs: Vec<Job> = (0..8)
        .map(|k| Job {
            controller: Box::new(
                Pd::new(vec![50.0 + k as f64], vec![10.0], Derivative::Velocity).unwrap(),
            ),
            reference: reference.clone(),
            q0: vec![0.0],
            qd0: vec![0.0],
            options: opts.clone(),
        })
        .collect();
    let results = simulate_batch(&m, &loaded, &mut jobs);
    let mut pd = Pd::new(vec![53.0], vec![10.0], Derivative::Velocity).unwrap();
    let single = simulate(&m, &loaded, &mut pd, &reference, &[0.0], &[0.0], &opts).unwrap();
    assert_eq!(results[3].as_ref().unwrap().q, single.q);
}

#[test]
fn bad_options_are_errors() {
    let m = model(1, [-10.0, 10.0], f64::INFINITY);
    let plant = inertias(&[1.0], &[0.0]);
    let reference = Reference::Constant { q: vec![1.0] };
    let mut pd = Pd::new(vec![1.0], vec![1.0], Derivative::Velocity).unwrap();
    for f in [
        |o: &mut SimOptions| o.dt = 0.0,
        |o: &mut SimOptions| o.dt = f64::NAN,
        |o: &mut SimOptions| o.duration = -1.0,
        |o: &mut SimOptions| o.control_every = 0,
        |o: &mut SimOptions| o.noise_q = vec![-1.0],
    ] {
        let mut o = SimOptions::new(1);
        f(&mut o);
        assert!(simulate(&m, &plant, &mut pd, &reference, &[0.0], &[0.0], &o).is_err());
    }
    let o = SimOptions::new(1);
    assert!(simulate(&m, &plant, &mut pd, &reference, &[f64::NAN], &[0.0], &o).is_err());
    assert!(simulate(
        &m,
        &plant,
        &mut pd,
        &Reference::Constant { q: vec![1.0, 2.0] },
        &[0.0],
        &[0.0],
        &o
    )
    .is_err());
    assert!(Pd::new(vec![1.0], vec![-1.0], Derivative::Velocity).is_err());
}
