//! Every dynamics quantity by a second route: CRBA against RNEA columns, Ṁ = C + Cᵀ
//! against finite differences of M, C against Christoffel symbols of finite-differenced
//! M, g against RNEA and the potential's gradient, a textbook closed form, and forward
//! dynamics against inverse dynamics.

use crate::common::*;
use nalgebra::{DMatrix, DVector};
use osmc_core::{Link, OsmcError, PlanarChain, Workspace, planar::dynamics as dyn_};

/// Agreement of two analytic routes (rounding only).
const EXACT_TOL: f64 = 1e-11;
/// Agreement with central finite differences (h = 1e-5, error ≈ 1e-10).
const FD_TOL: f64 = 1e-7;

fn chains(seed: u64) -> Vec<PlanarChain> {
    let mut r = rng(seed);
    let mut out = vec![];
    for n in [1, 2, 3, 4, 7, 16] {
        out.push(random_chain(&mut r, n));
        out.push(random_placed_chain(&mut r, n));
    }
    out
}

#[test]
fn crba_equals_rnea_columns_and_is_spd() {
    let mut r = rng(10);
    for chain in chains(11) {
        let n = chain.dof();
        let mut ws = Workspace::new(&chain);
        for _ in 0..5 {
            let q = random_vec(&mut r, n, 3.0);
            let m = dyn_::crba(&chain, &mut ws, &q).expect("M").clone();
            let zero = vec![0.0; n];
            let mut g0 = Workspace::new(&chain);
            // M e_k = RNEA(q, 0, e_k) − g(q).
            let g = dyn_::rnea(&chain, &mut g0, &q, &zero, &zero)
                .expect("g")
                .clone();
            for k in 0..n {
                let col = dyn_::rnea(&chain, &mut ws, &q, &zero, &unit(n, k))
                    .expect("tau")
                    .clone()
                    - &g;
                let err = (col - m.column(k)).amax();
                assert!(err < EXACT_TOL, "n={n} column {k}: {err:e}");
            }
            assert!((&m - m.transpose()).amax() < EXACT_TOL);
            assert!(
                m.clone().cholesky().is_some(),
                "M must be positive definite"
            );
        }
    }
}

#[test]
fn mdot_equals_c_plus_ct_and_mdot_minus_2c_is_skew() {
    let mut r = rng(12);
    for chain in chains(13) {
        let n = chain.dof();
        let mut ws = Workspace::new(&chain);
        let mut w2 = Workspace::new(&chain);
        for _ in 0..5 {
            let q = random_vec(&mut r, n, 3.0);
            let qd = random_vec(&mut r, n, 2.0);
            let c = dyn_::coriolis_matrix(&chain, &mut ws, &q, &qd)
                .expect("C")
                .clone();
            let mdot = fd_matrix(
                &mut |x| dyn_::crba(&chain, &mut w2, x).expect("M").clone(),
                &q,
                &qd,
            );
            let err = rel_err(&(&c + c.transpose()), &mdot);
            assert!(err < FD_TOL, "n={n}: Mdot vs C + Ct {err:e}");
            let s = &mdot - 2.0 * &c;
            let skew_err = (&s + s.transpose()).amax() / mdot.amax().max(1.0);
            assert!(skew_err < FD_TOL, "n={n}: Mdot - 2C not skew {skew_err:e}");
            // C(q, 0) = 0 exactly.
            let c0 = dyn_::coriolis_matrix(&chain, &mut ws, &q, &vec![0.0; n]).expect("C0");
            assert_eq!(c0.amax(), 0.0);
        }
    }
}

#[test]
fn coriolis_equals_christoffel_symbols_of_m() {
    // Γ_ijk = ½(∂_k M_ij + ∂_j M_ik − ∂_i M_jk), C_ij = Σ_k Γ_ijk q̇_k, with ∂M by finite differences.
    let mut r = rng(14);
    for chain in chains(15).into_iter().filter(|c| c.dof() <= 7) {
        let n = chain.dof();
        let mut ws = Workspace::new(&chain);
        let q = random_vec(&mut r, n, 3.0);
        let qd = random_vec(&mut r, n, 2.0);
        let dm: Vec<DMatrix<f64>> = (0..n)
            .map(|k| {
                fd_matrix(
                    &mut |x| dyn_::crba(&chain, &mut ws, x).expect("M").clone(),
                    &q,
                    &unit(n, k),
                )
            })
            .collect();
        let mut chr = DMatrix::zeros(n, n);
        for i in 0..n {
            for j in 0..n {
                chr[(i, j)] = (0..n)
                    .map(|k| 0.5 * (dm[k][(i, j)] + dm[j][(i, k)] - dm[i][(j, k)]) * qd[k])
                    .sum();
            }
        }
        let c = dyn_::coriolis_matrix(&chain, &mut ws, &q, &qd)
            .expect("C")
            .clone();
        assert!(rel_err(&c, &chr) < FD_TOL, "n={n}: {:e}", rel_err(&c, &chr));
    }
}

