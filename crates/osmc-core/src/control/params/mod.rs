//! Declared controller parameters. Every controller lists the parameters its law reads in its
//! [`Registration::params`](crate::control::Registration::params) — name, shape, unit,
//! default, bounds and one line of documentation — and every front end (scenario files,
//! Python keyword arguments, the `.pyi` stubs, the parameter table of docs/controllers.md)
//! is driven by that list: a front end hands the values it was given to a [`ControllerSpec`]
//! by name, [`resolve`] checks them against the declaration (shape, broadcast, bounds,
//! defaults, unknown names) and the controller reads the resolved [`Params`].

use crate::control::registry::Registration;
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
pub(super) enum Value {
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
    pub(super) fn new(key: &str, error: OsmcError) -> Self {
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
    pub(super) controller: &'static str,
    pub(super) values: Vec<(&'static str, Option<Value>)>,
    pub(super) given: Vec<&'static str>,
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

    /// Every declared parameter at the value the controller runs with (given or default), as
    /// JSON: numbers as arrays, flags, names, joint lists as 1-based joint numbers (as a
    /// scenario writes them); an absent optional parameter is `null`. Logs record it.
    pub fn to_json(&self) -> serde_json::Value {
        use serde_json::{Value as J, json};
        let map = self
            .values
            .iter()
            .map(|(name, v)| {
                let value = match v {
                    None => J::Null,
                    Some(Value::Numbers(x)) => json!(x),
                    Some(Value::Flag(b)) => json!(b),
                    Some(Value::Choice(c)) => json!(c),
                    Some(Value::Joints(j)) => json!(j.iter().map(|k| k + 1).collect::<Vec<_>>()),
                };
                ((*name).to_string(), value)
            })
            .collect();
        J::Object(map)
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

mod common;
mod resolve;
mod table;

pub use common::{
    COMPENSATE_VELOCITY, DAMPING_RATIO, DEFAULT_DAMPING_RATIO, SINGULAR_THRESHOLD, STIFFNESS,
    TASK_DAMPING_RATIO, TASK_STIFFNESS,
};
use resolve::part_of;
pub use resolve::{check_name, declaration, resolve};
pub use table::{all_params, markdown_table};
