//! The MLP coordinate runtime (thesis eq. 5.5) at the thesis's network sizes: φ, φ + N,
//! Ṅq̇, φ + N + Ṅ(q, q̇) in one sweep (`phi_n_rate`), and in the same run a roofline — the
//! bare layer products each evaluation performs (same shapes, buffers and kernels: the panel
//! kernel of `coords/mlp/panel/` for forward sweeps, faer for the reverse sweep's products),
//! without tanh, bias, derivative factors or bookkeeping. The ratio evaluation / roofline is
//! the runtime's overhead (goal ≤ 1.5). `faer_…` is the same forward products through faer's
//! matrix product, what the sweeps used before the panel kernel. For the 3-512-256-2 network
//! also the f32 evaluation (`…_f32`: the same sweeps in f32, twice the SIMD lanes) beside its
//! own f32 roofline.
//!
//! Run: `cargo bench -p osmc-benches --bench coords -- --warm-up-time 1 --measurement-time 3`.
//! Figures: benches/BASELINES.md, section "Coordinates (MLP)".

use criterion::{Criterion, criterion_group, criterion_main};
use faer::linalg::matmul::matmul;
use faer::{Accum, Mat, MatMut, MatRef, Par};
use nalgebra::DMatrix;
use osmc_core::coords::{Accumulation, Mlp, MlpScalar, SelfMotionCoordinates};
use std::hint::black_box;

/// The thesis's networks: [n, hidden…, r].
const SIZES: [&[usize]; 7] = [
    &[2, 512, 128, 1],
    &[3, 512, 256, 1],
    &[3, 512, 256, 2],
    &[4, 1024, 512, 2],
    &[3, 64, 64, 64, 2],
    &[7, 48, 48, 48, 1],
    &[7, 48, 48, 48, 48, 1],
];

/// The products of one φ + N evaluation, on buffers of the runtime's layout and with the
/// runtime's choice of stored copy (row-major W for one right-hand column, column-major
/// for several): forward, W_l a (one column per layer); then, for reverse accumulation,
/// W_lᵀ Gᵀ (r columns per hidden layer); for forward accumulation instead W_l [a | A]
/// with 1 + n columns per layer. In the scalar `T` (the network's f64 or f32 weights).
struct Roofline<T> {
    /// W_l column-major and W_lᵀ column-major (= W_l row-major).
    weights: Vec<Mat<T>>,
    transposed: Vec<Mat<T>>,
    /// Per layer output buffers, out_l × cols.
    out: Vec<Vec<T>>,
    input: Vec<T>,
    back: [Vec<T>; 2],
    n: usize,
    r: usize,
    /// The network and a workspace of its own, for the forward products.
    mlp: Mlp,
    ws: osmc_core::coords::MlpWorkspace<T>,
}

/// The stored copy the runtime uses for a product with `k` right-hand columns.
fn op<'a, T>(w: &'a Mat<T>, wt: &'a Mat<T>, transpose: bool, k: usize) -> MatRef<'a, T> {
    match (transpose, k == 1) {
        (false, true) => wt.transpose(),
        (false, false) => w.as_ref(),
        (true, true) => w.transpose(),
        (true, false) => wt.as_ref(),
    }
}

impl<T: MlpScalar> Roofline<T> {
    fn new(mlp: &Mlp) -> Self {
        let weights: Vec<Mat<T>> = (0..mlp.num_layers())
            .map(|l| {
                let w = mlp.weight_in::<T>(l).expect("layer");
                Mat::from_fn(w.nrows(), w.ncols(), |i, j| w[(i, j)])
            })
            .collect();
        let fill: T = nalgebra::convert(0.1);
        let n = weights[0].ncols();
        let r = weights[weights.len() - 1].nrows();
        let cols = n + 3;
        let max_width = weights.iter().map(|w| w.ncols()).max().unwrap_or(n);
        Roofline {
            transposed: weights
                .iter()
                .map(|w| Mat::from_fn(w.ncols(), w.nrows(), |i, j| w[(j, i)]))
                .collect(),
            out: weights
                .iter()
                .map(|w| vec![fill; w.nrows() * cols])
                .collect(),
            input: vec![fill; n * cols],
            back: [vec![fill; max_width * r], vec![fill; max_width * r]],
            weights,
            n,
            r,
            mlp: mlp.clone(),
            ws: mlp.workspace_in::<T>(),
        }
    }

