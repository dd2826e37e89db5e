//! Projected OSMC: the augmented impedance of the thesis (eq. 4.22) with the self-motion
//! torque passed through the dynamically consistent null-space projector (eq. 7.5 with
//! J^{M#}), for tasks where no exactly orthogonal coordinates exist (m ≥ 2, docs/nullspace.md):
//!
//! τ = Jᵀ (f + μ) + P Nᵀ η + g,   P = I − Jᵀ J^{M#ᵀ},  J^{M#ᵀ} = M_x J M⁻¹,
//! f = −K_x (f(q) ⊖ x_d) − D_x (J q̇ − ẋ_d),   η = −K_ξ (φ(q) − ξ_d) − D_ξ (N q̇ − ξ̇_d),
//!
//! with D_x by damping design (3.29) on M_x = (J M⁻¹ Jᵀ)⁻¹ and D_ξ on the ξ inertia seen
//! *after* projection, M_ξᴾ = (N M⁻¹ P Nᵀ)⁻¹. In the blocks of Λ_a = J_a M⁻¹ J_aᵀ,
//!
//! N M⁻¹ P Nᵀ = Λ_ξξ − Λ_ξx Λ_xx⁻¹ Λ_xξ   (a Schur complement: M_ξᴾ is the ξξ block of M_a),
//! P Nᵀ η = Nᵀ η − Jᵀ M_x Λ_xξ η,
//!
//! so J M⁻¹ P Nᵀ η = Λ_xξ η − Λ_xx M_x Λ_xξ η = 0: the ξ torque causes no task acceleration
//! whatever the fit error of N. μ, optional, is the operational-space velocity
//! compensation μ = M_x (J M⁻¹ C q̇ − J̇ q̇) (Khatib 1987): with it the task obeys
//! M_x ë + D_x ė + K_x e = 0 exactly, independent of the self-motion.
//!
//! The projection is [`Projection::Auto`] by default: on for m ≥ 2, off for m = 1 (where
//! exact coordinates exist and the thesis's controller needs no projector). Without it
//! the law is the augmented impedance with the independent damping design (4.20–4.24)
//! and D_ξ on M_ξ = (N M⁻¹ Nᵀ)⁻¹, plus the optional μ.

use crate::control::augmented_state::{AugmentedState, check_coords, check_threshold};
use crate::control::controller::{
    Command, Controller, Diagnostic, Setpoint, State, StepView, TaskAccelerations, check_step,
    visit_all,
};
use crate::control::damping::DampingDesign;
use crate::control::gains::{Gains, check_gain_dim};
use crate::control::params::{
    self, Bounds, COMPENSATE_VELOCITY, DAMPING_RATIO, Param, Params, SINGULAR_THRESHOLD, STIFFNESS,
    Shape,
};
use crate::control::registry::{NeedsCoordinates, Projection, Registration, build_fns, required};
use crate::coords::{Coordinates, CoordinatesWorkspace};
use crate::error::Result;
use crate::linalg::dense::{mat_vec, tr_mat_vec};
use crate::robot::{RobotData, RobotModel};
use crate::task::Task;
use nalgebra::DMatrix;

/// Projected OSMC as a [`Controller`]: set points [x_d; ξ_d] (n), velocities [ẋ_d; ξ̇_d].
#[derive(Debug)]
pub struct ProjectedOsmc<R: RobotModel> {
    chain: R,
    coords: Coordinates,
    task: Task,
    gains_x: Gains,
    gains_xi: Gains,
    project: bool,
    compensate: bool,
    singular_threshold: f64,
    st: AugmentedState<CoordinatesWorkspace, R>,
    design_x: DampingDesign,
    design_xi: DampingDesign,
    /// Λ_xx (m × m) and the ξ inverse inertia (r × r) the ξ damping is designed on.
    lxx: DMatrix<f64>,
    lxi: DMatrix<f64>,
    /// M_x Λ_xξ (m × r).
    mx_lxxi: DMatrix<f64>,
    e: Vec<f64>,
    xa_dot: Vec<f64>,
    f_a: Vec<f64>,
    /// f + μ (m), b = M_x Λ_xξ η (m), the task-velocity compensation μ (m).
    f_total: Vec<f64>,
    b: Vec<f64>,
    mu: Vec<f64>,
    tau_xi: Vec<f64>,
    tau: Vec<f64>,
    x_error: Vec<f64>,
    xi_error: Vec<f64>,
    xdd_err: Vec<f64>,
    xdd_curv: Vec<f64>,
    xdd_cc: Vec<f64>,
    scratch: Vec<f64>,
}

