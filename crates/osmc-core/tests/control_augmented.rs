//! Augmented impedance control (thesis eq. 4.27–4.29, 6.5): exact decoupling with the
//! closed-form orthogonal coordinate, the designed damping at rest, the acceleration
//! decomposition, and the typed errors.

use crate::control_support::{closed_loop_jacobian, modal_ratios, rk4_step, rng, uniform};
use nalgebra::DMatrix;
use osmc_core::control::{AugmentedImpedance, AugmentedImpedanceConfig, DampingStructure, Gains};
use osmc_core::coords::{JointSubset, SelfMotionCoordinates, TwoLinkInverseMassPhi};
use osmc_core::{
    OsmcError, PlanarChain, Task, Workspace,
    planar::{dynamics, kinematics},
};

/// Rounding-level coupling J M⁻¹ Nᵀ η relative to the self-motion acceleration.
const DECOUPLING_TOL: f64 = 1e-12;
/// Damping ratios and natural frequencies read off a finite-difference linearisation.
const LINEARISATION_TOL: f64 = 1e-5;
/// Identity (6.5) holds to rounding.
const DECOMPOSITION_TOL: f64 = 1e-10;
const DT: f64 = 1e-3;

fn phi_controller<C: SelfMotionCoordinates>(
    chain: &PlanarChain,
    coords: C,
    k: [f64; 2],
    zeta: [f64; 2],
) -> AugmentedImpedance<C> {
    let gains = Gains::new(&k, &zeta).expect("valid gains");
    let config = AugmentedImpedanceConfig::new(Task::parse("phi").expect("task"), gains);
    AugmentedImpedance::new(chain, coords, config).expect("valid controller")
}

fn value<C: SelfMotionCoordinates>(c: &C, q: &[f64]) -> Vec<f64> {
    let mut ws = c.workspace();
    let mut out = vec![0.0; c.output_dim()];
    c.value(&mut ws, q, &mut out).expect("valid");
    out
}

/// Initial task and self-motion accelerations after a jump Δξ in ξ_d, from rest at q0.
fn initial_accelerations<C: SelfMotionCoordinates>(
    chain: &PlanarChain,
    ctl: &AugmentedImpedance<C>,
    q0: &[f64],
    dxi: f64,
) -> (f64, f64) {
    let x0 = q0.iter().sum::<f64>();
    let xi0 = value(ctl.coords(), q0)[0];
    let mut ws = ctl.workspace();
    let tau = ctl
        .torque(&mut ws, q0, &[0.0, 0.0], &[x0], &[xi0 + dxi])
        .expect("regular")
        .tau
        .clone();
    let mut pws = Workspace::new(chain);
    let qdd = dynamics::forward_dynamics(chain, &mut pws, q0, &[0.0, 0.0], &tau)
        .expect("plant")
        .clone();
    let xdd = qdd[0] + qdd[1]; // J = [1 1], J̇ = 0 for "phi"
    let nm = ws.augmented_jacobian().row(1).clone_owned();
    let xidd = nm[0] * qdd[0] + nm[1] * qdd[1]; // q̇ = 0: ξ̈ = N q̈
    (xdd, xidd)
}

/// Largest |x − x_d| during the step response to a jump Δξ, and the ξ travel.
fn step_response<C: SelfMotionCoordinates>(
    chain: &PlanarChain,
    ctl: &AugmentedImpedance<C>,
    q0: &[f64],
    dxi: f64,
) -> (f64, f64) {
    let x0 = q0.iter().sum::<f64>();
    let xi0 = value(ctl.coords(), q0)[0];
    let mut ws = ctl.workspace();
    let mut pws = Workspace::new(chain);
    let mut s = vec![q0[0], q0[1], 0.0, 0.0];
    let mut torque = |q: &[f64], qd: &[f64]| {
        ctl.torque(&mut ws, q, qd, &[x0], &[xi0 + dxi])
            .expect("regular")
            .tau
            .clone()
    };
    let (mut dev, mut travel): (f64, f64) = (0.0, 0.0);
    for _ in 0..(1.5 / DT) as usize {
        s = rk4_step(chain, &mut pws, &s, DT, &mut torque);
        dev = dev.max((s[0] + s[1] - x0).abs());
        travel = travel.max((value(ctl.coords(), &s[..2])[0] - xi0).abs());
    }
    (dev, travel)
}

