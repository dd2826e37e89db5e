//! The control laws a scenario selects, each an osmc-core controller (crates/osmc-core/src/
//! control/) instantiated with the run-time coordinates [`DynCoords`]. The simulator only
//! feeds them the state and the desired trajectory and collects the command plus what the
//! log needs.

use crate::coordinates::DynCoords;
use osmc_core::control::{
    AugmentedImpedance, AugmentedImpedanceConfig, AugmentedImpedanceWorkspace, AugmentedResolver,
    AugmentedResolverConfig, AugmentedResolverWorkspace, FeedforwardConfig, FeedforwardController,
    FeedforwardWorkspace, Gains, JointImpedance, KinematicConfig, KinematicController,
    KinematicWorkspace, NullspaceImpedance, NullspaceImpedanceConfig, NullspaceImpedanceWorkspace,
    PseudoInverseResolver, PseudoInverseWorkspace, Stiffness, TaskImpedanceConfig,
};
use osmc_core::coords::SelfMotionCoordinates;
use osmc_core::{PlanarChain, Result, Task};

type CoordWs = <DynCoords as SelfMotionCoordinates>::Workspace;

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

/// The output of one law evaluation.
#[derive(Debug, Clone)]
pub struct LawOutput {
    /// Joint torques (dynamic loop) or joint velocities (kinematic loop), n.
    pub u: Vec<f64>,
    /// f_a(q) = [x; ξ] at the evaluated state (n), when `has_xa`.
    pub xa: Vec<f64>,
    /// Whether the law reported f_a (all but the passive law).
    pub has_xa: bool,
    /// σ_min(J_a) (or of J for the pseudo-inverse), when reported.
    pub sigma_min: Option<f64>,
    /// The eq. 6.5 accelerations (ẍ_err, ẍ_curv, ẍ_CC; m each) when the law computes them.
    pub accelerations: Option<[Vec<f64>; 3]>,
    /// The self-motion part of `u` (null-space torque P τ₀), valid when `has_u_self`.
    pub u_self: Vec<f64>,
    /// Whether the law reported `u_self`.
    pub has_u_self: bool,
}

impl LawOutput {
    /// Zeros for n joints, m task coordinates.
    pub fn new(n: usize, m: usize) -> Self {
        LawOutput {
            u: vec![0.0; n],
            xa: vec![0.0; n],
            has_xa: false,
            sigma_min: None,
            accelerations: Some([vec![0.0; m], vec![0.0; m], vec![0.0; m]]),
            u_self: vec![0.0; n],
            has_u_self: false,
        }
    }
}

/// A configured control law with its workspace.
#[allow(clippy::large_enum_variant)]
pub enum Law {
    /// τ = 0.
    Passive,
    /// Eq. 6.2 (core `KinematicController`).
    Kinematic(KinematicController<DynCoords>, KinematicWorkspace<CoordWs>),
    /// Eq. 4.27–4.29 / 6.4 (core `AugmentedImpedance`).
    Augmented(
        AugmentedImpedance<DynCoords>,
        AugmentedImpedanceWorkspace<CoordWs>,
    ),
    /// Eq. 6.12 + 6.7 (core `FeedforwardController`).
    Feedforward(
        FeedforwardController<DynCoords>,
        FeedforwardWorkspace<CoordWs>,
    ),
    /// Eq. 3.33 / 7.1 (core `NullspaceImpedance`) with the joint impedance acting on the
    /// joints `joints` (the joint-subset coordinates ξ = q_k); `q_d` is scratch.
    Nullspace {
        /// The controller.
        ctl: NullspaceImpedance,
        /// Its workspace.
        ws: NullspaceImpedanceWorkspace,
        /// 0-based joints of ξ.
        joints: Vec<usize>,
        /// Joint set point scratch (n).
        q_d: Vec<f64>,
    },
    /// Eq. 7.3 with the correctional velocity (core `PseudoInverseResolver`).
    PseudoInverse(PseudoInverseResolver, PseudoInverseWorkspace, f64, Vec<f64>),
    /// Eq. 7.4, ξ open loop (core `AugmentedResolver`).
    AugmentedInverse(
        AugmentedResolver<DynCoords>,
        AugmentedResolverWorkspace<CoordWs>,
        f64,
        Vec<f64>,
    ),
}

impl std::fmt::Debug for Law {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let name = match self {
            Law::Passive => "passive",
            Law::Kinematic(..) => "kinematic",
            Law::Augmented(..) => "augmented_impedance",
            Law::Feedforward(..) => "augmented_feedforward",
            Law::Nullspace { .. } => "nullspace",
            Law::PseudoInverse(..) => "resolved_rate(pseudoinverse)",
            Law::AugmentedInverse(..) => "resolved_rate(augmented_inverse)",
        };
        f.write_str(name)
    }
}