impl<R: RobotModel> ProjectedOsmc<R> {
    /// Checks the coordinates (n → r = n − m), the gains (n entries, task first) and the
    /// threshold; `projection` is resolved against m here.
    pub fn new(
        chain: &R,
        coords: Coordinates,
        task: Task,
        gains: &Gains,
        projection: Projection,
        compensate_velocity: bool,
        singular_threshold: f64,
    ) -> Result<Self> {
        check_coords(chain, &task, &coords)?;
        let (n, m) = (chain.dof(), task.dim());
        let r = n - m;
        check_gain_dim("projected OSMC gains", gains.dim(), n)?;
        check_threshold(singular_threshold)?;
        let (k, z) = (gains.stiffness(), gains.damping_ratios());
        let gains_x = Gains::new(&k[..m], &z[..m])?;
        let gains_xi = Gains::new(&k[m..], &z[m..])?;
        let st = AugmentedState::new(chain, &task, &coords);
        Ok(ProjectedOsmc {
            chain: chain.clone(),
            task,
            gains_x,
            gains_xi,
            project: projection.enabled(m),
            compensate: compensate_velocity,
            singular_threshold,
            st,
            coords,
            design_x: DampingDesign::new(m),
            design_xi: DampingDesign::new(r),
            lxx: DMatrix::zeros(m, m),
            lxi: DMatrix::zeros(r, r),
            mx_lxxi: DMatrix::zeros(m, r),
            e: vec![0.0; n],
            xa_dot: vec![0.0; n],
            f_a: vec![0.0; n],
            f_total: vec![0.0; m],
            b: vec![0.0; m],
            mu: vec![0.0; m],
            tau_xi: vec![0.0; n],
            tau: vec![0.0; n],
            x_error: vec![0.0; m],
            xi_error: vec![0.0; r],
            xdd_err: vec![0.0; m],
            xdd_curv: vec![0.0; m],
            xdd_cc: vec![0.0; m],
            scratch: vec![0.0; m],
        })
    }

    /// Whether the ξ torque is projected (the resolved [`Projection`]).
    pub fn projects(&self) -> bool {
        self.project
    }

    /// The ξ inertia the last step's ξ damping was designed on (r × r): M_ξᴾ with the
    /// projection, M_ξ without.
    pub fn xi_inertia(&self) -> &DMatrix<f64> {
        self.design_xi.mass()
    }

    /// The projected self-motion torque P Nᵀ η of the last step (n).
    pub fn self_motion_torque(&self) -> &[f64] {
        &self.tau_xi
    }

    fn compute(&mut self, q: &[f64], qd: &[f64], sp: &Setpoint<'_>) -> Result<()> {
        let chain = &self.chain;
        let rows = chain.task_rows(&self.task)?;
        let (n, m) = (chain.dof(), self.task.dim());
        let r = n - m;
        let st = &mut self.st;
        st.kinematics(chain, &rows, &self.coords, q, Some(self.singular_threshold))?;
        st.inverse_mass(chain)?;
        let l = &st.lambda;
        for i in 0..m {
            for j in 0..m {
                self.lxx[(i, j)] = l[(i, j)];
            }
        }
        self.design_x
            .from_inverse_mass(&self.lxx, &self.gains_x, "J M⁻¹ Jᵀ")?;
        let (dx, mx) = (self.design_x.damping(), self.design_x.mass());
        // M_x Λ_xξ (m × r), then the ξ inverse inertia Λ_ξξ [− Λ_ξx M_x Λ_xξ].
        for i in 0..m {
            for j in 0..r {
                let mut s = 0.0;
                for k in 0..m {
                    s += mx[(i, k)] * l[(k, m + j)];
                }
                self.mx_lxxi[(i, j)] = s;
            }
        }
        for i in 0..r {
            for j in 0..r {
                let mut s = l[(m + i, m + j)];
                if self.project {
                    for k in 0..m {
                        s -= l[(m + i, k)] * self.mx_lxxi[(k, j)];
                    }
                }
                self.lxi[(i, j)] = s;
            }
        }
        crate::linalg::dense::symmetrize(&mut self.lxi);
        self.design_xi.from_inverse_mass(
            &self.lxi,
            &self.gains_xi,
            if self.project {
                "N M⁻¹ P Nᵀ (the projected ξ inverse inertia)"
            } else {
                "N M⁻¹ Nᵀ"
            },
        )?;
        let dxi = self.design_xi.damping();
        chain.task_error(&rows, &st.x, &sp.pos[..m], &mut self.x_error);
        for i in 0..r {
            self.xi_error[i] = st.xi[i] - sp.pos[m + i];
        }
        mat_vec(&st.ja, qd, &mut self.xa_dot);
        for i in 0..n {
            self.e[i] = self.xa_dot[i] - sp.vel[i];
        }
        let (kx, kxi) = (self.gains_x.stiffness(), self.gains_xi.stiffness());
        for i in 0..m {
            let mut s = 0.0;
            for j in 0..m {
                s += dx[(i, j)] * self.e[j];
            }
            self.f_a[i] = -kx[i] * self.x_error[i] - s;
        }
        for i in 0..r {
            let mut s = 0.0;
            for j in 0..r {
                s += dxi[(i, j)] * self.e[m + j];
            }
            self.f_a[m + i] = -kxi[i] * self.xi_error[i] - s;
        }
        // τ_ξ = Nᵀ η − Jᵀ b,  b = M_x Λ_xξ η (zero without the projection).
        let eta = &self.f_a[m..];
        for i in 0..m {
            self.b[i] = 0.0;
            if self.project {
                for j in 0..r {
                    self.b[i] += self.mx_lxxi[(i, j)] * eta[j];
                }
            }
        }
        tr_mat_vec(&st.n_mat, eta, &mut self.tau_xi);
        tr_mat_vec(&st.j, &self.b, &mut self.tau);
        for i in 0..n {
            self.tau_xi[i] -= self.tau[i];
        }
        // The eq. 6.5 terms; ẍ_err = J M⁻¹ τ_ξ = Λ_xξ η − Λ_xx b.
        st.decomposition(
            chain,
            &rows,
            qd,
            &self.f_a,
            &mut self.xdd_err,
            &mut self.xdd_curv,
            &mut self.xdd_cc,
        );
        mat_vec(&self.lxx, &self.b, &mut self.scratch);
        for i in 0..m {
            self.xdd_err[i] -= self.scratch[i];
        }
        // μ = M_x (J M⁻¹ C q̇ − J̇ q̇).
        for i in 0..m {
            self.scratch[i] = self.xdd_cc[i] - self.xdd_curv[i];
        }
        if self.compensate {
            mat_vec(mx, &self.scratch, &mut self.mu);
        } else {
            self.mu.fill(0.0);
        }
        for i in 0..m {
            self.f_total[i] = self.f_a[i] + self.mu[i];
        }
        chain.stage_gravity(&mut st.chain);
        tr_mat_vec(&st.j, &self.f_total, &mut self.tau);
        for i in 0..n {
            self.tau[i] += self.tau_xi[i] + st.chain.gravity()[i];
        }
        Ok(())
    }
}

