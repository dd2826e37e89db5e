//! The first-order kinematic controller (thesis eq. 6.2) and its linearisation (6.3).

#![allow(clippy::let_unit_value)] // analytic coordinates have `()` workspaces

use crate::control_support::{rng, uniform};
use nalgebra::DMatrix;
use osmc_core::control::{KinematicConfig, KinematicController, Stiffness};
use osmc_core::coords::{JointDifferences, JointSubset, SelfMotionCoordinates};
use osmc_core::{OsmcError, PlanarChain, Task, Workspace, planar::kinematics};

/// Finite-difference step and tolerance for the Jacobian of q̇(q) at equilibrium.
const LIN_STEP: f64 = 1e-6;
const LIN_TOL: f64 = 1e-6;

#[test]
fn linearisation_is_negative_definite_and_is_the_true_linearisation() {
    let chain = PlanarChain::thesis(4).expect("valid");
    let task = Task::parse("xy").expect("task");
    let config = KinematicConfig {
        task,
        stiffness: Stiffness::new(&[5.0, 8.0, 2.0, 3.0]).expect("ok"),
    };
    let ctl = KinematicController::new(&chain, JointSubset::new(4, &[1, 3]).expect("ok"), config)
        .expect("ok");
    let mut ws = ctl.workspace();
    let mut kws = Workspace::new(&chain);
    let mut r = rng(51);
    let mut checked = 0;
    for _ in 0..200 {
        let q = uniform(&mut r, 4, -3.0, 3.0);
        let a = ctl.linearisation(&mut ws, &q).expect("valid").clone();
        let out = ctl
            .velocity(&mut ws, &q, &[0.0, 0.0], &[0.0, 0.0])
            .expect("valid")
            .clone();
        if out.sigma_min_ja < 1e-3 {
            continue; // rank-deficient J_a: only semi-definite there
        }
        checked += 1;
        assert!((&a - a.transpose()).amax() < 1e-12);
        let eig = a.clone().symmetric_eigen().eigenvalues;
        let kmin = 2.0;
        // λ_max(Ã) ≤ −k_min σ_min(J_a)²
        let bound = -kmin * out.sigma_min_ja.powi(2);
        assert!(
            eig.max() <= bound * (1.0 - 1e-9),
            "λ_max = {} > {bound}",
            eig.max()
        );
        // Ã is the Jacobian of q̇(q) at an equilibrium x_d = f(q), ξ_d = φ(q).
        let pose = kinematics::forward_kinematics(&chain, &mut kws, &q).expect("valid");
        let xd = [pose[0], pose[1]];
        let xid = [q[1], q[3]];
        let mut fd = DMatrix::zeros(4, 4);
        for j in 0..4 {
            let (mut qp, mut qm) = (q.clone(), q.clone());
            qp[j] += LIN_STEP;
            qm[j] -= LIN_STEP;
            let vp = ctl
                .velocity(&mut ws, &qp, &xd, &xid)
                .expect("valid")
                .qd
                .clone();
            let vm = ctl
                .velocity(&mut ws, &qm, &xd, &xid)
                .expect("valid")
                .qd
                .clone();
            for i in 0..4 {
                fd[(i, j)] = (vp[i] - vm[i]) / (2.0 * LIN_STEP);
            }
        }
        assert!(
            (&fd - &a).amax() < LIN_TOL * (1.0 + a.amax()),
            "FD {fd} vs Ã {a}"
        );
    }
    assert!(checked > 150, "too few regular samples: {checked}");
}

#[test]
fn velocity_is_the_transposed_jacobian_law() {
    // Task "phi" with joint differences: q̇ = 𝟙 k_x (x_d − Σq) + Nᵀ K_ξ (ξ_d − φ).
    let chain = PlanarChain::thesis(3).expect("valid");
    let config = KinematicConfig {
        task: Task::parse("phi").expect("task"),
        stiffness: Stiffness::new(&[2.0, 3.0, 4.0]).expect("ok"),
    };
    let coords = JointDifferences::new(3).expect("ok");
    let ctl = KinematicController::new(&chain, coords.clone(), config).expect("ok");
    let mut ws = ctl.workspace();
    let q = [0.1, 0.5, -0.3];
    let out = ctl
        .velocity(&mut ws, &q, &[1.0], &[0.2, -0.1])
        .expect("valid")
        .clone();
    let ex = 1.0 - 0.3;
    let exi = [0.2 - (0.1 - 0.5), -0.1 - (0.5 + 0.3)];
    let want = [
        2.0 * ex + 3.0 * exi[0],
        2.0 * ex - 3.0 * exi[0] + 4.0 * exi[1],
        2.0 * ex - 4.0 * exi[1],
    ];
    for i in 0..3 {
        assert!(
            (out.qd[i] - want[i]).abs() < 1e-14,
            "{:?} vs {want:?}",
            out.qd
        );
    }
    assert!((out.x_error[0] + ex).abs() < 1e-15);
    let mut cws = ctl.coords().workspace();
    let mut xi = [0.0; 2];
    ctl.coords().value(&mut cws, &q, &mut xi).expect("valid");
    assert_eq!(out.xi, xi.to_vec());
    // Bad sizes are refused.
    assert!(matches!(
        ctl.velocity(&mut ws, &q, &[1.0, 2.0], &[0.0, 0.0]),
        Err(OsmcError::DimensionMismatch { .. })
    ));
    let config = KinematicConfig {
        task: Task::parse("phi").expect("task"),
        stiffness: Stiffness::new(&[2.0, 3.0]).expect("ok"),
    };
    assert!(KinematicController::new(&chain, coords, config).is_err());
    assert!(Stiffness::new(&[1.0, 0.0]).is_err());
}
