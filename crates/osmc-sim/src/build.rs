//! The build step of a run: everything a scenario file describes — robot, coordinates,
//! controller (through osmc-core's registry), initial state, set-point schedule and path —
//! built, validated in one place, and handed to the loop as a [`Prepared`] run.

use crate::closed_loop::ClosedLoop;
use crate::domain_watch::DomainWatch;
use crate::error::{SimError, SimResult};
use crate::robot::SimRobot;
use crate::run::RunOptions;
use crate::scenario::RobotKind;
use crate::scenario::{ControlRate, Scenario, finite_list};
use crate::square::SquarePath;
use osmc_core::control::registry::RegistryRobot;
use osmc_core::control::{
    self, Command, IkConfig, NeedsCoordinates, Prefilter, solve_augmented_ik, solve_task_ik,
};
use osmc_core::coords::{Coordinates, Domain};
use osmc_core::spatial::SpatialChain;
use osmc_core::{AnyRobot, PlanarChain, RobotVisitor, STANDARD_GRAVITY, Task};
use std::path::Path;

/// The largest IK residual accepted for the initial state.
pub const IK_ACCEPT: f64 = 1e-8;

/// A validated run on a robot of type `R`, ready for the loop.
#[derive(Debug)]
pub struct Prepared<R: SimRobot> {
    pub(crate) lp: ClosedLoop<R>,
    pub(crate) watch: Option<DomainWatch<R>>,
    pub(crate) q0: Vec<f64>,
    pub(crate) qd0: Vec<f64>,
    pub(crate) xa0: Vec<f64>,
    /// Set-point changes (time, absolute [x_d; ξ_d]).
    pub(crate) changes: Vec<(f64, Vec<f64>)>,
    pub(crate) passive: bool,
    /// Every declared controller parameter at the value it runs with ([`Params::to_json`]).
    ///
    /// [`Params::to_json`]: osmc_core::control::params::Params::to_json
    pub(crate) controller_parameters: serde_json::Value,
}

/// Builds the robot of a scenario: a planar chain, or for `robot.kind = "spatial"` a
/// spatial chain read from the URDF (`robot.tip` names the tip link).
pub fn build_robot(sc: &Scenario) -> SimResult<AnyRobot> {
    match sc.spec.robot.kind {
        RobotKind::Planar => build_chain(sc).map(AnyRobot::from),
        RobotKind::Spatial => build_spatial(sc).map(AnyRobot::from),
    }
}

/// What to do with a prepared run, whatever its robot model ([`with_prepared`]).
pub(crate) trait OnPrepared {
    /// What it gives.
    type Output;
    /// Runs on the prepared run.
    fn on<R: SimRobot>(self, sc: &Scenario, prepared: Prepared<R>) -> SimResult<Self::Output>;
}

/// Builds the scenario's robot, prepares the run on it and hands it to `then`: the one
/// place where the simulator, the sweep and the checks meet the robot model.
pub(crate) fn with_prepared<T: OnPrepared>(
    sc: &Scenario,
    opts: &RunOptions,
    then: T,
) -> SimResult<T::Output> {
    struct Visit<'a, T> {
        sc: &'a Scenario,
        opts: &'a RunOptions,
        then: T,
    }
    impl<T: OnPrepared> RobotVisitor for Visit<'_, T> {
        type Output = SimResult<T::Output>;
        fn visit<R: RegistryRobot>(self, robot: &R) -> Self::Output {
            let prepared = prepare(self.sc, self.opts, robot.clone())?;
            self.then.on(self.sc, prepared)
        }
    }
    build_robot(sc)?.visit(Visit { sc, opts, then })
}

/// Builds the spatial arm of a `robot.kind = "spatial"` scenario.
pub fn build_spatial(sc: &Scenario) -> SimResult<SpatialChain> {
    let r = &sc.spec.robot;
    let Some(u) = &r.urdf else {
        return Err(sc.bad("robot.urdf", "a spatial robot needs a URDF file"));
    };
    let path = sc.resolve(u);
    if !path.exists() {
        return Err(sc.bad("robot.urdf", format!("file {} not found", path.display())));
    }
    let chain = osmc_core::spatial::urdf::load_spatial_urdf(&path, r.tip.as_deref())
        .map_err(|e| SimError::bad(&path.display().to_string(), "robot.urdf", e))?;
    let gravity = r.gravity.unwrap_or(STANDARD_GRAVITY);
    chain
        .with_gravity(nalgebra::Vector3::new(0.0, 0.0, -gravity))
        .map_err(|e| sc.bad("robot.gravity", e))
}

