//! The MLP coordinates evaluated in f32 (the weights as trained, the f32 tanh): on every
//! shipped model they agree with the f64 evaluation inside the model's domain; their N and
//! Ṅq̇ are the derivatives of φ (finite differences); the f32 weights are the file's
//! numbers; the run-time `Coordinates` routes f32 evaluations to them.

use nalgebra::DMatrix;
use osmc_core::coords::{
    Accumulation, Coordinates, Domain, JointDifferences, JointSubset, Mlp, MlpWorkspace,
    ModelMetadata, Normalisation, SelfMotionCoordinates, TwoLinkInverseMassPhi, load_weights,
};
use osmc_core::{PlanarChain, Task};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::path::{Path, PathBuf};

/// Largest accepted relative difference of f32 against f64 for φ, N and Ṅq̇:
/// max_q ‖x_f32(q) − x_f64(q)‖ / max_q ‖x_f64(q)‖ over the sampled configurations, i.e.
/// relative to the size the f64 result has on the model's domain ([`Agreement`]).
///
/// Why not per configuration: the error of a network output is absolute, ≈ ε₃₂·Σ|w_i a_i|
/// (ε₃₂ = 6·10⁻⁸, the output layer's terms do not shrink when their sum does), so where
/// φ or Ṅq̇ passes through zero — φ does on every level set, Ṅq̇ wherever the direction
/// q̇ makes it vanish — ‖x_f32 − x_f64‖/‖x_f64(q)‖ is unbounded for any f32 (or f64)
/// evaluation. Measured on the shipped models (256 configurations each, printed by the
/// test) the domain-relative difference is ≤ 2.7·10⁻⁶ for φ, N and Ṅq̇; the median of the
/// per-configuration ratio is 4·10⁻⁸–1.4·10⁻⁶ for φ and N and 6·10⁻⁷–5·10⁻⁶ for Ṅq̇ (whose
/// (1 − a²) factors lose digits in saturated units), and its maximum, at near-zeros of the
/// reference, exceeds 10⁻⁵.
const F32_REL_TOL: f64 = 1e-5;

/// Differences of an f32 result against its f64 reference over many configurations.
#[derive(Default)]
struct Agreement {
    max_diff: f64,
    max_norm: f64,
    pointwise: Vec<f64>,
}

impl Agreement {
    fn add(&mut self, a: &[f32], b: &[f64]) {
        assert_eq!(a.len(), b.len());
        let diff: f64 = a
            .iter()
            .zip(b)
            .map(|(&x, &y)| (f64::from(x) - y).powi(2))
            .sum::<f64>()
            .sqrt();
        let norm: f64 = b.iter().map(|y| y * y).sum::<f64>().sqrt();
        self.max_diff = self.max_diff.max(diff);
        self.max_norm = self.max_norm.max(norm);
        self.pointwise.push(diff / norm);
    }

    /// max ‖a − b‖ / max ‖b‖ (see [`F32_REL_TOL`]).
    fn relative(&self) -> f64 {
        assert!(self.max_norm > 0.0, "a zero reference proves nothing");
        self.max_diff / self.max_norm
    }

    /// Median of ‖a − b‖ / ‖b‖ per configuration.
    fn median_pointwise(&self) -> f64 {
        let mut v = self.pointwise.clone();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    }
}

/// Configurations drawn inside each model's domain.
const CONFIGS: usize = 256;

/// Every shipped model: the compact defaults in models/ and the thesis-sized ones in
/// models/thesis/.
fn models() -> Vec<PathBuf> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../models");
    let mut found: Vec<PathBuf> = [dir.clone(), dir.join("thesis")]
        .iter()
        .flat_map(|d| std::fs::read_dir(d).expect("models/ and models/thesis/ exist"))
        .filter_map(|e| {
            let p = e.expect("entry").path().join("model.safetensors");
            p.exists().then_some(p)
        })
        .collect();
    found.sort();
    assert!(
        found.len() >= 5,
        "expected the shipped models, found {found:?}"
    );
    found
}

/// Whether a configuration lies in a model's domain.
type InsideCheck = Box<dyn FnMut(&[f64]) -> bool>;

