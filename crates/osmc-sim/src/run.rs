//! Running a scenario: build robot, coordinates and controller from the file, find the
//! initial state, integrate with RK4, log to MCAP, compute the metrics.
//!
//! The entry points for the CLI and the Python binding are [`run_scenario_file`] and
//! [`run_scenario`]; both return a [`RunResult`] with the logged samples and the metrics —
//! also for a run that failed (then `failure` is set and the log holds what was simulated).

use crate::closed_loop::{ClosedLoop, TaskPath};
use crate::coordinates::DynCoords;
use crate::domain_watch::DomainWatch;
use crate::error::{SimError, SimResult};
use crate::interrupt::{Interrupt, Poller};
use crate::law::{Law, LawGains};
use crate::log::{Energy, RunLog, Stamp, StateMsg, StatusMsg};
use crate::metrics::{Metrics, MetricsAcc};
use crate::rk4::Rk4;
use crate::scenario::{ControlRate, ControllerKind, Resolver, Scenario, finite_list};
use osmc_core::control::{IkConfig, Prefilter, solve_augmented_ik, solve_task_ik};
use osmc_core::coords::{Domain, SelfMotionCoordinates};
use osmc_core::coords::{JointDifferences, JointSubset, TwoLinkInverseMassPhi};
use osmc_core::{PlanarChain, STANDARD_GRAVITY, Task};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The largest IK residual accepted for the initial state.
pub const IK_ACCEPT: f64 = 1e-8;
/// Default correction gain of the resolved-rate loop (1/s).
pub const DEFAULT_CORRECTION_GAIN: f64 = 10.0;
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
    /// A logged field as a row-major (samples × width) array: `t`, `q`, `qd`, `tau`,
    /// `tau_ext`, `x`, `x_d`, `x_set`, `xi`, `xi_d`, `xi_set`, `xdd_err`, `xdd_curv`, `xdd_cc`,
    /// `energy` (kinetic, potential, total), `sigma_min`, `in_domain` (1 inside the
    /// coordinate model's domain, 0 outside).
    pub fn array(&self, field: &str) -> Option<(usize, usize, Vec<f64>)> {
        let pick = |s: &StateMsg| -> Option<Vec<f64>> {
            Some(match field {
                "t" => vec![s.t],
                "q" => s.q.clone(),
                "qd" => s.qd.clone(),
                "tau" => s.tau.clone(),
                "tau_ext" => s.tau_ext.clone(),
                "x" => s.x.clone(),
                "x_d" => s.x_d.clone(),
                "x_set" => s.x_set.clone(),
                "xi" => s.xi.clone(),
                "xi_d" => s.xi_d.clone(),
                "xi_set" => s.xi_set.clone(),
                "xdd_err" => s.xdd_err.clone(),
                "xdd_curv" => s.xdd_curv.clone(),
                "xdd_cc" => s.xdd_cc.clone(),
                "energy" => vec![s.energy.kinetic, s.energy.potential, s.energy.total],
                "sigma_min" => vec![s.sigma_min],
                "in_domain" => vec![if s.in_domain { 1.0 } else { 0.0 }],
                _ => return None,
            })
        };
        let width = match self.samples.first() {
            Some(s) => pick(s)?.len(),
            None => {
                pick(&dummy_sample())?;
                0
            }
        };
        let mut data = Vec::with_capacity(width * self.samples.len());
        for s in &self.samples {
            data.extend(pick(s)?);
        }
        Some((self.samples.len(), width, data))
    }

    /// The metrics as a JSON document (the `metrics` of `osmc simulate --json`).
    pub fn metrics_json(&self) -> String {
        serde_json::to_string(&self.metrics).unwrap_or_else(|_| "{}".to_string())
    }

    /// Names accepted by [`RunResult::array`].
    pub const FIELDS: [&'static str; 17] = [
        "t",
        "q",
        "qd",
        "tau",
        "tau_ext",
        "x",
        "x_d",
        "x_set",
        "xi",
        "xi_d",
        "xi_set",
        "xdd_err",
        "xdd_curv",
        "xdd_cc",
        "energy",
        "sigma_min",
        "in_domain",
    ];
}