/// Builds the planar chain of a scenario.
pub fn build_chain(sc: &Scenario) -> SimResult<PlanarChain> {
    let r = &sc.spec.robot;
    let gravity = r.gravity.unwrap_or(STANDARD_GRAVITY);
    if let Some(u) = &r.urdf {
        let path = sc.resolve(u);
        if !path.exists() {
            return Err(sc.bad("robot.urdf", format!("file {} not found", path.display())));
        }
        let chain = crate::urdf_support::load(&path, r.tip.as_deref())
            .map_err(|e| crate::robot::planar_urdf_error(&path.display().to_string(), e))?;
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
pub fn load_coordinates<R: SimRobot>(
    sc: &Scenario,
    chain: &R,
    task: &Task,
    model: Option<&Path>,
) -> SimResult<Option<(Coordinates, Option<Domain>)>> {
    let n = chain.dof();
    let r = n - task.dim();
    let c = &sc.spec.coordinates;
    // Joint numbers 1..=n, checked by the core as Python's `joints=` is.
    let joint_indices = |numbers: &[usize]| {
        let numbers: Vec<i64> = numbers.iter().map(|&j| j as i64).collect();
        osmc_core::joint_numbers::joint_indices("coordinates.joints", &numbers, n)
            .map_err(|e| sc.bad("coordinates.joints", e))
    };
    let coords: Coordinates = if let Some(p) = model
        .map(Path::to_path_buf)
        .or_else(|| c.model.as_deref().map(|m| sc.resolve(m)))
    {
        let (coords, domain) = crate::model_support::load(&p, chain, task)?;
        check_dims(sc, &coords, n, r)?;
        let coords = coords
            .with_precision(c.precision)
            .map_err(|e| sc.bad("coordinates.precision", e))?;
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
                let idx = joint_indices(&joints)?;
                Coordinates::analytic("joint_subset", chain, Some(&idx))
                    .map_err(|e| sc.bad("coordinates.joints", e))?
            }
            other => {
                // Every other analytic coordinate takes joints only if it says so (the
                // swivel's shoulder, elbow and wrist, 1-based here as everywhere in a
                // scenario); the robot refuses a name it does not know, with those it does.
                let idx = c.joints.as_deref().map(joint_indices).transpose()?;
                let field = if idx.is_some() && other != osmc_core::coords::SWIVEL_NAME {
                    "coordinates.joints"
                } else {
                    "coordinates.analytic"
                };
                Coordinates::analytic(other, chain, idx.as_deref()).map_err(|e| sc.bad(field, e))?
            }
        }
    } else {
        return Ok(None);
    };
    check_dims(sc, &coords, n, r)?;
    if c.precision != osmc_core::coords::Precision::F64 {
        return Err(sc.bad(
            "coordinates.precision",
            "\"f32\" and \"mixed\" apply to a model file; analytic coordinates are evaluated in f64",
        ));
    }
    Ok(Some((coords, None)))
}

