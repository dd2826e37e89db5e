//! The MLP coordinates (thesis eq. 5.5): value against a direct evaluation, N(q) and
//! Ṅ(q, q̇) q̇ against central finite differences, forward against reverse accumulation,
//! and input validation.

use nalgebra::DMatrix;
use osmc_core::OsmcError;
use osmc_core::coords::{Accumulation, Mlp, Normalisation, SelfMotionCoordinates};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Step of the central difference for N (error ≈ h²·φ‴ + ε/h ≈ 1e-10).
const FD_STEP: f64 = 1e-5;
/// Tolerance for N against central differences of φ (relative to max(1, |N|)).
const FD_TOL_JAC: f64 = 1e-7;
/// Tolerance for Ṅq̇ against central differences of N along q̇.
const FD_TOL_NDOT: f64 = 1e-7;
/// Step of the second difference of φ along q̇ (error ≈ h² + ε/h² ≈ 1e-8).
const FD2_STEP: f64 = 1e-4;
/// Tolerance for Ṅq̇ against the second difference of φ(q + t q̇).
const FD2_TOL_NDOT: f64 = 1e-5;
/// Forward and reverse accumulation differ only by rounding.
const MODE_TOL: f64 = 1e-12;
/// The value against a direct, libm-tanh evaluation.
const DIRECT_TOL: f64 = 1e-13;

/// One random test case: a network, a state, and whether it has a normalisation.
struct Case {
    mlp: Mlp,
    q: Vec<f64>,
    qd: Vec<f64>,
    label: String,
}

fn random_cases() -> Vec<Case> {
    let mut rng = ChaCha8Rng::seed_from_u64(20261214);
    let mut cases = Vec::new();
    let mut seed = 0;
    for &n in &[2usize, 3, 4, 7] {
        for depth in 1..=3 {
            // r < n and r >= n, so both accumulation orders are the automatic choice somewhere.
            for &r in &[1usize, n - 1, n, n + 2] {
                for normalised in [false, true] {
                    seed += 1;
                    let mut sizes = vec![n];
                    for _ in 0..depth {
                        sizes.push(rng.random_range(3..40usize));
                    }
                    sizes.push(r);
                    let mut mlp = Mlp::random(&sizes, seed).expect("valid sizes");
                    if normalised {
                        let offset = (0..n).map(|_| rng.random_range(-1.0..1.0)).collect();
                        let scale = (0..n).map(|_| rng.random_range(0.3..2.0)).collect();
                        mlp = mlp
                            .with_normalisation(Some(Normalisation { offset, scale }))
                            .expect("matching normalisation");
                    }
                    let q = (0..n).map(|_| rng.random_range(-2.0..2.0)).collect();
                    let qd = (0..n).map(|_| rng.random_range(-1.5..1.5)).collect();
                    cases.push(Case {
                        mlp,
                        q,
                        qd,
                        label: format!("sizes {sizes:?}, normalised {normalised}"),
                    });
                }
            }
        }
    }
    cases
}

fn phi_at(mlp: &Mlp, ws: &mut osmc_core::coords::MlpWorkspace, q: &[f64]) -> Vec<f64> {
    let mut phi = vec![0.0; mlp.output_dim()];
    mlp.value(ws, q, &mut phi).expect("valid input");
    phi
}

fn jac_at(
    mlp: &Mlp,
    ws: &mut osmc_core::coords::MlpWorkspace,
    q: &[f64],
    mode: Accumulation,
) -> DMatrix<f64> {
    let mut phi = vec![0.0; mlp.output_dim()];
    let mut jac = DMatrix::zeros(mlp.output_dim(), mlp.input_dim());
    mlp.value_and_jacobian_with(ws, q, &mut phi, &mut jac, mode)
        .expect("valid input");
    jac
}

fn shifted(q: &[f64], dir: &[f64], t: f64) -> Vec<f64> {
    q.iter().zip(dir).map(|(a, b)| a + t * b).collect()
}

#[test]
fn case_list_covers_both_shapes() {
    let cases = random_cases();
    let wide = cases
        .iter()
        .filter(|c| c.mlp.output_dim() < c.mlp.input_dim())
        .count();
    let tall = cases.len() - wide;
    assert!(
        wide >= 20 && tall >= 20,
        "{wide} cases with r < n, {tall} with r >= n"
    );
}