/// `count` configurations inside the model's domain (rejection sampling in its joint box),
/// already rounded to f32 so both evaluations see the same point.
fn domain_configs(path: &Path, meta: &ModelMetadata, count: usize, seed: u64) -> Vec<Vec<f32>> {
    let domain: &Domain = meta.domain.as_ref().expect("shipped models have a domain");
    let task: Task = meta.task_space().expect("task");
    // A planar model checks its domain on its chain; a spatial one (the Panda models) on the
    // URDF its record names; both through the core's DomainProbe.
    let mut inside: InsideCheck = match meta.robot.spatial() {
        None => {
            let chain: PlanarChain = meta.chain().expect("chain");
            let mut probe = osmc_core::coords::DomainProbe::new(&chain, &task).expect("probe");
            let domain = domain.clone();
            Box::new(move |q| probe.check(&domain, q).expect("check").is_none())
        }
        Some(rec) => {
            let urdf = rec.urdf_path(path);
            let chain = osmc_core::spatial::urdf::load_spatial_urdf(&urdf, Some(&rec.tip))
                .expect("the model's URDF");
            let mut probe = osmc_core::coords::DomainProbe::new(&chain, &task).expect("probe");
            let domain = domain.clone();
            Box::new(move |q| probe.check(&domain, q).expect("check").is_none())
        }
    };
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(count);
    let mut tries = 0;
    while out.len() < count {
        tries += 1;
        assert!(tries < 200 * count, "the domain is too hard to hit");
        let q: Vec<f32> = domain
            .q_min
            .iter()
            .zip(&domain.q_max)
            .map(|(&lo, &hi)| rng.random_range(lo..hi) as f32)
            .collect();
        let q64: Vec<f64> = q.iter().map(|&x| f64::from(x)).collect();
        if inside(&q64) {
            out.push(q);
        }
    }
    out
}

fn widen(v: &[f32]) -> Vec<f64> {
    v.iter().map(|&x| f64::from(x)).collect()
}

/// Differences (φ, N, Ṅq̇) of f32 against f64 over `qs`, in `mode`.
fn differences(mlp: &Mlp, qs: &[Vec<f32>], mode: Accumulation, seed: u64) -> [Agreement; 3] {
    let (n, r) = (mlp.input_dim(), mlp.output_dim());
    let mut ws64 = mlp.workspace();
    let mut ws32 = mlp.workspace_in::<f32>();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (mut p64, mut p32) = (vec![0.0; r], vec![0.0f32; r]);
    let (mut j64, mut j32) = (DMatrix::zeros(r, n), DMatrix::<f32>::zeros(r, n));
    let (mut d64, mut d32) = (vec![0.0; r], vec![0.0f32; r]);
    let mut agree: [Agreement; 3] = Default::default();
    for q in qs {
        let qd: Vec<f32> = (0..n).map(|_| rng.random_range(-1.5f32..1.5)).collect();
        let (q64, qd64) = (widen(q), widen(&qd));
        mlp.value_and_jacobian_with(&mut ws64, &q64, &mut p64, &mut j64, mode)
            .expect("f64");
        mlp.value_and_jacobian_with(&mut ws32, q, &mut p32, &mut j32, mode)
            .expect("f32");
        mlp.jacobian_dot_times(&mut ws64, &q64, &qd64, &mut d64)
            .expect("f64");
        SelfMotionCoordinates::<f32>::jacobian_dot_times(mlp, &mut ws32, q, &qd, &mut d32)
            .expect("f32");
        // φ alone (one column: a matrix–vector kernel with another summation order).
        let mut v32 = vec![0.0f32; r];
        SelfMotionCoordinates::<f32>::value(mlp, &mut ws32, q, &mut v32).expect("f32");
        agree[0].add(&p32, &p64);
        agree[0].add(&v32, &p64);
        agree[1].add(j32.as_slice(), j64.as_slice());
        agree[2].add(&d32, &d64);
    }
    agree
}

#[test]
fn shipped_models_agree_in_f32_and_f64_inside_their_domains() {
    for (i, path) in models().iter().enumerate() {
        let (mlp, meta) = load_weights(path).expect("shipped model loads");
        let qs = domain_configs(path, &meta, CONFIGS, 100 + i as u64);
        for mode in [
            Accumulation::Auto,
            Accumulation::Forward,
            Accumulation::Reverse,
        ] {
            let agree = differences(&mlp, &qs, mode, 7 + i as u64);
            let name = path
                .parent()
                .and_then(|p| p.file_name())
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default();
            let [phi, n, ndot] = [0, 1, 2].map(|k| agree[k].relative());
            let [mphi, mn, mndot] = [0, 1, 2].map(|k| agree[k].median_pointwise());
            eprintln!(
                "{name}: {mode:?}: f32 vs f64 over {CONFIGS} configurations: max diff / max norm φ {phi:.2e}, N {n:.2e}, Ṅq̇ {ndot:.2e}; median per configuration φ {mphi:.2e}, N {mn:.2e}, Ṅq̇ {mndot:.2e}"
            );
            for (what, e) in [("φ", phi), ("N", n), ("Ṅq̇", ndot)] {
                assert!(
                    e <= F32_REL_TOL,
                    "{name} {mode:?}: {what} differs by {e:e} relative > {F32_REL_TOL:e}"
                );
                // f32 and f64 really are different evaluations.
                assert!(e > 0.0, "{name}: {what} identical in f32 and f64?");
            }
        }
    }
}