#[test]
fn rnea_bias_equals_c_qdot_plus_g() {
    let mut r = rng(16);
    for chain in chains(17) {
        let n = chain.dof();
        let mut ws = Workspace::new(&chain);
        let q = random_vec(&mut r, n, 3.0);
        let qd = random_vec(&mut r, n, 2.0);
        let qdd = random_vec(&mut r, n, 2.0);
        let tau = dyn_::rnea(&chain, &mut ws, &q, &qd, &qdd)
            .expect("tau")
            .clone();
        let m = dyn_::crba(&chain, &mut ws, &q).expect("M").clone();
        let c = dyn_::coriolis_matrix(&chain, &mut ws, &q, &qd)
            .expect("C")
            .clone();
        let g = dyn_::gravity_torques(&chain, &mut ws, &q)
            .expect("g")
            .clone();
        let want =
            &m * DVector::from_column_slice(&qdd) + &c * DVector::from_column_slice(&qd) + &g;
        let err = (&tau - &want).amax() / want.amax().max(1.0);
        assert!(err < EXACT_TOL, "n={n}: {err:e}");
    }
}

#[test]
fn gravity_is_the_gradient_of_the_potential() {
    let mut r = rng(18);
    for chain in chains(19) {
        let n = chain.dof();
        let mut ws = Workspace::new(&chain);
        let q = random_vec(&mut r, n, 3.0);
        let g = dyn_::gravity_torques(&chain, &mut ws, &q)
            .expect("g")
            .clone();
        let grad = DMatrix::from_fn(n, 1, |k, _| {
            fd_matrix(
                &mut |x| {
                    DMatrix::from_element(
                        1,
                        1,
                        dyn_::potential_energy(&chain, &mut ws, x).expect("V"),
                    )
                },
                &q,
                &unit(n, k),
            )[(0, 0)]
        });
        let err = (DMatrix::from_column_slice(n, 1, g.as_slice()) - grad).amax();
        assert!(err < FD_TOL * 10.0, "n={n}: {err:e}");
    }
}

#[test]
fn kinetic_energy_from_link_velocities_equals_half_qd_m_qd() {
    let mut r = rng(20);
    for chain in chains(21) {
        let n = chain.dof();
        let mut ws = Workspace::new(&chain);
        let q = random_vec(&mut r, n, 3.0);
        let qd = DVector::from_vec(random_vec(&mut r, n, 2.0));
        let t = dyn_::kinetic_energy(&chain, &mut ws, &q, qd.as_slice()).expect("T");
        let m = dyn_::crba(&chain, &mut ws, &q).expect("M");
        let want = 0.5 * qd.dot(&(m * &qd));
        assert!((t - want).abs() < EXACT_TOL * want.max(1.0), "n={n}");
    }
}

#[test]
fn two_link_arm_matches_the_textbook_closed_form() {
    // Spong, Hutchinson, Vidyasagar, *Robot Modeling and Control*, §7.4.2 (two-link planar arm),
    // with y the vertical: gravity terms use cos of the link angles from the horizontal.
    let (l1, l2, m1, m2, lc1, lc2, i1, i2, g0) = (0.7, 0.4, 2.0, 1.3, 0.3, 0.25, 0.05, 0.02, 9.81);
    let chain = PlanarChain::new(
        vec![
            Link {
                length: l1,
                mass: m1,
                com: [lc1, 0.0],
                inertia: i1,
            },
            Link {
                length: l2,
                mass: m2,
                com: [lc2, 0.0],
                inertia: i2,
            },
        ],
        g0,
    )
    .expect("chain");
    let mut ws = Workspace::new(&chain);
    let mut r = rng(22);
    for _ in 0..10 {
        let q = random_vec(&mut r, 2, 3.0);
        let qd = random_vec(&mut r, 2, 2.0);
        let (c2, s2) = (q[1].cos(), q[1].sin());
        let d11 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * c2) + i1 + i2;
        let d12 = m2 * (lc2 * lc2 + l1 * lc2 * c2) + i2;
        let d22 = m2 * lc2 * lc2 + i2;
        let want_m = DMatrix::from_row_slice(2, 2, &[d11, d12, d12, d22]);
        let h = -m2 * l1 * lc2 * s2;
        let want_c =
            DMatrix::from_row_slice(2, 2, &[h * qd[1], h * (qd[0] + qd[1]), -h * qd[0], 0.0]);
        let want_g = [
            (m1 * lc1 + m2 * l1) * g0 * q[0].cos() + m2 * lc2 * g0 * (q[0] + q[1]).cos(),
            m2 * lc2 * g0 * (q[0] + q[1]).cos(),
        ];
        let m = dyn_::crba(&chain, &mut ws, &q).expect("M").clone();
        assert!(rel_err(&m, &want_m) < EXACT_TOL);
        let c = dyn_::coriolis_matrix(&chain, &mut ws, &q, &qd)
            .expect("C")
            .clone();
        assert!(rel_err(&c, &want_c) < EXACT_TOL);
        let g = dyn_::gravity_torques(&chain, &mut ws, &q).expect("g");
        assert!(
            (g[0] - want_g[0]).abs() < EXACT_TOL * 10.0
                && (g[1] - want_g[1]).abs() < EXACT_TOL * 10.0
        );
    }
}