    /// W_l X_{l−1} for every layer, k columns, with the runtime's forward-sweep kernel (the
    /// panel kernel up to 8 columns, faer beyond) on the runtime's buffers.
    fn products(&mut self, k: usize) {
        self.mlp.forward_products_in(&mut self.ws, k);
    }

    /// W_l X_{l−1} for every layer with faer's product, as the sweeps did before the panel
    /// kernel: the reference the panel kernel is measured against in the same run.
    fn faer_products(&mut self, k: usize) {
        for l in 0..self.weights.len() {
            let (rows, cols) = (self.weights[l].nrows(), self.weights[l].ncols());
            let lhs = op(&self.weights[l], &self.transposed[l], false, k);
            let (before, rest) = self.out.split_at_mut(l);
            let rhs = if l == 0 {
                &self.input[..]
            } else {
                &before[l - 1][..]
            };
            matmul(
                MatMut::from_column_major_slice_mut(&mut rest[0][..rows * k], rows, k),
                Accum::Replace,
                lhs,
                MatRef::from_column_major_slice(&rhs[..cols * k], cols, k),
                nalgebra::convert(1.0),
                Par::Seq,
            );
        }
    }

    fn phi_and_jacobian(&mut self, mode: Accumulation) {
        let (n, r) = (self.n, self.r);
        if mode.is_forward(n, r) {
            self.products(1 + n);
            return;
        }
        self.products(1);
        let last = self.weights.len() - 1;
        let mut cur = 0;
        for l in (0..last).rev() {
            let (rows, cols) = (self.weights[l].nrows(), self.weights[l].ncols());
            let lhs = op(&self.weights[l], &self.transposed[l], true, r);
            let [b0, b1] = &mut self.back;
            let (src, dst) = if cur == 0 { (b0, b1) } else { (b1, b0) };
            matmul(
                MatMut::from_column_major_slice_mut(&mut dst[..cols * r], cols, r),
                Accum::Replace,
                lhs,
                MatRef::from_column_major_slice(&src[..rows * r], rows, r),
                nalgebra::convert(1.0),
                Par::Seq,
            );
            cur = 1 - cur;
        }
    }
}

fn label(sizes: &[usize]) -> String {
    sizes
        .iter()
        .map(|s| s.to_string())
        .collect::<Vec<_>>()
        .join("-")
}

