//! Declared controller parameters. Every controller lists the parameters its law reads in its
//! [`Registration::params`](crate::control::Registration::params) — name, shape, unit,
//! default, bounds and one line of documentation — and every front end (scenario files,
//! Python keyword arguments, the `.pyi` stubs, the parameter table of docs/controllers.md)
//! is driven by that list: a front end hands the values it was given to a [`ControllerSpec`]
//! by name, [`resolve`] checks them against the declaration (shape, broadcast, bounds,
//! defaults, unknown names) and the controller reads the resolved [`Params`].

use crate::control::registry::{REGISTRY, Registration};
use crate::error::{OsmcError, Result};
use crate::task::Task;

/// How many entries a parameter has and of what kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// One number.
    Scalar,
    /// One number per task coordinate (m); a single number is broadcast.
    Task,
    /// One number per controlled coordinate, task first, then the self-motion coordinates
    /// (n = m + r); a single number is broadcast. Also given as its two parts `<name>_x`
    /// (m) and `<name>_xi` (r).
    Coordinates,
    /// One number per joint (n); a single number is broadcast.
    Joints,
    /// A boolean.
    Flag,
    /// One of the listed names.
    Choice(&'static [&'static str]),
    /// A list of distinct joint indices (0-based here and in Python; scenario files write
    /// joint numbers 1..=n, as `coordinates.joints` does).
    JointList,
}

impl Shape {
    /// The type as the docs and the stubs spell it.
    pub fn describe(self) -> String {
        match self {
            Shape::Scalar => "number".into(),
            Shape::Task => "number or m numbers".into(),
            Shape::Coordinates => "number or n = m + r numbers (task first)".into(),
            Shape::Joints => "number or n numbers (per joint)".into(),
            Shape::Flag => "bool".into(),
            Shape::Choice(c) => c
                .iter()
                .map(|s| format!("\"{s}\""))
                .collect::<Vec<_>>()
                .join(" | "),
            Shape::JointList => "list of joints".into(),
        }
    }

    fn is_numeric(self) -> bool {
        matches!(
            self,
            Shape::Scalar | Shape::Task | Shape::Coordinates | Shape::Joints
        )
    }
}

/// What a parameter is when the front end does not give it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Default {
    /// The controller cannot run without it.
    Required,
    /// Absent: the controller does without (documented in [`Param::doc`]).
    Absent,
    /// This number (broadcast over the shape).
    Number(f64),
    /// This flag.
    Flag(bool),
    /// This choice.
    Choice(&'static str),
    /// The run's initial configuration q₀ where the front end has one (a scenario), else
    /// absent.
    InitialConfiguration,
}

impl Default {
    /// The default as the docs spell it.
    pub fn describe(self) -> String {
        match self {
            Default::Required => "required".into(),
            Default::Absent => "none".into(),
            Default::Number(v) => crate::error::fmt_num(v),
            Default::Flag(b) => b.to_string(),
            Default::Choice(c) => format!("\"{c}\""),
            Default::InitialConfiguration => "the initial q0 (scenarios)".into(),
        }
    }
}

/// The range every number of a parameter must lie in (finite always).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bounds {
    /// Lower bound.
    pub min: f64,
    /// Whether `min` itself is excluded.
    pub min_exclusive: bool,
    /// Upper bound (inclusive).
    pub max: f64,
}

impl Bounds {
    /// Any finite number.
    pub const ANY: Bounds = Bounds {
        min: f64::NEG_INFINITY,
        min_exclusive: false,
        max: f64::INFINITY,
    };
    /// ≥ 0.
    pub const NON_NEGATIVE: Bounds = Bounds {
        min: 0.0,
        min_exclusive: false,
        max: f64::INFINITY,
    };
    /// > 0.
    pub const POSITIVE: Bounds = Bounds {
        min: 0.0,
        min_exclusive: true,
        max: f64::INFINITY,
    };

    fn admits(self, v: f64) -> bool {
        v.is_finite() && (v > self.min || (!self.min_exclusive && v == self.min)) && v <= self.max
    }

    /// The bounds as the docs spell them ("> 0", "[0, 1]", "any").
    pub fn describe(self) -> String {
        let lo = self.min.is_finite();
        let hi = self.max.is_finite();
        let op = if self.min_exclusive { ">" } else { ">=" };
        match (lo, hi) {
            (false, false) => "finite".into(),
            (true, false) => format!("{op} {}", crate::error::fmt_num(self.min)),
            (false, true) => format!("<= {}", crate::error::fmt_num(self.max)),
            (true, true) => format!(
                "{}{}, {}]",
                if self.min_exclusive { "(" } else { "[" },
                crate::error::fmt_num(self.min),
                crate::error::fmt_num(self.max)
            ),
        }
    }
}