#[test]
fn value_matches_a_direct_evaluation() {
    for c in random_cases() {
        let mut ws = c.mlp.workspace();
        let got = phi_at(&c.mlp, &mut ws, &c.q);
        // Direct: a = tanh(W a + b) with nalgebra and libm tanh.
        let norm = c.mlp.normalisation();
        let mut a = nalgebra::DVector::from_iterator(
            c.q.len(),
            c.q.iter().enumerate().map(|(i, &qi)| match &norm {
                Some(nm) => (qi - nm.offset[i]) * nm.scale[i],
                None => qi,
            }),
        );
        let layers = c.mlp.num_layers();
        for l in 0..layers {
            let w = c.mlp.weight(l).expect("layer");
            let w = DMatrix::from_fn(w.nrows(), w.ncols(), |i, j| w[(i, j)]);
            let b = nalgebra::DVector::from_column_slice(c.mlp.bias(l).expect("layer"));
            a = w * a + b;
            if l + 1 < layers {
                a.apply(|x| *x = x.tanh());
            }
        }
        for i in 0..a.len() {
            assert!(
                (got[i] - a[i]).abs() < DIRECT_TOL,
                "{}: φ[{i}] {} vs {}",
                c.label,
                got[i],
                a[i]
            );
        }
    }
}

#[test]
fn jacobian_matches_central_differences_in_both_orders() {
    for c in random_cases() {
        let mut ws = c.mlp.workspace();
        let (r, n) = (c.mlp.output_dim(), c.mlp.input_dim());
        let fwd = jac_at(&c.mlp, &mut ws, &c.q, Accumulation::Forward);
        let rev = jac_at(&c.mlp, &mut ws, &c.q, Accumulation::Reverse);
        for j in 0..n {
            let mut e = vec![0.0; n];
            e[j] = 1.0;
            let plus = phi_at(&c.mlp, &mut ws, &shifted(&c.q, &e, FD_STEP));
            let minus = phi_at(&c.mlp, &mut ws, &shifted(&c.q, &e, -FD_STEP));
            for i in 0..r {
                let fd = (plus[i] - minus[i]) / (2.0 * FD_STEP);
                let scale = fd.abs().max(1.0);
                assert!(
                    (fwd[(i, j)] - fd).abs() < FD_TOL_JAC * scale,
                    "{}: forward N[{i},{j}] = {} vs FD {fd}",
                    c.label,
                    fwd[(i, j)]
                );
                assert!(
                    (fwd[(i, j)] - rev[(i, j)]).abs() < MODE_TOL * scale,
                    "{}: forward N[{i},{j}] = {} vs reverse {}",
                    c.label,
                    fwd[(i, j)],
                    rev[(i, j)]
                );
            }
        }
        assert!(
            fwd.norm() > 1e-3,
            "{}: a trivial Jacobian tests nothing",
            c.label
        );
    }
}

#[test]
fn automatic_order_and_value_agree_with_explicit_ones() {
    for c in random_cases() {
        let mut ws = c.mlp.workspace();
        let (r, n) = (c.mlp.output_dim(), c.mlp.input_dim());
        let mut phi = vec![0.0; r];
        let mut jac = DMatrix::zeros(r, n);
        c.mlp
            .value_and_jacobian(&mut ws, &c.q, &mut phi, &mut jac)
            .expect("valid");
        let fwd = jac_at(&c.mlp, &mut ws, &c.q, Accumulation::Forward);
        assert!((&jac - &fwd).amax() < MODE_TOL, "{}", c.label);
        let value = phi_at(&c.mlp, &mut ws, &c.q);
        for i in 0..r {
            assert!((phi[i] - value[i]).abs() < MODE_TOL, "{}: φ[{i}]", c.label);
        }
        // φ from the reverse pass, too.
        let mut phi_rev = vec![0.0; r];
        c.mlp
            .value_and_jacobian_with(&mut ws, &c.q, &mut phi_rev, &mut jac, Accumulation::Reverse)
            .expect("valid");
        for i in 0..r {
            assert!(
                (phi_rev[i] - value[i]).abs() < MODE_TOL,
                "{}: reverse φ[{i}]",
                c.label
            );
        }
    }
}

