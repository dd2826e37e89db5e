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

use crate::coordinates::DynCoords;
use crate::kin::Kin;
use crate::law::{Desired, Law, LawOutput};
use crate::rk4::OdeSystem;
use nalgebra::{DMatrix, DVector};
use osmc_core::control::Prefilter;
use osmc_core::coords::SelfMotionCoordinates;
use osmc_core::{OsmcError, PlanarChain, Task, Workspace, dynamics, kinematics};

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

/// The closed loop ẏ = F(t, y).
pub struct ClosedLoop {
    /// The robot.
    pub chain: PlanarChain,
    /// The task space.
    pub task: Task,
    ws: Workspace,
    coords: Option<DynCoords>,
    cws: Option<Box<dyn std::any::Any + Send>>,
    /// The control law (an osmc-core controller).
    pub law: Law,
    /// The prefilter (eq. 6.13, osmc-core), if any, over the n augmented coordinates.
    pub prefilter: Option<Prefilter>,
    /// True for the first-order loop q̇ = u.
    pub kinematic: bool,
    /// Zero-order hold of the control output over a step.
    pub zoh: bool,
    /// Raw set point [x̂_d; ξ̂_d] (n), held over a step.
    pub setpoint: DVector<f64>,
    /// External joint torque (n), held over a step.
    pub tau_ext: DVector<f64>,
    /// Optional time-varying task reference (replaces the task part of the set point).
    pub path: Option<Box<dyn TaskPath>>,
    /// Quantities of the last evaluation.
    pub kin: Kin,
    /// Desired trajectory of the last evaluation.
    pub desired: Desired,
    /// Law output of the last evaluation.
    pub out: LawOutput,
    /// q̈ (dynamic) of the last evaluation.
    pub qdd: DVector<f64>,
    held: bool,
    /// f_a(q) at the start of the last step (the exact state on the step grid).
    pub snapshot: DVector<f64>,
    xi: Vec<f64>,
    nbuf: DMatrix<f64>,
    tau_total: Vec<f64>,
    path_pos: Vec<f64>,
    path_vel: Vec<f64>,
}

impl std::fmt::Debug for ClosedLoop {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ClosedLoop")
            .field("n", &self.chain.dof())
            .field("task", &self.task.to_string())
            .field("law", &self.law)
            .field("kinematic", &self.kinematic)
            .finish()
    }
}

impl ClosedLoop {
    /// Assembles a loop. `coords` may be `None` only for a passive run.
    pub fn new(
        chain: PlanarChain,
        task: Task,
        coords: Option<DynCoords>,
        law: Law,
        kinematic: bool,
        prefilter: Option<Prefilter>,
        zoh: bool,
    ) -> Self {
        let n = chain.dof();
        let m = task.dim();
        let r = n - m;
        ClosedLoop {
            ws: Workspace::new(&chain),
            chain,
            task,
            cws: coords.as_ref().map(|c| c.workspace()),
            coords,
            law,
            prefilter,
            kinematic,
            zoh: zoh && !kinematic,
            setpoint: DVector::zeros(n),
            tau_ext: DVector::zeros(n),
            path: None,
            kin: Kin::new(n, m),
            desired: Desired::zeros(n),
            out: LawOutput::new(n, m),
            qdd: DVector::zeros(n),
            held: false,
            snapshot: DVector::zeros(n),
            xi: vec![0.0; r],
            nbuf: DMatrix::zeros(r, n),
            tau_total: vec![0.0; n],
            path_pos: vec![0.0; m],
            path_vel: vec![0.0; m],
        }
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
        let pose = kinematics::forward_kinematics(&self.chain, &mut self.ws, q)?;
        for (i, row) in self.task.rows().enumerate() {
            self.snapshot[i] = pose[row];
        }
        if let (Some(c), Some(cws)) = (self.coords.as_ref(), self.cws.as_mut()) {
            c.value(cws, q, &mut self.xi)?;
            for (i, v) in self.xi.iter().enumerate() {
                self.snapshot[m + i] = *v;
            }
        }
        Ok(())
    }

