//! The schema of a scenario file: one struct per TOML table, documented field by field
//! (docs/logs.md has the same in prose). Defaults live here; checks in the parent module.

use super::{
    DEFAULT_LOG_PERIOD, DEFAULT_MAX_JOINT_VELOCITY, DEFAULT_MIN_SIGMA, DEFAULT_SETTLE_ABS,
    DEFAULT_SETTLE_FRACTION, DEFAULT_STEP,
};
use osmc_core::control::registry::{Registration, lookup};
use serde::Deserialize;

/// The whole scenario file.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// Short name (used in listings and log metadata).
    pub name: String,
    /// One line saying what the scenario shows (thesis figure).
    #[serde(default)]
    pub description: String,
    /// Simulated time (s).
    pub duration: f64,
    /// Integration step (s), default 1 ms.
    #[serde(default = "default_step")]
    pub step: f64,
    /// The robot.
    pub robot: RobotSpec,
    /// The self-motion coordinates ξ = φ(q).
    pub coordinates: CoordSpec,
    /// The controller and its parameters.
    pub controller: ControllerSection,
    /// Optional second-order prefilter of the set points (eq. 6.13).
    pub prefilter: Option<PrefilterSpec>,
    /// Initial state.
    pub initial: InitialSpec,
    /// Set-point changes, in time order.
    #[serde(default)]
    pub schedule: Vec<SetPointSpec>,
    /// External joint-torque pulses (dynamic loop only).
    #[serde(default)]
    pub torque_pulse: Vec<TorquePulseSpec>,
    /// Square tracing (thesis §7.1, Fig. 7.2): the task set point runs around a square.
    pub square: Option<SquareSpec>,
    /// Logging options.
    #[serde(default)]
    pub log: LogSpec,
    /// Failure bounds.
    #[serde(default)]
    pub limits: LimitsSpec,
    /// Metric options.
    #[serde(default)]
    pub metrics: MetricsSpec,
}

fn default_step() -> f64 {
    DEFAULT_STEP
}

/// The robot: a URDF file, the thesis's robot with `links` equal links (1 m, 1 kg in all),
/// or explicit uniform rods.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct RobotSpec {
    /// The robot model: "planar" (the default: `urdf`, `links` or `lengths` describe a
    /// planar chain, joints about z) or "spatial" (a URDF serial arm such as the Panda,
    /// read by osmc-core's spatial reader; `urdf` and `tip` only).
    #[serde(default)]
    pub kind: RobotKind,
    /// URDF file (relative to the scenario file).
    pub urdf: Option<String>,
    /// Tip link of the URDF chain (default: the last link).
    pub tip: Option<String>,
    /// The thesis's robot with this many equal links (total length 1 m, mass 1 kg).
    pub links: Option<usize>,
    /// Explicit link lengths (m), uniform rods.
    pub lengths: Option<Vec<f64>>,
    /// Explicit link masses (kg), with `lengths`.
    pub masses: Option<Vec<f64>>,
    /// Gravity (m/s²), default 9.81: along −y of the base for a planar chain, along −z
    /// of the URDF root for a spatial one.
    pub gravity: Option<f64>,
    /// Task space: an ordered subset of x, y, phi, e.g. "x" or "xy" (planar); of x, y, z
    /// with rx, ry, rz all or none, e.g. "pose" or "xyz" (spatial).
    pub task: String,
}

/// The self-motion coordinates: a trained model file or an analytic coordinate.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CoordSpec {
    /// A weight file (.safetensors, docs/weights.md), relative to the scenario file.
    pub model: Option<String>,
    /// An analytic coordinate (osmc-core `coords::analytic`): "joint_subset" (ξ = q_k for k
    /// in `joints`, the naive augmentation of §7.4), "joint_differences" (ξ_k = q_k − q_{k+1},
    /// exactly orthogonal to the task "phi" under the identity metric) or
    /// "two_link_inverse_mass_phi" (2 links, task "phi", exactly orthogonal under M⁻¹).
    pub analytic: Option<String>,
    /// For "joint_subset": the joints (1-based) whose angles are the coordinates.
    pub joints: Option<Vec<usize>>,
    /// The scalar a model file's network is evaluated in: "f64" (the default), "f32" (the
    /// weights as trained; inputs rounded to f32, φ, N, Ṅq̇ widened — the robot math and the
    /// controllers stay f64; fastest) or "mixed" (as "f32", with φ in f64 from the same
    /// weights: the trajectory of the f64 run to ≈ 3·10⁻⁷ rad on the demo instead of
    /// 1.6·10⁻⁵, at ≈ 8 µs more per evaluation). Analytic coordinates are always f64.
    #[serde(default)]
    pub precision: Precision,
}

