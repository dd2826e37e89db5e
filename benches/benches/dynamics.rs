//! Kinematics and dynamics of the planar chain for n = 2, 3, 4, 7 (goals: CRBA n = 3 under
//! 100 ns, n = 7 under 400 ns). Beside them, in the same run, the textbook baseline
//! M = Σ_k m_k J_kᵀ J_k + I_k 𝟙ᵀ𝟙 from per-body Jacobians with nalgebra, so the ratio
//! CRBA / baseline is measured on the same machine state.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use nalgebra::DMatrix;
use osmc_core::{PlanarChain, Workspace, planar::dynamics as dyn_, planar::kinematics as kin};
use std::hint::black_box;

const DOFS: [usize; 4] = [2, 3, 4, 7];

fn state(n: usize) -> (Vec<f64>, Vec<f64>) {
    (
        (0..n).map(|i| 0.3 + 0.17 * i as f64).collect(),
        (0..n).map(|i| -0.4 + 0.23 * i as f64).collect(),
    )
}

/// The naive mass matrix: per body k the 2 × n CoM Jacobian, M += m Jᵀ J + I 𝟙ᵀ𝟙.
fn mass_matrix_naive(chain: &PlanarChain, q: &[f64], m: &mut DMatrix<f64>, jk: &mut DMatrix<f64>) {
    let n = chain.dof();
    m.fill(0.0);
    let mut theta = 0.0;
    let mut joints = [[0.0f64; 2]; 17];
    for (i, l) in chain.links().iter().enumerate() {
        theta += q[i];
        let (s, c) = theta.sin_cos();
        joints[i + 1] = [joints[i][0] + l.length * c, joints[i][1] + l.length * s];
    }
    let mut theta = 0.0;
    for (k, l) in chain.links().iter().enumerate() {
        theta += q[k];
        let (s, c) = theta.sin_cos();
        let com = [
            joints[k][0] + c * l.com[0] - s * l.com[1],
            joints[k][1] + s * l.com[0] + c * l.com[1],
        ];
        jk.fill(0.0);
        for i in 0..=k {
            jk[(0, i)] = -(com[1] - joints[i][1]);
            jk[(1, i)] = com[0] - joints[i][0];
        }
        m.gemm_tr(l.mass, jk, jk, 1.0);
        for i in 0..=k {
            for j in 0..=k {
                m[(i, j)] += l.inertia;
            }
        }
    }
    let _ = n;
}

fn bench(c: &mut Criterion) {
    let mut g = c.benchmark_group("chain");
    for n in DOFS {
        let chain = PlanarChain::thesis(n).expect("chain");
        let mut ws = Workspace::new(&chain);
        let (q, qd) = state(n);
        let qdd = vec![0.1; n];
        g.bench_with_input(BenchmarkId::new("fk_jacobian", n), &n, |b, _| {
            b.iter(|| kin::jacobian(&chain, &mut ws, black_box(&q)).expect("J")[(0, 0)])
        });
        g.bench_with_input(BenchmarkId::new("crba", n), &n, |b, _| {
            b.iter(|| dyn_::crba(&chain, &mut ws, black_box(&q)).expect("M")[(0, 0)])
        });
        let mut m = DMatrix::zeros(n, n);
        let mut jk = DMatrix::zeros(2, n);
        g.bench_with_input(BenchmarkId::new("mass_naive_baseline", n), &n, |b, _| {
            b.iter(|| {
                mass_matrix_naive(&chain, black_box(&q), &mut m, &mut jk);
                m[(0, 0)]
            })
        });
        g.bench_with_input(BenchmarkId::new("coriolis", n), &n, |b, _| {
            b.iter(|| {
                dyn_::coriolis_matrix(&chain, &mut ws, black_box(&q), black_box(&qd)).expect("C")
                    [(0, 0)]
            })
        });
        g.bench_with_input(BenchmarkId::new("rnea", n), &n, |b, _| {
            b.iter(|| {
                dyn_::rnea(
                    &chain,
                    &mut ws,
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                )
                .expect("tau")[0]
            })
        });
        g.bench_with_input(BenchmarkId::new("forward_dynamics", n), &n, |b, _| {
            b.iter(|| {
                dyn_::forward_dynamics(
                    &chain,
                    &mut ws,
                    black_box(&q),
                    black_box(&qd),
                    black_box(&qdd),
                )
                .expect("qdd")[0]
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = Criterion::default().warm_up_time(std::time::Duration::from_millis(500))
        .measurement_time(std::time::Duration::from_secs(2));
    targets = bench
}
criterion_main!(benches);
