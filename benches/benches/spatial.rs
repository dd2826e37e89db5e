//! Spatial-chain kinematics and dynamics on the shipped 7-DoF arms (Franka Panda, xArm7):
//! frame pose, frame Jacobian, CRBA-equivalent mass matrix, Coriolis matrix, gravity, RNEA
//! and forward dynamics (issue goals: M ≤ 0.5 µs, RNEA ≤ 0.3 µs). Pinocchio's figures for
//! the same arms come from `benches/python/bench_spatial.py`, run beside this one.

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
}

criterion_group!(benches, bench);
criterion_main!(benches);