#[test]
fn closed_form_coordinate_decouples_exactly() {
    let chain = PlanarChain::thesis(2).expect("valid");
    let exact = phi_controller(
        &chain,
        TwoLinkInverseMassPhi::new(&chain).expect("ok"),
        [50.0, 50.0],
        [0.7, 0.7],
    );
    let naive = phi_controller(
        &chain,
        JointSubset::new(2, &[1]).expect("ok"),
        [50.0, 50.0],
        [0.7, 0.7],
    );
    let mut r = rng(41);
    let mut ws = exact.workspace();
    for _ in 0..100 {
        let q = uniform(&mut r, 2, -3.0, 3.0);
        let qd = uniform(&mut r, 2, -2.0, 2.0);
        let out = exact
            .torque(&mut ws, &q, &qd, &[0.1], &[0.5])
            .expect("regular")
            .clone();
        let lam = ws.inverse_augmented_mass();
        assert!(
            lam[(0, 1)].abs() < DECOUPLING_TOL * lam.norm(),
            "J M⁻¹ Nᵀ = {:e}",
            lam[(0, 1)]
        );
        assert!(out.xdd_err[0].abs() < DECOUPLING_TOL * (1.0 + out.f_a[1].abs() * lam.norm()));
        // Task "phi": J is constant, so the curvature term vanishes identically.
        assert_eq!(out.xdd_curv[0], 0.0);
    }
    // A jump in ξ_d from rest: zero initial task acceleration (to rounding) with the
    // exact coordinate, a first-order one with the naive ξ = q₂.
    let q0 = [0.4, 1.1];
    let (xdd, xidd) = initial_accelerations(&chain, &exact, &q0, 0.3);
    assert!(xidd.abs() > 1.0, "ξ must accelerate: {xidd}");
    assert!(
        xdd.abs() < DECOUPLING_TOL * xidd.abs(),
        "ẍ(0) = {xdd:e} vs ξ̈(0) = {xidd}"
    );
    let (xdd_n, xidd_n) = initial_accelerations(&chain, &naive, &q0, 0.3);
    assert!(
        xdd_n.abs() > 0.1 * xidd_n.abs(),
        "naive coupling expected: {xdd_n} vs {xidd_n}"
    );

    // Closed-loop step response: with the exact coordinate the task deviation is of
    // second order in Δξ (only Coriolis/centrifugal terms ∝ q̇² couple), so halving
    // the jump divides it by ≈ 4; with the naive coordinate it is first order (÷ 2).
    let (d1, t1) = step_response(&chain, &exact, &q0, 0.4);
    let (d2, _) = step_response(&chain, &exact, &q0, 0.2);
    let (n1, _) = step_response(&chain, &naive, &q0, 0.4);
    let (n2, _) = step_response(&chain, &naive, &q0, 0.2);
    eprintln!(
        "exact: dev {d1:.3e} / {d2:.3e} (ratio {:.2}), travel {t1:.3}; naive: {n1:.3e} / {n2:.3e} (ratio {:.2})",
        d1 / d2,
        n1 / n2
    );
    assert!(t1 > 0.35, "ξ must reach the jump: {t1}");
    assert!(
        (3.0..5.0).contains(&(d1 / d2)),
        "exact: deviation not second order: {d1:e}, {d2:e}"
    );
    assert!(
        (1.5..2.7).contains(&(n1 / n2)),
        "naive: deviation not first order: {n1:e}, {n2:e}"
    );
    assert!(d2 < 0.1 * n2, "exact {d2:e} must be far below naive {n2:e}");
}