/// One declared parameter of a controller.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Param {
    /// The name in scenario files (`[controller]`) and Python keyword arguments.
    pub name: &'static str,
    /// Its shape.
    pub shape: Shape,
    /// Its unit ("N/m or N·m/rad", "1/s", "" for dimensionless).
    pub unit: &'static str,
    /// What it is when not given.
    pub default: Default,
    /// The range of its numbers (ignored for flags, choices and joint lists).
    pub bounds: Bounds,
    /// One line: what it does (with the thesis equation).
    pub doc: &'static str,
}

/// A value as a front end hands it over, before it is checked against the declaration.
#[derive(Debug, Clone, PartialEq)]
pub enum RawValue {
    /// One number (broadcast over a vector shape).
    Number(f64),
    /// A list of numbers.
    Numbers(Vec<f64>),
    /// A boolean.
    Flag(bool),
    /// A name.
    Text(String),
    /// Joint indices, 0-based (a front end with 1-based joint numbers converts first).
    Joints(Vec<usize>),
}

impl From<f64> for RawValue {
    fn from(v: f64) -> Self {
        RawValue::Number(v)
    }
}
impl From<Vec<f64>> for RawValue {
    fn from(v: Vec<f64>) -> Self {
        RawValue::Numbers(v)
    }
}
impl From<&[f64]> for RawValue {
    fn from(v: &[f64]) -> Self {
        RawValue::Numbers(v.to_vec())
    }
}
impl From<bool> for RawValue {
    fn from(v: bool) -> Self {
        RawValue::Flag(v)
    }
}
impl From<&str> for RawValue {
    fn from(v: &str) -> Self {
        RawValue::Text(v.to_string())
    }
}
impl From<Vec<usize>> for RawValue {
    fn from(v: Vec<usize>) -> Self {
        RawValue::Joints(v)
    }
}

/// The task and the parameter values given for one controller, by name: what every front
/// end builds and [`crate::control::build`] takes.
#[derive(Debug, Clone, PartialEq)]
pub struct ControllerSpec {
    /// The task space (m coordinates).
    pub task: Task,
    values: Vec<(String, RawValue)>,
}

impl ControllerSpec {
    /// A spec for `task` with no parameter given (every one at its default).
    pub fn new(task: Task) -> Self {
        ControllerSpec {
            task,
            values: Vec::new(),
        }
    }

    /// Gives parameter `name` (replacing an earlier value of it).
    pub fn set(&mut self, name: &str, value: impl Into<RawValue>) -> &mut Self {
        let value = value.into();
        match self.values.iter_mut().find(|(k, _)| k == name) {
            Some(slot) => slot.1 = value,
            None => self.values.push((name.to_string(), value)),
        }
        self
    }

    /// [`Self::set`] by value, for chaining.
    pub fn with(mut self, name: &str, value: impl Into<RawValue>) -> Self {
        self.set(name, value);
        self
    }

    /// The value given for `name`, if any.
    pub fn get(&self, name: &str) -> Option<&RawValue> {
        self.values.iter().find(|(k, _)| k == name).map(|(_, v)| v)
    }

    /// The values `reg` declares, the others dropped: one spec written for several
    /// controllers (a sweep over the registry) made fit for one of them.
    pub fn for_controller(&self, reg: &Registration) -> ControllerSpec {
        ControllerSpec {
            task: self.task,
            values: self
                .values
                .iter()
                .filter(|(k, _)| part_of(reg.params, k).is_some())
                .cloned()
                .collect(),
        }
    }

    /// The names given, in the order they were set.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.values.iter().map(|(k, _)| k.as_str())
    }
}

/// A checked value.
#[derive(Debug, Clone, PartialEq)]
enum Value {
    Numbers(Vec<f64>),
    Flag(bool),
    Choice(&'static str),
    Joints(Vec<usize>),
}

/// A refusal of one parameter: which (the key as given) and why.
#[derive(Debug)]
pub struct ParamError {
    /// The key the front end gave (or the declared name of a missing one).
    pub key: String,
    /// Why.
    pub error: OsmcError,
}

impl ParamError {
    fn new(key: &str, error: OsmcError) -> Self {
        ParamError {
            key: key.to_string(),
            error,
        }
    }

