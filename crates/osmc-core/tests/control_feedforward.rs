//! Feed-forward + feedback control (thesis §6.3.1): exact tracking on the desired
//! trajectory, J̇_a q̇_d against finite differences, and closed-loop tracking of the
//! prefiltered steps.

#![allow(clippy::let_unit_value)] // analytic coordinates have `()` workspaces

use crate::control_support::{FD_STEP, plant, rng, uniform};
use nalgebra::DMatrix;
use osmc_core::control::{
    AugmentedImpedance, AugmentedImpedanceConfig, FeedforwardConfig, FeedforwardController,
    FeedforwardVelocity, Gains, Prefilter,
};
use osmc_core::coords::{JointSubset, Mlp, SelfMotionCoordinates, TwoLinkInverseMassPhi};
use osmc_core::{
    OsmcError, PlanarChain, RobotModel, Task, Workspace,
    planar::{dynamics, kinematics},
};

/// ẍ_a = ẍ_d on the trajectory, to rounding.
const TRACKING_IDENTITY_TOL: f64 = 1e-9;
/// Central differences of J_a along q̇.
const FD_TOL: f64 = 1e-6;

/// x_a = f_a(q), ẋ_a = J_a q̇ and [J̇ q̇; Ṅ q̇] from the core and the coordinates directly.
fn augmented_state<C: SelfMotionCoordinates>(
    chain: &PlanarChain,
    task: &Task,
    c: &C,
    q: &[f64],
    qd: &[f64],
) -> (Vec<f64>, DMatrix<f64>, Vec<f64>) {
    let (n, m) = (chain.dof(), task.dim());
    let mut kws = Workspace::new(chain);
    let pose = kinematics::forward_kinematics(chain, &mut kws, q).expect("valid");
    let rows = chain.task_rows(task).expect("planar task");
    let mut xa: Vec<f64> = rows.rows().iter().map(|&r| pose[r]).collect();
    let mut xi = vec![0.0; n - m];
    let mut nm = DMatrix::zeros(n - m, n);
    let mut cws = c.workspace();
    c.value_and_jacobian(&mut cws, q, &mut xi, &mut nm)
        .expect("valid");
    xa.extend(&xi);
    let mut j = DMatrix::zeros(m, n);
    kinematics::task_jacobian(chain, &mut kws, q, task, &mut j).expect("valid");
    let mut ja = DMatrix::zeros(n, n);
    ja.view_mut((0, 0), (m, n)).copy_from(&j);
    ja.view_mut((m, 0), (n - m, n)).copy_from(&nm);
    let jdqd = kinematics::jacobian_dot_times_qdot(chain, &mut kws, q, qd).expect("valid");
    let mut bias: Vec<f64> = rows.rows().iter().map(|&r| jdqd[r]).collect();
    let mut ndq = vec![0.0; n - m];
    c.jacobian_dot_times(&mut cws, q, qd, &mut ndq)
        .expect("valid");
    bias.extend(&ndq);
    (xa, ja, bias)
}

fn check_exact_tracking<C: SelfMotionCoordinates + Clone>(
    chain: &PlanarChain,
    task: &str,
    coords: C,
    seed: u64,
) {
    for velocity in [FeedforwardVelocity::Measured, FeedforwardVelocity::Desired] {
        check_exact_tracking_with(chain, task, coords.clone(), seed, velocity);
    }
}

fn check_exact_tracking_with<C: SelfMotionCoordinates + Clone>(
    chain: &PlanarChain,
    task: &str,
    coords: C,
    seed: u64,
    velocity: FeedforwardVelocity,
) {
    let task = Task::parse(task).expect("task");
    let n = chain.dof();
    let gains = Gains::uniform(40.0, 0.7, n).expect("ok");
    let mut config = FeedforwardConfig::new(task, gains);
    config.velocity = velocity;
    let ctl = FeedforwardController::new(chain, coords.clone(), config).expect("ok");
    let mut ws = ctl.workspace();
    let mut pws = Workspace::new(chain);
    let mut r = rng(seed);
    let mut checked = 0;
    for _ in 0..100 {
        let q = uniform(&mut r, n, -2.5, 2.5);
        let qd = uniform(&mut r, n, -2.0, 2.0);
        let x_d_ddot = uniform(&mut r, n, -3.0, 3.0);
        let (xa, ja, bias) = augmented_state(chain, &task, &coords, &q, &qd);
        let xad: Vec<f64> = (&ja * nalgebra::DVector::from_column_slice(&qd))
            .iter()
            .copied()
            .collect();
        let out = match ctl.torque(&mut ws, &q, &qd, &xa, &xad, &x_d_ddot) {
            Ok(o) => o.clone(),
            Err(OsmcError::Singular { .. }) => continue,
            Err(e) => panic!("{e}"),
        };
        checked += 1;
        assert!(
            out.f_fb.iter().all(|f| f.abs() < 1e-9),
            "feedback on the trajectory: {:?}",
            out.f_fb
        );
        for k in 0..n {
            assert!(
                (out.qd_d[k] - qd[k]).abs() < 1e-9 * (1.0 + qd[k].abs()),
                "q̇_d = J_a⁻¹ ẋ_d"
            );
        }
        let qdd = dynamics::forward_dynamics(chain, &mut pws, &q, &qd, &out.tau)
            .expect("plant")
            .clone();
        for i in 0..n {
            let xdd = (0..n).map(|k| ja[(i, k)] * qdd[k]).sum::<f64>() + bias[i];
            assert!(
                (xdd - x_d_ddot[i]).abs()
                    < TRACKING_IDENTITY_TOL
                        * (1.0 + out.f_ff.iter().fold(0.0, |a: f64, b| a.max(b.abs()))),
                "coordinate {i}: ẍ = {xdd} vs ẍ_d = {}",
                x_d_ddot[i]
            );
        }
        // Polarised Ṅ(q, q̇) q̇_d equals Ṅ q̇ here because q̇_d = q̇.
        for i in 0..n {
            assert!((out.ja_dot_qd_d[i] - bias[i]).abs() < 1e-9 * (1.0 + bias[i].abs()));
        }
    }
    assert!(checked > 80, "only {checked} regular samples");
}