#[test]
fn closed_loop_at_rest_has_the_designed_damping() {
    // Exact coordinate: M_a is diagonal, so each coordinate is a 1-D oscillator with
    // its own ζᵢ and ωᵢ = √(kᵢ / M_a,ii).
    let chain = PlanarChain::thesis(2).expect("valid");
    let (k, zeta) = ([40.0, 90.0], [0.3, 0.8]);
    let ctl = phi_controller(
        &chain,
        TwoLinkInverseMassPhi::new(&chain).expect("ok"),
        k,
        zeta,
    );
    let q0 = [0.2, 0.9];
    let x0 = [q0[0] + q0[1]];
    let xi0 = value(ctl.coords(), &q0);
    let mut ws = ctl.workspace();
    ctl.torque(&mut ws, &q0, &[0.0, 0.0], &x0, &xi0)
        .expect("regular");
    let ma = ws.augmented_mass().clone();
    assert!(ma[(0, 1)].abs() < 1e-12 * ma.norm());
    let mut torque = |q: &[f64], qd: &[f64]| {
        ctl.torque(&mut ws, q, qd, &x0, &xi0)
            .expect("regular")
            .tau
            .clone()
    };
    let a = closed_loop_jacobian(&chain, &[q0[0], q0[1], 0.0, 0.0], &mut torque, 1e-6);
    let modes = modal_ratios(&a);
    for (i, (&ki, &zi)) in k.iter().zip(&zeta).enumerate() {
        let w = (ki / ma[(i, i)]).sqrt();
        let hits = modes
            .iter()
            .filter(|(z, l)| {
                (z - zi).abs() < LINEARISATION_TOL && (l - w).abs() < LINEARISATION_TOL * w
            })
            .count();
        assert_eq!(
            hits, 2,
            "coordinate {i}: ζ = {zi}, ω = {w}; modes {modes:?}"
        );
    }

    // Any coordinate with scalar K and ζ: every mode has ratio ζ (damping design makes
    // M_a ẍ + D_a ẋ + K x = 0 modal in the eigenbasis of M_a).
    let chain = PlanarChain::thesis(3).expect("valid");
    let gains = Gains::uniform(60.0, 0.6, 3).expect("valid");
    let config = AugmentedImpedanceConfig::new(Task::parse("xy").expect("task"), gains);
    let ctl = AugmentedImpedance::new(&chain, JointSubset::new(3, &[2]).expect("ok"), config)
        .expect("ok");
    let q0 = [0.3, 0.8, -0.6];
    let mut kws = Workspace::new(&chain);
    let pose = kinematics::forward_kinematics(&chain, &mut kws, &q0).expect("valid");
    let (xd, xid) = ([pose[0], pose[1]], [q0[2]]);
    let mut ws = ctl.workspace();
    let mut torque = |q: &[f64], qd: &[f64]| {
        ctl.torque(&mut ws, q, qd, &xd, &xid)
            .expect("regular")
            .tau
            .clone()
    };
    let mut s = q0.to_vec();
    s.extend([0.0; 3]);
    let a = closed_loop_jacobian(&chain, &s, &mut torque, 1e-6);
    for (z, _) in modal_ratios(&a) {
        assert!((z - 0.6).abs() < LINEARISATION_TOL, "ratio {z}");
    }
}

#[test]
fn acceleration_decomposition_matches_the_plant() {
    // ẍ = M_x⁻¹ f + ẍ_err + ẍ_curv − ẍ_CC (6.5) for the plant driven by τ.
    let chain = PlanarChain::thesis(3).expect("valid");
    let task = Task::parse("xy").expect("task");
    let gains = Gains::new(&[30.0, 40.0, 5.0], &[0.7, 0.5, 1.0]).expect("valid");
    let ctl = AugmentedImpedance::new(
        &chain,
        JointSubset::new(3, &[1]).expect("ok"),
        AugmentedImpedanceConfig::new(task, gains),
    )
    .expect("ok");
    let mut ws = ctl.workspace();
    let mut pws = Workspace::new(&chain);
    let mut r = rng(43);
    for _ in 0..50 {
        let q = uniform(&mut r, 3, -2.5, 2.5);
        let qd = uniform(&mut r, 3, -2.0, 2.0);
        let out = match ctl.torque(&mut ws, &q, &qd, &[0.2, 0.3], &[0.1]) {
            Ok(o) => o.clone(),
            Err(OsmcError::Singular { .. }) => continue,
            Err(e) => panic!("{e}"),
        };
        let lam = ws.inverse_augmented_mass().clone();
        let qdd = dynamics::forward_dynamics(&chain, &mut pws, &q, &qd, &out.tau)
            .expect("plant")
            .clone();
        let j = kinematics::jacobian(&chain, &mut pws, &q)
            .expect("valid")
            .rows(0, 2)
            .clone_owned();
        let jdqd = kinematics::jacobian_dot_times_qdot(&chain, &mut pws, &q, &qd).expect("valid");
        for i in 0..2 {
            let xdd = (0..3).map(|k| j[(i, k)] * qdd[k]).sum::<f64>() + jdqd[i];
            let mxf = lam[(i, 0)] * out.f_a[0] + lam[(i, 1)] * out.f_a[1];
            let rhs = mxf + out.xdd_err[i] + out.xdd_curv[i] - out.xdd_cc[i];
            assert!(
                (xdd - rhs).abs() < DECOMPOSITION_TOL * (1.0 + xdd.abs()),
                "{xdd} vs {rhs}"
            );
            assert!((out.xdd_curv[i] - jdqd[i]).abs() < 1e-14 * (1.0 + jdqd[i].abs()));
        }
        // The naive coordinate is not orthogonal: ẍ_err is genuinely non-zero.
        assert!(out.xdd_err.iter().any(|v| v.abs() > 0.0));
    }
}