    /// Fills [`Kin`] at (q, q̇): f_a, J_a, and for the dynamic loop M, C, g, J̇_a q̇.
    pub fn fill_kin(&mut self, q: &[f64], qd: &[f64]) -> Result<(), LoopFailure> {
        let n = self.dof();
        let m = self.task.dim();
        let r = n - m;
        let pose = kinematics::forward_kinematics(&self.chain, &mut self.ws, q)?;
        let jfull = kinematics::jacobian(&self.chain, &mut self.ws, q)?;
        for (i, row) in self.task.rows().enumerate() {
            self.kin.xa[i] = pose[row];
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
        self.kin.qd.copy_from_slice(qd);
        if !self.kinematic {
            self.kin
                .mass
                .copy_from(dynamics::crba(&self.chain, &mut self.ws, q)?);
            self.kin.coriolis.copy_from(dynamics::coriolis_matrix(
                &self.chain,
                &mut self.ws,
                q,
                qd,
            )?);
            self.kin
                .gravity
                .copy_from(dynamics::gravity_torques(&self.chain, &mut self.ws, q)?);
            let jdq = kinematics::jacobian_dot_times_qdot(&self.chain, &mut self.ws, q, qd)?;
            for (i, row) in self.task.rows().enumerate() {
                self.kin.jad_qd[i] = jdq[row];
            }
            // Ṅq̇ is not needed by the log (ẍ_curv is the task term J̇q̇), so it is not evaluated.
        }
        Ok(())
    }

    /// The desired trajectory at t from the prefilter state (or the raw set point) and the path.
    fn fill_desired(&mut self, t: f64, pf: &[f64]) -> Result<(), LoopFailure> {
        let m = self.task.dim();
        match &self.prefilter {
            Some(p) => {
                let d = &mut self.desired;
                p.desired(
                    pf,
                    self.setpoint.as_slice(),
                    &mut d.pos,
                    &mut d.vel,
                    &mut d.acc,
                )?;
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

    /// Evaluates everything at (t, y) without advancing (used before logging).
    pub fn evaluate(&mut self, t: f64, y: &[f64], scratch: &mut [f64]) -> Result<(), LoopFailure> {
        self.derivative(t, y, scratch)
    }

    /// Diagnostics of the state (q, q̇) after [`Self::evaluate`] there: the disturbing task
    /// accelerations of eq. 6.5 (from the controller when it reports them, else
    /// ẍ_err = J M⁻¹ τ_self, ẍ_curv = J̇ q̇, ẍ_CC = J M⁻¹ C q̇ from the chain quantities),
    /// σ_min(J_a), energies and joint positions. Allocates (logging rate only).
    pub fn diagnostics(&mut self, q: &[f64], qd: &[f64]) -> Result<Diagnostics, LoopFailure> {
        let n = self.dof();
        let m = self.task.dim();
        let kinematic = self.kinematic;
        let saved = self.kinematic;
        // Full chain quantities (M, C, J̇q̇) also for the kinematic loop's log.
        self.kinematic = false;
        let filled = self.fill_kin(q, qd);
        self.kinematic = saved;
        filled?;
        let j = self.kin.j();
        // The self-motion part of the command.
        let u_self: DVector<f64> = if self.out.has_u_self {
            DVector::from_column_slice(&self.out.u_self)
        } else if let Some(kxi) = self.law.kinematic_xi_stiffness(m) {
            let nj = self.kin.n_jac();
            let e = DVector::from_iterator(
                n - m,
                (0..n - m).map(|i| kxi[i] * (self.desired.pos[m + i] - self.kin.xa[m + i])),
            );
            nj.transpose() * e
        } else {
            DVector::zeros(n)
        };
        let (err, curv, cc) = if kinematic {
            (
                (&j * &u_self).as_slice().to_vec(),
                vec![0.0; m],
                vec![0.0; m],
            )
        } else if let Some([a, b, c]) = &self.out.accelerations {
            (a.clone(), b.clone(), c.clone())
        } else {
            let chol = self.kin.mass.clone().cholesky().ok_or_else(|| {
                LoopFailure::Core(OsmcError::NotPositiveDefinite {
                    what: "mass matrix".into(),
                })
            })?;
            let minv_uself = chol.solve(&u_self);
            let cq = &self.kin.coriolis * &self.kin.qd;
            let minv_cq = chol.solve(&cq);
            (
                (&j * minv_uself).as_slice().to_vec(),
                self.kin.jad_qd.rows(0, m).iter().copied().collect(),
                (&j * minv_cq).as_slice().to_vec(),
            )
        };
        let sigma_min = match (self.out.sigma_min, self.coords.is_some()) {
            (Some(s), true) => s,
            (_, true) => self
                .kin
                .ja
                .clone()
                .svd(false, false)
                .singular_values
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min),
            _ => 0.0,
        };
        let kinetic = dynamics::kinetic_energy(&self.chain, &mut self.ws, q, qd)?;
        let potential = dynamics::potential_energy(&self.chain, &mut self.ws, q)?;
        let points = kinematics::joint_positions(&self.chain, &mut self.ws, q)?.to_vec();
        Ok(Diagnostics {
            xdd_err: err,
            xdd_curv: curv,
            xdd_cc: cc,
            sigma_min,
            kinetic,
            potential,
            points,
        })
    }

    /// T + V at (q, q̇) (J).
    pub fn energy(&mut self, q: &[f64], qd: &[f64]) -> Result<f64, LoopFailure> {
        Ok(dynamics::kinetic_energy(&self.chain, &mut self.ws, q, qd)?
            + dynamics::potential_energy(&self.chain, &mut self.ws, q)?)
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
    /// Base, joints and tip positions.
    pub points: Vec<[f64; 2]>,
}

impl OdeSystem for ClosedLoop {
    type Error = LoopFailure;

    fn dim(&self) -> usize {
        self.state_dim()
    }

    fn derivative(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), LoopFailure> {
        let n = self.dof();
        let m = self.task.dim();
        let off = self.prefilter_offset();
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
            self.law.evaluate(m, q, qd, &self.desired, &mut self.out)?;
            self.held = true;
        }
        if first {
            // First stage of a step: the exact state on the step grid, kept for metrics.
            if self.out.has_xa {
                self.snapshot.copy_from_slice(&self.out.xa);
            } else {
                self.fill_xa(q)?;
            }
        }
        if self.kinematic {
            dy[..n].copy_from_slice(&self.out.u);
        } else {
            for i in 0..n {
                self.tau_total[i] = self.out.u[i] + self.tau_ext[i];
            }
            let qdd =
                dynamics::forward_dynamics(&self.chain, &mut self.ws, q, qd, &self.tau_total)?;
            self.qdd.copy_from(qdd);
            dy[..n].copy_from_slice(qd);
            dy[n..2 * n].copy_from_slice(self.qdd.as_slice());
        }
        if let Some(p) = &self.prefilter {
            p.derivative(&y[off..], self.setpoint.as_slice(), &mut dy[off..])?;
        }
        Ok(())
    }
}
