//! Controller steps for the thesis's 3-DoF robot (`PlanarChain::thesis(3)`, task "x")
//! with a random tanh network as ξ = φ(q) of each size in [`NETWORKS`]: the thesis's
//! 3→512→256→2 (Table 6.1, model 5) and the compact 3→64→64→64→2 that model 5 ships as:
//!
//! * `phi_and_N` — the bare MLP value + Jacobian, the baseline of the ratios;
//! * `augmented_step` — the full augmented impedance step (4.27–4.29): kinematics, CRBA,
//!   Coriolis, gravity, φ + N, σ_min(J_a), Λ_a, damping design, torque, eq. 6.5 terms;
//! * `feedforward_step` — feed-forward + feedback (6.12), incl. two Ṅ q̇ evaluations;
//! * `feedforward_step_desired_velocity` — the same with J̇_a, C at q̇_d (one Ṅ q̇);
//! * `kinematic_step` — the first-order controller (6.2);
//! * `augmented_step_joint_subset` — the augmented step with ξ = (q₂, q₃): the controller
//!   cost without the network;
//! * `registry_augmented_step`, `registry_augmented_step_joint_subset` — the same two steps
//!   through the uniform path every front end uses: `control::build` from a spec on the
//!   run-time `Coordinates`, `Controller::step` behind a `Box<dyn Controller>`.