#[test]
fn feedforward_tracks_exactly_on_the_trajectory() {
    let c2 = PlanarChain::thesis(2).expect("valid");
    check_exact_tracking(&c2, "phi", TwoLinkInverseMassPhi::new(&c2).expect("ok"), 71);
    let c3 = PlanarChain::thesis(3).expect("valid");
    check_exact_tracking(&c3, "x", JointSubset::new(3, &[1, 2]).expect("ok"), 72);
    // A random tanh network: non-zero Ṅ, so the polarised Ṅ(q, q̇) q̇_d is exercised.
    let mlp = Mlp::random(&[3, 16, 16, 2], 7).expect("valid sizes");
    check_exact_tracking(&c3, "x", mlp, 74);
}

#[test]
fn ja_dot_times_desired_velocity_matches_finite_differences() {
    // J̇_a(q, q̇) q̇_d = d/dt J_a(q + t q̇)|₀ q̇_d, with q̇_d ≠ q̇ (exercises polarisation).
    let chain = PlanarChain::thesis(2).expect("valid");
    let coords = TwoLinkInverseMassPhi::new(&chain).expect("ok");
    check_ja_dot(&chain, Task::parse("phi").expect("task"), coords, 73);
    let chain3 = PlanarChain::thesis(3).expect("valid");
    let mlp = Mlp::random(&[3, 16, 16, 2], 8).expect("ok");
    check_ja_dot(&chain3, Task::parse("x").expect("task"), mlp, 75);
}

fn check_ja_dot<C: SelfMotionCoordinates>(chain: &PlanarChain, task: Task, coords: C, seed: u64) {
    let n = chain.dof();
    let gains = Gains::uniform(10.0, 0.7, n).expect("ok");
    let ctl =
        FeedforwardController::new(chain, coords, FeedforwardConfig::new(task, gains)).expect("ok");
    let mut ws = ctl.workspace();
    let mut r = rng(seed);
    let mut checked = 0;
    for _ in 0..50 {
        let q = uniform(&mut r, n, -2.5, 2.5);
        let qd = uniform(&mut r, n, -2.0, 2.0);
        let xad = uniform(&mut r, n, -1.0, 1.0);
        let out = match ctl.torque(&mut ws, &q, &qd, &vec![0.0; n], &xad, &vec![0.0; n]) {
            Ok(o) => o.clone(),
            Err(OsmcError::Singular { .. }) => continue,
            Err(e) => panic!("{e}"),
        };
        checked += 1;
        let qp: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a + FD_STEP * b).collect();
        let qm: Vec<f64> = q.iter().zip(&qd).map(|(a, b)| a - FD_STEP * b).collect();
        let (_, jp, _) = augmented_state(chain, &task, ctl.coords(), &qp, &qd);
        let (_, jm, _) = augmented_state(chain, &task, ctl.coords(), &qm, &qd);
        let jdot = (jp - jm) / (2.0 * FD_STEP);
        let want = &jdot * nalgebra::DVector::from_column_slice(&out.qd_d);
        for i in 0..n {
            assert!(
                (out.ja_dot_qd_d[i] - want[i]).abs() < FD_TOL * (1.0 + want[i].abs()),
                "{} vs {}",
                out.ja_dot_qd_d[i],
                want[i]
            );
        }
    }
    assert!(checked > 40, "only {checked} regular samples");
}

