//! Position-level resolvers for square tracing (thesis §7.1, eq. 7.3, 7.4) and the
//! numerical inverse kinematics.

#![allow(clippy::let_unit_value)] // analytic coordinates have `()` workspaces

use crate::control_support;

use nalgebra::DMatrix;
use osmc_core::control::{
    AugmentedResolver, AugmentedResolverConfig, IkConfig, PseudoInverseResolver,
    solve_augmented_ik, solve_task_ik,
};
use osmc_core::coords::{JointSubset, SelfMotionCoordinates};
use osmc_core::{OsmcError, PlanarChain, Task, Workspace, planar::kinematics};

const STEPS_PER_SIDE: usize = 100;
const CYCLES: usize = 10;
/// IK tolerance in the config, and the check on the result.
const IK_TOL: f64 = 1e-10;

/// Target on a square of side 2a centred at c, parameter s ∈ [0, 4).
fn square(c: [f64; 2], a: f64, s: f64) -> [f64; 2] {
    let (side, t) = (s.floor() as usize % 4, s.fract());
    let corners = [[-a, -a], [a, -a], [a, a], [-a, a]];
    let (p, q) = (corners[side], corners[(side + 1) % 4]);
    [
        c[0] + p[0] + t * (q[0] - p[0]),
        c[1] + p[1] + t * (q[1] - p[1]),
    ]
}

/// Joint drift |q(after cycle k) − q(after cycle 1)|∞, k = 1..CYCLES, with the resolver
/// `step`. (Against cycle 1, not q₀: each step is linearised, so the first cycle ends
/// O(Δx²) away from q₀; an integrable resolver then repeats that cycle exactly.)
fn trace(q0: &[f64], step: impl FnMut(&[f64], [f64; 2]) -> Vec<f64>) -> Vec<f64> {
    trace_with(q0, STEPS_PER_SIDE, step)
}

fn trace_with(
    q0: &[f64],
    steps_per_side: usize,
    mut step: impl FnMut(&[f64], [f64; 2]) -> Vec<f64>,
) -> Vec<f64> {
    let (c, a) = ([0.45, 0.25], 0.1);
    let mut q = q0.to_vec();
    let mut drift = Vec::new();
    let mut first: Option<Vec<f64>> = None;
    for _ in 0..CYCLES {
        for k in 1..=4 * steps_per_side {
            let x = square(c, a, k as f64 / steps_per_side as f64);
            let dq = step(&q, x);
            for i in 0..q.len() {
                q[i] += dq[i];
            }
        }
        let reference = first.get_or_insert_with(|| q.clone());
        drift.push(
            q.iter()
                .zip(reference.iter())
                .fold(0.0, |m: f64, (a, b)| m.max((a - b).abs())),
        );
    }
    drift
}