#[test]
fn f32_weights_are_the_file_numbers_as_stored() {
    for path in models() {
        let bytes = std::fs::read(&path).expect("read");
        let file = safetensors::SafeTensors::deserialize(&bytes).expect("safetensors");
        let (mlp, _) = load_weights(&path).expect("load");
        for l in 0..mlp.num_layers() {
            let t = file.tensor(&format!("layers.{l}.weight")).expect("tensor");
            assert_eq!(t.dtype(), safetensors::Dtype::F32, "shipped models are f32");
            let cols = t.shape()[1];
            let w32 = mlp.weight_in::<f32>(l).expect("layer");
            let w64 = mlp.weight(l).expect("layer");
            for (k, c) in t.data().chunks_exact(4).enumerate() {
                let stored = f32::from_le_bytes([c[0], c[1], c[2], c[3]]);
                let (i, j) = (k / cols, k % cols);
                assert_eq!(
                    w32[(i, j)].to_bits(),
                    stored.to_bits(),
                    "layer {l} ({i}, {j})"
                );
                assert_eq!(w64[(i, j)], f64::from(stored));
            }
            let b = file.tensor(&format!("layers.{l}.bias")).expect("tensor");
            let b32 = mlp.bias_in::<f32>(l).expect("layer");
            for (k, c) in b.data().chunks_exact(4).enumerate() {
                assert_eq!(
                    b32[k].to_bits(),
                    f32::from_le_bytes([c[0], c[1], c[2], c[3]]).to_bits()
                );
            }
        }
    }
}

/// Central difference step for the f64 reference derivatives: truncation ≈ h²·|φ‴|/6 ≈
/// 10⁻¹¹, rounding ≈ ε₆₄/h ≈ 10⁻¹¹ — both far below F32_REL_TOL.
const FD_STEP: f64 = 1e-5;

