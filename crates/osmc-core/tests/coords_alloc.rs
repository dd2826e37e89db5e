//! The MLP coordinates allocate nothing per call once their workspace exists: a counting
//! global allocator (counting per thread, so other test threads cannot interfere) watches
//! `value`, `value_and_jacobian` (both accumulation orders) and `jacobian_dot_times`.

use nalgebra::DMatrix;
use osmc_core::coords::{Accumulation, Mlp, Normalisation, SelfMotionCoordinates};

use crate::counting_alloc::allocations;

#[test]
fn the_counter_sees_allocations() {
    let before = allocations();
    let v = std::hint::black_box(vec![1.0_f64; 100]);
    assert!(allocations() > before, "the counting allocator must count");
    drop(v);
}

#[test]
fn evaluations_allocate_nothing_after_the_workspace_exists() {
    // The thesis's sizes, both shapes (r < n: reverse; n ≤ r: forward), with normalisation.
    for sizes in [
        vec![3, 512, 256, 2],
        vec![4, 1024, 512, 2],
        vec![2, 64, 5],
        vec![3, 40, 30, 20, 1],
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
        let mut ws = mlp.workspace();
        let q: Vec<f64> = (0..n).map(|i| 0.3 * i as f64 - 0.5).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.2 - 0.1 * i as f64).collect();
        let mut phi = vec![0.0; r];
        let mut jac = DMatrix::zeros(r, n);
        let mut ndot = vec![0.0; r];
        let mut rate = DMatrix::zeros(r, n);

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
            mlp.value_jacobian_and_rate(&mut ws, &q, &qd, &mut phi, &mut jac, &mut rate)
                .expect("valid");
        }
        let during = allocations() - before;
        assert_eq!(
            during, 0,
            "{sizes:?}: {during} allocations in 18 evaluations"
        );
        assert!(jac.norm() > 0.0 && ndot.iter().any(|x| *x != 0.0));
    }
}
