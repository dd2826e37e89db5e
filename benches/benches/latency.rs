//! The step time of every registered controller on the Panda as a distribution, not a
//! mean: a real-time loop (libfranka's 1 kHz callback) is broken by its slowest steps, which
//! a criterion mean hides. Every entry of `control::REGISTRY` that builds on the Panda's
//! `SpatialChain` (pose task) with the shipped model (`models/panda_pose_inverse_mass`) or
//! the swivel angle is stepped along a smooth seeded trajectory — each joint
//! q_j(t) = q0_j + a_j sin(ω_j t + φ_j), sampled at 1 kHz — with `Instant::now()` around each
//! step; the table gives p50, p99, p99.9 and the maximum, with the CPU model and the load
//! average the figures were taken under (they say nothing on a loaded machine).
//!
//! ```text
//! cargo bench -p osmc-benches --bench latency -- --steps 1000000
//! ```
//!
//! Options: `--steps N` (per controller, default 1 000 000), `--seed S` (default 7).

use osmc_core::RobotModel;
use osmc_core::control::{self, ControllerSpec, Setpoint, State};
use osmc_core::coords::{Coordinates, load_weights};
use osmc_core::spatial::urdf::load_spatial_urdf;
use osmc_core::{Task, task_error};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::hint::black_box;
use std::path::Path;
use std::time::Instant;

/// The Panda's ready pose of the scenarios (scenarios/g_panda_projected_elbow.toml).
const Q0: [f64; 7] = [0.0, -0.3, 0.0, -2.2, 0.0, 0.8, -1.6];
/// The control period the trajectory is sampled at (s).
const DT: f64 = 1e-3;
/// Steps run before the timed ones (caches, branch predictors, lazy set-up).
const WARM_UP: usize = 1000;

struct Options {
    steps: usize,
    seed: u64,
}

fn options() -> Result<Options, String> {
    let mut o = Options {
        steps: 1_000_000,
        seed: 7,
    };
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut value = |name: &str| -> Result<u64, String> {
            let v = args.next().ok_or(format!("{name}: needs a value"))?;
            v.parse().map_err(|e| format!("{name} {v:?}: {e}"))
        };
        match a.as_str() {
            "--steps" => o.steps = value("--steps")?.max(1) as usize,
            "--seed" => o.seed = value("--seed")?,
            "--bench" => {} // what `cargo bench` passes to every harness = false target
            other => return Err(format!("unknown argument {other:?} (--steps N, --seed S)")),
        }
    }
    Ok(o)
}

/// A smooth trajectory around q0: amplitude, frequency and phase per joint, seeded.
struct Trajectory {
    a: [f64; 7],
    w: [f64; 7],
    phase: [f64; 7],
}

impl Trajectory {
    fn new(seed: u64) -> Self {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let mut t = Trajectory {
            a: [0.0; 7],
            w: [0.0; 7],
            phase: [0.0; 7],
        };
        for j in 0..7 {
            t.a[j] = rng.random_range(0.05..0.2);
            t.w[j] = rng.random_range(0.5..3.0);
            t.phase[j] = rng.random_range(0.0..std::f64::consts::TAU);
        }
        t
    }

    fn at(&self, k: usize, q: &mut [f64; 7], qd: &mut [f64; 7]) {
        let t = k as f64 * DT;
        for j in 0..7 {
            let s = self.w[j] * t + self.phase[j];
            q[j] = Q0[j] + self.a[j] * s.sin();
            qd[j] = self.a[j] * self.w[j] * s.cos();
        }
    }
}

/// Nanoseconds at the quantile `p` of sorted times.
fn quantile(sorted: &[u64], p: f64) -> u64 {
    let i = ((sorted.len() as f64 - 1.0) * p).round() as usize;
    sorted[i.min(sorted.len() - 1)]
}

fn micros(ns: u64) -> String {
    format!("{:.2}", ns as f64 / 1000.0)
}

/// The CPU model as lscpu names it (/proc/cpuinfo where lscpu is missing).
fn cpu_model() -> String {
    let from_lscpu = std::process::Command::new("lscpu")
        .output()
        .ok()
        .and_then(|o| String::from_utf8(o.stdout).ok())
        .and_then(|s| {
            s.lines()
                .find(|l| l.trim_start().starts_with("Model name:"))
                .map(|l| l.split_once(':').map_or("", |x| x.1).trim().to_string())
        });
    from_lscpu
        .or_else(|| {
            std::fs::read_to_string("/proc/cpuinfo").ok().and_then(|s| {
                s.lines()
                    .find(|l| l.starts_with("model name"))
                    .map(|l| l.split_once(':').map_or("", |x| x.1).trim().to_string())
            })
        })
        .unwrap_or_else(|| "unknown".into())
}