/// N and Ṅq̇ of the f32 evaluation against central differences of the f64 evaluation of
/// the same network (N: differences of φ; Ṅq̇: of N along q̇). Why this tests the f32
/// derivatives: f32 differences cannot resolve a derivative better than ≈ ε₃₂/h ≈ 10⁻³
/// relative, while the f64 function is the f32 one up to the rounding measured above
/// (≤ F32_REL_TOL in its measure). So, in that measure, the difference N₃₂ − FD₆₄ =
/// (N₃₂ − N₆₄) + (N₆₄ − FD₆₄) is at most F32_REL_TOL plus ≈ 10⁻¹⁰, and a wrong f32
/// derivative (a missing factor, a wrong layer, a transposed product) would be off by
/// O(1). Both accumulation orders, forward (n ≤ r or n ≤ 4) and reverse (n = 7 > r = 1),
/// with a normalisation.
#[test]
fn f32_derivatives_match_finite_differences_of_the_network() {
    let cases = [
        (Mlp::random(&[3, 512, 256, 2], 3).expect("valid"), 3_u64),
        (
            Mlp::random(&[7, 64, 48, 1], 5)
                .expect("valid")
                .with_normalisation(Some(Normalisation {
                    offset: vec![0.2; 7],
                    scale: vec![0.8; 7],
                }))
                .expect("valid"),
            4,
        ),
    ];
    for (mlp, seed) in &cases {
        let (n, r) = (mlp.input_dim(), mlp.output_dim());
        let mut rng = ChaCha8Rng::seed_from_u64(*seed);
        let mut ws64 = mlp.workspace();
        let mut ws32 = mlp.workspace_in::<f32>();
        let phi64 = |ws64: &mut MlpWorkspace, q: &[f64]| {
            let mut p = vec![0.0; r];
            mlp.value(ws64, q, &mut p).expect("f64");
            p
        };
        let mut agree_n: [Agreement; 2] = Default::default();
        let mut agree_ndot = Agreement::default();
        for _ in 0..20 {
            let q: Vec<f32> = (0..n).map(|_| rng.random_range(-1.2f32..1.2)).collect();
            let qd: Vec<f32> = (0..n).map(|_| rng.random_range(-1.0f32..1.0)).collect();
            let (q64, qd64) = (widen(&q), widen(&qd));
            // FD of φ along each axis: N; second difference along q̇: q̇ᵀ ∇²φ q̇ = Ṅq̇.
            let mut fd_n = DMatrix::zeros(r, n);
            for k in 0..n {
                let mut plus = q64.clone();
                let mut minus = q64.clone();
                plus[k] += FD_STEP;
                minus[k] -= FD_STEP;
                let (a, b) = (phi64(&mut ws64, &plus), phi64(&mut ws64, &minus));
                for i in 0..r {
                    fd_n[(i, k)] = (a[i] - b[i]) / (2.0 * FD_STEP);
                }
            }
            // Ṅq̇ = d/dt N(q + t q̇) q̇ at t = 0, by a central difference of the f64 N (itself
            // checked against differences of φ in coords_mlp.rs): error ≈ h²·|∂⁴φ| + ε₆₄/h
            // ≈ 1e-10. (A second difference of φ would carry 4ε₆₄/h² ≈ 1e-7, too coarse.)
            let jac64 = |ws64: &mut MlpWorkspace, q: &[f64]| {
                let mut p = vec![0.0; r];
                let mut j = DMatrix::zeros(r, n);
                mlp.value_and_jacobian(ws64, q, &mut p, &mut j)
                    .expect("f64");
                j
            };
            let at =
                |t: f64| -> Vec<f64> { q64.iter().zip(&qd64).map(|(a, d)| a + t * d).collect() };
            let dn = (jac64(&mut ws64, &at(FD_STEP)) - jac64(&mut ws64, &at(-FD_STEP)))
                / (2.0 * FD_STEP);
            let fd_ndot: Vec<f64> = (dn * nalgebra::DVector::from_column_slice(&qd64))
                .iter()
                .copied()
                .collect();
            for (k, mode) in [Accumulation::Forward, Accumulation::Reverse]
                .into_iter()
                .enumerate()
            {
                let mut p32 = vec![0.0f32; r];
                let mut j32 = DMatrix::<f32>::zeros(r, n);
                mlp.value_and_jacobian_with(&mut ws32, &q, &mut p32, &mut j32, mode)
                    .expect("f32");
                agree_n[k].add(j32.as_slice(), fd_n.as_slice());
            }
            let mut d32 = vec![0.0f32; r];
            SelfMotionCoordinates::<f32>::jacobian_dot_times(mlp, &mut ws32, &q, &qd, &mut d32)
                .expect("f32");
            agree_ndot.add(&d32, &fd_ndot);
        }
        for (what, a) in [
            ("N forward", &agree_n[0]),
            ("N reverse", &agree_n[1]),
            ("Ṅq̇", &agree_ndot),
        ] {
            let e = a.relative();
            eprintln!(
                "{:?}: f32 {what} against f64 differences: {e:.2e}",
                mlp.sizes()
            );
            assert!(e <= F32_REL_TOL, "{:?}: {what} off by {e:e}", mlp.sizes());
        }
    }
}