#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    let mut r = rng(23);
    for chain in chains(24) {
        let n = chain.dof();
        let mut ws = Workspace::new(&chain);
        let q = random_vec(&mut r, n, 3.0);
        let qd = random_vec(&mut r, n, 2.0);
        let qdd = random_vec(&mut r, n, 2.0);
        let tau = dyn_::rnea(&chain, &mut ws, &q, &qd, &qdd)
            .expect("tau")
            .clone();
        let back = dyn_::forward_dynamics(&chain, &mut ws, &q, &qd, tau.as_slice()).expect("qdd");
        let err = back
            .iter()
            .zip(&qdd)
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max);
        // M's condition number grows with n; 1e-9 leaves room for n = 16.
        assert!(err < 1e-9, "n={n}: {err:e}");
    }
}

#[test]
fn dynamics_refuse_bad_input() {
    let chain = PlanarChain::thesis(3).expect("chain");
    let mut ws = Workspace::new(&chain);
    let ok = [0.1, 0.2, 0.3];
    let e = dyn_::crba(&chain, &mut ws, &[0.0, f64::NAN, 0.0]).expect_err("NaN q");
    assert!(matches!(e, OsmcError::NonFinite { index: 1, .. }), "{e}");
    let e = dyn_::coriolis_matrix(&chain, &mut ws, &ok, &[0.0; 2]).expect_err("short qd");
    assert!(e.to_string().contains("qd: expected 3, got 2"), "{e}");
    let e =
        dyn_::rnea(&chain, &mut ws, &ok, &ok, &[f64::NEG_INFINITY, 0.0, 0.0]).expect_err("inf qdd");
    assert!(
        matches!(e, OsmcError::NonFinite { ref what, .. } if what == "qdd"),
        "{e}"
    );
    let e = dyn_::forward_dynamics(&chain, &mut ws, &ok, &ok, &[0.0; 4]).expect_err("long tau");
    assert!(e.to_string().contains("tau: expected 3, got 4"), "{e}");
    assert!(dyn_::gravity_torques(&chain, &mut ws, &[]).is_err());
}

/// Finite but huge velocities or accelerations overflow T, τ and J̇q̇: an error naming the
/// argument, never inf or NaN handed back.
#[test]
fn overflowing_results_name_the_argument() {
    let chain = PlanarChain::thesis(3).expect("chain");
    let mut ws = Workspace::new(&chain);
    let q = [0.3, 0.2, 0.1];
    let named = |r: Result<(), OsmcError>, arg: &str| match r {
        Err(OsmcError::InvalidParameter { what, reason, .. }) => {
            assert_eq!(what, arg, "{reason}");
            assert!(reason.contains("overflows"), "{reason}");
        }
        other => panic!("{other:?}"),
    };
    let big = [1e300, 0.0, 0.0];
    named(
        dyn_::kinetic_energy(&chain, &mut ws, &q, &big).map(drop),
        "qd",
    );
    named(
        osmc_core::planar::kinematics::jacobian_dot_times_qdot(&chain, &mut ws, &q, &big).map(drop),
        "qd",
    );
    named(
        dyn_::rnea(&chain, &mut ws, &q, &[0.0; 3], &[1e308, 1e308, 1e308]).map(drop),
        "qdd",
    );
}
