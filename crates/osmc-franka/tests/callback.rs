//! The torque callback's body on synthetic robot states: the schedule on the robot's clock,
//! the limits, the records, and no allocation per callback.

use crate::counting_alloc;
use crate::{Q0, panda_urdf, swivel_scenario};
use franka::RobotState;
use osmc_franka::FrankaController;
use osmc_franka::torque_limits::{CONTROL_PERIOD, MAX_TORQUE_RATE};
use osmc_franka::torque_loop::CallbackState;

fn state_at(q: [f64; 7]) -> RobotState {
    RobotState {
        q,
        control_command_success_rate: 1.0,
        ..RobotState::default()
    }
}

#[test]
fn callbacks_follow_the_schedule_within_the_limits_without_allocating() {
    let mut ctl =
        FrankaController::new(&swivel_scenario(), panda_urdf(), None, &Q0, None).expect("builds");
    let duration = 1.0;
    let mut cb = CallbackState::new(6, 1, duration).expect("state");
    let state = state_at(Q0);
    // The first callbacks allocate nothing either (the buffers are sized before the loop).
    let mut finished_at = None;
    let allocs = counting_alloc::allocations_in(|| {
        for k in 0..1100 {
            // The robot's first period is 0, then 1 ms.
            let period = if k == 0 { 0.0 } else { CONTROL_PERIOD };
            let out = cb.step(&mut ctl, &state, period);
            if out.motion_finished && finished_at.is_none() {
                finished_at = Some(k);
            }
        }
    });
    assert_eq!(allocs, 0, "the callback allocated");
    assert_eq!(finished_at, Some(1000), "finished after 1 s of robot time");
    let outcome = cb.finish("test", Ok(()));
    assert!(outcome.failure.is_none());
    let steps = outcome.records.steps();
    assert_eq!(steps.len(), 1100);
    // The robot did not move (a frozen state): at t = 0.3 s the swivel set point steps by 0.4,
    // the prefilter brings the desired ξ along, and the torque follows, never faster than the
    // rate limit.
    let xi0 = steps[0].xi_set[0];
    assert!((steps[400].xi_set[0] - xi0 - 0.4).abs() < 1e-12);
    assert!(steps[400].xi_d[0] > xi0 && steps[400].xi_d[0] < xi0 + 0.4);
    let step = MAX_TORQUE_RATE * CONTROL_PERIOD;
    let mut prev = [0.0; 7];
    for s in steps {
        for i in 0..7 {
            assert!(
                (s.tau[i] - prev[i]).abs() <= step + 1e-12,
                "rate at t = {}",
                s.t
            );
            assert!(s.tau[i].abs() <= ctl.limits.effort[i]);
        }
        prev = s.tau;
    }
    assert!(
        steps[800].tau.iter().any(|v| v.abs() > 0.1),
        "the swing commands torque"
    );
    let timing = outcome.times.summary().expect("timed");
    assert_eq!(timing.count, 1100);
    assert!(timing.p50_us <= timing.p99_us && timing.p99_us <= timing.max_us);
}

#[test]
fn a_controller_error_ramps_to_zero_and_finishes() {
    let mut ctl =
        FrankaController::new(&swivel_scenario(), panda_urdf(), None, &Q0, None).expect("builds");
    let mut cb = CallbackState::new(6, 1, 5.0).expect("state");
    let mut state = state_at(Q0);
    state.tau_J_d = [5.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let out = cb.step(&mut ctl, &state, 0.0);
    assert!(!out.motion_finished);
    state.q[0] = f64::NAN;
    let mut finished = 0;
    for k in 1..100 {
        let out = cb.step(&mut ctl, &state, CONTROL_PERIOD);
        assert!(out.tau_J.iter().all(|v| v.is_finite()));
        if out.motion_finished {
            finished = k;
            assert_eq!(out.tau_J, [0.0; 7]);
            break;
        }
    }
    assert!(finished > 0, "never finished");
    let outcome = cb.finish("test", Ok(()));
    let e = outcome.failure.expect("failed");
    assert!(
        e.to_string().contains("controller stopped at t = 0.0010"),
        "{e}"
    );
    assert_eq!(e.exit_code(), 1);
}

#[test]
fn a_run_longer_than_the_records_hold_is_refused() {
    let e = CallbackState::new(6, 1, 1e6).expect_err("too long");
    assert!(e.to_string().contains("--duration"), "{e}");
}
