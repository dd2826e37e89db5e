//! Running a scenario: the loop. [`crate::build::prepare`] builds and validates robot,
//! coordinates, controller and initial state; this integrates with RK4, logs to MCAP and
//! computes the metrics.
//!
//! The entry points for the CLI and the Python binding are [`run_scenario_file`] and
//! [`run_scenario`]; both return a [`RunResult`] with the logged samples and the metrics —
//! also for a run that failed (then `failure` is set and the log holds what was simulated).

use crate::build::{OnPrepared, Prepared, with_prepared};
use crate::domain_watch::DomainWatch;
use crate::error::{SimError, SimResult};
use crate::interrupt::{Interrupt, Poller};
use crate::log::{Energy, RunLog, Stamp, StateMsg, StatusMsg};
use crate::metrics::{Metrics, MetricsAcc};
use crate::rk4::Rk4;
use crate::robot::SimRobot;
use crate::robot_limits::LimitWatch;
use crate::scenario::Scenario;
use osmc_core::limits::{Crossing, LimitKind};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// A progress bar appears once a run has taken this long (s).
const PROGRESS_AFTER: f64 = 1.0;

/// Options of one run (the CLI flags / Python keyword arguments).
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Replaces `coordinates.model` of the scenario.
    pub model: Option<PathBuf>,
    /// Where to write the MCAP log (None: no log).
    pub out: Option<PathBuf>,
    /// Replaces the scenario's duration (e.g. short horizons in tests).
    pub duration: Option<f64>,
    /// Show a progress bar on stderr for runs longer than a second.
    pub progress: bool,
    /// Stops the run between two steps when it fires (signals, KeyboardInterrupt); the
    /// log is finished with status "interrupted".
    pub interrupt: Option<Interrupt>,
    /// Keep no samples in [`RunResult::samples`] (the CLI: memory stays bounded however
    /// long the run; the log has them all). Otherwise at most
    /// [`crate::limits::MAX_KEPT_SAMPLES`] are kept, and longer runs are refused.
    pub discard_samples: bool,
}

/// The outcome of a run.
#[derive(Debug, Clone)]
pub struct RunResult {
    /// Scenario name.
    pub name: String,
    /// n, m, r.
    pub dims: (usize, usize, usize),
    /// The finished log, if one was written.
    pub log_path: Option<PathBuf>,
    /// Metrics (up to the failure, if any).
    pub metrics: Metrics,
    /// Set when the run diverged or hit a singularity.
    pub failure: Option<SimError>,
    /// Set when the run was interrupted (the signal's name, "SIGINT", or "KeyboardInterrupt").
    pub interrupted: Option<String>,
    /// Every logged sample (same content as `/state` in the log).
    pub samples: Vec<StateMsg>,
}

impl RunResult {
    /// A logged field as a row-major (samples × width) array; the names are
    /// [`crate::fields::FIELDS`] (documented in docs/logs.md).
    pub fn array(&self, field: &str) -> Option<(usize, usize, Vec<f64>)> {
        crate::fields::array(&self.samples, field)
    }

    /// The metrics as a JSON document (the `metrics` of `osmc simulate --json`).
    pub fn metrics_json(&self) -> String {
        serde_json::to_string(&self.metrics).unwrap_or_else(|_| "{}".to_string())
    }

    /// Names accepted by [`RunResult::array`].
    pub const FIELDS: [&'static str; crate::fields::FIELDS.len()] = crate::fields::FIELDS;
}

/// Reads a scenario file and runs it.
pub fn run_scenario_file(path: &Path, opts: &RunOptions) -> SimResult<RunResult> {
    let sc = Scenario::from_file(path)?;
    run_scenario(&sc, opts)
}

/// Runs a parsed scenario.
pub fn run_scenario(sc: &Scenario, opts: &RunOptions) -> SimResult<RunResult> {
    // The loop below is generic; `with_prepared` picks the robot model.
    struct Simulate<'a>(&'a RunOptions);
    impl OnPrepared for Simulate<'_> {
        type Output = RunResult;
        fn on<R: SimRobot>(self, sc: &Scenario, prepared: Prepared<R>) -> SimResult<RunResult> {
            simulate(sc, prepared, self.0)
        }
    }
    with_prepared(sc, opts, Simulate(opts))
}