#[test]
fn dynamic_coordinates_evaluate_in_f32() {
    let path = models()
        .into_iter()
        .find(|p| p.to_string_lossy().contains("m3_"));
    let path = path.expect("m3 model");
    let (mlp, meta) = load_weights(&path).expect("load");
    let c = Coordinates::from(mlp.clone());
    let qs = domain_configs(&path, &meta, 5, 1);
    let mut cws = SelfMotionCoordinates::<f32>::workspace(&c);
    let mut mws = mlp.workspace_in::<f32>();
    let (n, r) = (c.input_dim(), c.output_dim());
    for q in &qs {
        let qd = vec![0.5f32; n];
        let (mut a, mut b) = (vec![0.0f32; r], vec![0.0f32; r]);
        let (mut ja, mut jb) = (DMatrix::<f32>::zeros(r, n), DMatrix::<f32>::zeros(r, n));
        c.value_and_jacobian(&mut cws, q, &mut a, &mut ja)
            .expect("dyn");
        SelfMotionCoordinates::<f32>::value_and_jacobian(&mlp, &mut mws, q, &mut b, &mut jb)
            .expect("mlp");
        assert_eq!((&a, &ja), (&b, &jb), "the enum routes to the f32 network");
        c.jacobian_dot_times(&mut cws, q, &qd, &mut a).expect("dyn");
        SelfMotionCoordinates::<f32>::jacobian_dot_times(&mlp, &mut mws, q, &qd, &mut b)
            .expect("mlp");
        assert_eq!(a, b);
    }
    // A workspace of another kind is refused, not misused.
    let subset = Coordinates::from(JointSubset::new(3, &[1, 2]).expect("subset"));
    let mut phi = [0.0f32; 2];
    assert!(subset.value(&mut cws, &qs[0], &mut phi).is_err());
    // The analytic variants evaluate in f32 too and agree with f64.
    let chain2 = PlanarChain::thesis(2).expect("chain");
    let chain3 = PlanarChain::thesis(3).expect("chain");
    let analytic: [(Coordinates, Vec<f32>); 3] = [
        (
            JointSubset::new(3, &[0, 2]).expect("subset").into(),
            vec![0.3, -0.4, 1.1],
        ),
        (
            JointDifferences::for_chain(&chain3).expect("diffs").into(),
            vec![0.3, -0.4, 1.1],
        ),
        (
            TwoLinkInverseMassPhi::new(&chain2)
                .expect("two link")
                .into(),
            vec![0.7, 1.3],
        ),
    ];
    for (c, q) in &analytic {
        let (n, r) = (c.input_dim(), c.output_dim());
        let qd = vec![0.9f32; n];
        let mut w32 = SelfMotionCoordinates::<f32>::workspace(c);
        let mut w64 = c.workspace();
        let (mut p32, mut p64) = (vec![0.0f32; r], vec![0.0; r]);
        let (mut j32, mut j64) = (DMatrix::<f32>::zeros(r, n), DMatrix::zeros(r, n));
        let (mut d32, mut d64) = (vec![0.0f32; r], vec![0.0; r]);
        c.value_and_jacobian(&mut w32, q, &mut p32, &mut j32)
            .expect("f32");
        c.value_and_jacobian(&mut w64, &widen(q), &mut p64, &mut j64)
            .expect("f64");
        c.jacobian_dot_times(&mut w32, q, &qd, &mut d32)
            .expect("f32");
        c.jacobian_dot_times(&mut w64, &widen(q), &widen(&qd), &mut d64)
            .expect("f64");
        let rel = |a: &[f32], b: &[f64]| {
            let mut g = Agreement::default();
            g.add(a, b);
            g.relative()
        };
        assert!(rel(&p32, &p64) <= 1e-6, "{}: φ", c.kind());
        assert!(
            rel(j32.as_slice(), j64.as_slice()) <= 1e-6,
            "{}: N",
            c.kind()
        );
        for (x, y) in d32.iter().zip(&d64) {
            assert!(
                (f64::from(*x) - y).abs() <= 1e-6 * y.abs().max(1.0),
                "{}: Ṅq̇",
                c.kind()
            );
        }
    }
}

#[test]
fn f32_constructor_keeps_the_numbers_and_shares_the_checks() {
    // f32 weights as a trainer would hand them over.
    let w0: Vec<f32> = (0..12).map(|i| 0.1f32 * i as f32 - 0.55).collect();
    let b0: Vec<f32> = vec![0.01, -0.02, 0.03, 0.7];
    let w1: Vec<f32> = vec![0.3, -0.1, 0.25, 0.9];
    let layers = vec![
        (w0.clone(), [4, 3], b0.clone()),
        (w1, [1, 4], vec![0.05f32]),
    ];
    let mlp = Mlp::from_row_major_f32(layers.clone(), None).expect("valid");
    let w32 = mlp.weight_in::<f32>(0).expect("layer");
    for (k, &x) in w0.iter().enumerate() {
        assert_eq!(w32[(k / 3, k % 3)].to_bits(), x.to_bits());
        assert_eq!(mlp.weight(0).expect("layer")[(k / 3, k % 3)], f64::from(x));
    }
    assert_eq!(mlp.bias_in::<f32>(0).expect("bias"), &b0[..]);
    // The same checker as the f64 constructors and the loader: names and numbers.
    let mut bad = layers.clone();
    bad[0].2[2] = f32::NAN;
    match Mlp::from_row_major_f32(bad, None) {
        Err(osmc_core::OsmcError::Weights { tensor, reason }) => {
            assert_eq!(tensor, "layers.0.bias");
            assert!(
                reason.contains("index 2") && reason.contains("NaN"),
                "{reason}"
            );
        }
        other => panic!("expected a Weights error, got {other:?}"),
    }
    let mut bad = layers;
    bad[1].1 = [1, 5];
    match Mlp::from_row_major_f32(bad, None) {
        Err(osmc_core::OsmcError::Weights { tensor, reason }) => {
            assert_eq!(tensor, "layers.1.weight");
            assert!(
                reason.contains("(1, 5)") && reason.contains("needs 5"),
                "{reason}"
            );
        }
        other => panic!("expected a Weights error, got {other:?}"),
    }
}

