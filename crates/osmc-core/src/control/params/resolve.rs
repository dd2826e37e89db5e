//! The checks of a [`ControllerSpec`] against a registration's declared parameters.

use super::{Context, ControllerSpec, Default, Param, ParamError, Params, RawValue, Shape, Value};
use crate::control::registry::{REGISTRY, Registration};
use crate::error::{OsmcError, Result};

/// The declared parameter a given key refers to: the parameter itself, or for a
/// [`Shape::Coordinates`] parameter one of its parts `<name>_x` / `<name>_xi`, and for a
/// [`Shape::Task`] parameter its task part `<name>_x`.
pub(super) fn part_of(params: &'static [Param], key: &str) -> Option<(&'static Param, Part)> {
    if let Some(p) = params.iter().find(|p| p.name == key) {
        return Some((p, Part::Whole));
    }
    for p in params {
        let Some(rest) = key.strip_prefix(p.name) else {
            continue;
        };
        match (rest, p.shape) {
            ("_x", Shape::Coordinates | Shape::Task) => return Some((p, Part::Task)),
            ("_xi", Shape::Coordinates) => return Some((p, Part::SelfMotion)),
            _ => {}
        }
    }
    None
}

/// The declaration a key of `reg` refers to (the parameter, or the one whose part it is).
pub fn declaration(reg: &Registration, key: &str) -> Option<&'static Param> {
    part_of(reg.params, key).map(|(p, _)| p)
}

