//! Spatial-chain kinematics and dynamics on the shipped 7-DoF arms (Franka Panda, xArm7):
//! frame pose, frame Jacobian, mass matrix (CRBA, and the body-Jacobian route it replaced as
//! the baseline), Coriolis matrix, gravity, RNEA
//! and forward dynamics (goals: M ≤ 0.5 µs, RNEA ≤ 0.3 µs). Pinocchio's figures for
//! the same arms come from `benches/python/bench_spatial.py`, run beside this one. Also the
//! full augmented impedance step on the Panda with the shipped pose model
//! (`models/panda_pose_inverse_mass`, 6-D pose task, r = 1; goal ≤ 20 µs), with the
//! network in f64 and in f32, beside the bare φ + N of the same network.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use osmc_core::spatial::{SpatialWorkspace, dynamics as sd, kinematics as sk, urdf};
use std::hint::black_box;
use std::path::Path;

fn bench(c: &mut Criterion) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models/urdf");
    let mut g = c.benchmark_group("spatial");
    for (name, file, tip) in [
        ("panda", "panda.urdf", "panda_hand_tcp"),
        ("xarm7", "xarm7.urdf", "link_eef"),
    ] {
        let arm = urdf::load_spatial_urdf(&root.join(file), Some(tip)).expect("shipped URDF");
        let mut ws = SpatialWorkspace::new(&arm);
        let q = [0.3, -0.4, 0.2, -1.9, 0.1, 1.6, 0.5];
        let qd = [0.2, -0.3, 0.4, 0.1, -0.5, 0.3, 0.2];
        let qdd = [0.1; 7];
        g.bench_function(BenchmarkId::new("frame_pose", name), |b| {
            b.iter(|| black_box(sk::frame_pose(&arm, &mut ws, black_box(&q)).is_ok()))
        });
        g.bench_function(BenchmarkId::new("jacobian", name), |b| {
            b.iter(|| black_box(sk::jacobian(&arm, &mut ws, black_box(&q)).is_ok()))
        });
        g.bench_function(BenchmarkId::new("mass_matrix", name), |b| {
            b.iter(|| black_box(sd::mass_matrix(&arm, &mut ws, black_box(&q)).is_ok()))
        });
        // The O(n³) body-Jacobian route M used before the CRBA: the in-run baseline.
        g.bench_function(BenchmarkId::new("mass_matrix_body_jacobians", name), |b| {
            b.iter(|| {
                black_box(sd::mass_matrix_body_jacobians(&arm, &mut ws, black_box(&q)).is_ok())
            })
        });
        g.bench_function(BenchmarkId::new("coriolis", name), |b| {
            b.iter(|| black_box(sd::coriolis_matrix(&arm, &mut ws, black_box(&q), &qd).is_ok()))
        });
        g.bench_function(BenchmarkId::new("gravity", name), |b| {
            b.iter(|| black_box(sd::gravity_torques(&arm, &mut ws, black_box(&q)).is_ok()))
        });
        g.bench_function(BenchmarkId::new("rnea", name), |b| {
            b.iter(|| black_box(sd::rnea(&arm, &mut ws, black_box(&q), &qd, &qdd).is_ok()))
        });
        g.bench_function(BenchmarkId::new("forward_dynamics", name), |b| {
            b.iter(|| {
                black_box(sd::forward_dynamics(&arm, &mut ws, black_box(&q), &qd, &qdd).is_ok())
            })
        });
    }
    g.finish();
    bench_panda_controller(c);
    bench_panda_nullspace_controllers(c);
}

