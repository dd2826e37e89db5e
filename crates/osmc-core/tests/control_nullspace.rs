//! Task impedance (3.31) and the null-space baseline (3.33): projector consistency
//! (3.21, 3.22), no task acceleration from the projected torque, designed damping, and
//! the typed errors.

use crate::control_support::{closed_loop_jacobian, modal_ratios, rng, uniform};
use nalgebra::{DMatrix, DVector};
use osmc_core::control::{
    Gains, JointImpedance, NullspaceImpedance, NullspaceImpedanceConfig, TaskImpedance,
    TaskImpedanceConfig,
};
use osmc_core::{
    OsmcError, PlanarChain, Task, Workspace,
    planar::{dynamics, kinematics},
};

/// Consistency products relative to the size of their factors: rounding level.
const CONSISTENCY_TOL: f64 = 1e-11;
/// Damping ratios read off a finite-difference linearisation.
const LINEARISATION_TOL: f64 = 1e-5;

fn baseline(chain: &PlanarChain, task: &str) -> NullspaceImpedance {
    let task = Task::parse(task).expect("task");
    let m = task.dim();
    let n = chain.dof();
    let config = NullspaceImpedanceConfig {
        task: TaskImpedanceConfig::new(task, Gains::uniform(50.0, 0.7, m).expect("ok")),
        joint: JointImpedance::new(&vec![5.0; n], &vec![0.5; n]).expect("ok"),
        compensate_velocity: false,
    };
    NullspaceImpedance::new(chain, config).expect("valid")
}

#[test]
fn projector_is_statically_and_dynamically_consistent() {
    let mut r = rng(61);
    for (n, task) in [(3, "xy"), (4, "xy"), (4, "x"), (5, "xyphi")] {
        let chain = PlanarChain::thesis(n).expect("valid");
        let ctl = baseline(&chain, task);
        let mut ws = ctl.workspace();
        let mut kws = Workspace::new(&chain);
        let t = Task::parse(task).expect("task");
        let mut checked = 0;
        for _ in 0..100 {
            let q = uniform(&mut r, n, -3.0, 3.0);
            let qd = uniform(&mut r, n, -1.0, 1.0);
            let q_d = uniform(&mut r, n, -1.0, 1.0);
            let xd = vec![0.1; t.dim()];
            match ctl.torque(&mut ws, &q, &qd, &xd, &vec![0.0; t.dim()], &q_d) {
                Ok(_) => {}
                Err(OsmcError::Singular { .. }) => continue,
                Err(e) => panic!("{e}"),
            }
            checked += 1;
            let p = ws.projector().clone();
            let jsharp_t = ws.dynamically_consistent_inverse_transpose().clone();
            // Independent J and M⁻¹ from the core.
            let mut j = DMatrix::zeros(t.dim(), n);
            kinematics::task_jacobian(&chain, &mut kws, &q, &t, &mut j).expect("valid");
            let minv = dynamics::crba(&chain, &mut kws, &q)
                .expect("valid")
                .clone()
                .try_inverse()
                .expect("spd");
            let dyn_c = &j * &minv * &p;
            let stat_c = &jsharp_t * &p;
            let scale = j.norm() * minv.norm() * p.norm();
            assert!(dyn_c.amax() < CONSISTENCY_TOL * scale, "J M⁻¹ P = {dyn_c}");
            assert!(
                stat_c.amax() < CONSISTENCY_TOL * jsharp_t.norm() * p.norm(),
                "J^M#ᵀ P = {stat_c}"
            );
            assert!(
                (&p * &p - &p).amax() < CONSISTENCY_TOL * p.norm() * p.norm(),
                "P² ≠ P"
            );
            // J^{M#} is a generalised inverse: J J^{M#} = I.
            assert!(
                (&j * jsharp_t.transpose() - DMatrix::identity(t.dim(), t.dim())).amax() < 1e-10
            );
            // Projected torque alone, at rest: no task acceleration.
            let tau_null = DVector::from_column_slice(&ws.output().tau_null);
            let g = dynamics::gravity_torques(&chain, &mut kws, &q)
                .expect("valid")
                .clone();
            let tau: Vec<f64> = (g + &tau_null).iter().copied().collect();
            let qdd = dynamics::forward_dynamics(&chain, &mut kws, &q, &vec![0.0; n], &tau)
                .expect("ok")
                .clone();
            let xdd = &j * &qdd;
            assert!(
                xdd.amax() < CONSISTENCY_TOL * (1.0 + j.norm() * qdd.norm()),
                "ẍ = {xdd}"
            );
            assert!(tau_null.amax() > 0.0);
        }
        assert!(checked > 80, "{task}: only {checked} regular samples");
    }
}

