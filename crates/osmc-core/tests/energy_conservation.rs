//! The passive chain under gravity conserves energy: τ = 0, RK4 at 1 ms for 10 s.
//! Drift is measured against the energy scale m_total g L of the swing (the potential's
//! zero is arbitrary, so |E − E₀|/|E₀| would not be meaningful).

mod common;
use common::*;
use osmc_core::{PlanarChain, Workspace, dynamics as dyn_};

/// Largest relative drift of T + V over the run (the bound).
const DRIFT_TOL: f64 = 1e-8;
const STEP: f64 = 1e-3;
const DURATION: f64 = 10.0;

fn energy(chain: &PlanarChain, ws: &mut Workspace, q: &[f64], qd: &[f64]) -> f64 {
    dyn_::kinetic_energy(chain, ws, q, qd).expect("T") + dyn_::potential_energy(chain, ws, q).expect("V")
}

/// One RK4 step of (q, q̇)' = (q̇, FD(q, q̇, 0)).
fn rk4(chain: &PlanarChain, ws: &mut Workspace, q: &mut [f64], qd: &mut [f64], h: f64) {
    let n = q.len();
    let zero = vec![0.0; n];
    let mut acc = |q: &[f64], qd: &[f64]| dyn_::forward_dynamics(chain, ws, q, qd, &zero).expect("FD").as_slice().to_vec();
    let add = |a: &[f64], b: &[f64], s: f64| a.iter().zip(b).map(|(x, y)| x + s * y).collect::<Vec<_>>();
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
        // Released from rest near the horizontal stretch (relative angles within ±0.5 rad):
        // the chain falls and swings through, exchanging energy of the order m g L.
        let mut q = random_vec(&mut r, n, 0.5);
        let mut qd = vec![0.0; n];
        let e0 = energy(&chain, &mut ws, &q, &qd);
        // Relative to the energy exchanged between T and V, which is what the integrator moves.
        let scale = chain.links().iter().map(|l| l.mass).sum::<f64>() * chain.gravity() * chain.reach();
        let mut worst: f64 = 0.0;
        for _ in 0..(DURATION / STEP) as usize {
            rk4(&chain, &mut ws, &mut q, &mut qd, STEP);
            worst = worst.max((energy(&chain, &mut ws, &q, &qd) - e0).abs() / scale);
        }
        assert!(worst < DRIFT_TOL, "n={n}: relative energy drift {worst:e}");
        assert!(qd.iter().any(|v| v.abs() > 0.1), "the chain must actually move");
    }
}