    /// The error with the key in front (unless its message already starts with it), for
    /// callers that report one message.
    pub fn into_error(self) -> OsmcError {
        if self.error.to_string().starts_with(&self.key) {
            self.error
        } else {
            OsmcError::Missing {
                what: self.key,
                reason: self.error.to_string(),
            }
        }
    }
}

/// What the front end knows beyond the given values.
#[derive(Debug, Clone, Copy, Default)]
pub struct Context<'a> {
    /// The run's initial configuration ([`Default::InitialConfiguration`]).
    pub initial_configuration: Option<&'a [f64]>,
}

/// The checked parameters of one controller: every declared parameter at its given or
/// default value (or absent).
#[derive(Debug, Clone, PartialEq)]
pub struct Params {
    controller: &'static str,
    values: Vec<(&'static str, Option<Value>)>,
    given: Vec<&'static str>,
}

impl Params {
    fn find(&self, p: &Param) -> Result<&Option<Value>> {
        self.values
            .iter()
            .find(|(k, _)| *k == p.name)
            .map(|(_, v)| v)
            .ok_or_else(|| OsmcError::Missing {
                what: format!("{} parameter {}", self.controller, p.name),
                reason: "read but not declared in the controller's registration".into(),
            })
    }

    /// Whether the front end gave `p` (or a part of it), rather than its default.
    pub fn given(&self, p: &Param) -> bool {
        self.given.contains(&p.name)
    }

    /// The numbers of a numeric parameter (its declared shape's length), `None` if absent.
    pub fn numbers_opt(&self, p: &Param) -> Result<Option<&[f64]>> {
        match self.find(p)? {
            Some(Value::Numbers(v)) => Ok(Some(v)),
            None => Ok(None),
            Some(_) => Err(self.kind_error(p)),
        }
    }

    /// The numbers of a numeric parameter with a default (or required).
    pub fn numbers(&self, p: &Param) -> Result<&[f64]> {
        self.numbers_opt(p)?.ok_or_else(|| self.absent(p))
    }

    /// The number of a scalar parameter.
    pub fn number(&self, p: &Param) -> Result<f64> {
        Ok(self.numbers(p)?[0])
    }

    /// A flag.
    pub fn flag(&self, p: &Param) -> Result<bool> {
        match self.find(p)? {
            Some(Value::Flag(b)) => Ok(*b),
            None => Err(self.absent(p)),
            Some(_) => Err(self.kind_error(p)),
        }
    }

    /// The chosen name of a choice.
    pub fn choice(&self, p: &Param) -> Result<&'static str> {
        match self.find(p)? {
            Some(Value::Choice(c)) => Ok(c),
            None => Err(self.absent(p)),
            Some(_) => Err(self.kind_error(p)),
        }
    }

    /// A joint list (0-based), `None` if absent.
    pub fn joints(&self, p: &Param) -> Result<Option<&[usize]>> {
        match self.find(p)? {
            Some(Value::Joints(j)) => Ok(Some(j)),
            None => Ok(None),
            Some(_) => Err(self.kind_error(p)),
        }
    }

    fn absent(&self, p: &Param) -> OsmcError {
        OsmcError::Missing {
            what: p.name.into(),
            reason: format!("{} needs it", self.controller),
        }
    }

    fn kind_error(&self, p: &Param) -> OsmcError {
        OsmcError::Missing {
            what: format!("{} parameter {}", self.controller, p.name),
            reason: format!("read as another kind than its declared {:?}", p.shape),
        }
    }
}