#[test]
fn task_impedance_has_the_designed_damping_at_rest() {
    // Non-redundant 2-link arm, task "xy": M_x ẍ + D ẋ + K x = 0 with scalar K, ζ has
    // every modal damping ratio ζ.
    let chain = PlanarChain::thesis(2).expect("valid");
    let config = TaskImpedanceConfig::new(
        Task::parse("xy").expect("task"),
        Gains::uniform(80.0, 0.45, 2).expect("ok"),
    );
    let ctl = TaskImpedance::new(&chain, config).expect("ok");
    let q0 = [0.4, 1.2];
    let mut kws = Workspace::new(&chain);
    let pose = kinematics::forward_kinematics(&chain, &mut kws, &q0).expect("valid");
    let xd = [pose[0], pose[1]];
    let mut ws = ctl.workspace();
    let out = ctl
        .torque(&mut ws, &q0, &[0.0, 0.0], &xd, &[0.0, 0.0])
        .expect("regular");
    assert!(out.x_error.iter().all(|e| e.abs() < 1e-15));
    // 1-D check of the design inside the controller: D = 2ζ√(M_x k) along eigen-directions
    // is covered by the modal ratios below.
    let mut torque = |q: &[f64], qd: &[f64]| {
        ctl.torque(&mut ws, q, qd, &xd, &[0.0, 0.0])
            .expect("regular")
            .tau
            .clone()
    };
    let a = closed_loop_jacobian(&chain, &[q0[0], q0[1], 0.0, 0.0], &mut torque, 1e-6);
    for (z, _) in modal_ratios(&a) {
        assert!((z - 0.45).abs() < LINEARISATION_TOL, "ratio {z}");
    }
}

#[test]
fn singular_task_jacobian_and_bad_gains_are_refused() {
    let chain = PlanarChain::thesis(2).expect("valid");
    let ctl = baseline(&chain, "xy");
    let mut ws = ctl.workspace();
    let e = ctl
        .torque(
            &mut ws,
            &[0.0, 0.0],
            &[0.0; 2],
            &[0.5, 0.0],
            &[0.0; 2],
            &[0.0; 2],
        )
        .expect_err("stretched arm");
    assert!(
        matches!(e, OsmcError::Singular { ref what, sigma_min, .. } if what == "J" && sigma_min < 1e-12),
        "{e}"
    );
    assert!(
        matches!(JointImpedance::new(&[1.0, 1.0], &[0.1, -0.1]), Err(OsmcError::InvalidParameter { ref what, index: 1, .. }) if what == "joint damping")
    );
    assert!(
        matches!(JointImpedance::new(&[1.0, 0.0], &[0.1, 0.1]), Err(OsmcError::InvalidParameter { ref what, .. }) if what == "joint stiffness")
    );
    assert!(JointImpedance::new(&[1.0], &[0.1, 0.1]).is_err());
    let task = Task::parse("xy").expect("task");
    let wrong = NullspaceImpedanceConfig {
        task: TaskImpedanceConfig::new(task, Gains::uniform(1.0, 0.7, 2).expect("ok")),
        joint: JointImpedance::new(&[1.0; 3], &[0.1; 3]).expect("ok"),
        compensate_velocity: false,
    };
    assert!(matches!(
        NullspaceImpedance::new(&chain, wrong),
        Err(OsmcError::DimensionMismatch { .. })
    ));
    let wrong = TaskImpedanceConfig::new(task, Gains::uniform(1.0, 0.7, 3).expect("ok"));
    assert!(matches!(
        TaskImpedance::new(&chain, wrong),
        Err(OsmcError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        ctl.torque(
            &mut ws,
            &[0.3, 0.4],
            &[0.0; 2],
            &[0.5, 0.0],
            &[0.0; 2],
            &[0.0]
        ),
        Err(OsmcError::DimensionMismatch { .. })
    ));
}