use criterion::{Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;
use osmc_core::control::{
    self, AugmentedImpedance, AugmentedImpedanceConfig, ControllerSpec, FeedforwardConfig,
    FeedforwardController, FeedforwardVelocity, Gains, KinematicConfig, KinematicController,
    Setpoint, State, Stiffness,
};
use osmc_core::coords::{Coordinates, JointSubset, Mlp, SelfMotionCoordinates};
use osmc_core::{PlanarChain, Task};
use std::hint::black_box;

/// The networks the steps are timed with: the thesis's and the shipped compact one.
const NETWORKS: [&[usize]; 2] = [&[3, 512, 256, 2], &[3, 64, 64, 64, 2]];

fn controllers(c: &mut Criterion) {
    for sizes in NETWORKS {
        controllers_with(c, sizes);
    }
}

fn controllers_with(c: &mut Criterion, sizes: &[usize]) {
    let chain = PlanarChain::thesis(3).expect("valid chain");
    let task = Task::parse("x").expect("valid task");
    let mlp = Mlp::random(sizes, 42).expect("valid sizes");
    let gains = Gains::uniform(50.0, 0.7, 3).expect("valid gains");
    let q = [0.4, 0.9, -0.7];
    let qd = [0.3, -0.5, 0.8];
    let (x_d, xi_d) = ([0.3], [0.1, -0.2]);

    let label = sizes
        .iter()
        .map(|s| s.to_string())
        .collect::<Vec<_>>()
        .join("-");
    let mut g = c.benchmark_group(format!("control/thesis3_x_mlp_{label}"));

    let mut mws = mlp.workspace();
    let mut phi = [0.0; 2];
    let mut jac = DMatrix::zeros(2, 3);
    g.bench_function("phi_and_N", |b| {
        b.iter(|| {
            mlp.value_and_jacobian(&mut mws, black_box(&q), &mut phi, &mut jac)
                .expect("valid");
            black_box(&jac);
        })
    });

    let aug = AugmentedImpedance::new(
        &chain,
        mlp.clone(),
        AugmentedImpedanceConfig::new(task, gains.clone()),
    )
    .expect("valid controller");
    let mut aws = aug.workspace();
    g.bench_function("augmented_step", |b| {
        b.iter(|| {
            black_box(
                aug.torque(&mut aws, black_box(&q), black_box(&qd), &x_d, &xi_d)
                    .expect("regular"),
            );
        })
    });

    let ff = FeedforwardController::new(
        &chain,
        mlp.clone(),
        FeedforwardConfig::new(task, gains.clone()),
    )
    .expect("valid controller");
    let mut fws = ff.workspace();
    let (xa_d, xa_dd, xa_ddd) = ([0.3, 0.1, -0.2], [0.1, 0.0, 0.05], [0.0, 0.2, 0.0]);
    g.bench_function("feedforward_step", |b| {
        b.iter(|| {
            black_box(
                ff.torque(
                    &mut fws,
                    black_box(&q),
                    black_box(&qd),
                    &xa_d,
                    &xa_dd,
                    &xa_ddd,
                )
                .expect("regular"),
            );
        })
    });

    // The same two steps with the network in f32 (its weights as trained) inside the f64
    // robot math: `Coordinates::with_precision`: `Precision::F32` (all f32) and `Precision::Mixed` (φ in f64), what
    // `coordinates.precision = "f32"` / `"mixed"` select.
    for (suffix, coords) in [
        (
            "f32",
            Coordinates::from(mlp.clone())
                .with_precision(osmc_core::coords::Precision::F32)
                .expect("a network"),
        ),
        (
            "mixed",
            Coordinates::from(mlp.clone())
                .with_precision(osmc_core::coords::Precision::Mixed)
                .expect("a network"),
        ),
    ] {
        let aug = AugmentedImpedance::new(
            &chain,
            coords.clone(),
            AugmentedImpedanceConfig::new(task, gains.clone()),
        )
        .expect("valid controller");
        let mut aws = aug.workspace();
        g.bench_function(format!("augmented_step_{suffix}"), |b| {
            b.iter(|| {
                black_box(
                    aug.torque(&mut aws, black_box(&q), black_box(&qd), &x_d, &xi_d)
                        .expect("regular"),
                );
            })
        });
        let ff =
            FeedforwardController::new(&chain, coords, FeedforwardConfig::new(task, gains.clone()))
                .expect("valid controller");
        let mut fws = ff.workspace();
        g.bench_function(format!("feedforward_step_{suffix}"), |b| {
            b.iter(|| {
                black_box(
                    ff.torque(
                        &mut fws,
                        black_box(&q),
                        black_box(&qd),
                        &xa_d,
                        &xa_dd,
                        &xa_ddd,
                    )
                    .expect("regular"),
                );
            })
        });
    }

    let mut desired = FeedforwardConfig::new(task, gains.clone());
    desired.velocity = FeedforwardVelocity::Desired;
    let ffd = FeedforwardController::new(&chain, mlp.clone(), desired).expect("valid controller");
    let mut fdws = ffd.workspace();
    g.bench_function("feedforward_step_desired_velocity", |b| {
        b.iter(|| {
            black_box(
                ffd.torque(
                    &mut fdws,
                    black_box(&q),
                    black_box(&qd),
                    &xa_d,
                    &xa_dd,
                    &xa_ddd,
                )
                .expect("regular"),
            );
        })
    });

    let kin = KinematicController::new(
        &chain,
        mlp.clone(),
        KinematicConfig {
            task,
            stiffness: Stiffness::uniform(2.0, 3).expect("valid"),
        },
    )
    .expect("valid controller");
    let mut kws = kin.workspace();
    g.bench_function("kinematic_step", |b| {
        b.iter(|| {
            black_box(
                kin.velocity(&mut kws, black_box(&q), &x_d, &xi_d)
                    .expect("valid"),
            );
        })
    });

    let sub = AugmentedImpedance::new(
        &chain,
        JointSubset::new(3, &[1, 2]).expect("valid"),
        AugmentedImpedanceConfig::new(task, gains),
    )
    .expect("valid controller");
    let mut sws = sub.workspace();
    g.bench_function("augmented_step_joint_subset", |b| {
        b.iter(|| {
            black_box(
                sub.torque(&mut sws, black_box(&q), black_box(&qd), &x_d, &xi_d)
                    .expect("regular"),
            );
        })
    });
    let spec = ControllerSpec::new(task)
        .with("stiffness", 50.0)
        .with("damping_ratio", 0.7);
    let pos = [x_d[0], xi_d[0], xi_d[1]];
    let zeros = [0.0; 3];
    let setpoint = Setpoint {
        pos: &pos,
        vel: &zeros,
        acc: &zeros,
    };
    for (name, coords) in [
        ("registry_augmented_step", Coordinates::from(mlp)),
        (
            "registry_augmented_step_joint_subset",
            Coordinates::analytic("joint_subset", &chain, Some(&[1, 2])).expect("valid"),
        ),
    ] {
        let mut ctl =
            control::build("augmented_impedance", &chain, Some(&coords), &spec).expect("valid");
        g.bench_function(name, |b| {
            b.iter(|| {
                ctl.step(
                    State {
                        q: black_box(&q),
                        qd: black_box(&qd),
                    },
                    setpoint,
                )
                .expect("regular");
                black_box(ctl.output().command);
            })
        });
    }
    g.finish();
}

criterion_group!(benches, controllers);
criterion_main!(benches);