/// Every controller of the 7-DoF null-space comparison on the Panda (pose task), one
/// `Controller::step` through the registry, as the simulator and Python call it.
fn bench_panda_nullspace_controllers(c: &mut Criterion) {
    use osmc_core::control::{self, ControllerSpec, Setpoint, State};
    use osmc_core::coords::{Coordinates, load_weights};
    use osmc_core::spatial::SwivelAngle;
    use osmc_core::{RobotModel, Task};
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    let arm = urdf::load_spatial_urdf(&root.join("urdf/panda.urdf"), Some("panda_hand_tcp"))
        .expect("shipped URDF");
    let (mlp, _) = load_weights(root.join("panda_pose_inverse_mass/model.safetensors"))
        .expect("shipped Panda model");
    let learned = Coordinates::from(mlp);
    let swivel = Coordinates::from(SwivelAngle::seven_dof(&arm).expect("swivel"));
    let posture =
        Coordinates::from(osmc_core::coords::JointSubset::new(7, &[2]).expect("joint subset"));
    let q = [0.1, -0.3, 0.1, -2.0, 0.05, 1.8, 0.7];
    let qd = [0.2, -0.3, 0.4, 0.1, -0.5, 0.3, 0.2];
    let mut pos = vec![0.0; 7];
    arm.tip_pose(&mut arm.workspace(), &q, &mut pos[..6])
        .expect("pose");
    let zeros = [0.0; 7];
    let spec = ControllerSpec::new(Task::parse("pose").expect("pose task"))
        .with(
            "stiffness",
            vec![1500.0, 1500.0, 1500.0, 150.0, 150.0, 150.0, 20.0],
        )
        .with("damping_ratio", 0.7)
        .with("joint_gains_at", &q[..]);
    let mu = spec.clone().with("compensate_velocity", true);
    let independent = spec.clone().with("damping_design", "independent");
    let learned_f32 = learned
        .clone()
        .with_precision(osmc_core::coords::Precision::F32)
        .expect("network");
    let cases: [(&str, &str, &Coordinates, &ControllerSpec); 12] = [
        (
            "cartesian_impedance",
            "cartesian_impedance",
            &posture,
            &spec,
        ),
        ("operational_space", "operational_space", &posture, &spec),
        ("nullspace", "nullspace", &posture, &spec),
        ("projected_osmc_swivel", "projected_osmc", &swivel, &spec),
        ("projected_osmc_swivel_mu", "projected_osmc", &swivel, &mu),
        ("projected_osmc_mlp", "projected_osmc", &learned, &spec),
        ("projected_osmc_mlp_mu", "projected_osmc", &learned, &mu),
        (
            "augmented_mlp_independent",
            "augmented_impedance",
            &learned,
            &independent,
        ),
        ("augmented_mlp", "augmented_impedance", &learned, &spec),
        ("feedforward_mlp", "augmented_feedforward", &learned, &spec),
        (
            "feedforward_mlp_f32",
            "augmented_feedforward",
            &learned_f32,
            &spec,
        ),
        (
            "projected_osmc_mlp_f32_mu",
            "projected_osmc",
            &learned_f32,
            &mu,
        ),
    ];
    let mut g = c.benchmark_group("spatial/panda_nullspace_step");
    for (label, name, coords, spec) in cases {
        let reg = control::registration(name).expect("registered");
        let spec = spec.for_controller(reg);
        let mut ctl = control::build(name, &arm, Some(coords), &spec).expect("controller");
        pos[6] = 0.1;
        g.bench_function(label, |b| {
            b.iter(|| {
                ctl.step(
                    State {
                        q: black_box(&q),
                        qd: black_box(&qd),
                    },
                    Setpoint {
                        pos: &pos,
                        vel: &zeros,
                        acc: &zeros,
                    },
                )
                .expect("regular");
                black_box(ctl.output().command[0]);
            })
        });
    }
    g.finish();
}

/// The pose networks of the Panda's augmented step: the thesis-sized 7→256→128→1, a compact
/// three-layer one and the four-layer one `panda_pose_inverse_mass` ships as (random weights of
/// the same shapes, so that builds before and after a change of the shipped model time the same
/// work).
const PANDA_NETWORKS: [&[usize]; 3] = [
    &[7, 256, 128, 1],
    &[7, 48, 48, 48, 1],
    &[7, 48, 48, 48, 48, 1],
];

/// The augmented impedance step (4.27–4.29) on the Panda with a pose model of each size.
fn bench_panda_controller(c: &mut Criterion) {
    for sizes in PANDA_NETWORKS {
        bench_panda_controller_with(c, sizes);
    }
}

fn bench_panda_controller_with(c: &mut Criterion, sizes: &[usize]) {
    use nalgebra::DMatrix;
    use osmc_core::control::{AugmentedImpedance, AugmentedImpedanceConfig, Gains};
    use osmc_core::coords::{Coordinates, Mlp, SelfMotionCoordinates};
    use osmc_core::{RobotModel, Task};
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    let arm = urdf::load_spatial_urdf(&root.join("urdf/panda.urdf"), Some("panda_hand_tcp"))
        .expect("shipped URDF");
    let mlp = Mlp::random(sizes, 7).expect("valid sizes");
    let task = Task::parse("pose").expect("pose task");
    let gains = Gains::uniform(50.0, 0.7, 7).expect("gains");
    let q = [0.1, -0.3, 0.1, -2.0, 0.05, 1.8, 0.7];
    let qd = [0.2, -0.3, 0.4, 0.1, -0.5, 0.3, 0.2];
    // The set point: the pose at q, so the step is a regular one near the task.
    let mut pose = vec![0.0; 6];
    arm.tip_pose(&mut arm.workspace(), &q, &mut pose)
        .expect("pose");
    let xi_d = [0.0];
    let label = sizes
        .iter()
        .map(|s| s.to_string())
        .collect::<Vec<_>>()
        .join("-");
    let mut g = c.benchmark_group(format!("spatial/panda_pose_mlp_{label}"));
    let (n, r) = (mlp.input_dim(), mlp.output_dim());
    let mut mws = mlp.workspace();
    let (mut phi, mut jac) = (vec![0.0; r], DMatrix::zeros(r, n));
    g.bench_function("phi_and_N", |b| {
        b.iter(|| {
            mlp.value_and_jacobian(&mut mws, black_box(&q), &mut phi, &mut jac)
                .expect("valid")
        })
    });
    for (name, coords) in [
        ("augmented_step", Coordinates::from(mlp.clone())),
        (
            "augmented_step_f32",
            Coordinates::from(mlp.clone())
                .with_precision(osmc_core::coords::Precision::F32)
                .expect("network"),
        ),
    ] {
        let aug = AugmentedImpedance::new(
            &arm,
            coords,
            AugmentedImpedanceConfig::new(task, gains.clone()),
        )
        .expect("valid controller");
        let mut ws = aug.workspace();
        g.bench_function(name, |b| {
            b.iter(|| {
                black_box(
                    aug.torque(&mut ws, black_box(&q), black_box(&qd), &pose, &xi_d)
                        .expect("regular"),
                );
            })
        });
    }
    g.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
