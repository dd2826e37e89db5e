//! The resolved-rate loop of the square-tracing experiment (thesis §7.1, eq. 7.3, 7.4) as a
//! [`Controller`]: a position-level resolver turned into a joint-velocity command with the
//! correctional velocity of Klein & Huang (eq. 20),
//!
//! q̇ = R(q) (ẋ_d + k (x_d − f(q))) = k R(q) (x_d + ẋ_d / k − f(q)),
//!
//! with R = J⁺ ([`PseudoInverseResolver`]) or the task columns of J_a⁻¹ with ξ open loop
//! ([`AugmentedResolver`]). The second form lets one `toward` call of the resolver do it.

use crate::control::controller::{
    Command, Controller, Diagnostic, Setpoint, State, StepView, check_step, visit_all,
};
use crate::control::params::{
    self, Bounds, ControllerSpec, Param, ParamError, Params, SINGULAR_THRESHOLD, Shape,
};
use crate::control::registry::{NeedsCoordinates, Registration, build_fns, required};
use crate::control::resolve::{
    AugmentedResolver, AugmentedResolverConfig, AugmentedResolverWorkspace, PseudoInverseResolver,
    PseudoInverseWorkspace, ResolverOutput,
};
use crate::coords::{Coordinates, CoordinatesWorkspace};
use crate::error::{OsmcError, Result};
use crate::planar::chain::PlanarChain;
use crate::robot::RobotModel;
use crate::task::Task;

// One per controller, built once; the size difference is irrelevant.
#[allow(clippy::large_enum_variant)]
#[derive(Debug)]
enum Resolver<R: RobotModel> {
    Pseudo(PseudoInverseResolver<R>, PseudoInverseWorkspace<R>),
    Augmented(
        AugmentedResolver<Coordinates, R>,
        AugmentedResolverWorkspace<CoordinatesWorkspace, R>,
    ),
}

/// A resolver with the correction gain k as a velocity-commanding [`Controller`]; also
/// offers the resolver's position-level `delta` and `toward`.
#[derive(Debug)]
pub struct ResolvedRate<R: RobotModel = PlanarChain> {
    resolver: Resolver<R>,
    task: Task,
    n: usize,
    gain: f64,
    target: Vec<f64>,
    qd: Vec<f64>,
    sigma: f64,
}

/// Default gain of the resolved-rate correction q̇ = J⁺(ẋ_d + k (x_d − f)) (1/s).
pub const DEFAULT_CORRECTION_GAIN: f64 = 10.0;

/// k of the correction (Klein & Huang eq. 20).
pub const CORRECTION_GAIN: Param = Param {
    name: "correction_gain",
    shape: Shape::Scalar,
    unit: "1/s",
    default: params::Default::Number(DEFAULT_CORRECTION_GAIN),
    bounds: Bounds::POSITIVE,
    doc: "gain k of the correctional velocity k (x_d − f(q))",
};

/// k_ξ of the augmented resolver's closed-loop Δξ = k_ξ (ξ_ref − φ(q)).
pub const XI_GAIN: Param = Param {
    name: "xi_gain",
    shape: Shape::Scalar,
    unit: "",
    default: params::Default::Number(0.0),
    bounds: Bounds::NON_NEGATIVE,
    doc: "gain of Δξ = k_ξ (ξ_ref − φ(q)); 0 holds ξ open loop as in eq. 7.4",
};

fn resolved(reg: &Registration, n: usize, spec: &ControllerSpec) -> Result<Params> {
    params::resolve(reg, n, spec, params::Context::default()).map_err(ParamError::into_error)
}

impl<R: RobotModel> ResolvedRate<R> {
    /// q̇ = k J⁺ (x_d + ẋ_d / k − f) (eq. 7.3 with the correction).
    /// `spec` takes the parameters of [`PSEUDOINVERSE_REGISTRATION`].
    pub fn pseudoinverse(chain: &R, spec: &ControllerSpec) -> Result<Self> {
        let p = resolved(&PSEUDOINVERSE_REGISTRATION, chain.dof(), spec)?;
        Self::pseudoinverse_with(chain, &spec.task, &p)
    }