#[test]
fn augmented_inverse_is_integrable_and_the_pseudo_inverse_is_not() {
    let chain = PlanarChain::thesis(3).expect("valid");
    let task = Task::parse("xy").expect("task");
    let cfg = IkConfig::default();
    let start = solve_task_ik(
        &chain,
        &task,
        &[0.3, 0.9, 0.8],
        &square([0.45, 0.25], 0.1, 0.0),
        &cfg,
    )
    .expect("reachable");
    let pinv = PseudoInverseResolver::with_default_threshold(&chain, task).expect("ok");
    let mut pws = pinv.workspace();
    let drift_pinv = trace(&start, |q, x| {
        pinv.toward(&mut pws, q, &x).expect("regular").dq.clone()
    });

    let coords = JointSubset::new(3, &[2]).expect("ok");
    let xi0 = [start[2]];
    let open = AugmentedResolver::new(
        &chain,
        coords.clone(),
        AugmentedResolverConfig::open_loop(task),
    )
    .expect("ok");
    let mut ows = open.workspace();
    let drift_open = trace(&start, |q, x| {
        open.toward(&mut ows, q, &x, &xi0)
            .expect("regular")
            .dq
            .clone()
    });

    let mut closed_cfg = AugmentedResolverConfig::open_loop(task);
    closed_cfg.xi_gain = 1.0;
    let closed = AugmentedResolver::new(&chain, coords, closed_cfg).expect("ok");
    let mut cws = closed.workspace();
    let drift_closed = trace(&start, |q, x| {
        closed
            .toward(&mut cws, q, &x, &xi0)
            .expect("regular")
            .dq
            .clone()
    });

    eprintln!(
        "drift after {CYCLES} cycles: pinv {:.3e}, J_a⁻¹ open {:.3e}, J_a⁻¹ closed {:.3e}",
        drift_pinv[CYCLES - 1],
        drift_open[CYCLES - 1],
        drift_closed[CYCLES - 1]
    );
    // The pseudo-inverse keeps drifting cycle after cycle (non-integrable).
    assert!(drift_pinv[CYCLES - 1] > 1e-2, "{drift_pinv:?}");
    assert!(
        drift_pinv[CYCLES - 1] > 1.5 * drift_pinv[CYCLES / 2],
        "{drift_pinv:?}"
    );
    // J_a⁻¹ returns to the same configuration every cycle. With ξ = q₃ the open loop
    // keeps ξ exactly (N Δq = 0), so both variants are exact here.
    assert!(drift_open[CYCLES - 1] < 1e-9, "{drift_open:?}");
    assert!(drift_closed[CYCLES - 1] < 1e-9, "{drift_closed:?}");
}

/// A nonlinear coordinate transversal to the self-motion of the square's region:
/// ξ = q₃ + a sin q₁ cos q₂ (a test-local implementation of the trait).
#[derive(Clone)]
struct Wavy {
    a: f64,
}

