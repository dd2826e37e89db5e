//! The f32 evaluation of the MLP coordinates allocates nothing per call once its workspace
//! exists (the f32 case of `coords_alloc.rs`, same counting allocator — a test binary has
//! one global allocator, hence the separate file): `value`, `value_and_jacobian` (both
//! accumulation orders) and `jacobian_dot_times`, directly and through `Coordinates`.

use nalgebra::DMatrix;
use osmc_core::coords::{Accumulation, Coordinates, Mlp, Normalisation, SelfMotionCoordinates};

use crate::counting_alloc::allocations;

#[test]
fn the_counter_sees_allocations() {
    let before = allocations();
    let v = std::hint::black_box(vec![1.0_f32; 100]);
    assert!(allocations() > before, "the counting allocator must count");
    drop(v);
}

#[test]
fn f32_evaluations_allocate_nothing_after_the_workspace_exists() {
    // The thesis's sizes, both shapes (r < n: reverse; n ≤ r: forward), with normalisation.
    for sizes in [
        vec![3, 512, 256, 2],
        vec![4, 1024, 512, 2],
        vec![2, 64, 5],
        vec![3, 40, 30, 20, 1],
        vec![7, 64, 32, 1],
    ] {
        let n = sizes[0];
        let r = sizes[sizes.len() - 1];
        let mlp = Mlp::random(&sizes, 7)
            .expect("valid")
            .with_normalisation(Some(Normalisation {
                offset: vec![0.1; n],
                scale: vec![0.9; n],
            }))
            .expect("valid");
        let coords = Coordinates::from(mlp.clone());
        let mut ws = mlp.workspace_in::<f32>();
        let mut cws = SelfMotionCoordinates::<f32>::workspace(&coords);
        let q: Vec<f32> = (0..n).map(|i| 0.3 * i as f32 - 0.5).collect();
        let qd: Vec<f32> = (0..n).map(|i| 0.2 - 0.1 * i as f32).collect();
        let mut phi = vec![0.0f32; r];
        let mut jac = DMatrix::<f32>::zeros(r, n);
        let mut ndot = vec![0.0f32; r];

        let before = allocations();
        for _ in 0..3 {
            mlp.value(&mut ws, &q, &mut phi).expect("valid");
            mlp.value_and_jacobian(&mut ws, &q, &mut phi, &mut jac)
                .expect("valid");
            for mode in [Accumulation::Forward, Accumulation::Reverse] {
                mlp.value_and_jacobian_with(&mut ws, &q, &mut phi, &mut jac, mode)
                    .expect("valid");
            }
            mlp.jacobian_dot_times(&mut ws, &q, &qd, &mut ndot)
                .expect("valid");
            coords
                .value_and_jacobian(&mut cws, &q, &mut phi, &mut jac)
                .expect("valid");
            coords
                .jacobian_dot_times(&mut cws, &q, &qd, &mut ndot)
                .expect("valid");
        }
        let during = allocations() - before;
        assert_eq!(
            during, 0,
            "{sizes:?}: {during} allocations in 21 f32 evaluations"
        );
        assert!(jac.norm() > 0.0 && ndot.iter().any(|x| *x != 0.0));
    }
}

/// The f32 network inside the f64 pipeline (`Precision::F32`) rounds in and widens out
/// without allocating, and agrees with the f64 evaluation to the f32 network's accuracy.
#[test]
fn widened_f32_coordinates_allocate_nothing_and_agree_with_f64() {
    let mlp = Mlp::random(&[3, 64, 32, 2], 5).expect("mlp");
    let c64 = Coordinates::from(mlp);
    let c32 = c64
        .clone()
        .with_precision(osmc_core::coords::Precision::F32)
        .expect("a network");
    assert_eq!(c32.precision(), osmc_core::coords::Precision::F32);
    let (mut w64, mut w32) = (
        SelfMotionCoordinates::<f64>::workspace(&c64),
        SelfMotionCoordinates::<f64>::workspace(&c32),
    );
    let (q, qd) = ([0.3, -0.7, 1.1], [0.5, 0.2, -0.4]);
    let (mut p64, mut p32) = ([0.0; 2], [0.0; 2]);
    let (mut n64, mut n32) = (DMatrix::zeros(2, 3), DMatrix::zeros(2, 3));
    let (mut d64, mut d32) = ([0.0; 2], [0.0; 2]);
    c64.value_and_jacobian(&mut w64, &q, &mut p64, &mut n64)
        .expect("f64");
    c64.jacobian_dot_times(&mut w64, &q, &qd, &mut d64)
        .expect("f64");
    c32.value_and_jacobian(&mut w32, &q, &mut p32, &mut n32)
        .expect("warm-up");
    let before = allocations();
    for _ in 0..10 {
        c32.value(&mut w32, &q, &mut p32).expect("f32 φ");
        c32.value_and_jacobian(&mut w32, &q, &mut p32, &mut n32)
            .expect("f32 φ, N");
        c32.jacobian_dot_times(&mut w32, &q, &qd, &mut d32)
            .expect("f32 Ṅq̇");
    }
    assert_eq!(
        allocations() - before,
        0,
        "the widened evaluation allocated"
    );
    let rel = |a: &[f64], b: &[f64]| {
        let scale = b.iter().fold(1e-3f64, |s, x| s.max(x.abs()));
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
            / scale
    };
    // f32 accumulation over 64 and 32 products: well inside 1e-5 of the output scale.
    assert!(rel(&p32, &p64) < 1e-5 && rel(n32.as_slice(), n64.as_slice()) < 1e-5);
    assert!(rel(&d32, &d64) < 1e-5);
    assert!(p32 != p64, "the f32 path must actually run in f32");
    let subset = Coordinates::from(osmc_core::coords::JointSubset::new(3, &[1]).expect("subset"));
    assert!(
        subset
            .with_precision(osmc_core::coords::Precision::F32)
            .is_err(),
        "analytic coordinates stay f64"
    );
}