/// Gains of a law: K and ζ per augmented coordinate (n), plus resolver settings.
#[derive(Debug, Clone)]
pub struct LawGains {
    /// K_a = (K_x, K_ξ).
    pub stiffness: Vec<f64>,
    /// ζ per augmented coordinate.
    pub damping_ratio: Vec<f64>,
    /// Correctional gain of the resolved-rate loop (1/s).
    pub correction_gain: f64,
}

impl Law {
    /// Passive.
    pub fn passive() -> Self {
        Law::Passive
    }

    /// Eq. 6.2.
    pub fn kinematic(
        chain: &PlanarChain,
        task: Task,
        coords: DynCoords,
        g: &LawGains,
    ) -> Result<Self> {
        let cfg = KinematicConfig {
            task,
            stiffness: Stiffness::new(&g.stiffness)?,
        };
        let c = KinematicController::new(chain, coords, cfg)?;
        let ws = c.workspace();
        Ok(Law::Kinematic(c, ws))
    }

    /// Eq. 6.4.
    pub fn augmented(
        chain: &PlanarChain,
        task: Task,
        coords: DynCoords,
        g: &LawGains,
    ) -> Result<Self> {
        let cfg = AugmentedImpedanceConfig::new(task, Gains::new(&g.stiffness, &g.damping_ratio)?);
        let c = AugmentedImpedance::new(chain, coords, cfg)?;
        let ws = c.workspace();
        Ok(Law::Augmented(c, ws))
    }

    /// Eq. 6.12.
    pub fn feedforward(
        chain: &PlanarChain,
        task: Task,
        coords: DynCoords,
        g: &LawGains,
    ) -> Result<Self> {
        let cfg = FeedforwardConfig::new(task, Gains::new(&g.stiffness, &g.damping_ratio)?);
        let c = FeedforwardController::new(chain, coords, cfg)?;
        let ws = c.workspace();
        Ok(Law::Feedforward(c, ws))
    }

    /// Eq. 3.33 with the joint impedance on `joints` (0-based): K₀ = K_ξ there,
    /// D₀ᵢ = 2 ζᵢ √(K₀ᵢ Mᵢᵢ(q₀)) (damping-ratio scaling at the initial configuration). The other
    /// joints get the smallest K_ξ and its damping but their set point follows q, so they
    /// feel damping only (the core's joint impedance needs K > 0 on every joint).
    pub fn nullspace(
        chain: &PlanarChain,
        task: Task,
        joints: Vec<usize>,
        g: &LawGains,
        mass_diag_q0: &[f64],
        q0: &[f64],
    ) -> Result<Self> {
        let n = chain.dof();
        let m = task.dim();
        let k_min = g.stiffness[m..]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let z_min = g.damping_ratio[m..]
            .iter()
            .copied()
            .fold(f64::INFINITY, f64::min);
        let mut k0 = vec![k_min; n];
        let mut d0: Vec<f64> = (0..n)
            .map(|j| 2.0 * z_min * (k_min * mass_diag_q0[j]).sqrt())
            .collect();
        for (i, &j) in joints.iter().enumerate() {
            k0[j] = g.stiffness[m + i];
            d0[j] = 2.0 * g.damping_ratio[m + i] * (k0[j] * mass_diag_q0[j]).sqrt();
        }
        let cfg = NullspaceImpedanceConfig {
            task: TaskImpedanceConfig::new(
                task,
                Gains::new(&g.stiffness[..m], &g.damping_ratio[..m])?,
            ),
            joint: JointImpedance::new(&k0, &d0)?,
        };
        let ctl = NullspaceImpedance::new(chain, cfg)?;
        let ws = ctl.workspace();
        Ok(Law::Nullspace {
            ctl,
            ws,
            joints,
            q_d: q0.to_vec(),
        })
    }

    /// Eq. 7.3 resolver.
    pub fn pseudo_inverse(chain: &PlanarChain, task: Task, g: &LawGains) -> Result<Self> {
        let m = task.dim();
        let c = PseudoInverseResolver::with_default_threshold(chain, task)?;
        let ws = c.workspace();
        Ok(Law::PseudoInverse(c, ws, g.correction_gain, vec![0.0; m]))
    }

    /// Eq. 7.4 resolver, ξ open loop.
    pub fn augmented_inverse(
        chain: &PlanarChain,
        task: Task,
        coords: DynCoords,
        g: &LawGains,
    ) -> Result<Self> {
        let m = task.dim();
        let c = AugmentedResolver::new(chain, coords, AugmentedResolverConfig::open_loop(task))?;
        let ws = c.workspace();
        Ok(Law::AugmentedInverse(
            c,
            ws,
            g.correction_gain,
            vec![0.0; m],
        ))
    }