#[test]
fn jacobian_dot_times_matches_finite_differences() {
    for c in random_cases() {
        let mut ws = c.mlp.workspace();
        let r = c.mlp.output_dim();
        let mut ndot = vec![0.0; r];
        c.mlp
            .jacobian_dot_times(&mut ws, &c.q, &c.qd, &mut ndot)
            .expect("valid");
        // Route 1: (N(q + h q̇) − N(q − h q̇)) / 2h · q̇.
        let np = jac_at(
            &c.mlp,
            &mut ws,
            &shifted(&c.q, &c.qd, FD_STEP),
            Accumulation::Auto,
        );
        let nm = jac_at(
            &c.mlp,
            &mut ws,
            &shifted(&c.q, &c.qd, -FD_STEP),
            Accumulation::Auto,
        );
        let qd = nalgebra::DVector::from_column_slice(&c.qd);
        let fd1 = (np - nm) / (2.0 * FD_STEP) * &qd;
        // Route 2: second difference of φ(q + t q̇) at t = 0.
        let pp = phi_at(&c.mlp, &mut ws, &shifted(&c.q, &c.qd, FD2_STEP));
        let p0 = phi_at(&c.mlp, &mut ws, &c.q);
        let pm = phi_at(&c.mlp, &mut ws, &shifted(&c.q, &c.qd, -FD2_STEP));
        for i in 0..r {
            let scale = ndot[i].abs().max(1.0);
            assert!(
                (ndot[i] - fd1[i]).abs() < FD_TOL_NDOT * scale,
                "{}: Ṅq̇[{i}] = {} vs FD of N {}",
                c.label,
                ndot[i],
                fd1[i]
            );
            let fd2 = (pp[i] - 2.0 * p0[i] + pm[i]) / (FD2_STEP * FD2_STEP);
            assert!(
                (ndot[i] - fd2).abs() < FD2_TOL_NDOT * scale,
                "{}: Ṅq̇[{i}] = {} vs second difference {fd2}",
                c.label,
                ndot[i]
            );
        }
        assert!(
            ndot.iter().any(|x| x.abs() > 1e-4),
            "{}: Ṅq̇ ≈ 0 tests nothing",
            c.label
        );
    }
}

#[test]
fn rate_matches_finite_differences_of_n_and_the_quadratic_form() {
    // Ṅ(q, q̇) from one sweep [a | A | Ȧ] (for every shape, wide inputs included)
    // against (N(q + h q̇) − N(q − h q̇)) / 2h, and Ṅ(q, q̇) q̇ against jacobian_dot_times;
    // φ and N as value_and_jacobian gives them.
    for c in random_cases() {
        let mut ws = c.mlp.workspace();
        let (n, r) = (c.mlp.input_dim(), c.mlp.output_dim());
        let (mut phi, mut jac, mut rate) =
            (vec![0.0; r], DMatrix::zeros(r, n), DMatrix::zeros(r, n));
        c.mlp
            .value_jacobian_and_rate(&mut ws, &c.q, &c.qd, &mut phi, &mut jac, &mut rate)
            .expect("valid");
        let np = jac_at(
            &c.mlp,
            &mut ws,
            &shifted(&c.q, &c.qd, FD_STEP),
            Accumulation::Auto,
        );
        let nm = jac_at(
            &c.mlp,
            &mut ws,
            &shifted(&c.q, &c.qd, -FD_STEP),
            Accumulation::Auto,
        );
        let fd = (np - nm) / (2.0 * FD_STEP);
        let scale = rate.amax().max(1.0);
        assert!(
            (&rate - &fd).amax() < FD_TOL_NDOT * scale,
            "{}: Ṅ(q, q̇) vs FD of N: {:.3e}",
            c.label,
            (&rate - &fd).amax()
        );
        let mut ndot = vec![0.0; r];
        c.mlp
            .jacobian_dot_times(&mut ws, &c.q, &c.qd, &mut ndot)
            .expect("valid");
        let qd = nalgebra::DVector::from_column_slice(&c.qd);
        let via_rate = &rate * &qd;
        for i in 0..r {
            assert!(
                (via_rate[i] - ndot[i]).abs() < MODE_TOL * ndot[i].abs().max(1.0) * 1e3,
                "{}: Ṅ(q, q̇) q̇ = {} vs Ṅq̇ = {}",
                c.label,
                via_rate[i],
                ndot[i]
            );
        }
        assert_eq!(phi, phi_at(&c.mlp, &mut ws, &c.q), "{}: φ", c.label);
        let j = jac_at(&c.mlp, &mut ws, &c.q, Accumulation::Auto);
        assert!(
            (&jac - &j).amax() <= MODE_TOL * j.amax().max(1.0),
            "{}: N",
            c.label
        );
        assert!(rate.amax() > 1e-4, "{}: Ṅ ≈ 0 tests nothing", c.label);
    }
}