#[test]
fn singular_augmented_jacobian_is_a_typed_error() {
    // Stretched 2-link arm along x, task "x": J = [0, 0], J_a = [J; (0, 1)] singular.
    let chain = PlanarChain::thesis(2).expect("valid");
    let config = AugmentedImpedanceConfig::new(
        Task::parse("x").expect("task"),
        Gains::uniform(10.0, 0.7, 2).expect("ok"),
    );
    let ctl = AugmentedImpedance::new(
        &chain,
        JointSubset::new(2, &[1]).expect("ok"),
        config.clone(),
    )
    .expect("ok");
    let mut ws = ctl.workspace();
    let e = ctl
        .torque(&mut ws, &[0.0, 0.0], &[0.0, 0.0], &[0.5], &[0.0])
        .expect_err("singular");
    match e {
        OsmcError::Singular {
            what,
            sigma_min,
            threshold,
        } => {
            assert!(what.contains("J_a"), "{what}");
            assert!(sigma_min < 1e-12 && threshold == config.singular_threshold);
        }
        e => panic!("expected Singular, got {e}"),
    }
    // Near the singularity, below a raised threshold: still refused, with σ_min reported.
    let mut near = config.clone();
    near.singular_threshold = 1e-2;
    let ctl =
        AugmentedImpedance::new(&chain, JointSubset::new(2, &[1]).expect("ok"), near).expect("ok");
    let mut ws = ctl.workspace();
    assert!(
        matches!(ctl.torque(&mut ws, &[1e-3, 0.0], &[0.0, 0.0], &[0.5], &[0.0]), Err(OsmcError::Singular { sigma_min, .. }) if sigma_min > 0.0 && sigma_min < 1e-2)
    );
    assert!(
        ctl.torque(&mut ws, &[0.5, 0.3], &[0.0, 0.0], &[0.5], &[0.0])
            .is_ok()
    );
}