/// Where a run's duration comes from, for its errors: the `--duration` override or the
/// scenario's `duration`.
fn duration_field(opts: &RunOptions) -> &'static str {
    if opts.duration.is_some() {
        "--duration"
    } else {
        "duration"
    }
}

/// The duration of a run of `sc` with `opts` and its number of steps, or why it is refused
/// (not finite, not > 0, shorter than a step, more than `limits::MAX_STEPS`).
pub(crate) fn run_length(sc: &Scenario, opts: &RunOptions) -> SimResult<(f64, usize)> {
    let duration = opts.duration.unwrap_or(sc.spec.duration);
    let dfield = duration_field(opts);
    if !(duration.is_finite() && duration > 0.0) {
        return Err(sc.bad(
            dfield,
            format!("{} must be > 0", osmc_core::fmt_num(duration)),
        ));
    }
    let steps = crate::limits::step_count(duration, sc.spec.step).map_err(|e| sc.bad(dfield, e))?;
    Ok((duration, steps))
}

/// Builds a run of `sc` with `opts` without simulating it: the robot, the coordinates
/// (`opts.model` included), the controller and the start, and the run's length — every
/// error a run would stop with before its first step.
pub(crate) fn check_run(sc: &Scenario, opts: &RunOptions) -> SimResult<()> {
    run_length(sc, opts)?;
    struct Built;
    impl OnPrepared for Built {
        type Output = ();
        fn on<R: SimRobot>(self, _: &Scenario, _: Prepared<R>) -> SimResult<()> {
            Ok(())
        }
    }
    with_prepared(sc, opts, Built)
}