#[test]
fn jacobian_dot_is_quadratic_in_the_velocity() {
    // Ṅ(q, c q̇) c q̇ = c² Ṅ(q, q̇) q̇, and a zero velocity gives zero.
    let mlp = Mlp::random(&[3, 17, 11, 2], 5).expect("valid");
    let mut ws = mlp.workspace();
    let q = [0.4, -1.1, 0.7];
    let qd = [0.3, 0.9, -0.5];
    let (mut a, mut b) = ([0.0; 2], [0.0; 2]);
    mlp.jacobian_dot_times(&mut ws, &q, &qd, &mut a)
        .expect("valid");
    let qd3: Vec<f64> = qd.iter().map(|x| -3.0 * x).collect();
    mlp.jacobian_dot_times(&mut ws, &q, &qd3, &mut b)
        .expect("valid");
    for i in 0..2 {
        assert!((b[i] - 9.0 * a[i]).abs() < MODE_TOL * 9.0 * a[i].abs().max(1.0));
    }
    mlp.jacobian_dot_times(&mut ws, &q, &[0.0; 3], &mut b)
        .expect("valid");
    assert_eq!(b, [0.0; 2]);
}

#[test]
fn linear_network_without_hidden_layers() {
    // L = 1: φ = W q̃ + b, N = W diag(s), Ṅq̇ = 0.
    let w = DMatrix::from_row_slice(2, 3, &[1.0, -2.0, 0.5, 0.25, 3.0, -1.0]);
    let norm = Normalisation {
        offset: vec![0.1, 0.2, 0.3],
        scale: vec![2.0, 0.5, -1.0],
    };
    let mlp = Mlp::new(vec![(w.clone(), vec![0.5, -0.5])], Some(norm.clone())).expect("valid");
    let mut ws = mlp.workspace();
    let q = [1.0, 2.0, 3.0];
    for mode in [Accumulation::Forward, Accumulation::Reverse] {
        let mut phi = [0.0; 2];
        let mut jac = DMatrix::zeros(2, 3);
        mlp.value_and_jacobian_with(&mut ws, &q, &mut phi, &mut jac, mode)
            .expect("valid");
        for i in 0..2 {
            let mut want = [0.5, -0.5][i];
            for j in 0..3 {
                want += w[(i, j)] * (q[j] - norm.offset[j]) * norm.scale[j];
                assert_eq!(jac[(i, j)], w[(i, j)] * norm.scale[j], "{mode:?}");
            }
            assert!((phi[i] - want).abs() < 1e-14, "{mode:?}");
        }
    }
    let mut ndot = [1.0; 2];
    mlp.jacobian_dot_times(&mut ws, &q, &[0.3, -0.2, 0.1], &mut ndot)
        .expect("valid");
    assert_eq!(ndot, [0.0; 2]);
}

#[test]
fn refuses_bad_inputs_with_named_errors() {
    let mlp = Mlp::random(&[3, 8, 2], 1).expect("valid");
    let mut ws = mlp.workspace();
    let mut phi = [0.0; 2];
    let mut jac = DMatrix::zeros(2, 3);
    let e = mlp
        .value(&mut ws, &[0.0; 2], &mut phi)
        .expect_err("short q");
    assert!(
        matches!(&e, OsmcError::DimensionMismatch { what, expected, got } if what == "q" && expected == "3" && got == "2"),
        "{e}"
    );
    let e = mlp
        .value(&mut ws, &[0.0, f64::NAN, 0.0], &mut phi)
        .expect_err("NaN q");
    assert!(
        matches!(&e, OsmcError::NonFinite { what, index: 1, .. } if what == "q"),
        "{e}"
    );
    let e = mlp
        .value(&mut ws, &[0.0; 3], &mut [0.0; 3])
        .expect_err("long phi");
    assert!(
        matches!(&e, OsmcError::DimensionMismatch { what, .. } if what == "phi"),
        "{e}"
    );
    let e = mlp
        .value_and_jacobian(&mut ws, &[0.0; 3], &mut phi, &mut DMatrix::zeros(3, 2))
        .expect_err("transposed jac");
    assert!(
        matches!(&e, OsmcError::DimensionMismatch { what, expected, got } if what == "jacobian" && expected == "(2, 3)" && got == "(3, 2)"),
        "{e}"
    );
    let e = mlp
        .value_and_jacobian(&mut ws, &[0.0, 0.0, f64::INFINITY], &mut phi, &mut jac)
        .expect_err("inf q");
    assert!(matches!(&e, OsmcError::NonFinite { index: 2, .. }), "{e}");
    let e = mlp
        .jacobian_dot_times(&mut ws, &[0.0; 3], &[0.0, f64::NAN, 1.0], &mut phi)
        .expect_err("NaN qd");
    assert!(
        matches!(&e, OsmcError::NonFinite { what, index: 1, .. } if what == "qd"),
        "{e}"
    );
    let e = mlp
        .jacobian_dot_times(&mut ws, &[0.0; 3], &[0.0; 4], &mut phi)
        .expect_err("long qd");
    assert!(
        matches!(&e, OsmcError::DimensionMismatch { what, .. } if what == "qd"),
        "{e}"
    );
    let e = mlp
        .jacobian_dot_times(&mut ws, &[0.0; 3], &[0.0; 3], &mut [0.0; 1])
        .expect_err("short out");
    assert!(matches!(&e, OsmcError::DimensionMismatch { .. }), "{e}");
    // A workspace of another network.
    let other = Mlp::random(&[3, 9, 2], 1).expect("valid");
    let mut ows = other.workspace();
    let e = mlp
        .value(&mut ows, &[0.0; 3], &mut phi)
        .expect_err("foreign workspace");
    assert!(
        matches!(&e, OsmcError::DimensionMismatch { what, .. } if what == "MLP workspace"),
        "{e}"
    );
}

