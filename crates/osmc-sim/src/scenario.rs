//! Scenario files (TOML): what to simulate. The schema is documented field by field on the
//! structs below and in docs/logs.md; unknown keys and wrong types are refused with the
//! file, the field and the reason ([`SimError::BadInput`]).
//!
//! Paths inside a scenario (URDF, coordinate model) are relative to the directory of the
//! scenario file, so the shipped scenarios in `scenarios/` refer to `../models/...`.

use crate::error::{SimError, SimResult};
use osmc_core::control::registry::{NeedsCoordinates, Registration, lookup};
use osmc_core::fmt_num;
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// Largest scenario file read (bytes).
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;

/// Default integration step (s): 1 ms.
pub const DEFAULT_STEP: f64 = 1e-3;
/// Default logging period (s): one sample every 10 ms.
pub const DEFAULT_LOG_PERIOD: f64 = 1e-2;
/// Default bound on |q̇ᵢ| (rad/s) beyond which a run counts as diverged.
pub const DEFAULT_MAX_JOINT_VELOCITY: f64 = 100.0;
/// Default threshold on the smallest singular value of J_a below which a run fails.
pub const DEFAULT_MIN_SIGMA: f64 = 1e-6;
/// Default settling band: a fraction of the jump size …
pub const DEFAULT_SETTLE_FRACTION: f64 = 0.02;
/// … but at least this absolute band (units of the coordinate).
pub const DEFAULT_SETTLE_ABS: f64 = 1e-3;

/// A scalar or a list: `damping_ratio = 0.7` or `damping_ratio = [0.7, 1.0]`.
#[derive(Debug, Clone, PartialEq)]
pub enum OneOrMany {
    /// One value for every coordinate.
    One(f64),
    /// One value per coordinate.
    Many(Vec<f64>),
}

impl OneOrMany {
    /// Expands to `len` values; a list must have exactly `len` entries.
    pub fn expand(&self, len: usize) -> Result<Vec<f64>, String> {
        match self {
            OneOrMany::One(v) => Ok(vec![*v; len]),
            OneOrMany::Many(v) if v.len() == len => Ok(v.clone()),
            OneOrMany::Many(v) if len == 1 => Err(format!(
                "expected one value (a number or a list of 1), got a list of {}",
                v.len()
            )),
            OneOrMany::Many(v) => Err(format!(
                "expected a number or a list of {len} values, got a list of {}",
                v.len()
            )),
        }
    }
}

impl<'de> Deserialize<'de> for OneOrMany {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = OneOrMany;
            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a number or a list of numbers")
            }
            fn visit_f64<E: serde::de::Error>(self, v: f64) -> Result<OneOrMany, E> {
                Ok(OneOrMany::One(v))
            }
            fn visit_i64<E: serde::de::Error>(self, v: i64) -> Result<OneOrMany, E> {
                Ok(OneOrMany::One(v as f64))
            }
            fn visit_u64<E: serde::de::Error>(self, v: u64) -> Result<OneOrMany, E> {
                Ok(OneOrMany::One(v as f64))
            }
            fn visit_seq<A: serde::de::SeqAccess<'de>>(
                self,
                mut a: A,
            ) -> Result<OneOrMany, A::Error> {
                let mut v = Vec::new();
                while let Some(x) = a.next_element::<f64>()? {
                    v.push(x);
                }
                Ok(OneOrMany::Many(v))
            }
        }
        d.deserialize_any(V)
    }
}

/// Characters a scenario name may hold: it names the default log `<name>.mcap` in the
/// working directory, so no path separators, no control characters, and no leading dot.
fn check_name(name: &str) -> Result<(), String> {
    if name.is_empty() {
        return Err("must not be empty (it names the default log <name>.mcap)".into());
    }
    if name.len() > 200 {
        return Err(format!("{} bytes long; at most 200", name.len()));
    }
    if name.starts_with('.') {
        return Err(format!(
            "{name:?} starts with '.': the default log would be hidden or outside the directory"
        ));
    }
    if let Some(c) = name
        .chars()
        .find(|c| !(c.is_alphanumeric() || matches!(c, '_' | '-' | '.' | '+' | ' ')))
    {
        return Err(format!(
            "{name:?} holds {c:?}; use letters, digits, '_', '-', '.', '+' and spaces (it names the default log <name>.mcap)"
        ));
    }
    Ok(())
}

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
    /// The controller and its gains.
    pub controller: ControllerSpec,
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
    /// Gravity along −y (m/s²), default 9.81.
    pub gravity: Option<f64>,
    /// Task space: an ordered subset of x, y, phi, e.g. "x" or "xy".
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
}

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

