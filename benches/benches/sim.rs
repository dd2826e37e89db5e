//! Simulation throughput: 10 s of the 3-DoF arm under the augmented impedance
//! controller at 1 ms RK4 with a 3→512→256→2 MLP (random weights), logging on (MCAP to a
//! temporary file, every 10 ms). Goal ≥ 20× real time on one core. Variants: controller
//! re-evaluated at every RK4 stage (continuous, the default) and once per step (ZOH), and a
//! passive run of the same plant as the baseline measured in the same process.

use criterion::{Criterion, criterion_group, criterion_main};
use osmc_core::coords::{Metric, Mlp, ModelMetadata, SelfMotionCoordinates, save_weights};
use osmc_core::{PlanarChain, Task};
use osmc_sim::{RunOptions, Scenario, run_scenario};
use std::path::{Path, PathBuf};
use std::time::Duration;

const SIM_SECONDS: f64 = 10.0;

fn model_file(dir: &Path) -> PathBuf {
    let chain = PlanarChain::thesis(3).expect("chain");
    let task = Task::parse("x").expect("task");
    let mlp = Mlp::random(&[3, 512, 256, 2], 7).expect("mlp");
    let meta = ModelMetadata::new(
        &chain,
        &task,
        Metric::InverseMass,
        serde_json::json!({"bench": true}),
    );
    let path = dir.join("bench_3_512_256_2.safetensors");
    save_weights(&path, &mlp, &meta).expect("save");
    path
}

fn scenario(model: &Path, kind: &str, rate: &str) -> Scenario {
    let text = format!(
        r#"
name = "bench"
duration = {SIM_SECONDS}
step = 0.001
[robot]
links = 3
task = "x"
[coordinates]
model = "{model}"
[controller]
kind = "{kind}"
stiffness_x = 50.0
stiffness_xi = 5.0
damping_ratio = 0.7
rate = "{rate}"
[initial]
q0 = [1.2, 0.6, 0.4]
[[schedule]]
t = 1.0
dx = [0.1]
[[schedule]]
t = 5.0
dxi = [0.2, 0.0]
"#,
        model = model.display()
    );
    Scenario::from_str_in(&text, "bench.toml", Path::new(".")).expect("scenario")
}

fn bench_sim(c: &mut Criterion) {
    let dir = std::env::temp_dir().join(format!("osmc-bench-sim-{}", std::process::id()));
    std::fs::create_dir_all(&dir).expect("dir");
    let model = model_file(&dir);
    let out = dir.join("bench.mcap");
    let opts = RunOptions {
        out: Some(out),
        ..Default::default()
    };
    let mut g = c.benchmark_group("sim_10s_1ms_3dof_mlp512x256");
    g.sample_size(10);
    g.warm_up_time(Duration::from_secs(1));
    g.measurement_time(Duration::from_secs(5));
    for (name, kind, rate) in [
        ("passive_baseline", "passive", "continuous"),
        ("augmented_zoh", "augmented_impedance", "zoh"),
        ("augmented_continuous", "augmented_impedance", "continuous"),
    ] {
        let sc = scenario(&model, kind, rate);
        g.bench_function(name, |b| {
            b.iter(|| {
                let res = run_scenario(&sc, &opts).expect("runs");
                assert!(res.failure.is_none(), "{:?}", res.failure);
                res.metrics.steps
            })
        });
    }
    // Baseline: the network alone, one ξ, N evaluation per simulated step (10 000).
    let mlp = Mlp::random(&[3, 512, 256, 2], 7).expect("mlp");
    let mut ws = SelfMotionCoordinates::<f64>::workspace(&mlp);
    let mut xi = [0.0; 2];
    let mut jac = nalgebra::DMatrix::zeros(2, 3);
    g.bench_function("mlp_value_and_jacobian_x10000", |b| {
        b.iter(|| {
            for k in 0..10_000 {
                let t = k as f64 * 1e-4;
                let q = [1.2 + t, 0.6 - t, 0.4];
                mlp.value_and_jacobian(&mut ws, &q, &mut xi, &mut jac)
                    .expect("eval");
            }
            xi[0]
        })
    });
    g.finish();
    let _ = std::fs::remove_dir_all(&dir);
}

criterion_group!(benches, bench_sim);
criterion_main!(benches);
