//! Many runs of one scenario from different initial configurations: `osmc sweep` and
//! `osmc.simulate_many`. This is how the decoupling is measured across a model's domain
//! instead of on one schedule.
//!
//! Each run is the scenario as written with `initial.q0` replaced, integrated by the same
//! loop as `osmc simulate` with no log and no kept samples (memory per run is the metrics).
//! The runs are spread over `jobs` worker threads; each worker builds its own robot,
//! coordinates and controller, so nothing is shared but the scenario text. The table
//! holds one row per run, in the order of the configurations whatever the threads did.

use crate::build::{OnPrepared, Prepared, with_prepared};
use crate::error::{SimError, SimResult};
use crate::interrupt::Interrupt;
use crate::metrics::{Metrics, PhaseKind};
use crate::output_file::{OutputFile, check_target, io_reason};
use crate::robot::SimRobot;
use crate::run::{RunOptions, run_scenario};
use crate::scenario::Scenario;
use std::fmt::Write as _;
use std::io::Write as _;
use std::path::{Path, PathBuf};
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};
use std::time::Instant;

pub use crate::coupling::MIN_TRAVEL_RAD;

/// Options of a sweep.
#[derive(Debug, Clone, Default)]
pub struct SweepOptions {
    /// Replaces `coordinates.model`.
    pub model: Option<PathBuf>,
    /// Replaces the scenario's duration.
    pub duration: Option<f64>,
    /// Worker threads (0: one per available core).
    pub jobs: usize,
    /// Stops the sweep between runs and the running ones between two steps.
    pub interrupt: Option<Interrupt>,
    /// Told after each finished run.
    pub progress: Option<Progress>,
}

/// A callback told (finished, total) after each run (a progress bar).
#[derive(Clone)]
pub struct Progress(pub std::sync::Arc<dyn Fn(usize, usize) + Send + Sync>);

impl std::fmt::Debug for Progress {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Progress(..)")
    }
}

/// One run's row of the table.
#[derive(Debug, Clone, PartialEq)]
pub struct SweepRow {
    /// The initial configuration.
    pub q0: Vec<f64>,
    /// Why the run stopped early (None: it ran to the end).
    pub failure: Option<String>,
    /// The run's [`coupling_per_rad`](crate::coupling::coupling_per_rad) (m or rad per rad);
    /// NaN when no ξ-only phase moved the joints by [`MIN_TRAVEL_RAD`].
    pub coupling_per_rad: f64,
    /// max peak ‖x − x_set‖ over the ξ-only phases; NaN for a failed run (a run cut short
    /// must not enter an aggregate as a run without deviation).
    pub peak_task_deviation: f64,
    /// max peak ‖ξ − ξ_set‖ over the task-only phases; NaN for a failed run.
    pub peak_self_deviation: f64,
    /// The longest settling time of the phases that changed a set point (s); NaN when one
    /// did not settle, and for a failed run.
    pub max_settling_time: f64,
    /// Simulated time the run reached (s): the duration, or less when it failed.
    pub simulated: f64,
    /// Whether q left the coordinates' domain (None: no domain).
    pub left_domain: Option<bool>,
    /// Wall time of the run (s).
    pub wall_time: f64,
}

impl SweepRow {
    fn from_metrics(q0: Vec<f64>, m: &Metrics, failure: Option<&SimError>) -> Self {
        let per_rad = crate::coupling::coupling_per_rad(&m.phases).unwrap_or(f64::NAN);
        let (mut dev_x, mut dev_xi, mut settle) = (0.0_f64, 0.0_f64, 0.0_f64);
        for p in &m.phases {
            match p.kind {
                PhaseKind::SelfOnly => dev_x = dev_x.max(p.peak_task_deviation),
                PhaseKind::TaskOnly => dev_xi = dev_xi.max(p.peak_self_deviation),
                _ => {}
            }
            if !matches!(p.kind, PhaseKind::Initial | PhaseKind::None) {
                settle = match p.settling_time {
                    Some(s) => settle.max(s),
                    None => f64::NAN,
                };
            }
        }
        if failure.is_some() {
            (dev_x, dev_xi, settle) = (f64::NAN, f64::NAN, f64::NAN);
        }
        SweepRow {
            q0,
            failure: failure.map(|f| f.to_string()),
            coupling_per_rad: if failure.is_some() { f64::NAN } else { per_rad },
            peak_task_deviation: dev_x,
            peak_self_deviation: dev_xi,
            max_settling_time: settle,
            left_domain: m.domain.as_ref().map(|d| !d.stayed_inside),
            wall_time: m.wall_time,
            simulated: m.t_end,
        }
    }
}