/// Controller and gains.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ControllerSpec {
    /// The controller: a name of osmc-core's registry (`osmc scenarios --controllers`
    /// lists them), e.g. "passive", "kinematic", "augmented_impedance",
    /// "augmented_feedforward", "nullspace", or "resolved_rate" with `resolver`.
    pub kind: String,
    /// Task stiffness K_x, one value or one per task coordinate (N/m, or 1/s in the
    /// kinematic loop).
    pub stiffness_x: Option<OneOrMany>,
    /// Self-motion stiffness K_ξ, one value or one per coordinate.
    pub stiffness_xi: Option<OneOrMany>,
    /// Damping ratio ζ of the damping design (eq. 3.29), one value or m + r values.
    pub damping_ratio: Option<OneOrMany>,
    /// Continuous (default) or zero-order-hold evaluation.
    #[serde(default)]
    pub rate: ControlRate,
    /// Resolver of the resolved-rate loop.
    pub resolver: Option<Resolver>,
    /// Gain of the correctional velocity of the resolved-rate loop (1/s).
    pub correction_gain: Option<f64>,
}

/// Second-order prefilter G(s) = ω₀² / (s² + 2ζ_p ω₀ s + ω₀²) applied per coordinate.
#[derive(Debug, Clone, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct PrefilterSpec {
    /// ω₀ (rad/s), default 2π as in the thesis.
    #[serde(default = "default_prefilter_omega")]
    pub omega: f64,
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

impl ControllerSpec {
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
            (k, _) => k,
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
}

