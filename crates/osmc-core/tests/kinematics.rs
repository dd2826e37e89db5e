//! Kinematics against finite differences and against their own definitions.

use crate::common::*;
use nalgebra::{DMatrix, DVector};
use osmc_core::{OsmcError, Task, Workspace, planar::kinematics as kin};

/// Finite-difference agreement of analytic Jacobians (FD error ≈ h² ≈ 1e-10).
const FD_TOL: f64 = 1e-8;
/// Agreement of two analytic routes to the same quantity.
const EXACT_TOL: f64 = 1e-12;

#[test]
fn jacobian_matches_finite_differences_of_fk() {
    let mut r = rng(1);
    for n in [1, 2, 3, 4, 7, 16] {
        for placed in [false, true] {
            let chain = if placed {
                random_placed_chain(&mut r, n)
            } else {
                random_chain(&mut r, n)
            };
            let mut ws = Workspace::new(&chain);
            for _ in 0..5 {
                let q = random_vec(&mut r, n, 3.0);
                let j = kin::jacobian(&chain, &mut ws, &q).expect("J").clone();
                let mut w2 = Workspace::new(&chain);
                for k in 0..n {
                    let col = fd_matrix(
                        &mut |x| {
                            let f = kin::forward_kinematics(&chain, &mut w2, x).expect("f");
                            DMatrix::from_column_slice(3, 1, &f)
                        },
                        &q,
                        &unit(n, k),
                    );
                    let err = (col - j.column(k)).amax();
                    assert!(err < FD_TOL, "n={n} placed={placed} column {k}: {err:e}");
                }
            }
        }
    }
}

#[test]
fn jacobian_dot_matches_finite_differences_along_qdot() {
    let mut r = rng(2);
    for n in [2, 3, 4, 7] {
        for placed in [false, true] {
            let chain = if placed {
                random_placed_chain(&mut r, n)
            } else {
                random_chain(&mut r, n)
            };
            let mut ws = Workspace::new(&chain);
            let mut w2 = Workspace::new(&chain);
            for _ in 0..5 {
                let q = random_vec(&mut r, n, 3.0);
                let qd = random_vec(&mut r, n, 2.0);
                let jd = kin::jacobian_dot(&chain, &mut ws, &q, &qd)
                    .expect("Jdot")
                    .clone();
                let fd = fd_matrix(
                    &mut |x| kin::jacobian(&chain, &mut w2, x).expect("J").clone(),
                    &q,
                    &qd,
                );
                let err = rel_err(&jd, &fd);
                assert!(err < FD_TOL, "n={n}: {err:e}");
                // J̇q̇ in O(n) equals the product.
                let jdqd = kin::jacobian_dot_times_qdot(&chain, &mut ws, &q, &qd).expect("Jdot qd");
                let prod = &jd * DVector::from_column_slice(&qd);
                for i in 0..3 {
                    assert!((jdqd[i] - prod[i]).abs() < EXACT_TOL, "row {i}");
                }
            }
        }
    }
}

#[test]
fn fk_of_appendix_b_by_chained_transforms() {
    // Thesis eq. B.1–B.3: T = Π [[cos qᵢ, −sin qᵢ, lᵢ cos qᵢ], [sin qᵢ, cos qᵢ, lᵢ sin qᵢ], [0, 0, 1]].
    let mut r = rng(3);
    let chain = random_chain(&mut r, 5);
    let mut ws = Workspace::new(&chain);
    let q = random_vec(&mut r, 5, 3.0);
    let mut t = nalgebra::Matrix3::<f64>::identity();
    for (qi, link) in q.iter().zip(chain.links()) {
        let (s, c) = qi.sin_cos();
        t *= nalgebra::Matrix3::new(c, -s, link.length * c, s, c, link.length * s, 0.0, 0.0, 1.0);
    }
    let f = kin::forward_kinematics(&chain, &mut ws, &q).expect("fk");
    assert!((f[0] - t[(0, 2)]).abs() < EXACT_TOL);
    assert!((f[1] - t[(1, 2)]).abs() < EXACT_TOL);
    let phi = t[(1, 0)].atan2(t[(0, 0)]);
    assert!(
        ((f[2] - phi + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI)
            .abs()
            < EXACT_TOL
    );
    let p = kin::joint_positions(&chain, &mut ws, &q).expect("positions");
    assert_eq!(p.len(), 6);
    assert_eq!(p[0], [0.0, 0.0]);
    assert!((p[5][0] - f[0]).abs() < EXACT_TOL && (p[5][1] - f[1]).abs() < EXACT_TOL);
}

#[test]
fn task_rows_are_selected_in_order() {
    let mut r = rng(4);
    let chain = random_chain(&mut r, 4);
    let mut ws = Workspace::new(&chain);
    let q = random_vec(&mut r, 4, 3.0);
    let full = kin::jacobian(&chain, &mut ws, &q).expect("J").clone();
    for (s, rows) in [
        ("x", vec![0]),
        ("yx", vec![1, 0]),
        ("phi", vec![2]),
        ("xyphi", vec![0, 1, 2]),
    ] {
        let task = Task::parse(s).expect("task");
        let mut out = DMatrix::zeros(task.dim(), 4);
        kin::task_jacobian(&chain, &mut ws, &q, &task, &mut out).expect("task J");
        for (i, &row) in rows.iter().enumerate() {
            assert_eq!(out.row(i), full.row(row), "{s}");
        }
        let mut wrong = DMatrix::zeros(task.dim() + 1, 4);
        assert!(matches!(
            kin::task_jacobian(&chain, &mut ws, &q, &task, &mut wrong),
            Err(OsmcError::DimensionMismatch { .. })
        ));
    }
}

#[test]
fn bad_input_is_an_error_not_nan() {
    let mut r = rng(5);
    let chain = random_chain(&mut r, 3);
    let mut ws = Workspace::new(&chain);
    let e = kin::forward_kinematics(&chain, &mut ws, &[0.0, f64::NAN, 0.0]).expect_err("NaN");
    assert!(
        matches!(e, OsmcError::NonFinite { ref what, index: 1, .. } if what == "q"),
        "{e}"
    );
    let e = kin::jacobian(&chain, &mut ws, &[0.0, 0.0]).expect_err("short");
    assert!(
        matches!(e, OsmcError::DimensionMismatch { ref what, .. } if what == "q"),
        "{e}"
    );
    assert!(e.to_string().contains("expected 3, got 2"), "{e}");
    let e =
        kin::jacobian_dot(&chain, &mut ws, &[0.0; 3], &[f64::INFINITY, 0.0, 0.0]).expect_err("inf");
    assert!(
        matches!(e, OsmcError::NonFinite { ref what, index: 0, .. } if what == "qd"),
        "{e}"
    );
    let other = random_chain(&mut r, 4);
    let e = kin::forward_kinematics(&other, &mut ws, &[0.0; 4])
        .expect_err("workspace of another chain");
    assert!(matches!(e, OsmcError::DimensionMismatch { .. }), "{e}");
}