fn dummy_sample() -> StateMsg {
    StateMsg {
        timestamp: Stamp { sec: 0, nsec: 0 },
        t: 0.0,
        q: vec![],
        qd: vec![],
        tau: vec![],
        tau_ext: vec![],
        x: vec![],
        x_d: vec![],
        x_set: vec![],
        xi: vec![],
        xi_d: vec![],
        xi_set: vec![],
        xdd_err: vec![],
        xdd_curv: vec![],
        xdd_cc: vec![],
        energy: Energy {
            kinetic: 0.0,
            potential: 0.0,
            total: 0.0,
        },
        sigma_min: 0.0,
        in_domain: true,
    }
}

/// Reads a scenario file and runs it.
pub fn run_scenario_file(path: &Path, opts: &RunOptions) -> SimResult<RunResult> {
    let sc = Scenario::from_file(path)?;
    run_scenario(&sc, opts)
}

/// Builds the robot of a scenario.
pub fn build_chain(sc: &Scenario) -> SimResult<PlanarChain> {
    let r = &sc.spec.robot;
    let gravity = r.gravity.unwrap_or(STANDARD_GRAVITY);
    if let Some(u) = &r.urdf {
        let path = sc.resolve(u);
        if !path.exists() {
            return Err(sc.bad("robot.urdf", format!("file {} not found", path.display())));
        }
        let chain = crate::urdf_support::load(&path, r.tip.as_deref())
            .map_err(|e| SimError::bad(&path.display().to_string(), "robot.urdf", e))?;
        return chain
            .with_gravity(gravity)
            .map_err(|e| sc.bad("robot.gravity", e));
    }
    if let Some(n) = r.links {
        return PlanarChain::thesis(n)
            .and_then(|c| c.with_gravity(gravity))
            .map_err(|e| sc.bad("robot.links", e));
    }
    let lengths = r.lengths.clone().unwrap_or_default();
    let masses = match &r.masses {
        Some(m) => m.clone(),
        None => return Err(sc.bad("robot.masses", "required with robot.lengths")),
    };
    PlanarChain::from_lengths_masses(&lengths, &masses, gravity).map_err(|e| {
        // Name the field the culprit came from (a zero mass is not a length problem).
        let field = match &e {
            osmc_core::OsmcError::InvalidParameter { what, .. }
            | osmc_core::OsmcError::NonFinite { what, .. }
            | osmc_core::OsmcError::DimensionMismatch { what, .. }
                if what.contains("mass") =>
            {
                "robot.masses"
            }
            osmc_core::OsmcError::InvalidParameter { what, .. }
            | osmc_core::OsmcError::NonFinite { what, .. }
                if what.contains("gravity") =>
            {
                "robot.gravity"
            }
            _ => "robot.lengths",
        };
        sc.bad(field, e)
    })
}

/// Loads the coordinates of a scenario (or the `model` override) and checks them against
/// the robot (n inputs, r = n − m outputs, the model's robot and task). A trained model comes
/// with the domain it was fitted on (if its file records one); analytic coordinates have none.
pub fn load_coordinates(
    sc: &Scenario,
    chain: &PlanarChain,
    task: &Task,
    model: Option<&Path>,
) -> SimResult<Option<(DynCoords, Option<Domain>)>> {
    let n = chain.dof();
    let r = n - task.dim();
    let c = &sc.spec.coordinates;
    let coords: DynCoords = if let Some(p) = model
        .map(Path::to_path_buf)
        .or_else(|| c.model.as_deref().map(|m| sc.resolve(m)))
    {
        let (coords, domain) = crate::model_support::load(&p, chain, task)?;
        check_dims(sc, &coords, n, r)?;
        return Ok(Some((coords, domain)));
    } else if let Some(kind) = &c.analytic {
        match kind.as_str() {
            "joint_subset" => {
                let joints = c
                    .joints
                    .clone()
                    .ok_or_else(|| sc.bad("coordinates.joints", "required for joint_subset"))?;
                if joints.len() != r {
                    return Err(sc.bad(
                        "coordinates.joints",
                        format!(
                            "{} joints given, but the robot has r = n - m = {r} redundant DoF",
                            joints.len()
                        ),
                    ));
                }
                if let Some(i) = joints.iter().position(|&j| j == 0 || j > n) {
                    return Err(sc.bad(
                        &format!("coordinates.joints[{i}]"),
                        format!("{} is not a joint number in 1..={n}", joints[i]),
                    ));
                }
                // Duplicates are named here, 1-based as the field is (the core would
                // report its 0-based indices).
                for (i, j) in joints.iter().enumerate() {
                    if let Some(p) = joints[..i].iter().position(|k| k == j) {
                        return Err(sc.bad(
                            &format!("coordinates.joints[{i}]"),
                            format!("joint {j} is listed twice (also at coordinates.joints[{p}])"),
                        ));
                    }
                }
                let idx: Vec<usize> = joints.iter().map(|j| j - 1).collect();
                let js = JointSubset::new(n, &idx).map_err(|e| sc.bad("coordinates.joints", e))?;
                DynCoords::new(js, format!("joint_subset {joints:?}"))
            }
            "joint_differences" => {
                no_joints(sc)?;
                let jd = JointDifferences::new(n).map_err(|e| sc.bad("coordinates.analytic", e))?;
                DynCoords::new(jd, "joint_differences")
            }
            "two_link_inverse_mass_phi" => {
                no_joints(sc)?;
                let tl = TwoLinkInverseMassPhi::new(chain)
                    .map_err(|e| sc.bad("coordinates.analytic", e))?;
                DynCoords::new(tl, "two_link_inverse_mass_phi")
            }
            other => {
                return Err(sc.bad(
                    "coordinates.analytic",
                    format!("unknown analytic coordinate {other:?}; known: \"joint_subset\", \"joint_differences\", \"two_link_inverse_mass_phi\""),
                ));
            }
        }
    } else {
        return Ok(None);
    };
    check_dims(sc, &coords, n, r)?;
    Ok(Some((coords, None)))
}

