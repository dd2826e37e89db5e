//! An operational-space controller as robosuite's `OperationalSpaceController` (OSC_POSE;
//! Zhu et al., robosuite, `robosuite/controllers/osc.py` and `controllers/base_controller`,
//! after Khatib, "A unified approach for motion and force control of robot manipulators:
//! the operational space formulation", IEEE J-RA 3(1), 1987):
//!
//! τ = Jᵀ Λ̂ (−k_p ẽ − k_v (J q̇ − ẋ_d)) + C q̇ + g + Pᵀ-projected posture,
//! posture = M (k₀ (q_d − q) − d₀ q̇),  P τ = τ − Jᵀ M_x J M⁻¹ τ (dynamically consistent),
//!
//! * k_v = 2 ζ √k_p per axis and d₀ = 2 ζ₀ √k₀ per joint (robosuite: ζ = 1, k₀ = 10): gains
//!   of a unit-mass task and a unit-inertia posture, the inertia coming from Λ̂ and M;
//! * Λ̂: with position and orientation rows in the task, robosuite's default
//!   `uncouple_pos_ori = True` — Λ̂ = diag(Λ_pos, Λ_ori), the inverses of the position and
//!   orientation blocks of J M⁻¹ Jᵀ — else the task mass M_x = (J M⁻¹ Jᵀ)⁻¹;
//! * ẽ: position x − x_d; orientation robosuite's `orientation_error` (½ Σᵢ rᵢ × r_{d,i} of
//!   the rotation matrices' columns, sin θ u), i.e. v = log(R R_dᵀ) scaled by sin θ / θ;
//! * the compensation is robosuite's `torque_compensation` = MuJoCo's `qfrc_bias` = C q̇ + g;
//!   with `compensate_velocity` the task also gets −Jᵀ M_x J̇ q̇, completing the
//!   operational-space μ;
//! * q_d: the set point's posture joints, the others at the first step's configuration
//!   (robosuite's `initial_joint`).

use crate::control::cartesian_impedance::{POSTURE_CONTROLLER_PARAMS, posture_controller_spec};
use crate::control::controller::{
    Command, Controller, Diagnostic, Setpoint, State, StepView, check_step, visit_all,
};
use crate::control::params::{COMPENSATE_VELOCITY, Params, SINGULAR_THRESHOLD};
use crate::control::registry::{NeedsCoordinates, Registration, build_fns};
use crate::control::task_dynamics::{Posture, TaskDynamics, rescale_rotation_error, rotation_rows};
use crate::coords::Coordinates;
use crate::error::{OsmcError, Result};
use crate::linalg::dense::{mat_vec, tr_mat_vec};
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::robot::RobotModel;
use crate::task::Task;
use nalgebra::DMatrix;

/// robosuite's OSC as a [`Controller`]; set points [x_d; q_d,k] for the posture joints k.
#[derive(Debug)]
pub struct OperationalSpace<R: RobotModel> {
    chain: R,
    task: Task,
    kp: Vec<f64>,
    kv: Vec<f64>,
    k0: Vec<f64>,
    d0: Vec<f64>,
    compensate: bool,
    singular_threshold: f64,
    posture: Posture,
    td: TaskDynamics<R>,
    /// Λ̂ (m × m) and the scratch of its blocks' factorisation.
    lam: DMatrix<f64>,
    blocks: DMatrix<f64>,
    a: Vec<f64>,
    f: Vec<f64>,
    mu: Vec<f64>,
    col: Vec<f64>,
    tau0: Vec<f64>,
    tau_null: Vec<f64>,
    tau: Vec<f64>,
    xi: Vec<f64>,
}

impl<R: RobotModel> OperationalSpace<R> {
    /// Task gains k_p, ζ (m each), joint gains k₀, d₀ (n each), the posture joints.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        chain: &R,
        task: Task,
        (kp, zeta): (&[f64], &[f64]),
        (k0, d0): (Vec<f64>, Vec<f64>),
        joints: Vec<usize>,
        compensate_velocity: bool,
        singular_threshold: f64,
    ) -> Result<Self> {
        let (n, m) = (chain.dof(), task.dim());
        let kv = crate::control::task_dynamics::check_posture_controller(
            chain,
            &task,
            (kp, zeta),
            (&k0, &d0),
            singular_threshold,
        )?;
        let r = joints.len();
        Ok(OperationalSpace {
            chain: chain.clone(),
            task,
            kp: kp.to_vec(),
            kv,
            k0,
            d0,
            compensate: compensate_velocity,
            singular_threshold,
            posture: Posture::new(n, joints)?,
            td: TaskDynamics::new(chain, m),
            lam: DMatrix::zeros(m, m),
            blocks: DMatrix::zeros(m, m),
            a: vec![0.0; m],
            f: vec![0.0; m],
            mu: vec![0.0; m],
            col: vec![0.0; m],
            tau0: vec![0.0; n],
            tau_null: vec![0.0; n],
            tau: vec![0.0; n],
            xi: vec![0.0; r],
        })
    }

    /// Λ̂ = diag(Λ_pos, Λ_ori) when the task has both kinds of rows, else M_x.
    fn task_mass(&mut self, rot: Option<usize>) -> Result<()> {
        let m = self.task.dim();
        let Some(r0) = rot.filter(|_| m > 3) else {
            self.lam.copy_from(&self.td.mx);
            return Ok(());
        };
        let is_rot = |i: usize| i >= r0 && i < r0 + 3;
        for i in 0..m {
            for j in 0..m {
                self.blocks[(i, j)] = if is_rot(i) == is_rot(j) {
                    self.td.lambda_inv[(i, j)]
                } else {
                    0.0
                };
            }
        }
        if !cholesky_in_place(&mut self.blocks) {
            return Err(OsmcError::NotPositiveDefinite {
                what: "the position and orientation blocks of J M⁻¹ Jᵀ".into(),
            });
        }
        for c in 0..m {
            self.col.fill(0.0);
            self.col[c] = 1.0;
            cholesky_solve_in_place(&self.blocks, &mut self.col);
            for i in 0..m {
                self.lam[(i, c)] = self.col[i];
            }
        }
        Ok(())
    }
}