/// Max |f_a(q) − x_d| while following prefiltered steps, with or without feed-forward.
fn prefiltered_tracking(with_feedforward: bool) -> (f64, f64) {
    let chain = PlanarChain::thesis(2).expect("valid");
    let task = Task::parse("phi").expect("task");
    let coords = TwoLinkInverseMassPhi::new(&chain).expect("ok");
    let gains = Gains::uniform(30.0, 0.7, 2).expect("ok");
    let ff =
        FeedforwardController::new(&chain, coords, FeedforwardConfig::new(task, gains.clone()))
            .expect("ok");
    let fb = AugmentedImpedance::new(&chain, coords, AugmentedImpedanceConfig::new(task, gains))
        .expect("ok");
    let (mut ffws, mut fbws) = (ff.workspace(), fb.workspace());
    let filter = Prefilter::thesis(2).expect("ok");
    let q0 = [0.3, 0.9];
    let (xa0, _, _) = augmented_state(&chain, &task, &coords, &q0, &[0.0, 0.0]);
    let input = [xa0[0] + 0.3, xa0[1] - 0.4];
    // Stacked state: q (2), q̇ (2), prefilter [x_d; ẋ_d] (4).
    let mut s = vec![q0[0], q0[1], 0.0, 0.0, xa0[0], xa0[1], 0.0, 0.0];
    let mut pws = Workspace::new(&chain);
    let mut field = |s: &[f64]| -> Vec<f64> {
        let (q, qd, pf) = (&s[..2], &s[2..4], &s[4..]);
        let (mut xd, mut vd, mut ad) = ([0.0; 2], [0.0; 2], [0.0; 2]);
        filter
            .desired(pf, &input, &mut xd, &mut vd, &mut ad)
            .expect("ok");
        let tau = if with_feedforward {
            ff.torque(&mut ffws, q, qd, &xd, &vd, &ad)
                .expect("regular")
                .tau
                .clone()
        } else {
            fb.torque(&mut fbws, q, qd, &xd[..1], &xd[1..])
                .expect("regular")
                .tau
                .clone()
        };
        let mut ds = plant(&chain, &mut pws, q, qd, &tau);
        let mut dpf = [0.0; 4];
        filter.derivative(pf, &input, &mut dpf).expect("ok");
        ds.extend(dpf);
        ds
    };
    let dt = 1e-3;
    let (mut err, mut travel): (f64, f64) = (0.0, 0.0);
    for _ in 0..2000 {
        let add = |s: &[f64], k: &[f64], h: f64| -> Vec<f64> {
            s.iter().zip(k).map(|(a, b)| a + h * b).collect()
        };
        let k1 = field(&s);
        let k2 = field(&add(&s, &k1, 0.5 * dt));
        let k3 = field(&add(&s, &k2, 0.5 * dt));
        let k4 = field(&add(&s, &k3, dt));
        for i in 0..s.len() {
            s[i] += dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        let (xa, _, _) = augmented_state(&chain, &task, &coords, &s[..2], &s[2..4]);
        for i in 0..2 {
            err = err.max((xa[i] - s[4 + i]).abs());
            travel = travel.max((xa[i] - xa0[i]).abs());
        }
    }
    (err, travel)
}

#[test]
fn feedforward_follows_prefiltered_steps() {
    let (err_ff, travel) = prefiltered_tracking(true);
    let (err_fb, _) = prefiltered_tracking(false);
    eprintln!(
        "tracking error: feed-forward {err_ff:.3e}, feedback only {err_fb:.3e}, travel {travel:.3}"
    );
    assert!(travel > 0.35, "the trajectory must move: {travel}");
    // Starting on the trajectory, feed-forward leaves only integration error.
    assert!(err_ff < 1e-6, "feed-forward tracking error {err_ff:e}");
    assert!(err_fb > 1e3 * err_ff, "feedback alone lags: {err_fb:e}");
}

#[test]
fn singular_and_bad_inputs_are_refused() {
    let chain = PlanarChain::thesis(2).expect("valid");
    let task = Task::parse("x").expect("task");
    let ctl = FeedforwardController::new(
        &chain,
        JointSubset::new(2, &[1]).expect("ok"),
        FeedforwardConfig::new(task, Gains::uniform(10.0, 0.7, 2).expect("ok")),
    )
    .expect("ok");
    let mut ws = ctl.workspace();
    let z = [0.0, 0.0];
    assert!(matches!(
        ctl.torque(&mut ws, &z, &z, &z, &z, &z),
        Err(OsmcError::Singular { .. })
    ));
    assert!(matches!(
        ctl.torque(&mut ws, &[0.3, 0.2], &z, &z, &z, &[0.0]),
        Err(OsmcError::DimensionMismatch { .. })
    ));
    assert!(ctl.torque(&mut ws, &[0.3, 0.2], &z, &z, &z, &z).is_ok());
    assert!(
        FeedforwardController::new(
            &chain,
            JointSubset::new(2, &[1]).expect("ok"),
            FeedforwardConfig::new(task, Gains::uniform(10.0, 0.7, 1).expect("ok"))
        )
        .is_err()
    );
}