/// The declared parameter a given key refers to: the parameter itself, or for a
/// [`Shape::Coordinates`] parameter one of its parts `<name>_x` / `<name>_xi`, and for a
/// [`Shape::Task`] parameter its task part `<name>_x`.
fn part_of(params: &'static [Param], key: &str) -> Option<(&'static Param, Part)> {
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
enum Part {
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

/// Every parameter name any controller declares, with the first declaration of each (the
/// union a front end without a chosen controller offers, e.g. the Python stubs).
pub fn all_params() -> Vec<&'static Param> {
    let mut out: Vec<&'static Param> = Vec::new();
    for r in REGISTRY {
        for p in r.params {
            if !out.iter().any(|q| q.name == p.name) {
                out.push(p);
            }
        }
    }
    out
}

/// The parameter table of docs/controllers.md: one section per controller, one row per
/// parameter (generated from the declarations; a test keeps the document equal to it).
pub fn markdown_table() -> String {
    let mut s = String::new();
    for r in REGISTRY {
        s.push_str(&format!("### `{}`\n\n{}\n\n", r.name, r.summary));
        if r.params.is_empty() {
            s.push_str("No parameters.\n\n");
            continue;
        }
        s.push_str("| parameter | shape | unit | default | bounds | what it does |\n");
        s.push_str("|---|---|---|---|---|---|\n");
        for p in r.params {
            let bounds = if p.shape.is_numeric() {
                p.bounds.describe()
            } else {
                "".into()
            };
            s.push_str(&format!(
                "| `{}` | {} | {} | {} | {} | {} |\n",
                p.name,
                p.shape.describe(),
                p.unit,
                p.default.describe(),
                bounds,
                p.doc
            ));
        }
        s.push('\n');
    }
    s
}

/// ζ when none is given: the thesis's choice for its impedance experiments.
pub const DEFAULT_DAMPING_RATIO: f64 = 0.7;

/// K per controlled coordinate, task first (the augmented controllers, eq. 4.27–4.29).
pub const STIFFNESS: Param = Param {
    name: "stiffness",
    shape: Shape::Coordinates,
    unit: "N/m, N·m/rad; ξ: per its unit",
    default: Default::Required,
    bounds: Bounds::NON_NEGATIVE,
    doc: "stiffness K of the task and self-motion coordinates",
};

/// K per task coordinate (the task-space controllers).
pub const TASK_STIFFNESS: Param = Param {
    name: "stiffness",
    shape: Shape::Task,
    unit: "N/m, N·m/rad",
    default: Default::Required,
    bounds: Bounds::NON_NEGATIVE,
    doc: "task stiffness K",
};

/// ζ per controlled coordinate (the damping design of eq. 3.29).
pub const DAMPING_RATIO: Param = Param {
    name: "damping_ratio",
    shape: Shape::Coordinates,
    unit: "",
    default: Default::Number(DEFAULT_DAMPING_RATIO),
    bounds: Bounds::NON_NEGATIVE,
    doc: "damping ratio ζ of the damping design (eq. 3.29)",
};

/// ζ per task coordinate.
pub const TASK_DAMPING_RATIO: Param = Param {
    name: "damping_ratio",
    shape: Shape::Task,
    unit: "",
    default: Default::Number(DEFAULT_DAMPING_RATIO),
    bounds: Bounds::NON_NEGATIVE,
    doc: "task damping ratio ζ (eq. 3.29)",
};

/// σ_min below which an inverting controller refuses the step.
pub const SINGULAR_THRESHOLD: Param = Param {
    name: "singular_threshold",
    shape: Shape::Scalar,
    unit: "",
    default: Default::Number(crate::control::augmented_state::DEFAULT_SINGULAR_THRESHOLD),
    bounds: Bounds::POSITIVE,
    doc: "σ_min of the inverted Jacobian below which a step is refused (the chart's edge)",
};

/// The operational-space velocity compensation (docs/nullspace.md).
pub const COMPENSATE_VELOCITY: Param = Param {
    name: "compensate_velocity",
    shape: Shape::Flag,
    unit: "",
    default: Default::Flag(false),
    bounds: Bounds::ANY,
    doc: "add Jᵀμ, μ = M_x (J M⁻¹ C q̇ − J̇ q̇): the task dynamics do not see the self-motion's velocity terms",
};

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_admit_and_describe() {
        assert!(Bounds::POSITIVE.admits(1e-9));
        assert!(!Bounds::POSITIVE.admits(0.0));
        assert!(Bounds::NON_NEGATIVE.admits(0.0));
        assert!(!Bounds::ANY.admits(f64::NAN));
        assert_eq!(Bounds::POSITIVE.describe(), "> 0");
        assert_eq!(Bounds::NON_NEGATIVE.describe(), ">= 0");
    }

    #[test]
    fn every_declaration_is_sound() {
        for r in REGISTRY {
            for (i, p) in r.params.iter().enumerate() {
                assert!(
                    !r.params[..i].iter().any(|q| q.name == p.name),
                    "{}: {} declared twice",
                    r.name,
                    p.name
                );
                assert!(!p.doc.is_empty(), "{}: {} has no doc", r.name, p.name);
                if let Default::Number(d) = p.default {
                    assert!(
                        p.bounds.admits(d),
                        "{}: {} default out of bounds",
                        r.name,
                        p.name
                    );
                }
                if let (Shape::Choice(c), Default::Choice(d)) = (p.shape, p.default) {
                    assert!(
                        c.contains(&d),
                        "{}: {} default not a choice",
                        r.name,
                        p.name
                    );
                }
            }
            // One kind per name across controllers (a front end offers the union): numeric
            // shapes may differ in length (task or all coordinates), nothing else.
            for p in r.params {
                for q in all_params() {
                    if q.name == p.name {
                        assert!(
                            q.shape == p.shape || (q.shape.is_numeric() && p.shape.is_numeric()),
                            "{} has two kinds of shape",
                            p.name
                        );
                    }
                }
            }
        }
    }
}