fn check_dims(sc: &Scenario, coords: &DynCoords, n: usize, r: usize) -> SimResult<()> {
    if coords.input_dim() != n || coords.output_dim() != r {
        return Err(sc.bad(
            "coordinates",
            format!(
                "coordinates map {} joints to {} values, the robot needs {n} -> r = {r}",
                coords.input_dim(),
                coords.output_dim()
            ),
        ));
    }
    Ok(())
}

fn no_joints(sc: &Scenario) -> SimResult<()> {
    if sc.spec.coordinates.joints.is_some() {
        return Err(sc.bad("coordinates.joints", "only joint_subset takes joints"));
    }
    Ok(())
}

fn expand(
    sc: &Scenario,
    field: &str,
    v: &Option<crate::scenario::OneOrMany>,
    len: usize,
    default: Option<f64>,
) -> SimResult<Vec<f64>> {
    let v = match (v, default) {
        (Some(v), _) => v.expand(len).map_err(|e| sc.bad(field, e))?,
        (None, Some(d)) => vec![d; len],
        (None, None) => return Err(sc.bad(field, "required by this controller")),
    };
    finite_list(sc, field, &v)?;
    if let Some(i) = v.iter().position(|&x| x < 0.0) {
        return Err(sc.bad(&format!("{field}[{i}]"), format!("{} must be >= 0", v[i])));
    }
    Ok(v)
}

fn check_len(sc: &Scenario, field: &str, v: &[f64], len: usize) -> SimResult<()> {
    if v.len() != len {
        return Err(sc.bad(field, format!("expected {len} values, got {}", v.len())));
    }
    finite_list(sc, field, v)
}

/// The square path of §7.1 (counter-clockwise from the lower-left corner).
#[derive(Debug, Clone)]
struct SquarePath {
    corner: [f64; 2],
    side: f64,
    period: f64,
    cycles: usize,
}

impl TaskPath for SquarePath {
    fn at(&self, t: f64, pos: &mut [f64], vel: &mut [f64]) {
        if t >= self.period * self.cycles as f64 || t < 0.0 {
            pos.copy_from_slice(&self.corner);
            vel.fill(0.0);
            return;
        }
        let u = (t / self.period).fract() * 4.0;
        let edge = (u.floor() as usize).min(3);
        let s = u - edge as f64;
        let speed = 4.0 * self.side / self.period;
        let (start, dir): ([f64; 2], [f64; 2]) = match edge {
            0 => ([0.0, 0.0], [1.0, 0.0]),
            1 => ([1.0, 0.0], [0.0, 1.0]),
            2 => ([1.0, 1.0], [-1.0, 0.0]),
            _ => ([0.0, 1.0], [0.0, -1.0]),
        };
        for i in 0..2 {
            pos[i] = self.corner[i] + self.side * (start[i] + s * dir[i]);
            vel[i] = speed * dir[i];
        }
    }
}