#[test]
fn constructor_refuses_malformed_layers() {
    let w = |r: usize, c: usize| DMatrix::from_element(r, c, 0.1);
    let err = |layers, norm| match Mlp::new(layers, norm) {
        Err(OsmcError::Weights { tensor, reason }) => (tensor, reason),
        other => panic!("expected a Weights error, got {other:?}"),
    };
    let (t, r) = err(vec![(w(4, 3), vec![0.0; 4]), (w(2, 5), vec![0.0; 2])], None);
    assert_eq!(t, "layers.1.weight");
    assert!(r.contains("(2, 5)") && r.contains("4 inputs"), "{r}");
    let (t, r) = err(vec![(w(4, 3), vec![0.0; 3])], None);
    assert_eq!(t, "layers.0.bias");
    assert!(r.contains("(3,)") && r.contains("(4,)"), "{r}");
    let mut bad = w(4, 3);
    bad[(2, 1)] = f64::NAN;
    let (t, _) = err(vec![(bad, vec![0.0; 4])], None);
    assert_eq!(t, "layers.0.weight");
    let (t, _) = err(vec![(w(4, 3), vec![0.0, f64::INFINITY, 0.0, 0.0])], None);
    assert_eq!(t, "layers.0.bias");
    let (t, _) = err(vec![], None);
    assert_eq!(t, "layers.0.weight");
    let (t, _) = err(vec![(w(0, 3), vec![])], None);
    assert_eq!(t, "layers.0.weight");
    let norm = Normalisation {
        offset: vec![0.0; 2],
        scale: vec![1.0; 3],
    };
    let (t, r) = err(vec![(w(4, 3), vec![0.0; 4])], Some(norm));
    assert_eq!(t, "normalisation.offset");
    assert!(r.contains('2') && r.contains('3'), "{r}");
    assert!(Mlp::random(&[3], 0).is_err());
}

#[test]
fn random_networks_are_reproducible() {
    let a = Mlp::random(&[3, 16, 2], 42).expect("valid");
    let b = Mlp::random(&[3, 16, 2], 42).expect("valid");
    let c = Mlp::random(&[3, 16, 2], 43).expect("valid");
    assert_eq!(a.weight(0), b.weight(0));
    assert_ne!(a.weight(0), c.weight(0));
    assert_eq!(a.sizes(), vec![3, 16, 2]);
}

#[test]
fn automatic_order_follows_the_shape() {
    let auto = Accumulation::Auto;
    // n ≤ r: always forward.
    assert!(auto.is_forward(2, 5) && auto.is_forward(4, 4) && auto.is_forward(7, 9));
    // r < n with few joints (the thesis's robots): one forward sweep beats two reverse ones.
    assert!(auto.is_forward(2, 1) && auto.is_forward(3, 1) && auto.is_forward(3, 2));
    assert!(auto.is_forward(4, 2));
    // More joints with r < n: reverse.
    assert!(!auto.is_forward(5, 2) && !auto.is_forward(7, 1) && !auto.is_forward(16, 3));
    assert!(Accumulation::Forward.is_forward(16, 1) && !Accumulation::Reverse.is_forward(1, 16));
}