/// Which robot model a scenario's `[robot]` describes.
#[derive(Debug, Clone, Copy, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum RobotKind {
    /// A planar chain (osmc-core's `PlanarChain`): the thesis's robots.
    #[default]
    Planar,
    /// A spatial serial chain from URDF (osmc-core's `SpatialChain`): 6-D tip pose
    /// x, y, z, rx, ry, rz (position, rotation vector), tasks such as "pose" or "xyz".
    Spatial,
}

/// The scalar of a network's evaluation (osmc-core's one statement of it).
pub use osmc_core::coords::Precision;

/// The resolver of the resolved-rate loop.
#[derive(Debug, Clone, Copy, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Resolver {
    /// Moore–Penrose pseudo-inverse Δq = J⁺ Δx (eq. 7.3): not integrable.
    Pseudoinverse,
    /// Inverse of the augmented Jacobian Δq = J_a⁻¹ [Δx; 0] (eq. 7.4): ξ held open loop.
    AugmentedInverse,
}

/// When the controller is evaluated.
#[derive(Debug, Clone, Copy, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum ControlRate {
    /// Re-evaluated at every RK4 stage: a continuous-time controller (as in the thesis's
    /// Simulink models). The default.
    #[default]
    Continuous,
    /// Evaluated once per step and held (zero-order hold): a digital controller at the step
    /// rate. Four times cheaper; dynamic loops only.
    Zoh,
}

/// The `[controller]` table: the controller and its declared parameters.
#[derive(Debug, Clone, Deserialize, PartialEq)]
pub struct ControllerSection {
    /// The controller: a name of osmc-core's registry (`osmc scenarios --controllers`
    /// lists them), e.g. "passive", "kinematic", "augmented_impedance",
    /// "augmented_feedforward", "nullspace", or "resolved_rate" with `resolver`.
    pub kind: String,
    /// Continuous (default) or zero-order-hold evaluation.
    #[serde(default)]
    pub rate: ControlRate,
    /// Resolver of `kind = "resolved_rate"`.
    pub resolver: Option<Resolver>,
    /// Every other key: a parameter the controller declares (docs/controllers.md lists
    /// them per controller, generated from the declarations), checked against the
    /// declaration when the run is built; a key the controller does not declare is refused.
    #[serde(flatten)]
    pub params: std::collections::BTreeMap<String, toml::Value>,
}

/// Second-order prefilter G(s) = ω₀² / (s² + 2ζ_p ω₀ s + ω₀²) applied per coordinate.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PrefilterSpec {
    /// ω₀ (rad/s), default 2π as in the thesis (`osmc.Prefilter`'s `omega0`,
    /// `THESIS_OMEGA0`); the key is `omega0`, its old name `omega` is accepted.
    #[serde(
        default = "default_prefilter_omega",
        rename = "omega0",
        alias = "omega"
    )]
    pub omega0: f64,
    /// ζ_p, default 0.7 as in the thesis.
    #[serde(default = "default_prefilter_zeta")]
    pub zeta: f64,
}

fn default_prefilter_omega() -> f64 {
    2.0 * std::f64::consts::PI
}
fn default_prefilter_zeta() -> f64 {
    0.7
}

/// The initial state: `q0` directly, or `x0` reached by inverse kinematics from `q_guess`
/// (with `xi0` also fixing the self-motion coordinates; without it ξ₀ = φ(q₀)).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct InitialSpec {
    /// Joint angles (rad).
    pub q0: Option<Vec<f64>>,
    /// Task coordinates to reach by IK.
    pub x0: Option<Vec<f64>>,
    /// Self-motion coordinates to reach by IK together with `x0`.
    pub xi0: Option<Vec<f64>>,
    /// Start of the IK iteration (rad); default all 0.3.
    pub q_guess: Option<Vec<f64>>,
    /// Joint velocities (rad/s), default 0.
    pub qd0: Option<Vec<f64>>,
}

/// A set-point change at time `t`. Absolute (`x_d`, `xi_d`) or relative to the initial
/// values (`dx`, `dxi`: offsets from x₀ and ξ₀, which is how the thesis's jumps are meant —
/// learned coordinates have an arbitrary offset, §7.4). Unchanged values persist.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SetPointSpec {
    /// Time of the change (s).
    pub t: f64,
    /// New absolute task set point.
    pub x_d: Option<Vec<f64>>,
    /// New task set point as an offset from x₀.
    pub dx: Option<Vec<f64>>,
    /// New absolute self-motion set point.
    pub xi_d: Option<Vec<f64>>,
    /// New self-motion set point as an offset from ξ₀.
    pub dxi: Option<Vec<f64>>,
}