/// Runs a parsed scenario.
pub fn run_scenario(sc: &Scenario, opts: &RunOptions) -> SimResult<RunResult> {
    let spec = &sc.spec;
    let chain = build_chain(sc)?;
    let n = chain.dof();
    let task = Task::parse(&spec.robot.task).map_err(|e| sc.bad("robot.task", e))?;
    let m = task.dim();
    if m >= n && spec.controller.kind != ControllerKind::Passive {
        return Err(sc.bad(
            "robot.task",
            format!("task {task} has {m} coordinates but the robot only {n} joints: not redundant"),
        ));
    }
    let r = n - m;
    if spec.controller.kind == ControllerKind::Nullspace
        && let Some(mp) = &opts.model
    {
        return Err(SimError::bad(
            &mp.display().to_string(),
            "coordinates.model",
            "the null-space baseline projects a joint impedance on joint_subset coordinates; a model cannot replace them",
        ));
    }
    let (coords, domain) = match load_coordinates(sc, &chain, &task, opts.model.as_deref())? {
        Some((c, d)) => (Some(c), d),
        None => (None, None),
    };
    let watch = domain.map(|d| DomainWatch::new(d, &chain, &task));
    let kind = spec.controller.kind;
    if coords.is_none() && kind != ControllerKind::Passive {
        return Err(sc.bad(
            "coordinates",
            "this controller needs coordinates (model or analytic)",
        ));
    }
    if kind == ControllerKind::AugmentedFeedforward && spec.prefilter.is_none() {
        return Err(sc.bad(
            "prefilter",
            "augmented_feedforward needs a [prefilter] section",
        ));
    }
    if kind == ControllerKind::ResolvedRate && spec.controller.resolver.is_none() {
        return Err(sc.bad(
            "controller.resolver",
            "resolved_rate needs resolver = \"pseudoinverse\" or \"augmented_inverse\"",
        ));
    }
    if spec.square.is_some() && task.to_string() != "xy" {
        return Err(sc.bad(
            "square",
            format!("square tracing needs task \"xy\", not \"{task}\""),
        ));
    }
    if kind.is_kinematic() && spec.controller.rate == ControlRate::Zoh {
        return Err(sc.bad("controller.rate", "zoh applies to the dynamic loop only"));
    }
    if kind.is_kinematic() && !spec.torque_pulse.is_empty() {
        return Err(sc.bad("torque_pulse", "torque pulses need the dynamic loop"));
    }

    // Gains.
    let passive = kind == ControllerKind::Passive;
    let needs_k = !passive && kind != ControllerKind::ResolvedRate;
    let kx = expand(
        sc,
        "controller.stiffness_x",
        &spec.controller.stiffness_x,
        m,
        (!needs_k).then_some(0.0),
    )?;
    let kxi = expand(
        sc,
        "controller.stiffness_xi",
        &spec.controller.stiffness_xi,
        r,
        (!needs_k).then_some(0.0),
    )?;
    let needs_zeta = !passive && !kind.is_kinematic();
    let zeta = expand(
        sc,
        "controller.damping_ratio",
        &spec.controller.damping_ratio,
        n,
        (!needs_zeta).then_some(0.0),
    )?;
    let mut stiffness = kx.clone();
    stiffness.extend_from_slice(&kxi);
    let gains = LawGains {
        stiffness,
        damping_ratio: zeta,
        correction_gain: spec
            .controller
            .correction_gain
            .unwrap_or(DEFAULT_CORRECTION_GAIN),
    };
    if !(gains.correction_gain.is_finite() && gains.correction_gain > 0.0) {
        return Err(sc.bad(
            "controller.correction_gain",
            format!("{} must be > 0", gains.correction_gain),
        ));
    }

    // Initial state.
    let init = &spec.initial;
    let q0 = match (&init.q0, &init.x0) {
        (Some(q0), None) => {
            check_len(sc, "initial.q0", q0, n)?;
            q0.clone()
        }
        (None, Some(x0)) => {
            check_len(sc, "initial.x0", x0, m)?;
            let guess = init.q_guess.clone().unwrap_or_else(|| vec![0.3; n]);
            check_len(sc, "initial.q_guess", &guess, n)?;
            if let Some(xi0) = &init.xi0 {
                check_len(sc, "initial.xi0", xi0, r)?;
            }
            let cfg = IkConfig::default();
            let solved = match (&init.xi0, coords.as_ref()) {
                (Some(xi0), Some(c)) => solve_augmented_ik(&chain, &task, c, &guess, x0, xi0, &cfg),
                (Some(_), None) => return Err(sc.bad("initial.xi0", "needs coordinates")),
                (None, _) => solve_task_ik(&chain, &task, &guess, x0, &cfg),
            };

            solved.map_err(|e| {
                sc.bad(
                    "initial.x0",
                    format!("inverse kinematics from q_guess failed: {e}"),
                )
            })?
        }
        _ => return Err(sc.bad("initial", "give exactly one of q0, x0")),
    };
    let qd0 = init.qd0.clone().unwrap_or_else(|| vec![0.0; n]);
    check_len(sc, "initial.qd0", &qd0, n)?;
    if kind.is_kinematic() && qd0.iter().any(|&v| v != 0.0) {
        return Err(sc.bad("initial.qd0", "the kinematic loop has no velocity state"));
    }

    let prefilter = match &spec.prefilter {
        Some(p) => Some(Prefilter::new(n, p.omega, p.zeta).map_err(|e| sc.bad("prefilter", e))?),
        None => None,
    };
    let law = build_law(sc, kind, &chain, task, coords.clone(), &gains, &q0)?;
    let mut lp = ClosedLoop::new(
        chain,
        task,
        coords,
        law,
        kind.is_kinematic(),
        prefilter,
        spec.controller.rate == ControlRate::Zoh,
    );
    lp.fill_kin(&q0, &qd0).map_err(|e| sc.bad("initial", e))?;
    let xa0: Vec<f64> = lp.kin.xa.iter().copied().collect();

    // Schedule → absolute set points.
    let mut changes: Vec<(f64, Vec<f64>)> = Vec::new();
    let mut sp = xa0.clone();
    for (i, e) in spec.schedule.iter().enumerate() {
        let f = |k: &str| format!("schedule[{i}].{k}");
        if let Some(v) = &e.x_d {
            check_len(sc, &f("x_d"), v, m)?;
            sp[..m].copy_from_slice(v);
        }
        if let Some(v) = &e.dx {
            check_len(sc, &f("dx"), v, m)?;
            for k in 0..m {
                sp[k] = xa0[k] + v[k];
            }
        }
        if let Some(v) = &e.xi_d {
            check_len(sc, &f("xi_d"), v, r)?;
            sp[m..].copy_from_slice(v);
        }
        if let Some(v) = &e.dxi {
            check_len(sc, &f("dxi"), v, r)?;
            for k in 0..r {
                sp[m + k] = xa0[m + k] + v[k];
            }
        }
        changes.push((e.t, sp.clone()));
    }
    for (i, p) in spec.torque_pulse.iter().enumerate() {
        check_len(sc, &format!("torque_pulse[{i}].tau"), &p.tau, n)?;
    }
    if let Some(sq) = &spec.square {
        let corner = match &sq.corner {
            Some(c) => {
                check_len(sc, "square.corner", c, 2)?;
                [c[0], c[1]]
            }
            None => [xa0[0], xa0[1]],
        };
        lp.path = Some(Box::new(SquarePath {
            corner,
            side: sq.side,
            period: sq.period,
            cycles: sq.cycles,
        }));
    }

    simulate(sc, lp, watch, &q0, &qd0, &xa0, &changes, opts)
}