impl<R: RobotModel> Controller for OperationalSpace<R> {
    fn name(&self) -> &'static str {
        REGISTRATION.name
    }
    fn command(&self) -> Command {
        Command::Torque
    }
    fn dof(&self) -> usize {
        self.chain.dof()
    }
    fn task(&self) -> &Task {
        &self.task
    }
    fn setpoint_dim(&self) -> usize {
        self.task.dim() + self.posture.joints.len()
    }
    fn step(&mut self, s: State<'_>, sp: Setpoint<'_>) -> Result<()> {
        check_step(self.dof(), self.setpoint_dim(), &s, &sp, true)?;
        let (n, m) = (self.dof(), self.task.dim());
        let rows = self.chain.task_rows(&self.task)?;
        self.td.update(
            &self.chain,
            &rows,
            (s.q, s.qd),
            &sp.pos[..m],
            self.singular_threshold,
        )?;
        let rot = rotation_rows(&self.chain, &rows);
        if let Some(i) = rot {
            // sin θ / θ → 1 as θ → 0.
            rescale_rotation_error(&mut self.td.x_error, i, |t| {
                if t < 1e-8 { 1.0 } else { t.sin() / t }
            });
        }
        self.task_mass(rot)?;
        let td = &mut self.td;
        for i in 0..m {
            self.a[i] = -self.kp[i] * td.x_error[i] - self.kv[i] * (td.x_dot[i] - sp.vel[i]);
        }
        mat_vec(&self.lam, &self.a, &mut self.f);
        if self.compensate {
            mat_vec(&td.mx, &td.jdot_qd, &mut self.mu);
            for v in &mut self.mu {
                *v = -*v;
            }
        } else {
            self.mu.fill(0.0);
        }
        // Posture: P (M (k₀ (q_d − q) − d₀ q̇)).
        self.posture.update(s.q, &sp, m);
        for i in 0..n {
            self.tau_null[i] = self.k0[i] * (self.posture.q_ref[i] - s.q[i]) - self.d0[i] * s.qd[i];
        }
        td.mass_times(&self.tau_null, &mut self.tau0);
        td.project_dynamically_consistent(&self.tau0, &mut self.tau_null);
        for i in 0..m {
            self.a[i] = self.f[i] + self.mu[i];
        }
        tr_mat_vec(&td.j, &self.a, &mut self.tau);
        let g = td.gravity();
        for i in 0..n {
            self.tau[i] += self.tau_null[i] + td.c_qd[i] + g[i];
        }
        for (x, &j) in self.xi.iter_mut().zip(&self.posture.joints) {
            *x = s.q[j];
        }
        Ok(())
    }
    fn output(&self) -> StepView<'_> {
        StepView {
            command: &self.tau,
            x: Some(&self.td.x),
            xi: Some(&self.xi),
            sigma_min_ja: None,
            accelerations: None,
            self_motion_command: Some(&self.tau_null),
        }
    }
    fn diagnostics(&self, visit: &mut dyn FnMut(&'static str, Diagnostic<'_>)) {
        visit_all(
            visit,
            &[
                ("x", &self.td.x),
                ("x_error", &self.td.x_error),
                ("x_dot", &self.td.x_dot),
                ("f", &self.f),
                ("mu", &self.mu),
                ("q_posture", &self.posture.q_ref),
                ("tau0", &self.tau0),
                ("tau_null", &self.tau_null),
            ],
            &[("sigma_min_j", self.td.sigma_min)],
        );
    }
}

fn build<R: RobotModel>(
    chain: &R,
    coords: Option<&Coordinates>,
    task: &Task,
    p: &Params,
) -> Result<Box<dyn Controller>> {
    let (task_gains, posture, joints) = posture_controller_spec(chain, coords, task, p)?;
    Ok(Box::new(OperationalSpace::new(
        chain,
        *task,
        (&task_gains.0, &task_gains.1),
        posture,
        joints,
        p.flag(&COMPENSATE_VELOCITY)?,
        p.number(&SINGULAR_THRESHOLD)?,
    )?))
}

/// The registry row of the operational-space controller.
pub(crate) const REGISTRATION: Registration = Registration {
    name: "operational_space",
    aliases: &["osc"],
    summary: "robosuite's OSC: J^T Lambda (-kp e - kv xdot) + C qdot + g + dynamically consistent M-weighted posture PD (Khatib 1987)",
    command: Command::Torque,
    coordinates: NeedsCoordinates::No,
    trajectory: false,
    params: POSTURE_CONTROLLER_PARAMS,
    build: build_fns!(build),
};