    fn pseudoinverse_with(chain: &R, task: &Task, p: &Params) -> Result<Self> {
        let res = PseudoInverseResolver::new(chain, *task, p.number(&SINGULAR_THRESHOLD)?)?;
        let ws = res.workspace();
        Self::with(
            Resolver::Pseudo(res, ws),
            chain,
            task,
            p.number(&CORRECTION_GAIN)?,
        )
    }

    /// q̇ = k J_a⁻¹ [x_d + ẋ_d / k − f; k_ξ (ξ_d − φ)] (eq. 7.4 with the correction;
    /// `xi_gain` = 0 holds ξ open loop as in the thesis); `spec` takes the parameters of
    /// [`AUGMENTED_INVERSE_REGISTRATION`].
    pub fn augmented_inverse(
        chain: &R,
        coords: Coordinates,
        spec: &ControllerSpec,
    ) -> Result<Self> {
        let p = resolved(&AUGMENTED_INVERSE_REGISTRATION, chain.dof(), spec)?;
        Self::augmented_inverse_with(chain, coords, &spec.task, &p)
    }

    fn augmented_inverse_with(
        chain: &R,
        coords: Coordinates,
        task: &Task,
        p: &Params,
    ) -> Result<Self> {
        let config = AugmentedResolverConfig {
            task: *task,
            xi_gain: p.number(&XI_GAIN)?,
            singular_threshold: p.number(&SINGULAR_THRESHOLD)?,
        };
        let res = AugmentedResolver::new(chain, coords, config)?;
        let ws = res.workspace();
        Self::with(
            Resolver::Augmented(res, ws),
            chain,
            task,
            p.number(&CORRECTION_GAIN)?,
        )
    }

    fn with(resolver: Resolver<R>, chain: &R, task: &Task, gain: f64) -> Result<Self> {
        let n = chain.dof();
        if !(gain.is_finite() && gain > 0.0) {
            return Err(OsmcError::InvalidParameter {
                what: "correction_gain".into(),
                index: 0,
                value: gain,
                reason: "must be finite and > 0".into(),
            });
        }
        Ok(ResolvedRate {
            resolver,
            task: *task,
            n,
            gain,
            target: vec![0.0; task.dim()],
            qd: vec![0.0; n],
            sigma: 0.0,
        })
    }

    fn r(&self) -> usize {
        match self.resolver {
            Resolver::Pseudo(..) => 0,
            Resolver::Augmented(..) => self.n - self.task.dim(),
        }
    }

    /// Δq = R(q) Δx (`xi_ref`: r values for the augmented resolver, empty otherwise).
    pub fn delta(&mut self, q: &[f64], dx: &[f64], xi_ref: &[f64]) -> Result<&ResolverOutput> {
        match &mut self.resolver {
            Resolver::Pseudo(r, ws) => r.delta(ws, q, dx),
            Resolver::Augmented(r, ws) => r.delta(ws, q, dx, xi_ref),
        }
    }

    /// Δq = R(q) (x_target − f(q)).
    pub fn toward(
        &mut self,
        q: &[f64],
        x_target: &[f64],
        xi_ref: &[f64],
    ) -> Result<&ResolverOutput> {
        match &mut self.resolver {
            Resolver::Pseudo(r, ws) => r.toward(ws, q, x_target),
            Resolver::Augmented(r, ws) => r.toward(ws, q, x_target, xi_ref),
        }
    }

    fn last(&self) -> &ResolverOutput {
        match &self.resolver {
            Resolver::Pseudo(_, ws) => ws.output(),
            Resolver::Augmented(_, ws) => ws.output(),
        }
    }
}

