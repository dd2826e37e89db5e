//! The closed loop as one ODE for the RK4 integrator: the plant (second-order
//! M q̈ + C q̇ + g = τ + τ_ext, eq. 3.16, or the first-order kinematic loop q̇ = u, eq. 6.2),
//! the controller, and the prefilter state (eq. 6.13), integrated together in the same
//! RK4 stages.
//!
//! State layout: `[q (n), q̇ (n, dynamic loop only), x_d (n), ẋ_d (n)]`, the last two only
//! with a prefilter. Set points and external torques are inputs held constant over a step
//! (they change on the step grid, so no RK4 step straddles a jump). The controller is
//! re-evaluated at every stage (continuous) or once per step (zero-order hold), as the
//! scenario says.

use crate::kin::Kin;
use crate::rk4::OdeSystem;
use crate::robot::SimRobot;
use nalgebra::{DMatrix, DVector};
use osmc_core::control::{
    AccelerationDecomposition, Command, Controller, Prefilter, Setpoint, State, augmented_sigma_min,
};
use osmc_core::coords::{Coordinates, CoordinatesWorkspace, SelfMotionCoordinates};
use osmc_core::robot::TaskRows;
use osmc_core::{OsmcError, Task};

/// Desired trajectory in augmented coordinates: position, velocity, acceleration (n each).
#[derive(Debug, Clone)]
pub struct Desired {
    /// [x_d; ξ_d].
    pub pos: Vec<f64>,
    /// [ẋ_d; ξ̇_d].
    pub vel: Vec<f64>,
    /// [ẍ_d; ξ̈_d].
    pub acc: Vec<f64>,
}

impl Desired {
    /// Zeros for n coordinates.
    pub fn zeros(n: usize) -> Self {
        Desired {
            pos: vec![0.0; n],
            vel: vec![0.0; n],
            acc: vec![0.0; n],
        }
    }
}

/// Why a derivative evaluation failed.
#[derive(Debug, Clone, PartialEq)]
pub enum LoopFailure {
    /// A core algorithm or controller refused (non-finite state, M not positive definite,
    /// J_a singular, ...).
    Core(OsmcError),
}

impl std::fmt::Display for LoopFailure {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            LoopFailure::Core(e) => write!(f, "{e}"),
        }
    }
}

impl From<OsmcError> for LoopFailure {
    fn from(e: OsmcError) -> Self {
        LoopFailure::Core(e)
    }
}

/// A reference path for the task coordinates (square tracing): position and velocity at t.
pub trait TaskPath: Send {
    /// Writes x_d(t) and ẋ_d(t) (length m each).
    fn at(&self, t: f64, pos: &mut [f64], vel: &mut [f64]);
}

/// The closed loop ẏ = F(t, y), for any robot the simulator runs.
pub struct ClosedLoop<R: SimRobot> {
    chain: R,
    task: Task,
    /// The task's rows in the chain's pose.
    rows: TaskRows,
    ws: R::Workspace,
    coords: Option<Coordinates>,
    cws: Option<CoordinatesWorkspace>,
    ctl: Box<dyn Controller>,
    prefilter: Option<Prefilter>,
    kinematic: bool,
    zoh: bool,
    /// Raw set point [x̂_d; ξ̂_d] (n), held over a step.
    pub setpoint: DVector<f64>,
    /// External joint torque (n), held over a step.
    pub tau_ext: DVector<f64>,
    /// Optional time-varying task reference (replaces the task part of the set point).
    pub path: Option<Box<dyn TaskPath>>,
    kin: Kin,
    desired: Desired,
    decomposition: AccelerationDecomposition<R>,
    no_self_motion: Vec<f64>,
    held: bool,
    snapshot: DVector<f64>,
    /// The command at the step's grid state, and the law's own before saturation.
    grid_command: Vec<f64>,
    grid_law_command: Vec<f64>,
    xi: Vec<f64>,
    nbuf: DMatrix<f64>,
    tau_total: Vec<f64>,
    path_pos: Vec<f64>,
    path_vel: Vec<f64>,
    /// The initial task set point x₀ (m): the base of the prefilter's chart
    /// ([`RobotModel::trajectory_chart`]; orientation rows filter log(R R₀ᵀ)).
    chart_base: Vec<f64>,
    /// The set point in the chart (n: task rows charted, ξ rows as they are): the prefilter's input.
    chart_input: Vec<f64>,
    /// The prefilter's chart trajectory s, ṡ, s̈ (n each) before it is mapped back.
    chart_traj: [Vec<f64>; 3],
    /// The tip pose (`pose_dim`).
    pose: Vec<f64>,
    /// The scene's points (base, joints, tip).
    points: Vec<[f64; 3]>,
}