impl SelfMotionCoordinates for Wavy {
    type Workspace = ();
    fn input_dim(&self) -> usize {
        3
    }
    fn output_dim(&self) -> usize {
        1
    }
    fn workspace(&self) {}
    fn value(&self, _: &mut (), q: &[f64], phi: &mut [f64]) -> osmc_core::Result<()> {
        phi[0] = q[2] + self.a * q[0].sin() * q[1].cos();
        Ok(())
    }
    fn value_and_jacobian(
        &self,
        ws: &mut (),
        q: &[f64],
        phi: &mut [f64],
        jac: &mut DMatrix<f64>,
    ) -> osmc_core::Result<()> {
        self.value(ws, q, phi)?;
        jac[(0, 0)] = self.a * q[0].cos() * q[1].cos();
        jac[(0, 1)] = -self.a * q[0].sin() * q[1].sin();
        jac[(0, 2)] = 1.0;
        Ok(())
    }
    fn jacobian_dot_times(
        &self,
        _: &mut (),
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> osmc_core::Result<()> {
        let (s1, c1, s2, c2) = (q[0].sin(), q[0].cos(), q[1].sin(), q[1].cos());
        out[0] = self.a
            * (-s1 * c2 * qd[0] * qd[0] - 2.0 * c1 * s2 * qd[0] * qd[1] - s1 * c2 * qd[1] * qd[1]);
        Ok(())
    }
}

#[test]
fn wavy_coordinate_derivatives_match_finite_differences() {
    let c = Wavy { a: 0.4 };
    let (en, ed) = control_support::fd_check_coords(&c, &[0.3, -0.8, 0.5], &[0.7, -1.1, 0.2]);
    assert!(
        en < control_support::FD_TOL && ed < control_support::FD_TOL,
        "{en:e} {ed:e}"
    );
}

#[test]
fn nonlinear_coordinates_return_with_closed_loop_correction() {
    // A nonlinear ξ. Open loop on ξ (7.4) lets ξ creep by O(h²) per step of size h, i.e.
    // O(h) per cycle: the drift halves when the steps are halved (it vanishes for the
    // continuous, integrable flow). The pseudo-inverse drift is a property of the
    // continuous flow itself (non-integrability) and does not shrink with h. The
    // closed-loop correction on ξ returns exactly.
    let chain = PlanarChain::thesis(3).expect("valid");
    let task = Task::parse("xy").expect("task");
    let corner = square([0.45, 0.25], 0.1, 0.0);
    let start = solve_task_ik(
        &chain,
        &task,
        &[0.3, 0.9, 0.8],
        &corner,
        &IkConfig::default(),
    )
    .expect("reachable");
    let wavy = Wavy { a: 0.4 };
    let mut cws = wavy.workspace();
    let mut xi0 = [0.0];
    wavy.value(&mut cws, &start, &mut xi0).expect("valid");
    let pinv = PseudoInverseResolver::with_default_threshold(&chain, task).expect("ok");
    let mut pws = pinv.workspace();
    let open = AugmentedResolver::new(
        &chain,
        wavy.clone(),
        AugmentedResolverConfig::open_loop(task),
    )
    .expect("ok");
    let mut ows = open.workspace();
    let mut drift = |steps: usize| {
        let p = trace_with(&start, steps, |q, x| {
            pinv.toward(&mut pws, q, &x).expect("regular").dq.clone()
        });
        let o = trace_with(&start, steps, |q, x| {
            open.toward(&mut ows, q, &x, &xi0)
                .expect("regular")
                .dq
                .clone()
        });
        (p[CYCLES - 1], o[CYCLES - 1])
    };
    let (p1, o1) = drift(STEPS_PER_SIDE);
    let (p2, o2) = drift(2 * STEPS_PER_SIDE);
    eprintln!(
        "wavy ξ, drift after {CYCLES} cycles (h, h/2): pinv {p1:.3e}, {p2:.3e}; open {o1:.3e}, {o2:.3e}"
    );
    assert!(
        (1.7..2.3).contains(&(o1 / o2)),
        "open-loop drift must be O(h): {o1:e}, {o2:e}"
    );
    assert!(
        (0.8..1.25).contains(&(p1 / p2)),
        "pseudo-inverse drift must not shrink: {p1:e}, {p2:e}"
    );
    assert!(o2 < 0.1 * p2);

    let mut cfg = AugmentedResolverConfig::open_loop(task);
    cfg.xi_gain = 1.0;
    let closed = AugmentedResolver::new(&chain, wavy, cfg).expect("ok");
    let mut clws = closed.workspace();
    let drift_closed = trace(&start, |q, x| {
        closed
            .toward(&mut clws, q, &x, &xi0)
            .expect("regular")
            .dq
            .clone()
    });
    assert!(drift_closed[CYCLES - 1] < 1e-9, "{drift_closed:?}");
}

#[test]
fn delta_and_toward_agree_and_singularities_are_typed() {
    let chain = PlanarChain::thesis(3).expect("valid");
    let task = Task::parse("xy").expect("task");
    let pinv = PseudoInverseResolver::with_default_threshold(&chain, task).expect("ok");
    let mut ws = pinv.workspace();
    let q = [0.3, 0.7, -0.4];
    let mut kws = Workspace::new(&chain);
    let pose = kinematics::forward_kinematics(&chain, &mut kws, &q).expect("valid");
    let dx = [1e-3, -2e-3];
    let a = pinv.delta(&mut ws, &q, &dx).expect("regular").dq.clone();
    let b = pinv
        .toward(&mut ws, &q, &[pose[0] + dx[0], pose[1] + dx[1]])
        .expect("regular")
        .dq
        .clone();
    assert!(a.iter().zip(&b).all(|(u, v)| (u - v).abs() < 1e-12));
    // J Δq = Δx and Δq ⟂ ker J (minimum norm): Δq = Jᵀ y.
    let j = kinematics::jacobian(&chain, &mut kws, &q)
        .expect("valid")
        .rows(0, 2)
        .clone_owned();
    let jdq = &j * nalgebra::DVector::from_column_slice(&a);
    assert!((jdq[0] - dx[0]).abs() < 1e-14 && (jdq[1] - dx[1]).abs() < 1e-14);
    let e = pinv
        .delta(&mut ws, &[0.0, 0.0, 0.0], &dx)
        .expect_err("stretched arm");
    assert!(
        matches!(e, OsmcError::Singular { ref what, .. } if what == "J"),
        "{e}"
    );
    let aug = AugmentedResolver::new(
        &chain,
        JointSubset::new(3, &[2]).expect("ok"),
        AugmentedResolverConfig::open_loop(task),
    )
    .expect("ok");
    let mut aws = aug.workspace();
    let e = aug
        .delta(&mut aws, &[0.0, 0.0, 0.0], &dx, &[0.0])
        .expect_err("singular J_a");
    assert!(
        matches!(e, OsmcError::Singular { ref what, .. } if what.contains("J_a")),
        "{e}"
    );
    // Open loop on ξ: the increment leaves ξ = q₃ unchanged exactly (N Δq = 0).
    let out = aug.delta(&mut aws, &q, &dx, &[0.0]).expect("regular");
    assert!(out.dq[2].abs() < 1e-15);
    let mut bad = AugmentedResolverConfig::open_loop(task);
    bad.xi_gain = -1.0;
    assert!(AugmentedResolver::new(&chain, JointSubset::new(3, &[2]).expect("ok"), bad).is_err());
}

#[test]
fn inverse_kinematics_reaches_x0_with_a_given_xi() {
    let chain = PlanarChain::thesis(4).expect("valid");
    let task = Task::parse("xy").expect("task");
    let cfg = IkConfig {
        tolerance: IK_TOL,
        ..IkConfig::default()
    };
    let x0 = [0.5, 0.5]; // the thesis's start point (§6.2)
    let mut kws = Workspace::new(&chain);
    let q = solve_task_ik(&chain, &task, &[0.5, 0.5, 0.5, 0.5], &x0, &cfg).expect("reachable");
    let p = kinematics::forward_kinematics(&chain, &mut kws, &q).expect("valid");
    assert!((p[0] - x0[0]).abs() <= IK_TOL && (p[1] - x0[1]).abs() <= IK_TOL);
    let coords = JointSubset::new(4, &[1, 3]).expect("ok");
    let xi0 = [0.9, -0.4];
    let q = solve_augmented_ik(&chain, &task, &coords, &q, &x0, &xi0, &cfg).expect("reachable");
    let p = kinematics::forward_kinematics(&chain, &mut kws, &q).expect("valid");
    assert!((p[0] - x0[0]).abs() <= IK_TOL && (p[1] - x0[1]).abs() <= IK_TOL);
    let mut cws = coords.workspace();
    let mut xi = [0.0; 2];
    coords.value(&mut cws, &q, &mut xi).expect("valid");
    assert!((xi[0] - xi0[0]).abs() <= IK_TOL && (xi[1] - xi0[1]).abs() <= IK_TOL);
    // Out of reach: a typed error with the residual reached.
    let e = solve_task_ik(&chain, &task, &[0.5; 4], &[2.0, 0.0], &cfg).expect_err("unreachable");
    match e {
        OsmcError::NotConverged {
            residual,
            tolerance,
            iterations,
            ..
        } => {
            assert!(
                residual > 0.9 && tolerance == IK_TOL && iterations == cfg.max_iterations,
                "{residual}"
            );
        }
        e => panic!("expected NotConverged, got {e}"),
    }
    let bad = IkConfig {
        damping: 0.0,
        ..cfg
    };
    assert!(matches!(
        solve_task_ik(&chain, &task, &[0.5; 4], &x0, &bad),
        Err(OsmcError::InvalidParameter { .. })
    ));
    assert!(matches!(
        solve_task_ik(&chain, &task, &[0.5; 3], &x0, &cfg),
        Err(OsmcError::DimensionMismatch { .. })
    ));
}