impl Default for LimitsSpec {
    fn default() -> Self {
        LimitsSpec {
            max_joint_velocity: DEFAULT_MAX_JOINT_VELOCITY,
            min_sigma: DEFAULT_MIN_SIGMA,
            stop_outside_domain: false,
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

/// A parsed scenario with the directory its relative paths refer to.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// The file it came from (or `"<string>"`).
    pub file: String,
    /// Directory for relative paths.
    pub base_dir: PathBuf,
    /// The content.
    pub spec: ScenarioFile,
}

impl Scenario {
    /// Reads and parses a scenario file.
    pub fn from_file(path: &Path) -> SimResult<Self> {
        let file = path.display().to_string();
        // At most one byte past the limit: /dev/zero or a huge file is refused, not read for ever.
        let mut text = String::new();
        std::fs::File::open(path)
            .and_then(|f| {
                std::io::Read::read_to_string(
                    &mut std::io::Read::take(f, MAX_SCENARIO_BYTES as u64 + 1),
                    &mut text,
                )
            })
            .map_err(|e| SimError::bad(&file, "file", format!("cannot read: {e}")))?;
        if text.len() > MAX_SCENARIO_BYTES {
            return Err(SimError::bad(
                &file,
                "file",
                format!("larger than the limit of {MAX_SCENARIO_BYTES} bytes for a scenario"),
            ));
        }
        let base = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        Self::from_str_in(&text, &file, &base)
    }

    /// Parses scenario text; `file` names it in errors, `base_dir` anchors relative paths.
    pub fn from_str_in(text: &str, file: &str, base_dir: &Path) -> SimResult<Self> {
        let spec: ScenarioFile = toml::from_str(text).map_err(|e| {
            let field = e
                .span()
                .map(|s| field_at(text, s.start))
                .unwrap_or_else(|| "(document)".to_string());
            SimError::bad(file, &field, e.message().trim())
        })?;
        let sc = Scenario {
            file: file.to_string(),
            base_dir: base_dir.to_path_buf(),
            spec,
        };
        sc.check_basic()?;
        Ok(sc)
    }

    /// A path of the scenario, resolved against its directory.
    pub fn resolve(&self, p: &str) -> PathBuf {
        let p = Path::new(p);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.base_dir.join(p)
        }
    }

    pub(crate) fn bad(&self, field: &str, reason: impl ToString) -> SimError {
        SimError::bad(&self.file, field, reason)
    }

    /// Checks that need no robot or model: positive times, a step that divides the log
    /// period, one robot source, one coordinate source, sorted schedule.
    fn check_basic(&self) -> SimResult<()> {
        let s = &self.spec;
        check_name(&s.name).map_err(|e| self.bad("name", e))?;
        positive(self, "duration", s.duration)?;
        positive(self, "step", s.step)?;
        crate::limits::step_count(s.duration, s.step).map_err(|e| self.bad("step", e))?;
        positive(self, "log.every", s.log.every)?;
        if s.log.every < s.step * (1.0 - 1e-9) {
            return Err(self.bad(
                "log.every",
                format!(
                    "{} is shorter than the step {}",
                    fmt_num(s.log.every),
                    fmt_num(s.step)
                ),
            ));
        }
        let ratio = s.log.every / s.step;
        if (ratio - ratio.round()).abs() > 1e-6 * ratio {
            return Err(self.bad(
                "log.every",
                format!(
                    "{} is not a multiple of the step {} ({} steps); the nearest are {} and {}",
                    fmt_num(s.log.every),
                    fmt_num(s.step),
                    fmt_num(ratio),
                    fmt_num(ratio.floor().max(1.0) * s.step),
                    fmt_num(ratio.ceil() * s.step)
                ),
            ));
        }
        let sources = [
            s.robot.urdf.is_some(),
            s.robot.links.is_some(),
            s.robot.lengths.is_some(),
        ]
        .iter()
        .filter(|&&b| b)
        .count();
        if sources != 1 {
            return Err(self.bad(
                "robot",
                format!("give exactly one of urdf, links, lengths (got {sources})"),
            ));
        }
        let csources = [
            s.coordinates.model.is_some(),
            s.coordinates.analytic.is_some(),
        ]
        .iter()
        .filter(|&&b| b)
        .count();
        let reg = s
            .controller
            .registration()
            .map_err(|e| self.bad("controller.kind", e))?;
        let optional = reg.coordinates == NeedsCoordinates::No;
        if csources > 1 || (csources == 0 && !optional) {
            return Err(self.bad(
                "coordinates",
                format!("give exactly one of model, analytic (got {csources})"),
            ));
        }
        if let Some(p) = &s.prefilter {
            positive(self, "prefilter.omega", p.omega)?;
            positive(self, "prefilter.zeta", p.zeta)?;
        }
        let mut last = f64::NEG_INFINITY;
        for (i, sp) in s.schedule.iter().enumerate() {
            let f = format!("schedule[{i}].t");
            if !sp.t.is_finite() || sp.t < 0.0 {
                return Err(self.bad(&f, format!("{} must be a time >= 0", sp.t)));
            }
            if sp.t < last {
                return Err(self.bad(&f, format!("{} is before the previous entry {last}", sp.t)));
            }
            if sp.t > s.duration {
                return Err(self.bad(
                    &f,
                    format!(
                        "{} is after the end of the run (duration = {}): the change would never happen",
                        fmt_num(sp.t),
                        fmt_num(s.duration)
                    ),
                ));
            }
            if sp.x_d.is_some() && sp.dx.is_some() {
                return Err(self.bad(&format!("schedule[{i}]"), "give x_d or dx, not both"));
            }
            if sp.xi_d.is_some() && sp.dxi.is_some() {
                return Err(self.bad(&format!("schedule[{i}]"), "give xi_d or dxi, not both"));
            }
            last = sp.t;
        }
        for (i, p) in s.torque_pulse.iter().enumerate() {
            positive(self, &format!("torque_pulse[{i}].duration"), p.duration)?;
            finite_list(self, &format!("torque_pulse[{i}].tau"), &p.tau)?;
        }
        if let Some(sq) = &s.square {
            positive(self, "square.side", sq.side)?;
            positive(self, "square.period", sq.period)?;
            if sq.cycles == 0 {
                return Err(self.bad("square.cycles", "must be >= 1"));
            }
        }
        positive(
            self,
            "limits.max_joint_velocity",
            s.limits.max_joint_velocity,
        )?;
        non_negative(self, "limits.min_sigma", s.limits.min_sigma)?;
        non_negative(self, "metrics.settle_fraction", s.metrics.settle_fraction)?;
        non_negative(self, "metrics.settle_abs", s.metrics.settle_abs)?;
        Ok(())
    }
}

fn positive(sc: &Scenario, field: &str, v: f64) -> SimResult<()> {
    if !(v.is_finite() && v > 0.0) {
        return Err(sc.bad(field, format!("{} must be a finite number > 0", fmt_num(v))));
    }
    Ok(())
}

fn non_negative(sc: &Scenario, field: &str, v: f64) -> SimResult<()> {
    if !(v.is_finite() && v >= 0.0) {
        return Err(sc.bad(
            field,
            format!("{} must be a finite number >= 0", fmt_num(v)),
        ));
    }
    Ok(())
}

pub(crate) fn finite_list(sc: &Scenario, field: &str, v: &[f64]) -> SimResult<()> {
    if let Some(i) = v.iter().position(|x| !x.is_finite()) {
        return Err(sc.bad(
            &format!("{field}[{i}]"),
            format!("{} is not finite", fmt_num(v[i])),
        ));
    }
    Ok(())
}

/// The dotted key path of the TOML entry at byte `pos`: the last table header before it
/// plus the key on its line (`controller.stiffness_x`, `schedule.t`).
fn field_at(text: &str, pos: usize) -> String {
    let pos = pos.min(text.len());
    let before = &text[..pos];
    let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
    let line_end = text[pos..]
        .find('\n')
        .map(|i| pos + i)
        .unwrap_or(text.len());
    let line = text[line_start..line_end].trim();
    let key = if line.starts_with('[') {
        None
    } else {
        line.split('=')
            .next()
            .map(|k| k.trim().trim_matches('"').to_string())
    };
    let table = before[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    let header_here = line.starts_with('[').then(|| {
        line.trim_matches(|c| c == '[' || c == ']')
            .trim()
            .to_string()
    });
    match (header_here.or(table), key) {
        (Some(t), Some(k)) if !k.is_empty() => format!("{t}.{k}"),
        (Some(t), _) => t,
        (None, Some(k)) if !k.is_empty() => k,
        _ => "(document)".to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = r#"
name = "t"
duration = 1.0
[robot]
links = 3
task = "x"
[coordinates]
analytic = "joint_subset"
joints = [1, 2]
[controller]
kind = "augmented_impedance"
stiffness_x = 100.0
stiffness_xi = 10.0
damping_ratio = 0.7
[initial]
q0 = [0.1, 0.2, 0.3]
"#;

    fn parse(text: &str) -> SimResult<Scenario> {
        Scenario::from_str_in(text, "test.toml", Path::new("."))
    }

    #[test]
    fn minimal_parses_with_defaults() {
        let sc = parse(MINIMAL).expect("parses");
        assert_eq!(sc.spec.step, DEFAULT_STEP);
        assert_eq!(sc.spec.log.every, DEFAULT_LOG_PERIOD);
        assert_eq!(sc.spec.controller.rate, ControlRate::Continuous);
    }

    #[test]
    fn unknown_key_names_table_and_key() {
        let text = MINIMAL.replace("damping_ratio = 0.7", "damping_ratio = 0.7\nzeta = 1");
        let e = parse(&text).expect_err("unknown key");
        match e {
            SimError::BadInput { field, reason, .. } => {
                assert_eq!(field, "controller.zeta");
                assert!(reason.contains("unknown field"), "{reason}");
            }
            e => panic!("wrong error {e}"),
        }
    }

    #[test]
    fn wrong_type_names_the_field() {
        let text = MINIMAL.replace("duration = 1.0", "duration = \"long\"");
        let e = parse(&text).expect_err("wrong type");
        match e {
            SimError::BadInput { field, reason, .. } => {
                assert_eq!(field, "duration");
                assert!(reason.contains("invalid type"), "{reason}");
            }
            e => panic!("wrong error {e}"),
        }
    }

    #[test]
    fn unsorted_schedule_is_refused() {
        let text = format!(
            "{MINIMAL}\n[[schedule]]\nt = 0.8\ndx = [0.1]\n[[schedule]]\nt = 0.5\ndx = [0.0]\n"
        );
        let e = parse(&text).expect_err("unsorted");
        assert!(
            matches!(e, SimError::BadInput { ref field, .. } if field == "schedule[1].t"),
            "{e}"
        );
    }
}