fn check_dims(sc: &Scenario, coords: &Coordinates, n: usize, r: usize) -> SimResult<()> {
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

fn check_len(sc: &Scenario, field: &str, v: &[f64], len: usize) -> SimResult<()> {
    if v.len() != len {
        return Err(sc.bad(field, format!("expected {len} values, got {}", v.len())));
    }
    finite_list(sc, field, v)
}

/// Builds everything a run on `chain` needs from a parsed scenario, validating it on the
/// way (every refusal names the scenario field).
pub fn prepare<R: SimRobot>(sc: &Scenario, opts: &RunOptions, chain: R) -> SimResult<Prepared<R>> {
    let spec = &sc.spec;
    let n = chain.dof();
    let task = Task::parse(&spec.robot.task).map_err(|e| sc.bad("robot.task", e))?;
    let rows = chain
        .task_rows(&task)
        .map_err(|e| sc.bad("robot.task", e))?;
    let m = task.dim();
    let reg = spec
        .controller
        .registration()
        .map_err(|e| sc.bad("controller.kind", e))?;
    let passive = spec.controller.is_passive();
    let kinematic = reg.command == Command::Velocity;
    if m >= n && !passive {
        return Err(sc.bad(
            "robot.task",
            format!("task {task} has {m} coordinates but the robot only {n} joints: not redundant"),
        ));
    }
    let r = n - m;
    let (coords, domain) = match load_coordinates(sc, &chain, &task, opts.model.as_deref())? {
        Some((c, d)) => (Some(c), d),
        None => (None, None),
    };
    let watch = match domain {
        Some(d) => {
            Some(DomainWatch::new(d, &chain, &task).map_err(|e| sc.bad("coordinates.model", e))?)
        }
        None => None,
    };
    if coords.is_none() && reg.coordinates == NeedsCoordinates::Required {
        return Err(sc.bad(
            "coordinates",
            format!("{} needs coordinates (model or analytic)", reg.name),
        ));
    }
    if reg.trajectory && spec.prefilter.is_none() {
        return Err(sc.bad(
            "prefilter",
            format!("{} needs a [prefilter] section", reg.name),
        ));
    }
    if spec.square.is_some() && task.to_string() != "xy" {
        return Err(sc.bad(
            "square",
            format!("square tracing needs task \"xy\", not \"{task}\""),
        ));
    }
    if kinematic && spec.controller.rate == ControlRate::Zoh {
        return Err(sc.bad("controller.rate", "zoh applies to the dynamic loop only"));
    }
    if kinematic && !spec.torque_pulse.is_empty() {
        return Err(sc.bad("torque_pulse", "torque pulses need the dynamic loop"));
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
    if kinematic && qd0.iter().any(|&v| v != 0.0) {
        return Err(sc.bad("initial.qd0", "the kinematic loop has no velocity state"));
    }

    let prefilter = match &spec.prefilter {
        Some(p) => Some(Prefilter::new(n, p.omega0, p.zeta).map_err(|e| sc.bad("prefilter", e))?),
        None => None,
    };
    let (_, params) = crate::controller_params::controller_params(sc, reg, n, task, &q0)?;
    let controller_parameters = params.to_json();
    let ctl = control::build_resolved(reg, &chain, coords.as_ref(), &task, &params)
        .map_err(|e| sc.bad("controller", e))?;
    let k = ctl.setpoint_dim();
    if k != n && k != m {
        return Err(sc.bad(
            "coordinates",
            format!(
                "{} takes {k} set points, but the task and coordinates give m + r = {n} (a \
                 controller that drives joints takes one set point per driven joint after the \
                 task part: give analytic = \"joint_subset\" coordinates of r joints)",
                reg.name,
            ),
        ));
    }
    let mut lp = ClosedLoop::new(
        chain.clone(),
        task,
        coords,
        ctl,
        prefilter,
        spec.controller.rate == ControlRate::Zoh,
    )
    .map_err(|e| sc.bad("task", e))?;
    lp.fill_kin(&q0).map_err(|e| sc.bad("initial", e))?;
    let xa0: Vec<f64> = lp.xa().iter().copied().collect();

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
            // x₀ ⊕ dx: added, or for orientation rows composed on SO(3) by the robot model.
            chain.task_offset(&rows, &xa0[..m], v, &mut sp[..m]);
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

    Ok(Prepared {
        lp,
        watch,
        q0,
        qd0,
        xa0,
        changes,
        passive,
        controller_parameters,
    })
}

impl<R: SimRobot> Prepared<R> {
    /// The closed loop's initial state y₀ = [q₀; q̇₀ (dynamic loop); prefilter state], with
    /// the set point at the initial [x; ξ] (as the loop in `run.rs` starts).
    pub fn initial_state(&mut self) -> Vec<f64> {
        let n = self.lp.dof();
        let mut y = vec![0.0; self.lp.state_dim()];
        y[..n].copy_from_slice(&self.q0);
        if !self.lp.is_kinematic() {
            y[n..2 * n].copy_from_slice(&self.qd0);
        }
        let off = self.lp.prefilter_offset();
        if self.lp.has_prefilter() {
            // At rest at the initial set point, in the prefilter's chart around it.
            let start = self.lp.start_chart(&self.xa0);
            y[off..off + n].copy_from_slice(start);
        }
        self.lp.setpoint.copy_from_slice(&self.xa0);
        y
    }

    /// The scratch of one integration step for states like [`Prepared::initial_state`].
    pub fn integrator(&self) -> crate::rk4::Rk4 {
        crate::rk4::Rk4::new(self.lp.state_dim())
    }

    /// One RK4 step of the closed loop from (t, y), without logging or metrics — what the
    /// run's inner loop does per step; allocation-free.
    pub fn step(
        &mut self,
        rk: &mut crate::rk4::Rk4,
        t: f64,
        h: f64,
        y: &mut [f64],
    ) -> Result<(), crate::closed_loop::LoopFailure> {
        self.lp.begin_step();
        rk.step(&mut self.lp, t, h, y)
    }
}
