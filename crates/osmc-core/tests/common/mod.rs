//! Shared fixtures of the osmc-core integration tests: seeded random chains and states,
//! and central finite differences.
#![allow(dead_code)]

use nalgebra::DMatrix;
use osmc_core::{Link, Placement, PlanarChain};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Step of the central finite differences (error ~ h² · third derivative ≈ 1e-10).
pub const FD_STEP: f64 = 1e-5;

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A random chain: lengths 0.1–0.8 m, masses 0.2–3 kg, CoM anywhere near the link
/// (including off its axis), inertias 0–0.1 kg·m², gravity 9.81.
pub fn random_chain(rng: &mut ChaCha8Rng, n: usize) -> PlanarChain {
    let links = (0..n)
        .map(|_| {
            let length = rng.random_range(0.1..0.8);
            Link {
                length,
                mass: rng.random_range(0.2..3.0),
                com: [
                    rng.random_range(-0.2..1.2) * length,
                    rng.random_range(-0.3..0.3) * length,
                ],
                inertia: rng.random_range(0.0..0.1),
            }
        })
        .collect();
    PlanarChain::new(links, 9.81).expect("valid random chain")
}

/// A random chain with a random placement (base offset, angle offsets, axis signs).
pub fn random_placed_chain(rng: &mut ChaCha8Rng, n: usize) -> PlanarChain {
    let chain = random_chain(rng, n);
    let placement = Placement {
        base: [rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5)],
        offsets: (0..n).map(|_| rng.random_range(-1.0..1.0)).collect(),
        signs: (0..n)
            .map(|_| if rng.random_bool(0.5) { 1.0 } else { -1.0 })
            .collect(),
        phi_offset: rng.random_range(-1.0..1.0),
    };
    chain.with_placement(placement).expect("valid placement")
}

pub fn random_vec(rng: &mut ChaCha8Rng, n: usize, scale: f64) -> Vec<f64> {
    (0..n).map(|_| rng.random_range(-scale..scale)).collect()
}

/// Central difference of a matrix-valued function along direction `dir`.
pub fn fd_matrix(
    f: &mut dyn FnMut(&[f64]) -> DMatrix<f64>,
    q: &[f64],
    dir: &[f64],
) -> DMatrix<f64> {
    let plus: Vec<f64> = q.iter().zip(dir).map(|(a, d)| a + FD_STEP * d).collect();
    let minus: Vec<f64> = q.iter().zip(dir).map(|(a, d)| a - FD_STEP * d).collect();
    (f(&plus) - f(&minus)) / (2.0 * FD_STEP)
}

pub fn unit(n: usize, k: usize) -> Vec<f64> {
    let mut e = vec![0.0; n];
    e[k] = 1.0;
    e
}

/// max |a − b| / max(1, max |b|).
pub fn rel_err(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    (a - b).amax() / b.amax().max(1.0)
}