impl<R: RobotModel> Controller for ProjectedOsmc<R> {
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
        self.chain.dof()
    }
    fn step(&mut self, state: State<'_>, sp: Setpoint<'_>) -> Result<()> {
        check_step(self.dof(), self.dof(), &state, &sp, true)?;
        self.st.check_dims(self.dof(), self.task.dim())?;
        self.compute(state.q, state.qd, &sp)
    }
    fn output(&self) -> StepView<'_> {
        StepView {
            command: &self.tau,
            x: Some(&self.st.x),
            xi: Some(&self.st.xi),
            sigma_min_ja: Some(self.st.sigma_min),
            accelerations: Some(TaskAccelerations {
                xdd_err: &self.xdd_err,
                xdd_curv: &self.xdd_curv,
                xdd_cc: &self.xdd_cc,
            }),
            self_motion_command: Some(&self.tau_xi),
        }
    }
    fn diagnostics(&self, visit: &mut dyn FnMut(&'static str, Diagnostic<'_>)) {
        visit_all(
            visit,
            &[
                ("x", &self.st.x),
                ("xi", &self.st.xi),
                ("x_error", &self.x_error),
                ("xi_error", &self.xi_error),
                ("xa_dot", &self.xa_dot),
                ("f_a", &self.f_a),
                ("mu", &self.mu),
                ("tau_xi", &self.tau_xi),
                ("xi_inertia", self.design_xi.mass().as_slice()),
                ("xdd_err", &self.xdd_err),
                ("xdd_curv", &self.xdd_curv),
                ("xdd_cc", &self.xdd_cc),
            ],
            &[
                ("sigma_min_ja", self.st.sigma_min),
                ("projected", if self.project { 1.0 } else { 0.0 }),
            ],
        );
    }
}

fn build<R: RobotModel>(
    chain: &R,
    coords: Option<&Coordinates>,
    task: &Task,
    p: &Params,
) -> Result<Box<dyn Controller>> {
    let coords = required(coords, REGISTRATION.name)?.clone();
    let gains = Gains::new(p.numbers(&STIFFNESS)?, p.numbers(&DAMPING_RATIO)?)?;
    Ok(Box::new(ProjectedOsmc::new(
        chain,
        coords,
        *task,
        &gains,
        Projection::parse(p.choice(&PROJECTION)?)?,
        p.flag(&COMPENSATE_VELOCITY)?,
        p.number(&SINGULAR_THRESHOLD)?,
    )?))
}

/// Whether the ξ torque goes through the projector ([`Projection`]).
pub const PROJECTION: Param = Param {
    name: "projection",
    shape: Shape::Choice(&["auto", "on", "off"]),
    unit: "",
    default: params::Default::Choice("auto"),
    bounds: Bounds::ANY,
    doc: "the ξ torque through the dynamically consistent projector: auto = on for m ≥ 2",
};

/// The registry row of projected OSMC.
pub(crate) const REGISTRATION: Registration = Registration {
    name: "projected_osmc",
    aliases: &[],
    summary: "augmented impedance with the ξ torque through the dynamically consistent projector, D_ξ on the projected ξ inertia (eq. 4.22, 7.5)",
    command: Command::Torque,
    coordinates: NeedsCoordinates::Required,
    trajectory: false,
    params: &[
        STIFFNESS,
        DAMPING_RATIO,
        SINGULAR_THRESHOLD,
        PROJECTION,
        COMPENSATE_VELOCITY,
        crate::control::saturation::SATURATE,
        crate::control::joint_limit_potential::JOINT_LIMIT_STIFFNESS,
        crate::control::joint_limit_potential::JOINT_LIMIT_MARGIN,
    ],
    build: build_fns!(build),
};
