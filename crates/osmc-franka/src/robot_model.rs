//! The robot model of the torque loop: the URDF the robot serves (FCI v10's `GetRobotModel`;
//! or a file given in its place), and the scenario re-pointed at it. The controller runs on
//! that URDF with gravity switched off, because the Franka compensates gravity itself (the real
//! robot and franka-sim alike): the plant the controller acts on is M q̈ + C q̇ = τ, and a
//! controller that adds g(q) on a model with g = 0 commands exactly τ − g_model(q).

use crate::error::{FrankaLoopError, Result};
use osmc_sim::Scenario;
use osmc_sim::scenario::RobotKind;
use std::path::{Path, PathBuf};

/// The Franka's joints.
pub const FRANKA_DOF: usize = 7;

/// A URDF text and where it came from, kept in a file for osmc's URDF reader.
#[derive(Debug)]
pub struct RobotUrdf {
    /// The URDF.
    pub text: String,
    /// Where it came from ("served by 127.0.0.1:1337", or the file's path).
    pub origin: String,
    path: PathBuf,
    _file: Option<tempfile::NamedTempFile>,
}

impl RobotUrdf {
    /// A URDF a robot served, written to a temporary file that lives as long as this value.
    pub fn served(text: String, address: &str) -> Result<Self> {
        let mut file = tempfile::Builder::new()
            .prefix("osmc-franka-")
            .suffix(".urdf")
            .tempfile()
            .map_err(|e| FrankaLoopError::Output {
                path: std::env::temp_dir().display().to_string(),
                reason: format!("a temporary file for the robot's URDF: {e}"),
            })?;
        std::io::Write::write_all(&mut file, text.as_bytes()).map_err(|e| {
            FrankaLoopError::Output {
                path: file.path().display().to_string(),
                reason: e.to_string(),
            }
        })?;
        Ok(RobotUrdf {
            text,
            origin: format!("served by {address}"),
            path: file.path().to_path_buf(),
            _file: Some(file),
        })
    }

    /// A URDF file (`--urdf`): an FCI v5 robot serves none, or no robot is reachable.
    pub fn file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| FrankaLoopError::bad("--urdf", format!("{}: {e}", path.display())))?;
        let path = std::path::absolute(path)
            .map_err(|e| FrankaLoopError::bad("--urdf", format!("{}: {e}", path.display())))?;
        Ok(RobotUrdf {
            text,
            origin: path.display().to_string(),
            path,
            _file: None,
        })
    }

    /// The file osmc reads.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// Whether the URDF has a link of this name.
    pub fn has_link(&self, name: &str) -> bool {
        roxmltree::Document::parse(&self.text).is_ok_and(|doc| {
            doc.descendants()
                .any(|n| n.has_tag_name("link") && n.attribute("name") == Some(name))
        })
    }

    /// The flange: the link a chain of fixed joints leads to from the last moving joint's
    /// child, while each link on the way has exactly one child (`link8` of the FR3's URDF).
    pub fn flange(&self) -> Option<String> {
        let doc = roxmltree::Document::parse(&self.text).ok()?;
        let joints: Vec<_> = doc
            .descendants()
            .filter(|n| n.has_tag_name("joint"))
            .collect();
        let link_of = |j: &roxmltree::Node, tag: &str| {
            j.children()
                .find(|c| c.has_tag_name(tag))
                .and_then(|c| c.attribute("link"))
                .map(str::to_string)
        };
        let moving = |j: &roxmltree::Node| {
            matches!(
                j.attribute("type"),
                Some("revolute" | "continuous" | "prismatic")
            )
        };
        // The last moving joint whose child has no moving joint below it.
        let mut link = joints
            .iter()
            .filter(|j| moving(j))
            .filter_map(|j| link_of(j, "child"))
            .next_back()?;
        loop {
            let below: Vec<_> = joints
                .iter()
                .filter(|j| link_of(j, "parent").as_deref() == Some(link.as_str()))
                .collect();
            match below.as_slice() {
                [only] if !moving(only) => link = link_of(only, "child")?,
                _ => return Some(link),
            }
        }
    }
}

/// What the scenario became on the robot.
#[derive(Debug, Clone, PartialEq)]
pub struct Adapted {
    /// The tip link the task is measured at.
    pub tip: String,
    /// Why it is that link.
    pub tip_reason: String,
}

/// The scenario re-pointed at the robot: its URDF, a tip link it has (`tip`, else the
/// scenario's when the URDF has it, else the flange), gravity off (the robot compensates it),
/// and the initial configuration `q0` (the robot's, so that the schedule's offsets start from
/// where the robot stands). Refuses a planar scenario.
pub fn adapt_scenario(
    sc: &Scenario,
    urdf: &RobotUrdf,
    tip: Option<&str>,
    q0: &[f64],
) -> Result<(Scenario, Adapted)> {
    if sc.spec.robot.kind != RobotKind::Spatial {
        return Err(FrankaLoopError::bad(
            format!("{}: robot.kind", sc.file),
            "a Franka is a spatial arm: the scenario needs robot.kind = \"spatial\"",
        ));
    }
    if q0.len() != FRANKA_DOF || q0.iter().any(|v| !v.is_finite()) {
        return Err(FrankaLoopError::bad(
            "initial configuration",
            format!("need {FRANKA_DOF} finite joint angles, got {q0:?}"),
        ));
    }
    let scenario_tip = sc.spec.robot.tip.as_deref();
    let adapted = match (tip, scenario_tip) {
        (Some(t), _) => {
            if !urdf.has_link(t) {
                return Err(FrankaLoopError::bad(
                    "--tip",
                    format!("the robot's URDF ({}) has no link {t:?}", urdf.origin),
                ));
            }
            Adapted {
                tip: t.to_string(),
                tip_reason: "--tip".into(),
            }
        }
        (None, Some(t)) if urdf.has_link(t) => Adapted {
            tip: t.to_string(),
            tip_reason: "the scenario's robot.tip".into(),
        },
        (None, other) => {
            let flange = urdf.flange().ok_or_else(|| {
                FrankaLoopError::bad(
                    "the robot's URDF",
                    format!(
                        "{}: no moving joint, so no flange to measure the task at; give --tip",
                        urdf.origin
                    ),
                )
            })?;
            let reason = match other {
                Some(t) => {
                    format!("the scenario's robot.tip {t:?} is not in the robot's URDF: the flange")
                }
                None => "the flange".to_string(),
            };
            Adapted {
                tip: flange,
                tip_reason: reason,
            }
        }
    };
    let mut out = sc.clone();
    let robot = &mut out.spec.robot;
    robot.urdf = Some(urdf.path().display().to_string());
    robot.tip = Some(adapted.tip.clone());
    robot.gravity = Some(0.0);
    let init = &mut out.spec.initial;
    init.q0 = Some(q0.to_vec());
    init.x0 = None;
    init.xi0 = None;
    init.q_guess = None;
    init.qd0 = None;
    Ok((out, adapted))
}