/// The outcome of a sweep.
#[derive(Debug, Clone)]
pub struct SweepResult {
    /// Scenario name.
    pub name: String,
    /// One row per configuration that ran, in their order.
    pub rows: Vec<SweepRow>,
    /// Wall time of the whole sweep (s).
    pub wall_time: f64,
    /// Simulated seconds per run.
    pub duration: f64,
    /// Worker threads used.
    pub jobs: usize,
    /// Set when the sweep was interrupted (the rows hold the runs that finished).
    pub interrupted: Option<String>,
}

impl SweepResult {
    /// The table as CSV: one header line, one line per run.
    pub fn csv(&self) -> String {
        let n = self.rows.first().map_or(0, |r| r.q0.len());
        let mut s = String::from("run");
        for i in 1..=n {
            let _ = write!(s, ",q0_{i}");
        }
        s.push_str(",status,coupling_per_rad,peak_task_deviation,peak_self_deviation,max_settling_time,left_domain,wall_s,reason\n");
        for (k, r) in self.rows.iter().enumerate() {
            let _ = write!(s, "{k}");
            for v in &r.q0 {
                let _ = write!(s, ",{v:.17e}");
            }
            let status = if r.failure.is_some() { "failed" } else { "ok" };
            let left = r.left_domain.map_or("", |b| if b { "1" } else { "0" });
            let reason = r.failure.as_deref().unwrap_or("").replace(['"', '\n'], "'");
            let _ = writeln!(
                s,
                ",{status},{:e},{:e},{:e},{:e},{left},{:.4},\"{reason}\"",
                r.coupling_per_rad,
                r.peak_task_deviation,
                r.peak_self_deviation,
                r.max_settling_time,
                r.wall_time
            );
        }
        s
    }

    /// Writes [`Self::csv`] to `out`, whole or not at all (a temporary renamed onto it; the
    /// target must be absent or a regular file — check it with [`check_table_target`]
    /// before the sweep, so that a bad path does not cost the runs).
    /// `inputs`: the files the sweep read ([`crate::Scenario::input_paths`]), none of
    /// which it may replace.
    pub fn write_csv(&self, out: &Path, inputs: &[PathBuf]) -> SimResult<PathBuf> {
        let mut f = OutputFile::create(out, inputs)?;
        f.write_all(self.csv().as_bytes())
            .map_err(|e| SimError::output(out, io_reason(&e)))?;
        f.commit()
    }

    /// Whether every run failed (the CLI then exits 1: the table holds no result).
    pub fn all_failed(&self) -> bool {
        !self.rows.is_empty() && self.rows.iter().all(|r| r.failure.is_some())
    }