    /// Evaluates the law at (q, q̇) for the desired trajectory `d`; m = task dimension.
    pub fn evaluate(
        &mut self,
        m: usize,
        q: &[f64],
        qd: &[f64],
        d: &Desired,
        out: &mut LawOutput,
    ) -> Result<()> {
        let n = q.len();
        out.has_u_self = false;
        match self {
            Law::Passive => {
                out.u.fill(0.0);
                out.has_xa = false;
                out.sigma_min = None;
                out.accelerations = None;
            }
            Law::Kinematic(c, ws) => {
                let o = c.velocity(ws, q, &d.pos[..m], &d.pos[m..])?;
                out.u.copy_from_slice(&o.qd);
                out.xa[..m].copy_from_slice(&o.x);
                out.xa[m..].copy_from_slice(&o.xi);
                out.has_xa = true;
                out.sigma_min = Some(o.sigma_min_ja);
                out.accelerations = None;
            }
            Law::Augmented(c, ws) => {
                let o = c.torque(ws, q, qd, &d.pos[..m], &d.pos[m..])?;
                out.u.copy_from_slice(&o.tau);
                out.xa[..m].copy_from_slice(&o.x);
                out.xa[m..].copy_from_slice(&o.xi);
                out.has_xa = true;
                out.sigma_min = Some(o.sigma_min_ja);
                set_acc(out, &o.xdd_err, &o.xdd_curv, &o.xdd_cc);
            }
            Law::Feedforward(c, ws) => {
                let o = c.torque(ws, q, qd, &d.pos, &d.vel, &d.acc)?;
                out.u.copy_from_slice(&o.tau);
                out.xa[..m].copy_from_slice(&o.x);
                out.xa[m..].copy_from_slice(&o.xi);
                out.has_xa = true;
                out.sigma_min = Some(o.sigma_min_ja);
                set_acc(out, &o.xdd_err, &o.xdd_curv, &o.xdd_cc);
            }
            Law::Nullspace {
                ctl,
                ws,
                joints,
                q_d,
            } => {
                // Joints outside ξ: set point = current angle (no spring force, damping only).
                q_d.copy_from_slice(q);
                for (i, &j) in joints.iter().enumerate() {
                    q_d[j] = d.pos[m + i];
                }
                let o = ctl.torque(ws, q, qd, &d.pos[..m], &d.vel[..m], q_d)?;
                out.u.copy_from_slice(&o.tau);
                out.xa[..m].copy_from_slice(&o.task.x);
                for (i, &j) in joints.iter().enumerate() {
                    out.xa[m + i] = q[j];
                }
                out.has_xa = true;
                out.sigma_min = None;
                out.accelerations = None;
                out.u_self.copy_from_slice(&o.tau_null);
                out.has_u_self = true;
            }
            Law::PseudoInverse(c, ws, gain, target) => {
                // q̇ = J⁺ (ẋ_d + k (x_d − f)) = k J⁺ (x_d + ẋ_d / k − f).
                let k = gain.max(f64::MIN_POSITIVE);
                for i in 0..m {
                    target[i] = d.pos[i] + d.vel[i] / k;
                }
                let o = c.toward(ws, q, target)?;
                for i in 0..n {
                    out.u[i] = k * o.dq[i];
                }
                out.xa[..m].copy_from_slice(&o.x);
                out.has_xa = false; // no ξ from the pseudo-inverse; the loop fills it
                out.sigma_min = None;
                out.accelerations = None;
            }
            Law::AugmentedInverse(c, ws, gain, target) => {
                let k = gain.max(f64::MIN_POSITIVE);
                for i in 0..m {
                    target[i] = d.pos[i] + d.vel[i] / k;
                }
                let o = c.toward(ws, q, target, &d.pos[m..])?;
                for i in 0..n {
                    out.u[i] = k * o.dq[i];
                }
                out.xa[..m].copy_from_slice(&o.x);
                out.xa[m..].copy_from_slice(&o.xi);
                out.has_xa = true;
                out.sigma_min = Some(o.sigma_min);
                out.accelerations = None;
            }
        }
        Ok(())
    }

    /// For the kinematic law: K_ξ, to form the self-motion command Nᵀ K_ξ (ξ_d − ξ) in the log.
    pub fn kinematic_xi_stiffness(&self, m: usize) -> Option<Vec<f64>> {
        match self {
            Law::Kinematic(c, _) => Some(c.config().stiffness.values()[m..].to_vec()),
            _ => None,
        }
    }
}

fn set_acc(out: &mut LawOutput, err: &[f64], curv: &[f64], cc: &[f64]) {
    match out.accelerations.as_mut() {
        Some([a, b, c]) => {
            a.copy_from_slice(err);
            b.copy_from_slice(curv);
            c.copy_from_slice(cc);
        }
        None => out.accelerations = Some([err.to_vec(), curv.to_vec(), cc.to_vec()]),
    }
}