/// The osmc-core controller for `kind`.
fn build_law(
    sc: &Scenario,
    kind: ControllerKind,
    chain: &PlanarChain,
    task: Task,
    coords: Option<DynCoords>,
    gains: &LawGains,
    q0: &[f64],
) -> SimResult<Law> {
    let need = |c: Option<DynCoords>| {
        c.ok_or_else(|| sc.bad("coordinates", "this controller needs coordinates"))
    };
    let ctl = |e: osmc_core::OsmcError| sc.bad("controller", e);
    Ok(match kind {
        ControllerKind::Passive => Law::passive(),
        ControllerKind::Kinematic => {
            Law::kinematic(chain, task, need(coords)?, gains).map_err(ctl)?
        }
        ControllerKind::AugmentedImpedance => {
            Law::augmented(chain, task, need(coords)?, gains).map_err(ctl)?
        }
        ControllerKind::AugmentedFeedforward => {
            Law::feedforward(chain, task, need(coords)?, gains).map_err(ctl)?
        }
        ControllerKind::Nullspace => {
            let c = &sc.spec.coordinates;
            let joints = match (c.analytic.as_deref(), &c.joints) {
                (Some("joint_subset"), Some(j)) => j.iter().map(|k| k - 1).collect::<Vec<_>>(),
                _ => {
                    return Err(sc.bad(
                        "coordinates",
                        "the null-space baseline (eq. 3.33) projects a joint impedance: use analytic = \"joint_subset\"",
                    ));
                }
            };
            let mut ws = osmc_core::Workspace::new(chain);
            let mass =
                osmc_core::dynamics::crba(chain, &mut ws, q0).map_err(|e| sc.bad("initial", e))?;
            let diag: Vec<f64> = (0..chain.dof()).map(|i| mass[(i, i)]).collect();
            Law::nullspace(chain, task, joints, gains, &diag, q0).map_err(ctl)?
        }
        ControllerKind::ResolvedRate => match sc
            .spec
            .controller
            .resolver
            .unwrap_or(Resolver::AugmentedInverse)
        {
            Resolver::Pseudoinverse => Law::pseudo_inverse(chain, task, gains).map_err(ctl)?,
            Resolver::AugmentedInverse => {
                Law::augmented_inverse(chain, task, need(coords)?, gains).map_err(ctl)?
            }
        },
    })
}