impl<R: SimRobot> std::fmt::Debug for ClosedLoop<R> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClosedLoop")
            .field("robot", &self.chain.kind())
            .field("n", &self.chain.dof())
            .field("task", &self.task.to_string())
            .field("controller", &self.ctl.name())
            .field("kinematic", &self.kinematic)
            .finish()
    }
}

impl<R: SimRobot> ClosedLoop<R> {
    /// The robot the loop runs.
    pub(crate) fn robot(&self) -> &R {
        &self.chain
    }

    /// Assembles a loop around a controller (its [`Command`] decides the plant: torque →
    /// M q̈ + C q̇ + g = τ, velocity → q̇ = u). `coords` are logged as ξ when present.
    pub fn new(
        chain: R,
        task: Task,
        coords: Option<Coordinates>,
        ctl: Box<dyn Controller>,
        prefilter: Option<Prefilter>,
        zoh: bool,
    ) -> Result<Self, OsmcError> {
        let rows = chain.task_rows(&task)?;
        let n = chain.dof();
        let m = task.dim();
        let r = n - m;
        let kinematic = ctl.command() == Command::Velocity;
        Ok(ClosedLoop {
            ws: chain.workspace(),
            pose: vec![0.0; chain.pose_dim()],
            points: Vec::with_capacity(chain.dof() + 2),
            decomposition: AccelerationDecomposition::new(&chain, rows),
            chain,
            task,
            rows,
            cws: coords.as_ref().map(|c| c.workspace()),
            coords,
            ctl,
            prefilter,
            kinematic,
            zoh: zoh && !kinematic,
            setpoint: DVector::zeros(n),
            tau_ext: DVector::zeros(n),
            path: None,
            kin: Kin::new(n, m),
            desired: Desired::zeros(n),
            no_self_motion: vec![0.0; n],
            held: false,
            snapshot: DVector::zeros(n),
            grid_command: vec![0.0; n],
            grid_law_command: vec![0.0; n],
            xi: vec![0.0; r],
            nbuf: DMatrix::zeros(r, n),
            tau_total: vec![0.0; n],
            path_pos: vec![0.0; m],
            path_vel: vec![0.0; m],
            chart_base: vec![0.0; m],
            chart_input: vec![0.0; n],
            chart_traj: [vec![0.0; n], vec![0.0; n], vec![0.0; n]],
        })
    }

    /// Sets the base x₀ (m) of the prefilter's chart and returns x in that chart (n) — the
    /// prefilter's initial state for a start at rest at x = [x₀; ξ₀].
    pub(crate) fn start_chart(&mut self, x: &[f64]) -> &[f64] {
        let m = self.task.dim();
        self.chart_base.copy_from_slice(&x[..m]);
        self.chart_input.copy_from_slice(x);
        self.chain.trajectory_chart(
            &self.rows,
            &self.chart_base,
            &x[..m],
            &mut self.chart_input[..m],
        );
        &self.chart_input
    }

    /// The raw set point in the prefilter's chart, into `chart_input`.
    fn chart_setpoint(&mut self) {
        let m = self.task.dim();
        let sp = self.setpoint.as_slice();
        self.chart_input[m..].copy_from_slice(&sp[m..]);
        self.chain.trajectory_chart(
            &self.rows,
            &self.chart_base,
            &sp[..m],
            &mut self.chart_input[..m],
        );
    }

    /// x ⊖ x_d of two task vectors as the robot model defines it (`RobotModel::task_error`:
    /// a rotation error on SO(3) for orientation rows), for the metrics.
    pub(crate) fn task_difference(&self) -> crate::metrics::TaskDifference {
        let (robot, rows) = (self.chain.clone(), self.rows);
        Box::new(move |x, x_d, out| robot.task_error(&rows, x, x_d, out))
    }