#[test]
fn bad_configuration_and_inputs_are_refused() {
    let chain = PlanarChain::thesis(3).expect("valid");
    let task = Task::parse("xy").expect("task");
    let sub = JointSubset::new(3, &[2]).expect("ok");
    let wrong_len = AugmentedImpedanceConfig::new(task, Gains::uniform(1.0, 0.7, 2).expect("ok"));
    assert!(matches!(
        AugmentedImpedance::new(&chain, sub.clone(), wrong_len),
        Err(OsmcError::DimensionMismatch { .. })
    ));
    let good = AugmentedImpedanceConfig::new(task, Gains::uniform(1.0, 0.7, 3).expect("ok"));
    let wrong_r = JointSubset::new(3, &[1, 2]).expect("ok");
    assert!(matches!(
        AugmentedImpedance::new(&chain, wrong_r, good.clone()),
        Err(OsmcError::DimensionMismatch { .. })
    ));
    let wrong_n = JointSubset::new(4, &[2]).expect("ok");
    assert!(matches!(
        AugmentedImpedance::new(&chain, wrong_n, good.clone()),
        Err(OsmcError::DimensionMismatch { .. })
    ));
    let mut bad_t = good.clone();
    bad_t.singular_threshold = f64::NAN;
    assert!(AugmentedImpedance::new(&chain, sub.clone(), bad_t).is_err());
    assert!(Gains::new(&[1.0, -1.0, 1.0], &[0.7; 3]).is_err());
    let ctl = AugmentedImpedance::new(&chain, sub, good).expect("ok");
    let mut ws = ctl.workspace();
    let q = [0.3, 0.5, 0.2];
    assert!(matches!(
        ctl.torque(&mut ws, &q, &[0.0; 3], &[0.1], &[0.0]),
        Err(OsmcError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        ctl.torque(&mut ws, &q, &[0.0, f64::NAN, 0.0], &[0.1, 0.2], &[0.0]),
        Err(OsmcError::NonFinite { .. })
    ));
    assert!(
        ctl.torque(&mut ws, &q, &[0.0; 3], &[0.1, 0.2], &[0.0])
            .is_ok()
    );
    let _ = DMatrix::<f64>::zeros(1, 1);
}

fn with_damping<C: SelfMotionCoordinates>(
    chain: &PlanarChain,
    coords: C,
    structure: DampingStructure,
) -> AugmentedImpedance<C> {
    let gains = Gains::new(&[400.0, 4.0], &[0.7, 0.7]).expect("valid gains");
    let mut config = AugmentedImpedanceConfig::new(Task::parse("phi").expect("task"), gains);
    config.damping = structure;
    AugmentedImpedance::new(chain, coords, config).expect("valid controller")
}

/// The independent design (eq. 4.20–4.24): D_a = diag(D_x, D_ξ) with each block the 1-D
/// design 2ζ√(m k) on M_x = 1/(J M⁻¹ Jᵀ) and M_ξ = 1/(N M⁻¹ Nᵀ), so the task force does not
/// depend on ξ̇ — even for coordinates far from orthogonal (ξ = q₂), where the augmented
/// design (4.28) makes it depend on ξ̇.
#[test]
fn independent_damping_keeps_the_task_force_free_of_xi_rate() {
    let chain = PlanarChain::thesis(2).expect("valid");
    let ind = with_damping(
        &chain,
        JointSubset::new(2, &[1]).expect("ok"),
        DampingStructure::Independent,
    );
    let aug = with_damping(
        &chain,
        JointSubset::new(2, &[1]).expect("ok"),
        DampingStructure::Augmented,
    );
    let (mut wi, mut wa) = (ind.workspace(), aug.workspace());
    let mut r = rng(43);
    for _ in 0..50 {
        let q = uniform(&mut r, 2, -3.0, 3.0);
        let qd = uniform(&mut r, 2, -2.0, 2.0);
        // A self-motion velocity: J = [1 1] for "phi", so J (1, −1) = 0 — ẋ unchanged, ξ̇ not.
        let qd2 = [qd[0] + 0.8, qd[1] - 0.8];
        let f = |c: &AugmentedImpedance<JointSubset>, w: &mut _, v: &[f64]| {
            c.torque(w, &q, v, &[0.1], &[0.5])
                .expect("regular")
                .f_a
                .clone()
        };
        let (fi, fi2) = (f(&ind, &mut wi, &qd), f(&ind, &mut wi, &qd2));
        assert!(
            (fi[0] - fi2[0]).abs() <= DECOUPLING_TOL * fi[0].abs().max(1.0),
            "independent: task force moved with ξ̇: {} vs {}",
            fi[0],
            fi2[0]
        );
        let d = wi.augmented_damping();
        assert_eq!((d[(0, 1)], d[(1, 0)]), (0.0, 0.0));
        let lam = wi.inverse_augmented_mass();
        let expect = [
            2.0 * 0.7 * (400.0 / lam[(0, 0)]).sqrt(),
            2.0 * 0.7 * (4.0 / lam[(1, 1)]).sqrt(),
        ];
        for i in 0..2 {
            assert!((d[(i, i)] - expect[i]).abs() <= DECOUPLING_TOL * expect[i] * 1e3);
        }
        let (fa, fa2) = (f(&aug, &mut wa, &qd), f(&aug, &mut wa, &qd2));
        assert!(
            (fa[0] - fa2[0]).abs() > 1e-3,
            "augmented: the cross damping should show with ξ = q₂"
        );
    }
}

/// With exactly orthogonal coordinates M_a = diag(M_x, M_ξ): both designs give one torque.
#[test]
fn damping_designs_agree_for_exact_coordinates() {
    let chain = PlanarChain::thesis(2).expect("valid");
    let exact = TwoLinkInverseMassPhi::new(&chain).expect("ok");
    let ind = with_damping(&chain, exact, DampingStructure::Independent);
    let aug = with_damping(&chain, exact, DampingStructure::Augmented);
    let (mut wi, mut wa) = (ind.workspace(), aug.workspace());
    let mut r = rng(44);
    for _ in 0..50 {
        let q = uniform(&mut r, 2, -3.0, 3.0);
        let qd = uniform(&mut r, 2, -2.0, 2.0);
        let ti = ind
            .torque(&mut wi, &q, &qd, &[0.1], &[0.5])
            .expect("ok")
            .tau
            .clone();
        let ta = aug
            .torque(&mut wa, &q, &qd, &[0.1], &[0.5])
            .expect("ok")
            .tau
            .clone();
        for k in 0..2 {
            assert!(
                (ti[k] - ta[k]).abs() <= 1e-9 * ta[k].abs().max(1.0),
                "{ti:?} vs {ta:?}"
            );
        }
    }
}

#[test]
fn damping_design_names_parse_and_unknown_ones_are_refused() {
    for s in [DampingStructure::Independent, DampingStructure::Augmented] {
        assert_eq!(DampingStructure::parse(s.name()).expect("known"), s);
    }
    let err = DampingStructure::parse("block")
        .expect_err("unknown")
        .to_string();
    assert!(
        err.contains("block") && err.contains("independent"),
        "{err}"
    );
}