    /// A few lines for the terminal: counts, the coupling distribution (over the runs that
    /// did not fail) and the throughput (of the simulated seconds).
    pub fn summary(&self) -> String {
        let total = self.rows.len();
        let failed = self.rows.iter().filter(|r| r.failure.is_some()).count();
        let left = self
            .rows
            .iter()
            .filter(|r| r.left_domain == Some(true))
            .count();
        let mut c: Vec<f64> = self
            .rows
            .iter()
            .filter(|r| r.failure.is_none())
            .map(|r| r.coupling_per_rad)
            .filter(|v| v.is_finite())
            .collect();
        c.sort_by(f64::total_cmp);
        let q = |p: f64| osmc_core::integrability::quantile(&c, p);
        let mut s = format!(
            "sweep {}: {total} runs ({failed} failed, {left} left the coordinates' domain), {} simulated s each\n",
            self.name,
            osmc_core::fmt_num(self.duration)
        );
        if c.is_empty() {
            s.push_str("task deviation per rad of reconfiguration in the xi-only phases: no run reconfigured the arm\n");
        } else {
            let _ = writeln!(
                s,
                "task deviation per rad of reconfiguration in the xi-only phases ({} runs): median {:.3e}, p95 {:.3e}, max {:.3e}",
                c.len(),
                q(0.5),
                q(0.95),
                q(1.0)
            );
        }
        let cpu: f64 = self.rows.iter().map(|r| r.wall_time).sum();
        // What was simulated, not runs × duration: a failed run stops early.
        let simulated: f64 = self.rows.iter().map(|r| r.simulated).sum();
        let _ = writeln!(
            s,
            "{:.1} s wall on {} threads: {:.2} runs/s, {:.0} simulated s per wall s (each run {:.1}x real time on its thread)",
            self.wall_time,
            self.jobs,
            total as f64 / self.wall_time.max(1e-9),
            simulated / self.wall_time.max(1e-9),
            simulated / cpu.max(1e-9)
        );
        if let Some(why) = &self.interrupted {
            let _ = writeln!(s, "interrupted by {why}: the table holds the finished runs");
        }
        s
    }
}

/// Refuses a table path that cannot be written (a directory, a FIFO, a device, a missing
/// file name, a read-only file, one of `inputs`) before anything is simulated.
pub fn check_table_target(out: &Path, inputs: &[PathBuf]) -> SimResult<()> {
    check_target(out, inputs)
}

/// The scenario with `initial.q0 = q` (and no `x0`).
fn starting_at(sc: &Scenario, q: &[f64]) -> Scenario {
    let mut one = sc.clone();
    one.spec.initial.q0 = Some(q.to_vec());
    one.spec.initial.x0 = None;
    one
}

/// The configuration a scenario starts from: `initial.q0`, or the inverse-kinematics
/// solution of `initial.x0` (and `xi0`) that `osmc simulate` would start from.
pub fn initial_configuration(sc: &Scenario) -> SimResult<Vec<f64>> {
    let opts = RunOptions {
        discard_samples: true,
        ..RunOptions::default()
    };
    struct Start;
    impl OnPrepared for Start {
        type Output = Vec<f64>;
        fn on<R: SimRobot>(self, _: &Scenario, prepared: Prepared<R>) -> SimResult<Vec<f64>> {
            Ok(prepared.q0)
        }
    }
    with_prepared(sc, &opts, Start)
}

/// `count` initial configurations: the scenario's start ([`initial_configuration`]) plus a
/// uniform offset in [−spread, spread] per joint, from a seeded generator (SplitMix64, so
/// that the draws do not change with a dependency's version). The first one is the
/// scenario's own start. Schedules written as offsets (`dx`, `dxi`) move each run by the
/// same amounts from its own start.
pub fn perturbed_configurations(
    sc: &Scenario,
    count: usize,
    spread: f64,
    seed: u64,
) -> SimResult<Vec<Vec<f64>>> {
    if !(spread.is_finite() && spread >= 0.0) {
        return Err(sc.bad(
            "--spread",
            format!("{spread} must be a finite angle ≥ 0 (rad)"),
        ));
    }
    check_run_count(sc, count)?;
    let q0 = initial_configuration(sc)?;
    let mut state = seed ^ 0x9E37_79B9_7F4A_7C15;
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
    };
    Ok((0..count)
        .map(|k| {
            q0.iter()
                .map(|&v| {
                    let u = next();
                    if k == 0 {
                        v
                    } else {
                        v + spread * (2.0 * u - 1.0)
                    }
                })
                .collect()
        })
        .collect())
}