fn load_average() -> String {
    std::fs::read_to_string("/proc/loadavg")
        .map(|s| s.split_whitespace().take(3).collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|_| "unknown".into())
}

fn main() {
    let o = match options() {
        Ok(o) => o,
        Err(e) => {
            eprintln!("latency: {e}");
            std::process::exit(2);
        }
    };
    let models = Path::new(env!("CARGO_MANIFEST_DIR")).join("../models");
    let arm = load_spatial_urdf(&models.join("urdf/panda.urdf"), Some("panda_hand_tcp"))
        .expect("the shipped Panda URDF");
    let task = Task::parse("pose").expect("pose");
    let learned = Coordinates::from(
        load_weights(models.join("panda_pose_inverse_mass"))
            .expect("the shipped Panda model")
            .0,
    );
    let swivel = Coordinates::analytic("swivel", &arm, None).expect("the swivel angle");
    let trajectory = Trajectory::new(o.seed);
    let mut ws = arm.workspace();
    let x0 = task_error::task_vector(&arm, &mut ws, &Q0, &task).expect("x(q0)");

    println!("CPU: {}", cpu_model());
    println!(
        "load average (1, 5, 15 min) at the start: {}",
        load_average()
    );
    println!(
        "{} timed steps per controller after {WARM_UP} warm-up steps, seed {}, Panda, task \"pose\"\n",
        o.steps, o.seed
    );
    println!("| controller | coordinates | p50 (µs) | p99 (µs) | p99.9 (µs) | max (µs) |");
    println!("|---|---|---:|---:|---:|---:|");
    let mut times = vec![0u64; o.steps];
    let mut skipped = Vec::new();
    for reg in control::REGISTRY {
        for (label, coords) in [("panda_pose_inverse_mass", &learned), ("swivel", &swivel)] {
            // One stiffness for every row (a number broadcasts over any shape), the
            // posture and null-space baselines on joint 3; cut to what `reg` declares.
            let spec = ControllerSpec::new(task)
                .with("stiffness", 100.0)
                .with("damping_ratio", 0.7)
                .with("joints", vec![2usize])
                .with("joint_gains_at", &Q0[..])
                .for_controller(reg);
            let mut ctl = match control::build(reg.name, &arm, Some(coords), &spec) {
                Ok(c) => c,
                Err(e) => {
                    skipped.push(format!("{} ({label}): {e}", reg.name));
                    continue;
                }
            };
            // The set point holds x(q0), ξ(q0) and q0 of the driven joints.
            let d = ctl.setpoint_dim();
            let mut pos = vec![0.0; d];
            pos[..x0.len()].copy_from_slice(&x0);
            let zeros = vec![0.0; d];
            let (mut q, mut qd) = (Q0, [0.0; 7]);
            let mut step = |ctl: &mut Box<dyn control::Controller>, pos: &[f64], k: usize| {
                trajectory.at(k, &mut q, &mut qd);
                let start = Instant::now();
                let r = ctl.step(
                    State { q: &q, qd: &qd },
                    Setpoint {
                        pos,
                        vel: &zeros,
                        acc: &zeros,
                    },
                );
                let ns = start.elapsed().as_nanos() as u64;
                black_box(r).map(|_| ns)
            };
            if let Err(e) = step(&mut ctl, &pos, 0) {
                skipped.push(format!(
                    "{} ({label}): the first step failed: {e}",
                    reg.name
                ));
                continue;
            }
            if let Some(xi) = ctl.output().xi
                && x0.len() + xi.len() == d
            {
                pos[x0.len()..].copy_from_slice(xi);
            }
            let mut failed = None;
            for k in 0..WARM_UP + o.steps {
                match step(&mut ctl, &pos, k) {
                    Ok(ns) if k >= WARM_UP => times[k - WARM_UP] = ns,
                    Ok(_) => {}
                    Err(e) => {
                        failed = Some(format!("step {k}: {e}"));
                        break;
                    }
                }
            }
            if let Some(e) = failed {
                skipped.push(format!("{} ({label}): {e}", reg.name));
                continue;
            }
            times.sort_unstable();
            println!(
                "| {} | {label} | {} | {} | {} | {} |",
                reg.name,
                micros(quantile(&times, 0.5)),
                micros(quantile(&times, 0.99)),
                micros(quantile(&times, 0.999)),
                micros(*times.last().expect("at least one step")),
            );
        }
    }
    println!(
        "\nload average (1, 5, 15 min) at the end: {}",
        load_average()
    );
    if !skipped.is_empty() {
        println!("\nNot timed (they do not build or step on the Panda with these coordinates):");
        for s in skipped {
            println!("- {s}");
        }
    }
}
