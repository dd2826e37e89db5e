//! Shared fixtures of the control_* integration tests: seeded random states, a
//! finite-difference check of any `SelfMotionCoordinates`, and a small RK4 for the
//! closed loop plant + controller.
#![allow(dead_code)]

/// A controller as the tests integrate it: τ(q, q̇).
pub type Torque<'a> = dyn FnMut(&[f64], &[f64]) -> Vec<f64> + 'a;

use nalgebra::DMatrix;
use osmc_core::coords::SelfMotionCoordinates;
use osmc_core::{PlanarChain, Workspace, planar::dynamics};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Central-difference step for first derivatives.
pub const FD_STEP: f64 = 1e-6;
/// Agreement of analytic derivatives with central differences (truncation ~h², rounding ~ε/h).
pub const FD_TOL: f64 = 1e-7;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

pub fn uniform(rng: &mut ChaCha8Rng, n: usize, lo: f64, hi: f64) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(lo..hi)).collect()
}

/// Checks N against central differences of φ and Ṅq̇ against the central difference of
/// t ↦ N(q + t q̇) q̇ at t = 0; returns the largest errors (N, Ṅq̇).
pub fn fd_check_coords<C: SelfMotionCoordinates>(c: &C, q: &[f64], qd: &[f64]) -> (f64, f64) {
    let (n, r) = (c.input_dim(), c.output_dim());
    let mut ws = c.workspace();
    let mut phi = vec![0.0; r];
    let mut jac = DMatrix::zeros(r, n);
    c.value_and_jacobian(&mut ws, q, &mut phi, &mut jac)
        .expect("valid q");
    let mut check = vec![0.0; r];
    c.value(&mut ws, q, &mut check).expect("valid q");
    assert_eq!(check, phi, "value and value_and_jacobian disagree");
    let (mut pp, mut pm) = (vec![0.0; r], vec![0.0; r]);
    let mut err_n: f64 = 0.0;
    for k in 0..n {
        let mut qp = q.to_vec();
        let mut qm = q.to_vec();
        qp[k] += FD_STEP;
        qm[k] -= FD_STEP;
        c.value(&mut ws, &qp, &mut pp).expect("valid");
        c.value(&mut ws, &qm, &mut pm).expect("valid");
        for i in 0..r {
            let fd = (pp[i] - pm[i]) / (2.0 * FD_STEP);
            err_n = err_n.max((fd - jac[(i, k)]).abs());
        }
    }
    let mut ndq = vec![0.0; r];
    c.jacobian_dot_times(&mut ws, q, qd, &mut ndq)
        .expect("valid");
    let (mut jp, mut jm) = (DMatrix::zeros(r, n), DMatrix::zeros(r, n));
    let qp: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a + FD_STEP * b).collect();
    let qm: Vec<f64> = q.iter().zip(qd).map(|(a, b)| a - FD_STEP * b).collect();
    c.value_and_jacobian(&mut ws, &qp, &mut pp, &mut jp)
        .expect("valid");
    c.value_and_jacobian(&mut ws, &qm, &mut pm, &mut jm)
        .expect("valid");
    let mut err_d: f64 = 0.0;
    for i in 0..r {
        let mut fd = 0.0;
        for k in 0..n {
            fd += (jp[(i, k)] - jm[(i, k)]) / (2.0 * FD_STEP) * qd[k];
        }
        err_d = err_d.max((fd - ndq[i]).abs());
    }
    (err_n, err_d)
}

/// The plant's state derivative (q̇, q̈) for torques τ.
pub fn plant(
    chain: &PlanarChain,
    ws: &mut Workspace,
    q: &[f64],
    qd: &[f64],
    tau: &[f64],
) -> Vec<f64> {
    let qdd = dynamics::forward_dynamics(chain, ws, q, qd, tau).expect("plant");
    qd.iter().copied().chain(qdd.iter().copied()).collect()
}

/// One RK4 step of ṡ = F(s), s = (q, q̇), where `torque(q, q̇)` is the controller
/// (held continuous: evaluated at every stage, as in a continuous-time simulation).
pub fn rk4_step(
    chain: &PlanarChain,
    ws: &mut Workspace,
    s: &[f64],
    dt: f64,
    torque: &mut Torque<'_>,
) -> Vec<f64> {
    let n = chain.dof();
    let mut f = |s: &[f64]| {
        let tau = torque(&s[..n], &s[n..]);
        plant(chain, ws, &s[..n], &s[n..], &tau)
    };
    let add = |s: &[f64], k: &[f64], h: f64| -> Vec<f64> {
        s.iter().zip(k).map(|(a, b)| a + h * b).collect()
    };
    let k1 = f(s);
    let k2 = f(&add(s, &k1, 0.5 * dt));
    let k3 = f(&add(s, &k2, 0.5 * dt));
    let k4 = f(&add(s, &k3, dt));
    (0..2 * n)
        .map(|i| s[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]))
        .collect()
}

/// Damping ratios −Re λ/|λ| and |λ| of the eigenvalues of a real square matrix.
pub fn modal_ratios(a: &DMatrix<f64>) -> Vec<(f64, f64)> {
    let mut v: Vec<(f64, f64)> = a
        .complex_eigenvalues()
        .iter()
        .map(|l| (-l.re / l.norm(), l.norm()))
        .collect();
    v.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.total_cmp(&b.1)));
    v
}

/// Central-difference Jacobian of the closed-loop vector field at s.
pub fn closed_loop_jacobian(
    chain: &PlanarChain,
    s: &[f64],
    torque: &mut Torque<'_>,
    h: f64,
) -> DMatrix<f64> {
    let n = chain.dof();
    let mut ws = Workspace::new(chain);
    let mut field = |s: &[f64]| {
        let tau = torque(&s[..n], &s[n..]);
        plant(chain, &mut ws, &s[..n], &s[n..], &tau)
    };
    let mut a = DMatrix::zeros(2 * n, 2 * n);
    for j in 0..2 * n {
        let mut sp = s.to_vec();
        let mut sm = s.to_vec();
        sp[j] += h;
        sm[j] -= h;
        let (fp, fm) = (field(&sp), field(&sm));
        for i in 0..2 * n {
            a[(i, j)] = (fp[i] - fm[i]) / (2.0 * h);
        }
    }
    a
}