/// A constant external joint torque over [start, start + duration).
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct TorquePulseSpec {
    /// Start (s).
    pub start: f64,
    /// Length (s).
    pub duration: f64,
    /// Joint torques (N·m), one per joint.
    pub tau: Vec<f64>,
}

/// Square tracing: the set point runs around an axis-aligned square, counter-clockwise
/// from its lower-left corner, with constant speed.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct SquareSpec {
    /// Lower-left corner (m); default: the initial tip position.
    pub corner: Option<Vec<f64>>,
    /// Side length (m).
    pub side: f64,
    /// Time per full cycle (s).
    pub period: f64,
    /// Number of cycles.
    pub cycles: usize,
}

/// Logging options.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LogSpec {
    /// Logging period (s), a multiple of the step; default 10 ms.
    #[serde(default = "default_log_period")]
    pub every: f64,
    /// Also write the arm drawing (foxglove.SceneUpdate), default true.
    #[serde(default = "default_true")]
    pub scene: bool,
}

impl ControllerSection {
    /// The registry row this spec selects: `kind`, where "resolved_rate" with `resolver`
    /// stands for "resolved_rate_pseudoinverse" / "resolved_rate_augmented_inverse".
    pub fn registration(&self) -> Result<&'static Registration, String> {
        let name = match (self.kind.as_str(), self.resolver) {
            ("resolved_rate", Some(Resolver::Pseudoinverse)) => "resolved_rate_pseudoinverse",
            ("resolved_rate", Some(Resolver::AugmentedInverse)) => {
                "resolved_rate_augmented_inverse"
            }
            ("resolved_rate", None) => {
                return Err(
                    "resolved_rate needs resolver = \"pseudoinverse\" or \"augmented_inverse\""
                        .into(),
                );
            }
            (k, Some(_)) => {
                return Err(format!(
                    "resolver applies to kind = \"resolved_rate\" only, not {k:?}"
                ));
            }
            (k, None) => k,
        };
        lookup(name).ok_or_else(|| {
            format!(
                "unknown controller {:?}; known: {}, resolved_rate",
                self.kind,
                osmc_core::control::registry::names().join(", ")
            )
        })
    }

    /// True for the passive chain (no controller, coordinates optional).
    pub fn is_passive(&self) -> bool {
        self.kind == "passive"
    }
}

impl Default for LogSpec {
    fn default() -> Self {
        LogSpec {
            every: DEFAULT_LOG_PERIOD,
            scene: true,
        }
    }
}

fn default_log_period() -> f64 {
    DEFAULT_LOG_PERIOD
}
fn default_true() -> bool {
    true
}

/// When a run counts as failed.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LimitsSpec {
    /// Bound on |q̇ᵢ| (rad/s).
    #[serde(default = "default_max_qd")]
    pub max_joint_velocity: f64,
    /// Lower bound on σ_min(J_a).
    #[serde(default = "default_min_sigma")]
    pub min_sigma: f64,
    /// Stop the run (as failed) when q leaves the coordinate model's domain; by default the
    /// run goes on and the exit is reported in the metrics and the `/state` flag.
    #[serde(default)]
    pub stop_outside_domain: bool,
    /// Stop the run (as failed) at the first step beyond one of the robot's own limits
    /// (position, velocity, effort, effort rate); by default the run goes on and every
    /// crossing is reported in the metrics and the `/state` field `limits`.
    #[serde(default)]
    pub stop_at_robot_limits: bool,
}

impl Default for LimitsSpec {
    fn default() -> Self {
        LimitsSpec {
            max_joint_velocity: DEFAULT_MAX_JOINT_VELOCITY,
            min_sigma: DEFAULT_MIN_SIGMA,
            stop_outside_domain: false,
            stop_at_robot_limits: false,
        }
    }
}

fn default_max_qd() -> f64 {
    DEFAULT_MAX_JOINT_VELOCITY
}
fn default_min_sigma() -> f64 {
    DEFAULT_MIN_SIGMA
}

/// Metric options.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MetricsSpec {
    /// Settling band as a fraction of the jump size.
    #[serde(default = "default_settle_fraction")]
    pub settle_fraction: f64,
    /// Smallest settling band (coordinate units).
    #[serde(default = "default_settle_abs")]
    pub settle_abs: f64,
}

impl Default for MetricsSpec {
    fn default() -> Self {
        MetricsSpec {
            settle_fraction: DEFAULT_SETTLE_FRACTION,
            settle_abs: DEFAULT_SETTLE_ABS,
        }
    }
}

fn default_settle_fraction() -> f64 {
    DEFAULT_SETTLE_FRACTION
}
fn default_settle_abs() -> f64 {
    DEFAULT_SETTLE_ABS
}