impl<R: RobotModel> Controller for ResolvedRate<R> {
    fn name(&self) -> &'static str {
        match self.resolver {
            Resolver::Pseudo(..) => PSEUDOINVERSE_REGISTRATION.name,
            Resolver::Augmented(..) => AUGMENTED_INVERSE_REGISTRATION.name,
        }
    }
    fn command(&self) -> Command {
        Command::Velocity
    }
    fn dof(&self) -> usize {
        self.n
    }
    fn task(&self) -> &Task {
        &self.task
    }
    fn setpoint_dim(&self) -> usize {
        self.task.dim() + self.r()
    }
    fn step(&mut self, state: State<'_>, sp: Setpoint<'_>) -> Result<()> {
        check_step(self.n, self.setpoint_dim(), &state, &sp, false)?;
        let m = self.task.dim();
        let k = self.gain;
        for i in 0..m {
            self.target[i] = sp.pos[i] + sp.vel[i] / k;
        }
        let (dq, sigma) = match &mut self.resolver {
            Resolver::Pseudo(r, ws) => {
                let o = r.toward(ws, state.q, &self.target)?;
                (&o.dq, o.sigma_min)
            }
            Resolver::Augmented(r, ws) => {
                let o = r.toward(ws, state.q, &self.target, &sp.pos[m..])?;
                (&o.dq, o.sigma_min)
            }
        };
        for (u, d) in self.qd.iter_mut().zip(dq) {
            *u = k * d;
        }
        self.sigma = sigma;
        Ok(())
    }
    fn output(&self) -> StepView<'_> {
        let o = self.last();
        let augmented = matches!(self.resolver, Resolver::Augmented(..));
        StepView {
            command: &self.qd,
            x: Some(&o.x),
            xi: augmented.then_some(&o.xi[..]),
            sigma_min_ja: augmented.then_some(self.sigma),
            accelerations: None,
            self_motion_command: None,
        }
    }
    fn diagnostics(&self, visit: &mut dyn FnMut(&'static str, Diagnostic<'_>)) {
        let o = self.last();
        visit_all(
            visit,
            &[("x", &o.x), ("xi", &o.xi)],
            &[("sigma_min", o.sigma_min)],
        );
    }
}

fn build_pseudoinverse<R: RobotModel>(
    chain: &R,
    _coords: Option<&Coordinates>,
    task: &Task,
    p: &Params,
) -> Result<Box<dyn Controller>> {
    Ok(Box::new(ResolvedRate::pseudoinverse_with(chain, task, p)?))
}

fn build_augmented_inverse<R: RobotModel>(
    chain: &R,
    coords: Option<&Coordinates>,
    task: &Task,
    p: &Params,
) -> Result<Box<dyn Controller>> {
    let coords = required(coords, AUGMENTED_INVERSE_REGISTRATION.name)?.clone();
    Ok(Box::new(ResolvedRate::augmented_inverse_with(
        chain, coords, task, p,
    )?))
}

/// The registry row of the pseudo-inverse resolved-rate loop (eq. 7.3).
pub const PSEUDOINVERSE_REGISTRATION: Registration = Registration {
    name: "resolved_rate_pseudoinverse",
    aliases: &["pseudoinverse_resolver"],
    summary: "resolved rate with the pseudo-inverse, q̇ = J⁺(ẋ_d + k (x_d − f)) (eq. 7.3)",
    command: Command::Velocity,
    coordinates: NeedsCoordinates::No,
    trajectory: false,
    params: &[CORRECTION_GAIN, SINGULAR_THRESHOLD],
    build: build_fns!(build_pseudoinverse),
};

/// The registry row of the augmented-inverse resolved-rate loop (eq. 7.4).
pub const AUGMENTED_INVERSE_REGISTRATION: Registration = Registration {
    name: "resolved_rate_augmented_inverse",
    aliases: &["augmented_resolver"],
    summary: "resolved rate with J_a⁻¹, ξ open loop (eq. 7.4)",
    command: Command::Velocity,
    coordinates: NeedsCoordinates::Required,
    trajectory: false,
    params: &[CORRECTION_GAIN, XI_GAIN, SINGULAR_THRESHOLD],
    build: build_fns!(build_augmented_inverse),
};