fn simulate<R: SimRobot>(
    sc: &Scenario,
    prepared: Prepared<R>,
    opts: &RunOptions,
) -> SimResult<RunResult> {
    let Prepared {
        mut lp,
        mut watch,
        q0,
        qd0,
        xa0,
        changes,
        passive,
        controller_parameters,
    } = prepared;
    let (q0, qd0, xa0, changes) = (&q0[..], &qd0[..], &xa0[..], &changes[..]);
    let spec = &sc.spec;
    let n = lp.dof();
    let m = lp.task().dim();
    let r = n - m;
    let h = spec.step;
    let (duration, steps) = run_length(sc, opts)?;
    let dfield = duration_field(opts);
    let log_every = ((spec.log.every / h).round() as usize).max(1);
    if !opts.discard_samples {
        let kept = (steps / log_every) as u64 + 2;
        if kept > crate::limits::MAX_KEPT_SAMPLES {
            return Err(sc.bad(
                dfield,
                format!(
                    "{kept} logged samples would be kept in memory, more than the limit of {} (osmc_sim::limits::MAX_KEPT_SAMPLES); write a log and read it, or raise log.every",
                    crate::limits::MAX_KEPT_SAMPLES
                ),
            ));
        }
    }
    let kinematic = lp.is_kinematic();

    let mut y = vec![0.0; lp.state_dim()];
    y[..n].copy_from_slice(q0);
    if !kinematic {
        y[n..2 * n].copy_from_slice(qd0);
    }
    let off = lp.prefilter_offset();
    if lp.has_prefilter() {
        // At rest at the initial set point, in the prefilter's chart around it.
        let start = lp.start_chart(xa0);
        y[off..off + n].copy_from_slice(start);
    }
    lp.setpoint.copy_from_slice(xa0);
    let mut scratch = vec![0.0; y.len()];
    let mut rk = Rk4::new(y.len());

    let mut acc = MetricsAcc::new(
        lp.task_difference(),
        m,
        xa0,
        changes,
        duration,
        spec.metrics.settle_fraction,
        spec.metrics.settle_abs,
        h,
    );
    if let Some(sq) = &spec.square {
        acc.track_cycles(sq.period);
    }
    if passive {
        acc.track_energy();
    }

    let mut log = match &opts.out {
        Some(out) => {
            let mut meta = BTreeMap::new();
            meta.insert("name".to_string(), spec.name.clone());
            meta.insert("description".to_string(), spec.description.clone());
            meta.insert("file".to_string(), sc.file.clone());
            meta.insert("controller".to_string(), spec.controller.kind.clone());
            let command = if kinematic { "velocity" } else { "torque" };
            meta.insert("command".to_string(), command.to_string());
            meta.insert("task".to_string(), lp.task().to_string());
            meta.insert("robot".to_string(), lp.robot().kind().to_string());
            meta.insert("dof".to_string(), n.to_string());
            meta.insert("step".to_string(), h.to_string());
            meta.insert("duration".to_string(), duration.to_string());
            meta.insert(
                "osmc_version".to_string(),
                env!("CARGO_PKG_VERSION").to_string(),
            );
            meta.insert(
                "controller_parameters".to_string(),
                controller_parameters.to_string(),
            );
            if let Some(model) = sc.model_path(opts.model.as_deref()) {
                meta.insert("model".to_string(), model.display().to_string());
                meta.insert("model_sha256".to_string(), crate::log::sha256_of(&model)?);
            }
            let inputs = sc.input_paths(opts.model.as_deref());
            Some(RunLog::create(out, &inputs, spec.log.scene, &meta)?)
        }
        None => None,
    };

    let started = Instant::now();
    let mut poller = Poller::new(opts.interrupt.as_ref());
    let mut interrupted: Option<String> = None;
    let mut last_sigma = f64::NAN;
    let mut bar: Option<indicatif::ProgressBar> = None;
    let mut samples = Vec::new();
    let mut next_change = 0usize;
    let mut failure: Option<SimError> = None;
    let mut t;
    let mut k = 0usize;
    let qd_bound = spec.limits.max_joint_velocity;
    let min_sigma = spec.limits.min_sigma;
    let mut q_prev = vec![0.0; n];
    let mut qd_prev = vec![0.0; n];
    let limits = lp.robot().joint_limits();
    let declares_limits = LimitKind::ALL.iter().any(|k| limits.has(*k));
    let mut limit_watch = LimitWatch::new(limits.clone(), n, !kinematic);
    let stop_at_limits = spec.limits.stop_at_robot_limits;
    // The step whose grid state the limit watch has seen (a logged step's is seen before it
    // is logged, every other one's after the RK4 step computed its command).
    let mut observed = usize::MAX;
    let mut snap = vec![0.0; n];
    if let Some(w) = watch.as_mut() {
        // The initial state counts too (an initial configuration outside the domain is the
        // most common way to leave it).
        if let Some(v) = w.observe(0.0, 0.0, q0).map_err(|e| sc.bad("initial", e))?
            && spec.limits.stop_outside_domain
        {
            return Err(sc.bad(
                "initial",
                format!("the initial configuration lies outside the coordinates' domain: {v}"),
            ));
        }
    }

    loop {
        t = k as f64 * h;
        // Inputs on the step grid: set-point changes and torque pulses.
        while next_change < changes.len() && changes[next_change].0 <= t + 0.5 * h {
            lp.setpoint.copy_from_slice(&changes[next_change].1);
            next_change += 1;
        }
        lp.tau_ext.fill(0.0);
        for p in &spec.torque_pulse {
            if t + 0.5 * h >= p.start && t + 0.5 * h < p.start + p.duration {
                for i in 0..n {
                    lp.tau_ext[i] += p.tau[i];
                }
            }
        }
        lp.begin_step();
        let last = k >= steps;
        if k.is_multiple_of(log_every) || last {
            if let Err(e) = lp.evaluate(t, &y, &mut scratch) {
                failure = Some(SimError::failed(t, e));
                break;
            }
            let q = &y[..n];
            let qd: Vec<f64> = if kinematic {
                lp.command().to_vec()
            } else {
                y[n..2 * n].to_vec()
            };
            observed = k;
            if let Some(c) =
                limit_watch.observe(t, (q, &qd), (lp.grid_command(), lp.grid_law_command()), h)
                && stop_at_limits
            {
                failure = Some(robot_limit_failure(t, &c));
                break;
            }
            let d = match lp.diagnostics(q, &qd) {
                Ok(d) => d,
                Err(e) => {
                    failure = Some(SimError::failed(t, e));
                    break;
                }
            };
            let msg = StateMsg {
                timestamp: Stamp::from_secs(t),
                t,
                q: q.to_vec(),
                qd: qd.clone(),
                tau: lp.command().to_vec(),
                tau_ext: lp.tau_ext.iter().copied().collect(),
                x: lp.xa().rows(0, m).iter().copied().collect(),
                x_d: lp.desired().pos[..m].to_vec(),
                x_set: lp.setpoint.rows(0, m).iter().copied().collect(),
                xi: lp.xa().rows(m, r).iter().copied().collect(),
                xi_d: lp.desired().pos[m..].to_vec(),
                xi_set: lp.setpoint.rows(m, r).iter().copied().collect(),
                xdd_err: d.xdd_err,
                xdd_curv: d.xdd_curv,
                xdd_cc: d.xdd_cc,
                energy: Energy {
                    kinetic: d.kinetic,
                    potential: d.potential,
                    total: d.kinetic + d.potential,
                },
                sigma_min: d.sigma_min,
                in_domain: watch.as_ref().is_none_or(|w| w.inside),
                limits: limit_watch.counts.map(|c| c as f64),
            };
            // A sample with an infinite or NaN entry ends the run here: JSON has no such
            // numbers (the log would hold nulls).
            if let Some((field, i, v)) = crate::log::first_non_finite(&msg) {
                failure = Some(SimError::failed(
                    t,
                    format!(
                        "{field}[{i}] = {} is not finite (the state diverged)",
                        osmc_core::fmt_num(v)
                    ),
                ));
                break;
            }
            if let Some(l) = log.as_mut() {
                l.write_state(&msg)?;
                l.write_scene(t, &d.points)?;
            }
            if lp.is_kinematic()
                && let Some((i, v)) = msg
                    .qd
                    .iter()
                    .enumerate()
                    .find(|(_, v)| v.abs() > crate::limits::MAX_KINEMATIC_SPEED)
            {
                failure = Some(SimError::failed(
                    t,
                    format!(
                        "the kinematic loop diverged: commanded qd[{i}] = {} beyond {} (the explicit step is stable for step * stiffness < 2; here step = {h}: a smaller step or stiffness helps)",
                        osmc_core::fmt_num(*v),
                        osmc_core::fmt_num(crate::limits::MAX_KINEMATIC_SPEED),
                    ),
                ));
                break;
            }
            let sig = msg.sigma_min;
            last_sigma = sig;
            if !opts.discard_samples {
                samples.push(msg);
            }
            if lp.has_coordinates() && sig < min_sigma {
                failure = Some(SimError::failed(
                    t,
                    format!(
                        "J_a is singular: smallest singular value {:.3e} below {min_sigma:.3e}",
                        sig.max(0.0)
                    ),
                ));
                break;
            }
        }
        if last {
            // Record the final state exactly.
            // Record the final state exactly (the evaluation above refreshed the snapshot).
            let energy = if passive {
                lp.energy(&y[..n], &y[n..2 * n]).unwrap_or(f64::NAN)
            } else {
                0.0
            };
            snap.copy_from_slice(lp.snapshot().as_slice());
            acc.record(t, &snap, &y[..n], energy);
            break;
        }
        q_prev.copy_from_slice(&y[..n]);
        if !kinematic {
            qd_prev.copy_from_slice(&y[n..2 * n]);
        }
        let e_prev = if passive {
            lp.energy(&y[..n], &y[n..2 * n]).unwrap_or(f64::NAN)
        } else {
            0.0
        };
        if let Err(e) = rk.step(&mut lp, t, h, &mut y) {
            // The error comes from an intermediate RK4 stage, whose state may already have
            // left the grid state far behind: say so, with the last logged σ_min.
            failure = Some(SimError::failed(
                t,
                format!(
                    "the RK4 step from t = {t:.4} s diverged (an intermediate stage failed: {e}); the last logged sigma_min was {:.3e}; a smaller step may help",
                    last_sigma.max(0.0)
                ),
            ));
            break;
        }
        // The first RK4 stage evaluated f_a at (t, y_k): lp.snapshot is the exact grid state.
        snap.copy_from_slice(lp.snapshot().as_slice());
        acc.record(t, &snap, &q_prev, e_prev);
        acc.count_step();
        if observed != k {
            if kinematic {
                qd_prev.copy_from_slice(lp.grid_command());
            }
            if let Some(c) = limit_watch.observe(
                t,
                (&q_prev, &qd_prev),
                (lp.grid_command(), lp.grid_law_command()),
                h,
            ) && stop_at_limits
            {
                failure = Some(robot_limit_failure(t, &c));
                break;
            }
        }
        k += 1;
        let tn = k as f64 * h;
        if let Some(w) = watch.as_mut() {
            match w.observe(tn, h, &y[..n]) {
                Ok(Some(v)) if spec.limits.stop_outside_domain => {
                    failure = Some(SimError::failed(
                        tn,
                        format!("left the coordinates' domain: {v} (limits.stop_outside_domain)"),
                    ));
                    break;
                }
                Ok(_) => {}
                Err(e) => {
                    failure = Some(SimError::failed(tn, e));
                    break;
                }
            }
        }
        if let Some(i) = y.iter().position(|v| !v.is_finite()) {
            failure = Some(SimError::failed(
                tn,
                format!("state y[{i}] = {} is not finite", y[i]),
            ));
            break;
        }
        let qd_now: &[f64] = if kinematic {
            // The kinematic loop's velocity is the commanded q̇ = u of the last stage.
            lp.command()
        } else {
            &y[n..2 * n]
        };
        if let Some(i) = qd_now.iter().position(|v| v.is_nan() || v.abs() > qd_bound) {
            failure = Some(SimError::failed(
                tn,
                format!(
                    "|qd[{i}]| = {:.3e} rad/s exceeds the bound limits.max_joint_velocity = {}",
                    qd_now[i].abs(),
                    osmc_core::fmt_num(qd_bound)
                ),
            ));
            break;
        }
        if let Some(reason) = poller.poll() {
            t = tn;
            interrupted = Some(reason);
            break;
        }
        if opts.progress {
            let el = started.elapsed().as_secs_f64();
            if bar.is_none() && el > PROGRESS_AFTER {
                let b = indicatif::ProgressBar::with_draw_target(
                    Some(steps as u64),
                    indicatif::ProgressDrawTarget::stderr(),
                );
                b.set_style(
                    indicatif::ProgressStyle::with_template(
                        "{spinner} [{bar:40}] {pos}/{len} steps, {eta} left",
                    )
                    .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
                );
                bar = Some(b);
            }
            if let Some(b) = &bar
                && k.is_multiple_of(100)
            {
                b.set_position(k as u64);
            }
        }
    }
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let mut metrics = acc.finish(h, started.elapsed().as_secs_f64());
    metrics.domain = watch.as_ref().map(DomainWatch::report);
    metrics.robot_limits = declares_limits.then(|| limit_watch.report().clone());
    let t_reached = if failure.is_some() || interrupted.is_some() {
        t
    } else {
        duration
    };
    let log_path = match log {
        Some(l) => {
            let metrics_json = serde_json::to_string(&metrics).unwrap_or_default();
            let status = StatusMsg {
                timestamp: Stamp::from_secs(t_reached),
                t: t_reached,
                status: if failure.is_some() {
                    "failed".into()
                } else if interrupted.is_some() {
                    "interrupted".into()
                } else {
                    "ok".into()
                },
                reason: match (&failure, &interrupted) {
                    (Some(f), _) => f.to_string(),
                    (None, Some(sig)) => format!("interrupted by {sig} at t = {t_reached:.4} s"),
                    _ => String::new(),
                },
                metrics_json,
            };
            Some(l.finish(&status)?)
        }
        None => None,
    };
    Ok(RunResult {
        name: spec.name.clone(),
        dims: (n, m, r),
        log_path,
        metrics,
        failure,
        interrupted,
        samples,
    })
}

/// The failure of a run stopped at a robot limit (`limits.stop_at_robot_limits`).
fn robot_limit_failure(t: f64, c: &Crossing) -> SimError {
    SimError::failed(
        t,
        format!("stopped at the robot's limits (limits.stop_at_robot_limits): {c}"),
    )
}
