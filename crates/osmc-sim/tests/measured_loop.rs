//! `MeasuredLoop` (a prepared run's controller on measured states) against the simulator: fed
//! the states the simulator integrated, it commands the torques the simulator logged, through
//! the schedule and the prefilter; and its step does not allocate.

use crate::common::scenarios;
use crate::counting_alloc;
use osmc_sim::measured_loop::MeasuredLoop;
use osmc_sim::{RunOptions, Scenario, build, run_scenario};

/// Commands of the two routes agree to this (N·m): the same arithmetic up to the order of sums.
const TORQUE_AGREEMENT: f64 = 1e-9;

#[test]
fn commands_the_simulators_torques_on_the_simulators_states() {
    let mut sc =
        Scenario::from_file(&scenarios().join("h_franka_swivel_hold.toml")).expect("parses");
    sc.spec.log.every = sc.spec.step;
    let opts = RunOptions {
        duration: Some(2.5),
        ..RunOptions::default()
    };
    let run = run_scenario(&sc, &opts).expect("runs");
    assert!(run.failure.is_none(), "{:?}", run.failure);
    let (rows, n, q) = run.array("q").expect("q");
    let (_, _, qd) = run.array("qd").expect("qd");
    let (_, _, tau) = run.array("tau").expect("tau");
    let (_, _, t) = run.array("t").expect("t");
    let (_, r, xi) = run.array("xi").expect("xi");
    assert!(rows > 2000 && n == 7 && r == 1);
    assert!(xi[(rows - 1) * r] - xi[0] > 0.3, "the elbow swung");

    let chain = build::build_spatial(&sc).expect("chain");
    let mut lp = MeasuredLoop::new(build::prepare(&sc, &opts, chain).expect("prepared"));
    let h = sc.spec.step;
    let mut worst: f64 = 0.0;
    for k in 0..rows {
        let (qk, qdk) = (&q[k * n..(k + 1) * n], &qd[k * n..(k + 1) * n]);
        let cmd = lp.step(t[k], h, qk, qdk).expect("step");
        for i in 0..n {
            worst = worst.max((cmd[i] - tau[k * n + i]).abs());
        }
    }
    assert!(
        worst <= TORQUE_AGREEMENT,
        "MeasuredLoop's torques differ from the simulator's by {worst:e} N·m"
    );
}

#[test]
fn a_measured_step_does_not_allocate() {
    let sc = Scenario::from_file(&scenarios().join("h_franka_swivel_hold.toml")).expect("parses");
    let chain = build::build_spatial(&sc).expect("chain");
    let mut lp =
        MeasuredLoop::new(build::prepare(&sc, &RunOptions::default(), chain).expect("prepared"));
    let q = lp.q0().to_vec();
    let qd = vec![0.05; 7];
    lp.step(0.0, 1e-3, &q, &qd).expect("step");
    let allocs = counting_alloc::allocations_in(|| {
        for k in 1..600 {
            lp.step(k as f64 * 1e-3, 1e-3, &q, &qd).expect("step");
        }
    });
    assert_eq!(allocs, 0);
}