    /// The task space.
    pub fn task(&self) -> &Task {
        &self.task
    }

    /// True for the first-order loop q̇ = u.
    pub fn is_kinematic(&self) -> bool {
        self.kinematic
    }

    /// Whether a prefilter shapes the set points.
    pub fn has_prefilter(&self) -> bool {
        self.prefilter.is_some()
    }

    /// The command (τ or q̇) of the last evaluation.
    pub fn command(&self) -> &[f64] {
        self.ctl.output().command
    }

    /// f_a(q) = [x; ξ] of the last [`Self::fill_kin`].
    pub fn xa(&self) -> &DVector<f64> {
        &self.kin.xa
    }

    /// The desired trajectory of the last evaluation.
    pub fn desired(&self) -> &Desired {
        &self.desired
    }

    /// The command at the start of the last step (the state on the step grid).
    pub fn grid_command(&self) -> &[f64] {
        &self.grid_command
    }

    /// The law's command at the start of the last step before saturation to the effort
    /// limits (the [`Self::grid_command`] where the controller does not saturate).
    pub fn grid_law_command(&self) -> &[f64] {
        &self.grid_law_command
    }

    /// f_a(q) at the start of the last step (the exact state on the step grid).
    pub fn snapshot(&self) -> &DVector<f64> {
        &self.snapshot
    }

    /// n.
    pub fn dof(&self) -> usize {
        self.chain.dof()
    }

    /// Whether coordinates are present (σ_min(J_a) is meaningful).
    pub fn has_coordinates(&self) -> bool {
        self.coords.is_some()
    }

    /// Offset of the prefilter state in y.
    pub fn prefilter_offset(&self) -> usize {
        if self.kinematic {
            self.dof()
        } else {
            2 * self.dof()
        }
    }

    /// Length of the state vector.
    pub fn state_dim(&self) -> usize {
        self.prefilter_offset()
            + if self.prefilter.is_some() {
                2 * self.dof()
            } else {
                0
            }
    }

    /// Call at the start of each step: a zero-order-hold controller is re-evaluated once.
    pub fn begin_step(&mut self) {
        self.held = false;
    }

    /// f_a(q) = [x; ξ] into the snapshot, by values only (no Jacobians).
    fn fill_xa(&mut self, q: &[f64]) -> Result<(), LoopFailure> {
        let m = self.task.dim();
        self.chain.tip_pose(&mut self.ws, q, &mut self.pose)?;
        for (i, &row) in self.rows.rows().iter().enumerate() {
            self.snapshot[i] = self.pose[row];
        }
        if let (Some(c), Some(cws)) = (self.coords.as_ref(), self.cws.as_mut()) {
            c.value(cws, q, &mut self.xi)?;
            for (i, v) in self.xi.iter().enumerate() {
                self.snapshot[m + i] = *v;
            }
        }
        Ok(())
    }

    /// Fills f_a(q) and J_a(q) (the log's x, ξ and the σ_min(J_a) fallback).
    pub fn fill_kin(&mut self, q: &[f64]) -> Result<(), LoopFailure> {
        let n = self.dof();
        let m = self.task.dim();
        let r = n - m;
        let jfull = self
            .chain
            .pose_and_jacobian(&mut self.ws, q, &mut self.pose)?;
        for (i, &row) in self.rows.rows().iter().enumerate() {
            self.kin.xa[i] = self.pose[row];
            for j in 0..n {
                self.kin.ja[(i, j)] = jfull[(row, j)];
            }
        }
        if let (Some(c), Some(cws)) = (self.coords.as_ref(), self.cws.as_mut()) {
            c.value_and_jacobian(cws, q, &mut self.xi, &mut self.nbuf)?;
            for i in 0..r {
                self.kin.xa[m + i] = self.xi[i];
                for j in 0..n {
                    self.kin.ja[(m + i, j)] = self.nbuf[(i, j)];
                }
            }
        }
        Ok(())
    }

