//! The passive chain under gravity conserves energy: τ = 0, RK4 at 1 ms for 10 s.
//! Drift is measured against the energy scale m_total g L of the swing (the potential's
//! zero is arbitrary, so |E − E₀|/|E₀| would not be meaningful).

use crate::common::*;
use osmc_core::{PlanarChain, Workspace, planar::dynamics as dyn_};

/// Largest relative drift of T + V over the run (the bound the tests were specified with).
const DRIFT_TOL: f64 = 1e-8;
const STEP: f64 = 1e-3;
const DURATION: f64 = 10.0;

fn energy(chain: &PlanarChain, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> f64 {
    dyn_::kinetic_energy(chain, ws, q, qd).expect("T")
        + dyn_::potential_energy(chain, ws, q).expect("V")
}

/// One RK4 step of (q, q̇)' = (q̇, FD(q, q̇, 0)).
fn rk4(chain: &PlanarChain, ws: &mut Workspace, q: &mut [f64], qd: &mut [f64], h: f64) {
    let n = q.len();
    let zero = vec![0.0; n];
    let mut acc = |q: &[f64], qd: &[f64]| {
        dyn_::forward_dynamics(chain, ws, q, qd, &zero)
            .expect("FD")
            .as_slice()
            .to_vec()
    };
    let add =
        |a: &[f64], b: &[f64], s: f64| a.iter().zip(b).map(|(x, y)| x + s * y).collect::<Vec<_>>();
    let k1v = qd.to_vec();
    let k1a = acc(q, qd);
    let (q2, v2) = (add(q, &k1v, h / 2.0), add(qd, &k1a, h / 2.0));
    let k2a = acc(&q2, &v2);
    let (q3, v3) = (add(q, &v2, h / 2.0), add(qd, &k2a, h / 2.0));
    let k3a = acc(&q3, &v3);
    let (q4, v4) = (add(q, &v3, h), add(qd, &k3a, h));
    let k4a = acc(&q4, &v4);
    for i in 0..n {
        q[i] += h / 6.0 * (k1v[i] + 2.0 * v2[i] + 2.0 * v3[i] + v4[i]);
        qd[i] += h / 6.0 * (k1a[i] + 2.0 * k2a[i] + 2.0 * k3a[i] + k4a[i]);
    }
}

#[test]
fn passive_chain_conserves_energy() {
    for n in [2, 3, 7] {
        let chain = PlanarChain::thesis(n).expect("chain");
        let mut ws = Workspace::new(&chain);
        let mut r = rng(30 + n as u64);
        // Released from rest, hanging down with every relative angle perturbed by up to
        // ±0.5 rad: a swinging multiple pendulum.
        let mut q0 = random_vec(&mut r, n, 0.5);
        q0[0] -= std::f64::consts::FRAC_PI_2;
        let (worst, qd) = max_drift(&chain, &mut ws, &q0, STEP);
        assert!(worst < DRIFT_TOL, "n={n}: relative energy drift {worst:e}");
        assert!(
            qd.iter().any(|v| v.abs() > 0.1),
            "the chain must actually move"
        );
    }
}

/// Largest |E(t) − E₀| / (m g L) over the run, and the final velocity.
fn max_drift(chain: &PlanarChain, ws: &mut Workspace, q0: &[f64], h: f64) -> (f64, Vec<f64>) {
    let mut q = q0.to_vec();
    let mut qd = vec![0.0; q.len()];
    let e0 = energy(chain, ws, &q, &qd);
    let scale = chain.links().iter().map(|l| l.mass).sum::<f64>() * chain.gravity() * chain.reach();
    let mut worst: f64 = 0.0;
    for _ in 0..(DURATION / h).round() as usize {
        rk4(chain, ws, &mut q, &mut qd, h);
        worst = worst.max((energy(chain, ws, &q, &qd) - e0).abs() / scale);
    }
    (worst, qd)
}

#[test]
fn violent_fall_drift_is_integration_error_of_fourth_order() {
    // Falling from the horizontal stretch the tip whips; at 1 ms RK4 the drift reaches
    // ~1e-8. That it is the integrator's and not the model's shows in its order: halving
    // the step divides it by ≈ 2⁴ (a wrong C or g would leave a drift that does not vanish).
    let chain = PlanarChain::thesis(2).expect("chain");
    let mut ws = Workspace::new(&chain);
    let q0 = random_vec(&mut rng(32), 2, 0.5);
    let (coarse, _) = max_drift(&chain, &mut ws, &q0, STEP);
    let (fine, _) = max_drift(&chain, &mut ws, &q0, STEP / 2.0);
    assert!(
        coarse > 0.0 && coarse / fine > 10.0,
        "drift {coarse:e} -> {fine:e} when halving the step"
    );
    assert!(fine < DRIFT_TOL, "{fine:e}");
}