#[allow(clippy::too_many_arguments)]
fn simulate(
    sc: &Scenario,
    mut lp: ClosedLoop,
    mut watch: Option<DomainWatch>,
    q0: &[f64],
    qd0: &[f64],
    xa0: &[f64],
    changes: &[(f64, Vec<f64>)],
    opts: &RunOptions,
) -> SimResult<RunResult> {
    let spec = &sc.spec;
    let n = lp.dof();
    let m = lp.task.dim();
    let r = n - m;
    let h = spec.step;
    let duration = opts.duration.unwrap_or(spec.duration);
    let dfield = if opts.duration.is_some() {
        "--duration"
    } else {
        "duration"
    };
    if !(duration.is_finite() && duration > 0.0) {
        return Err(sc.bad(
            dfield,
            format!("{} must be > 0", osmc_core::fmt_num(duration)),
        ));
    }
    let steps = crate::limits::step_count(duration, h).map_err(|e| sc.bad(dfield, e))?;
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
    let kinematic = lp.kinematic;

    let mut y = vec![0.0; lp.state_dim()];
    y[..n].copy_from_slice(q0);
    if !kinematic {
        y[n..2 * n].copy_from_slice(qd0);
    }
    let off = lp.prefilter_offset();
    if lp.prefilter.is_some() {
        y[off..off + n].copy_from_slice(xa0);
    }
    lp.setpoint.copy_from_slice(xa0);
    let mut scratch = vec![0.0; y.len()];
    let mut rk = Rk4::new(y.len());

    let mut acc = MetricsAcc::new(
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
    let passive = spec.controller.kind == ControllerKind::Passive;
    if passive {
        acc.track_energy();
    }

    let mut log = match &opts.out {
        Some(out) => {
            let mut meta = BTreeMap::new();
            meta.insert("name".to_string(), spec.name.clone());
            meta.insert("description".to_string(), spec.description.clone());
            meta.insert("file".to_string(), sc.file.clone());
            meta.insert(
                "controller".to_string(),
                format!("{:?}", spec.controller.kind),
            );
            meta.insert("task".to_string(), lp.task.to_string());
            meta.insert("dof".to_string(), n.to_string());
            meta.insert("step".to_string(), h.to_string());
            meta.insert("duration".to_string(), duration.to_string());
            Some(RunLog::create(out, spec.log.scene, &meta)?)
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
        if k % log_every == 0 || last {
            if let Err(e) = lp.evaluate(t, &y, &mut scratch) {
                failure = Some(SimError::failed(t, e));
                break;
            }
            let q = &y[..n];
            let qd: Vec<f64> = if kinematic {
                lp.out.u.to_vec()
            } else {
                y[n..2 * n].to_vec()
            };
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
                tau: lp.out.u.clone(),
                tau_ext: lp.tau_ext.iter().copied().collect(),
                x: lp.kin.xa.rows(0, m).iter().copied().collect(),
                x_d: lp.desired.pos[..m].to_vec(),
                x_set: lp.setpoint.rows(0, m).iter().copied().collect(),
                xi: lp.kin.xa.rows(m, r).iter().copied().collect(),
                xi_d: lp.desired.pos[m..].to_vec(),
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
            snap.copy_from_slice(lp.snapshot.as_slice());
            acc.record(t, &snap, &y[..n], energy);
            break;
        }
        q_prev.copy_from_slice(&y[..n]);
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
        snap.copy_from_slice(lp.snapshot.as_slice());
        acc.record(t, &snap, &q_prev, e_prev);
        acc.count_step();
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
            &lp.out.u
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
                && k % 100 == 0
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