    /// The desired trajectory at t from the prefilter state (or the raw set point) and the path.
    fn fill_desired(&mut self, t: f64, pf: &[f64]) -> Result<(), LoopFailure> {
        let m = self.task.dim();
        if self.prefilter.is_some() {
            self.chart_setpoint();
        }
        match &self.prefilter {
            Some(p) => {
                let [s, sd, sdd] = &mut self.chart_traj;
                p.desired(pf, &self.chart_input, s, sd, sdd)?;
                let d = &mut self.desired;
                self.chain.trajectory_from_chart(
                    &self.rows,
                    &self.chart_base,
                    &s[..m],
                    &sd[..m],
                    &sdd[..m],
                    (&mut d.pos[..m], &mut d.vel[..m], &mut d.acc[..m]),
                );
                d.pos[m..].copy_from_slice(&s[m..]);
                d.vel[m..].copy_from_slice(&sd[m..]);
                d.acc[m..].copy_from_slice(&sdd[m..]);
            }
            None => {
                self.desired.pos.copy_from_slice(self.setpoint.as_slice());
                self.desired.vel.fill(0.0);
                self.desired.acc.fill(0.0);
            }
        }
        if let Some(path) = &self.path {
            path.at(t, &mut self.path_pos, &mut self.path_vel);
            for i in 0..m {
                self.desired.pos[i] = self.path_pos[i];
                self.desired.vel[i] = self.path_vel[i];
                self.desired.acc[i] = 0.0;
            }
        }
        Ok(())
    }

    /// One controller step at (q, q̇) on the desired trajectory of the last [`Self::fill_desired`].
    fn step_controller(&mut self, q: &[f64], qd: &[f64]) -> Result<(), LoopFailure> {
        let k = self.ctl.setpoint_dim();
        let d = &self.desired;
        self.ctl.step(
            State { q, qd },
            Setpoint {
                pos: &d.pos[..k],
                vel: &d.vel[..k],
                acc: &d.acc[..k],
            },
        )?;
        Ok(())
    }

    /// The controller's step on a measured state (q, q̇) of a plant outside this loop, at
    /// time t with the prefilter state `pf` (empty without a prefilter): the desired
    /// trajectory from the set point, then one controller step; allocation-free.
    pub(crate) fn control_measured(
        &mut self,
        t: f64,
        q: &[f64],
        qd: &[f64],
        pf: &[f64],
    ) -> Result<(), LoopFailure> {
        self.fill_desired(t, pf)?;
        self.step_controller(q, qd)
    }

    /// d/dt of the prefilter state `pf` under the held set point (nothing without a prefilter).
    pub(crate) fn prefilter_derivative(
        &mut self,
        pf: &[f64],
        dpf: &mut [f64],
    ) -> Result<(), LoopFailure> {
        if self.prefilter.is_some() {
            self.chart_setpoint();
        }
        if let Some(p) = &self.prefilter {
            p.derivative(pf, &self.chart_input, dpf)?;
        }
        Ok(())
    }

    /// The controller's output of its last step.
    pub fn output(&self) -> osmc_core::control::StepView<'_> {
        self.ctl.output()
    }

    /// The controller's registered name.
    pub fn controller_name(&self) -> &'static str {
        self.ctl.name()
    }

    /// Evaluates everything at (t, y) without advancing (used before logging).
    pub fn evaluate(&mut self, t: f64, y: &[f64], scratch: &mut [f64]) -> Result<(), LoopFailure> {
        self.derivative(t, y, scratch)
    }

    /// Diagnostics of the state (q, q̇) after [`Self::evaluate`] there: the disturbing task
    /// accelerations of eq. 6.5 (from the controller when it reports them, else from the
    /// chain quantities by osmc-core's [`AccelerationDecomposition`]), σ_min(J_a), energies
    /// and joint positions. Allocates the returned vectors (logging rate only).
    pub fn diagnostics(&mut self, q: &[f64], qd: &[f64]) -> Result<Diagnostics, LoopFailure> {
        self.fill_kin(q)?;
        let out = self.ctl.output();
        let u_self = out.self_motion_command.unwrap_or(&self.no_self_motion);
        let acc = match (self.kinematic, out.accelerations) {
            (true, _) => self.decomposition.kinematic(&self.chain, q, u_self)?,
            (false, Some(a)) => a,
            (false, None) => self.decomposition.dynamic(&self.chain, q, qd, u_self)?,
        };
        let (xdd_err, xdd_curv, xdd_cc) = (
            acc.xdd_err.to_vec(),
            acc.xdd_curv.to_vec(),
            acc.xdd_cc.to_vec(),
        );
        let sigma_min = match (out.sigma_min_ja, self.coords.is_some()) {
            (Some(s), true) => s,
            (None, true) => augmented_sigma_min(&self.kin.ja)?,
            _ => 0.0,
        };
        let kinetic = self.chain.kinetic_energy(&mut self.ws, q, qd)?;
        let potential = self.chain.potential_energy(&mut self.ws, q)?;
        self.chain.skeleton(&mut self.ws, q, &mut self.points)?;
        let points = self.points.clone();
        Ok(Diagnostics {
            xdd_err,
            xdd_curv,
            xdd_cc,
            sigma_min,
            kinetic,
            potential,
            points,
        })
    }

    /// T + V at (q, q̇) (J).
    pub fn energy(&mut self, q: &[f64], qd: &[f64]) -> Result<f64, LoopFailure> {
        Ok(self.chain.kinetic_energy(&mut self.ws, q, qd)?
            + self.chain.potential_energy(&mut self.ws, q)?)
    }
}