fn bench_coords(c: &mut Criterion) {
    for sizes in SIZES {
        let mlp = Mlp::random(sizes, 1).expect("valid sizes");
        let (n, r) = (mlp.input_dim(), mlp.output_dim());
        let mut ws = mlp.workspace();
        let q: Vec<f64> = (0..n).map(|i| 0.4 - 0.3 * i as f64).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.2 + 0.1 * i as f64).collect();
        let mut phi = vec![0.0; r];
        let mut jac = DMatrix::zeros(r, n);
        let mut ndot = vec![0.0; r];
        let mut roof = Roofline::<f64>::new(&mlp);

        let mut g = c.benchmark_group(format!("coords/{}", label(sizes)));
        g.bench_function("phi", |b| {
            b.iter(|| mlp.value(&mut ws, black_box(&q), &mut phi).expect("valid"))
        });
        g.bench_function("phi_n", |b| {
            b.iter(|| {
                mlp.value_and_jacobian(&mut ws, black_box(&q), &mut phi, &mut jac)
                    .expect("valid")
            })
        });
        g.bench_function("roofline_phi_n", |b| {
            b.iter(|| roof.phi_and_jacobian(Accumulation::Auto))
        });
        for (name, mode) in [
            ("forward", Accumulation::Forward),
            ("reverse", Accumulation::Reverse),
        ] {
            g.bench_function(format!("phi_n_{name}"), |b| {
                b.iter(|| {
                    mlp.value_and_jacobian_with(&mut ws, black_box(&q), &mut phi, &mut jac, mode)
                        .expect("valid")
                })
            });
            g.bench_function(format!("roofline_phi_n_{name}"), |b| {
                b.iter(|| roof.phi_and_jacobian(mode))
            });
        }
        g.bench_function("roofline_phi", |b| b.iter(|| roof.products(1)));
        g.bench_function("ndot_qd", |b| {
            b.iter(|| {
                mlp.jacobian_dot_times(&mut ws, black_box(&q), black_box(&qd), &mut ndot)
                    .expect("valid")
            })
        });
        g.bench_function("roofline_ndot_qd", |b| b.iter(|| roof.products(3)));
        let mut rate = DMatrix::zeros(r, n);
        g.bench_function("phi_n_rate", |b| {
            b.iter(|| {
                mlp.value_jacobian_and_rate(
                    &mut ws,
                    black_box(&q),
                    black_box(&qd),
                    &mut phi,
                    &mut jac,
                    &mut rate,
                )
                .expect("valid")
            })
        });
        g.bench_function("roofline_phi_n_rate", |b| {
            b.iter(|| roof.products(1 + 2 * n))
        });
        g.bench_function("faer_roofline_phi_n", |b| {
            b.iter(|| roof.faer_products(1 + n))
        });
        if sizes == [3, 512, 256, 2] {
            bench_f32(&mut g, &mlp, &q, &qd);
        }
        g.finish();
    }
}

/// The f32 evaluation of `mlp` (φ + N, Ṅq̇) and the bare f32 products of the same sweeps.
fn bench_f32(
    g: &mut criterion::BenchmarkGroup<'_, criterion::measurement::WallTime>,
    mlp: &Mlp,
    q: &[f64],
    qd: &[f64],
) {
    let (n, r) = (mlp.input_dim(), mlp.output_dim());
    let mut ws = mlp.workspace_in::<f32>();
    let q: Vec<f32> = q.iter().map(|&x| x as f32).collect();
    let qd: Vec<f32> = qd.iter().map(|&x| x as f32).collect();
    let mut phi = vec![0.0f32; r];
    let mut jac = DMatrix::<f32>::zeros(r, n);
    let mut ndot = vec![0.0f32; r];
    let mut roof = Roofline::<f32>::new(mlp);
    g.bench_function("phi_n_f32", |b| {
        b.iter(|| {
            mlp.value_and_jacobian(&mut ws, black_box(&q), &mut phi, &mut jac)
                .expect("valid")
        })
    });
    g.bench_function("roofline_phi_n_f32", |b| {
        b.iter(|| roof.phi_and_jacobian(Accumulation::Auto))
    });
    g.bench_function("ndot_qd_f32", |b| {
        b.iter(|| {
            mlp.jacobian_dot_times(&mut ws, black_box(&q), black_box(&qd), &mut ndot)
                .expect("valid")
        })
    });
    g.bench_function("roofline_ndot_qd_f32", |b| b.iter(|| roof.products(3)));
    let mut rate = DMatrix::<f32>::zeros(r, n);
    g.bench_function("phi_n_rate_f32", |b| {
        b.iter(|| {
            mlp.value_jacobian_and_rate(
                &mut ws,
                black_box(&q),
                black_box(&qd),
                &mut phi,
                &mut jac,
                &mut rate,
            )
            .expect("valid")
        })
    });
    g.bench_function("roofline_phi_n_rate_f32", |b| {
        b.iter(|| roof.products(1 + 2 * n))
    });
    g.bench_function("faer_roofline_phi_n_f32", |b| {
        b.iter(|| roof.faer_products(1 + n))
    });
}

criterion_group!(benches, bench_coords);
criterion_main!(benches);