/// Refuses a key `reg` does not declare (as [`resolve`] would), before any value is known:
/// a front end's early check.
pub fn check_name(reg: &Registration, key: &str) -> Result<()> {
    match part_of(reg.params, key) {
        Some(_) => Ok(()),
        None => Err(unknown(reg, key)),
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(super) enum Part {
    Whole,
    Task,
    SelfMotion,
}

/// Checks the values of `spec` against the parameters `reg` declares, for a robot of `n`
/// joints: unknown names (naming the controllers that take them), shapes and broadcasts,
/// bounds, choices, required parameters; fills the defaults.
pub fn resolve(
    reg: &Registration,
    n: usize,
    spec: &ControllerSpec,
    ctx: Context<'_>,
) -> std::result::Result<Params, ParamError> {
    let m = spec.task.dim();
    let r = n.saturating_sub(m);
    let mut given: Vec<(&Param, Part, &str, &RawValue)> = Vec::new();
    for (key, value) in &spec.values {
        match part_of(reg.params, key) {
            Some((p, part)) => given.push((p, part, key, value)),
            None => return Err(ParamError::new(key, unknown(reg, key))),
        }
    }
    let mut values = Vec::with_capacity(reg.params.len());
    for p in reg.params {
        let mine: Vec<_> = given.iter().filter(|g| g.0.name == p.name).collect();
        let whole = mine.iter().find(|g| g.1 == Part::Whole);
        let task_part = mine.iter().find(|g| g.1 == Part::Task);
        let xi_part = mine.iter().find(|g| g.1 == Part::SelfMotion);
        if let (Some(w), Some(part)) = (whole, task_part.or(xi_part)) {
            return Err(ParamError::new(
                part.2,
                OsmcError::Missing {
                    what: part.2.into(),
                    reason: format!("give either {} or its parts, not both", w.2),
                },
            ));
        }
        let value = if let Some(&&(_, _, key, v)) = whole {
            let len = match p.shape {
                Shape::Task => m,
                Shape::Coordinates | Shape::Joints => n,
                _ => 1,
            };
            Some(convert(p, key, v, len, n).map_err(|e| ParamError::new(key, e))?)
        } else if task_part.is_some() || xi_part.is_some() {
            // The parts of a vector: each given, else the default, else required.
            let part = |g: Option<&&(&Param, Part, &str, &RawValue)>, len: usize, suffix: &str| {
                let key = format!("{}{suffix}", p.name);
                match g {
                    Some(&&(_, _, k, v)) => {
                        match convert(p, k, v, len, n).map_err(|e| ParamError::new(k, e))? {
                            Value::Numbers(v) => Ok(v),
                            _ => unreachable!("numeric shapes convert to numbers"),
                        }
                    }
                    None => match p.default {
                        Default::Number(d) => Ok(vec![d; len]),
                        _ => Err(ParamError::new(
                            &key,
                            OsmcError::Missing {
                                what: key.clone(),
                                reason: format!("{} needs it", reg.name),
                            },
                        )),
                    },
                }
            };
            let mut v = part(task_part, m, "_x")?;
            if p.shape == Shape::Coordinates {
                v.extend(part(xi_part, r, "_xi")?);
            }
            Some(Value::Numbers(v))
        } else {
            default_value(reg, p, m, n, ctx).map_err(|e| ParamError::new(p.name, e))?
        };
        values.push((p.name, value));
    }
    let mut names: Vec<&'static str> = given.iter().map(|g| g.0.name).collect();
    names.dedup();
    Ok(Params {
        controller: reg.name,
        values,
        given: names,
    })
}

fn default_value(
    reg: &Registration,
    p: &Param,
    m: usize,
    n: usize,
    ctx: Context<'_>,
) -> Result<Option<Value>> {
    let len = match p.shape {
        Shape::Task => m,
        Shape::Coordinates | Shape::Joints => n,
        _ => 1,
    };
    Ok(match p.default {
        Default::Required => {
            return Err(OsmcError::Missing {
                what: p.name.into(),
                reason: format!("{} needs it ({})", reg.name, p.doc),
            });
        }
        Default::Absent => None,
        Default::Number(d) => Some(Value::Numbers(vec![d; len])),
        Default::Flag(b) => Some(Value::Flag(b)),
        Default::Choice(c) => Some(Value::Choice(c)),
        Default::InitialConfiguration => match ctx.initial_configuration {
            Some(q0) if q0.len() == n && p.shape == Shape::Joints => {
                Some(Value::Numbers(q0.to_vec()))
            }
            Some(q0) => return Err(OsmcError::dim(p.name, n, q0.len())),
            None => None,
        },
    })
}

/// Checks one given value against its declaration.
fn convert(p: &Param, key: &str, v: &RawValue, len: usize, n: usize) -> Result<Value> {
    let wrong = |got: &str| OsmcError::Missing {
        what: key.into(),
        reason: if p.shape.is_numeric() {
            format!(
                "expected a number or a list of numbers ({}), got {got}",
                p.shape.describe()
            )
        } else {
            format!("expected {}, got {got}", p.shape.describe())
        },
    };
    match (p.shape, v) {
        (s, RawValue::Number(x)) if s.is_numeric() => {
            check_bounds(p, key, &[*x])?;
            Ok(Value::Numbers(vec![*x; len]))
        }
        (Shape::Scalar, RawValue::Numbers(_)) => Err(wrong("a list")),
        (s, RawValue::Numbers(x)) if s.is_numeric() => {
            if x.len() != len {
                let expected = if len == 1 {
                    "one value (a number or a list of 1)".to_string()
                } else {
                    format!("{len} values (or one number)")
                };
                return Err(OsmcError::dim(
                    key,
                    expected,
                    format!("a list of {}", x.len()),
                ));
            }
            check_bounds(p, key, x)?;
            Ok(Value::Numbers(x.clone()))
        }
        (Shape::Flag, RawValue::Flag(b)) => Ok(Value::Flag(*b)),
        (Shape::Choice(names), RawValue::Text(t)) => names
            .iter()
            .find(|c| **c == t.as_str())
            .map(|c| Value::Choice(c))
            .ok_or_else(|| OsmcError::UnknownName {
                what: key.into(),
                got: t.clone(),
                known: names.join(", "),
            }),
        (Shape::JointList, RawValue::Joints(j)) => {
            for (i, &k) in j.iter().enumerate() {
                if k >= n {
                    return Err(OsmcError::InvalidParameter {
                        what: key.into(),
                        index: i,
                        value: k as f64,
                        reason: format!("not a joint of the robot's {n}"),
                    });
                }
                if j[..i].contains(&k) {
                    return Err(OsmcError::InvalidParameter {
                        what: key.into(),
                        index: i,
                        value: k as f64,
                        reason: "listed twice".into(),
                    });
                }
            }
            Ok(Value::Joints(j.clone()))
        }
        (_, RawValue::Number(_)) => Err(wrong("a number")),
        (_, RawValue::Numbers(_)) => Err(wrong("a list of numbers")),
        (_, RawValue::Flag(_)) => Err(wrong("a bool")),
        (_, RawValue::Text(t)) => Err(wrong(&format!("\"{t}\""))),
        (_, RawValue::Joints(_)) => Err(wrong("a list of joints")),
    }
}

fn check_bounds(p: &Param, key: &str, x: &[f64]) -> Result<()> {
    for (i, &v) in x.iter().enumerate() {
        if !v.is_finite() {
            return Err(OsmcError::NonFinite {
                what: key.into(),
                index: i,
                value: v,
            });
        }
        if !p.bounds.admits(v) {
            return Err(OsmcError::InvalidParameter {
                what: key.into(),
                index: i,
                value: v,
                reason: format!("must be {}", p.bounds.describe()),
            });
        }
    }
    Ok(())
}

/// The refusal of a key `reg` does not declare: the controllers that take it, or that no
/// controller does, and what `reg` takes.
fn unknown(reg: &Registration, key: &str) -> OsmcError {
    let takers: Vec<&str> = REGISTRY
        .iter()
        .filter(|r| part_of(r.params, key).is_some())
        .map(|r| r.name)
        .collect();
    let takes = if reg.params.is_empty() {
        "no parameter".to_string()
    } else {
        reg.params
            .iter()
            .map(|p| p.name)
            .collect::<Vec<_>>()
            .join(", ")
    };
    let reason = if takers.is_empty() {
        format!(
            "unknown parameter (no controller takes it; {} takes {takes})",
            reg.name
        )
    } else {
        format!(
            "{} does not take {key} (the controllers that do: {}; {} takes {takes})",
            reg.name,
            takers.join(", "),
            reg.name
        )
    };
    OsmcError::Missing {
        what: key.into(),
        reason,
    }
}