/// φ of the f32 mode against the f64 network: the same f64 sums of the same (f32) weights,
/// so rounding level in f64 relative to the output's size — not f32's 10⁻⁶.
const MIXED_PHI_TOL: f64 = 1e-12;

#[test]
fn the_mixed_mode_computes_phi_in_f64_and_the_derivatives_in_f32() {
    // `Precision::Mixed` on every shipped model: φ from the f64 value column of the f32
    // sweep agrees with the f64 network to f64 rounding; N and Ṅ(q, q̇) agree to the f32
    // tolerance and are not bit-equal to f64 (they are really computed in f32); the pure
    // f32 mode's φ is not at f64 accuracy.
    for path in models() {
        let (mlp, meta) = load_weights(&path).expect("load");
        let c64 = Coordinates::from(mlp.clone());
        let c32 = c64
            .clone()
            .with_precision(osmc_core::coords::Precision::Mixed)
            .expect("network");
        let pure = c64
            .clone()
            .with_precision(osmc_core::coords::Precision::F32)
            .expect("network");
        let mut wp = pure.workspace();
        let mut worst_pure = 0.0f64;
        let (n, r) = (c64.input_dim(), c64.output_dim());
        let (mut w64, mut w32) = (c64.workspace(), c32.workspace());
        let (mut worst_phi, mut worst_n, mut scale_phi, mut scale_n) =
            (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for q in domain_configs(&path, &meta, 64, 5) {
            let q = widen(&q);
            let qd: Vec<f64> = (0..n).map(|i| 0.4 - 0.3 * i as f64).collect();
            let (mut pa, mut pb) = (vec![0.0; r], vec![0.0; r]);
            let (mut ja, mut jb) = (DMatrix::zeros(r, n), DMatrix::zeros(r, n));
            let (mut ra, mut rb) = (DMatrix::zeros(r, n), DMatrix::zeros(r, n));
            c64.value_jacobian_and_rate(&mut w64, &q, &qd, &mut pa, &mut ja, &mut ra)
                .expect("f64");
            c32.value_jacobian_and_rate(&mut w32, &q, &qd, &mut pb, &mut jb, &mut rb)
                .expect("f32");
            for i in 0..r {
                worst_phi = worst_phi.max((pa[i] - pb[i]).abs());
                scale_phi = scale_phi.max(pa[i].abs());
            }
            worst_n = worst_n.max((&ja - &jb).amax()).max((&ra - &rb).amax());
            scale_n = scale_n.max(ja.amax()).max(ra.amax());
            let mut phi_only = vec![0.0; r];
            c32.value(&mut w32, &q, &mut phi_only).expect("value");
            assert_eq!(
                phi_only,
                pb,
                "{}: φ alone and with the derivatives",
                path.display()
            );
            pure.value(&mut wp, &q, &mut phi_only).expect("value");
            for i in 0..r {
                worst_pure = worst_pure.max((phi_only[i] - pa[i]).abs());
            }
        }
        let (rel_phi, rel_n) = (worst_phi / scale_phi.max(1.0), worst_n / scale_n.max(1.0));
        println!("{}: φ {rel_phi:.2e}, N and Ṅ {rel_n:.2e}", path.display());
        assert!(
            rel_phi <= MIXED_PHI_TOL,
            "{}: φ differs by {rel_phi:.3e}",
            path.display()
        );
        assert!(
            worst_pure / scale_phi.max(1.0) > MIXED_PHI_TOL,
            "{}: the f32 mode's φ is f32",
            path.display()
        );
        assert!(
            rel_n <= F32_REL_TOL && rel_n > 0.0,
            "{}: N, Ṅ differ by {rel_n:.3e}",
            path.display()
        );
    }
}