/// Logged diagnostics of one state.
#[derive(Debug, Clone, PartialEq)]
pub struct Diagnostics {
    /// ẍ_err = J M⁻¹ τ_self (kinematic loop: J u_self).
    pub xdd_err: Vec<f64>,
    /// ẍ_curv = J̇ q̇.
    pub xdd_curv: Vec<f64>,
    /// ẍ_CC = J M⁻¹ C q̇.
    pub xdd_cc: Vec<f64>,
    /// σ_min(J_a).
    pub sigma_min: f64,
    /// Kinetic energy (J).
    pub kinetic: f64,
    /// Potential energy (J).
    pub potential: f64,
    /// Base, joints and tip positions (m; z = 0 for a planar chain).
    pub points: Vec<[f64; 3]>,
}

impl<R: SimRobot> OdeSystem for ClosedLoop<R> {
    type Error = LoopFailure;

    fn derivative(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), LoopFailure> {
        let n = self.dof();
        let m = self.task.dim();
        let off = self.prefilter_offset();
        debug_assert!(m <= n);
        let (q, rest) = y.split_at(n);
        let zeros = [0.0; osmc_core::MAX_DOF];
        let qd: &[f64] = if self.kinematic {
            &zeros[..n]
        } else {
            &rest[..n]
        };
        self.fill_desired(t, &y[off..])?;
        let first = !self.held;
        if !(self.zoh && self.held) {
            self.step_controller(q, qd)?;
            self.held = true;
        }
        if first {
            // First stage of a step: the exact state on the step grid, kept for metrics.
            let out = self.ctl.output();
            match (out.x, out.xi) {
                (Some(x), Some(xi)) if x.len() == m && xi.len() == n - m => {
                    self.snapshot.rows_mut(0, m).copy_from_slice(x);
                    self.snapshot.rows_mut(m, n - m).copy_from_slice(xi);
                }
                _ => self.fill_xa(q)?,
            }
            let out = self.ctl.output().command;
            self.grid_command.copy_from_slice(out);
            self.grid_law_command.copy_from_slice(out);
            let law = &mut self.grid_law_command;
            self.ctl.diagnostics(&mut |name, d| {
                if let ("tau_unsaturated", osmc_core::control::Diagnostic::Vector(v)) = (name, d)
                    && v.len() == law.len()
                {
                    law.copy_from_slice(v);
                }
            });
        }
        let u = self.ctl.output().command;
        if self.kinematic {
            dy[..n].copy_from_slice(u);
        } else {
            for i in 0..n {
                self.tau_total[i] = u[i] + self.tau_ext[i];
            }
            let qdd = self
                .chain
                .forward_dynamics(&mut self.ws, q, qd, &self.tau_total)?;
            dy[..n].copy_from_slice(qd);
            dy[n..2 * n].copy_from_slice(qdd.as_slice());
        }
        if self.prefilter.is_some() {
            self.chart_setpoint();
        }
        if let Some(p) = &self.prefilter {
            p.derivative(&y[off..], &self.chart_input, &mut dy[off..])?;
        }
        Ok(())
    }
}