/// `count` runs are at most [`crate::limits::MAX_SWEEP_RUNS`].
fn check_run_count(sc: &Scenario, count: usize) -> SimResult<()> {
    if count > crate::limits::MAX_SWEEP_RUNS {
        return Err(sc.bad(
            "--samples",
            format!(
                "{count} runs exceed the limit of {} runs per sweep (osmc_sim::limits::MAX_SWEEP_RUNS)",
                crate::limits::MAX_SWEEP_RUNS
            ),
        ));
    }
    Ok(())
}

/// Runs the scenario once per configuration in `q0s` and collects the table. A scenario
/// that cannot be built is an error (the first run's); a run that diverges is a row with
/// its `failure`.
pub fn sweep(sc: &Scenario, q0s: &[Vec<f64>], opts: &SweepOptions) -> SimResult<SweepResult> {
    let duration = opts.duration.unwrap_or(sc.spec.duration);
    let jobs = match opts.jobs {
        0 => std::thread::available_parallelism().map_or(1, |n| n.get()),
        j => j,
    }
    .min(q0s.len().max(1));
    let run_opts = RunOptions {
        model: opts.model.clone(),
        out: None,
        duration: opts.duration,
        progress: false,
        interrupt: opts.interrupt.clone(),
        discard_samples: true,
    };
    // Build the first configuration's run once here, with the runs' options: a scenario, a
    // model or a duration that cannot be run fails the sweep with its error instead of
    // failing every row; a later configuration that cannot (q0 of the wrong length, say)
    // becomes a failed row.
    check_run_count(sc, q0s.len())?;
    if let Some(q) = q0s.first() {
        crate::run::check_run(&starting_at(sc, q), &run_opts)?;
    }
    let next = AtomicUsize::new(0);
    let done = AtomicUsize::new(0);
    let stop = AtomicBool::new(false);
    let rows: Mutex<Vec<Option<SweepRow>>> = Mutex::new(vec![None; q0s.len()]);
    let interrupted: Mutex<Option<String>> = Mutex::new(None);
    let started = Instant::now();
    // The calling thread works too: an interrupt check that only answers on the main thread
    // (Python's signal handlers) is then asked by one of the workers.
    let work = || {
        loop {
            if stop.load(Ordering::Relaxed) {
                break;
            }
            let k = next.fetch_add(1, Ordering::Relaxed);
            if k >= q0s.len() {
                break;
            }
            if let Some(why) = opts.interrupt.as_ref().and_then(Interrupt::check) {
                *interrupted.lock().unwrap_or_else(|e| e.into_inner()) = Some(why);
                stop.store(true, Ordering::Relaxed);
                break;
            }
            match run_scenario(&starting_at(sc, &q0s[k]), &run_opts) {
                Ok(res) => {
                    if let Some(why) = res.interrupted {
                        *interrupted.lock().unwrap_or_else(|e| e.into_inner()) = Some(why);
                        stop.store(true, Ordering::Relaxed);
                        break;
                    }
                    let row =
                        SweepRow::from_metrics(q0s[k].clone(), &res.metrics, res.failure.as_ref());
                    rows.lock().unwrap_or_else(|e| e.into_inner())[k] = Some(row);
                }
                Err(e) => {
                    let row = SweepRow::from_metrics(q0s[k].clone(), &Metrics::default(), Some(&e));
                    rows.lock().unwrap_or_else(|e| e.into_inner())[k] = Some(row);
                }
            }
            let d = done.fetch_add(1, Ordering::Relaxed) + 1;
            if let Some(p) = &opts.progress {
                (p.0)(d, q0s.len());
            }
        }
    };
    std::thread::scope(|s| {
        for _ in 1..jobs {
            s.spawn(work);
        }
        work();
    });
    Ok(SweepResult {
        name: sc.spec.name.clone(),
        rows: rows
            .into_inner()
            .unwrap_or_else(|e| e.into_inner())
            .into_iter()
            .flatten()
            .collect(),
        wall_time: started.elapsed().as_secs_f64(),
        duration,
        jobs,
        interrupted: interrupted.into_inner().unwrap_or_else(|e| e.into_inner()),
    })
}
