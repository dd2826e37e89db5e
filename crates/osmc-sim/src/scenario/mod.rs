//! Scenario files (TOML): what to simulate. The schema is documented field by field on the
//! structs below and in docs/logs.md; unknown keys and wrong types are refused with the
//! file, the field and the reason ([`SimError::BadInput`]).
//!
//! Paths inside a scenario (URDF, coordinate model) are relative to the directory of the
//! scenario file, so the shipped scenarios in `scenarios/` refer to `../models/...`.

mod spec;

pub use spec::*;

use crate::error::{SimError, SimResult};
use osmc_core::control::registry::NeedsCoordinates;
use osmc_core::{OsmcError, fmt_num};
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
        // A FIFO, a device or a file over the limit is refused before it is opened
        // (osmc_core::files): a FIFO would block the run before any signal check.
        let text = osmc_core::files::read_regular_text(
            path,
            MAX_SCENARIO_BYTES as u64,
            "osmc_sim::scenario::MAX_SCENARIO_BYTES",
        )
        .map_err(|e| SimError::bad(&file, "file", format!("cannot read: {e}")))?;
        let base = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        Self::from_str_in(&text, &file, &base)
    }

    /// Parses scenario text; `file` names it in errors, `base_dir` anchors relative paths.
    pub fn from_str_in(text: &str, file: &str, base_dir: &Path) -> SimResult<Self> {
        let spec: ScenarioFile = toml::from_str(text).map_err(|e| {
            let message = e.message().trim();
            // A missing key's span is the table that lacks it: name the key in that table.
            let missing = message
                .strip_prefix("missing field `")
                .and_then(|m| m.split('`').next());
            let field = match (e.span(), missing) {
                (Some(s), Some(key)) => match table_at(text, s.start) {
                    Some(t) => format!("{t}.{key}"),
                    None => key.to_string(),
                },
                (Some(s), None) => field_at(text, s.start),
                (None, _) => "(document)".to_string(),
            };
            SimError::bad(file, &field, message)
        })?;
        let sc = Scenario {
            file: file.to_string(),
            base_dir: base_dir.to_path_buf(),
            spec,
        };
        sc.check_basic()?;
        Ok(sc)
    }

    /// The files a run of this scenario reads: the scenario itself, its URDF and its
    /// coordinate model (`model` replaces the scenario's). No output may replace one of them.
    pub fn input_paths(&self, model: Option<&Path>) -> Vec<PathBuf> {
        let mut v = Vec::new();
        let own = Path::new(&self.file);
        if own.exists() {
            v.push(own.to_path_buf());
        }
        if let Some(u) = &self.spec.robot.urdf {
            v.push(self.resolve(u));
        }
        v.extend(self.model_path(model));
        v
    }

    /// The weight file a run reads (`model` replaces the scenario's), if it reads one.
    pub fn model_path(&self, model: Option<&Path>) -> Option<PathBuf> {
        match (model, &self.spec.coordinates.model) {
            (Some(m), _) => Some(osmc_core::coords::model_file(m)),
            (None, Some(m)) => Some(osmc_core::coords::model_file(&self.resolve(m))),
            (None, None) => None,
        }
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

    pub(crate) fn bad(&self, field: &str, reason: impl crate::error::Reason) -> SimError {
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
        if s.robot.kind == RobotKind::Spatial {
            if s.robot.urdf.is_none() {
                return Err(self.bad(
                    "robot.urdf",
                    "robot.kind = \"spatial\" reads its arm from a URDF file (links and lengths describe planar chains)",
                ));
            }
            if s.robot.masses.is_some() {
                return Err(self.bad("robot.masses", "a spatial arm's masses come from its URDF"));
            }
        }
        let csources = [
            s.coordinates.model.is_some(),
            s.coordinates.analytic.is_some(),
        ]
        .iter()
        .filter(|&&b| b)
        .count();
        let field = if s.controller.resolver.is_some() && s.controller.kind != "resolved_rate" {
            "controller.resolver"
        } else {
            "controller.kind"
        };
        let reg = s
            .controller
            .registration()
            .map_err(|e| self.bad(field, e))?;
        for key in s.controller.params.keys() {
            osmc_core::control::params::check_name(reg, key)
                .map_err(|e| self.bad(&format!("controller.{key}"), e))?;
        }
        let optional = reg.coordinates == NeedsCoordinates::No;
        if csources > 1 || (csources == 0 && !optional) {
            return Err(self.bad(
                "coordinates",
                format!("give exactly one of model, analytic (got {csources})"),
            ));
        }
        if let Some(p) = &s.prefilter {
            // The core's check, so that a scenario and `osmc.Prefilter` accept the same
            // filters.
            osmc_core::control::Prefilter::new(1, p.omega0, p.zeta).map_err(|e| {
                let field = match &e {
                    OsmcError::NonFinite { what, .. }
                    | OsmcError::InvalidParameter { what, .. }
                        if what.ends_with("omega0") =>
                    {
                        "prefilter.omega0"
                    }
                    _ => "prefilter.zeta",
                };
                self.bad(field, e)
            })?;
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
            // Two entries at one time: only the last would act, and the phase between them
            // (of length 0) would enter the metrics as a phase that settled at once.
            if sp.t == last {
                return Err(self.bad(
                    &f,
                    format!(
                        "{} is the time of schedule[{}] too; merge the two entries",
                        fmt_num(sp.t),
                        i - 1
                    ),
                ));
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
            non_negative(self, &format!("torque_pulse[{i}].start"), p.start)?;
            if p.start >= s.duration {
                return Err(self.bad(
                    &format!("torque_pulse[{i}].start"),
                    format!(
                        "{} is at or after the end of the run (duration = {}): the pulse would never act",
                        fmt_num(p.start),
                        fmt_num(s.duration)
                    ),
                ));
            }
            positive(self, &format!("torque_pulse[{i}].duration"), p.duration)?;
            finite_list(self, &format!("torque_pulse[{i}].tau"), &p.tau)?;
        }
        if let Some(sq) = &s.square {
            positive(self, "square.side", sq.side)?;
            positive(self, "square.period", sq.period)?;
            // Each side is traced in period / 4 on the step grid: shorter than a step, the
            // path is sampled at most once per side and the metrics trace nothing.
            if sq.period / 4.0 < s.step {
                return Err(self.bad(
                    "square.period",
                    format!(
                        "{} s gives each side {} s, shorter than the step = {} s; a period must be at least 4 steps",
                        fmt_num(sq.period),
                        fmt_num(sq.period / 4.0),
                        fmt_num(s.step)
                    ),
                ));
            }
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
    // A header names a table, a comment nothing (the span of the whole document starts
    // on its first line, often a comment).
    let key = if line.starts_with('[') || line.starts_with('#') {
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

/// The table at `pos` (its header is on that line or the last one before it), `None` at
/// the top level.
fn table_at(text: &str, pos: usize) -> Option<String> {
    let pos = pos.min(text.len());
    let line_end = text[pos..]
        .find('\n')
        .map(|i| pos + i)
        .unwrap_or(text.len());
    text[..line_end]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('['))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string())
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
    fn a_missing_key_is_named_in_its_table() {
        let no_name = format!(
            "# a comment line first\n{}",
            MINIMAL.replace("name = \"t\"\n", "")
        );
        let e = parse(&no_name).expect_err("no name").to_string();
        assert!(e.contains("name: missing field `name`"), "{e}");
        let no_kind = MINIMAL.replace("kind = \"augmented_impedance\"\n", "");
        let e = parse(&no_kind).expect_err("no kind").to_string();
        assert!(e.contains("controller.kind: missing field `kind`"), "{e}");
    }

    #[test]
    fn prefilter_omega0_has_its_old_name_as_an_alias() {
        for key in ["omega0", "omega"] {
            let sc = parse(&format!("{MINIMAL}[prefilter]\n{key} = 3.0\n")).expect("parses");
            assert_eq!(sc.spec.prefilter.map(|p| p.omega0), Some(3.0), "{key}");
        }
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
                assert!(reason.contains("unknown parameter"), "{reason}");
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
