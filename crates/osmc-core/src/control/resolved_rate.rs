//! The resolved-rate loop of the square-tracing experiment (thesis §7.1, eq. 7.3, 7.4) as a
//! [`Controller`]: a position-level resolver turned into a joint-velocity command with the
//! correctional velocity of Klein & Huang (eq. 20),
//!
//! q̇ = R(q) (ẋ_d + k (x_d − f(q))) = k R(q) (x_d + ẋ_d / k − f(q)),
//!
//! with R = J⁺ ([`PseudoInverseResolver`]) or the task columns of J_a⁻¹ with ξ open loop
//! ([`AugmentedResolver`]). The second form lets one `toward` call of the resolver do it.

use crate::chain::PlanarChain;
use crate::control::controller::{
    Command, Controller, Diagnostic, Setpoint, State, StepView, check_step, visit_all,
};
use crate::control::registry::{
    ControllerSpec, GainLayout, NeedsCoordinates, Registration, Uses, build_fns, required,
};
use crate::control::resolve::{
    AugmentedResolver, AugmentedResolverConfig, AugmentedResolverWorkspace, PseudoInverseResolver,
    PseudoInverseWorkspace, ResolverOutput,
};
use crate::coords::{Coordinates, CoordinatesWorkspace};
use crate::error::{OsmcError, Result};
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

fn check_gain(k: f64) -> Result<f64> {
    if !(k.is_finite() && k > 0.0) {
        return Err(OsmcError::InvalidParameter {
            what: "correction_gain".into(),
            index: 0,
            value: k,
            reason: "must be finite and > 0".into(),
        });
    }
    Ok(k)
}

impl<R: RobotModel> ResolvedRate<R> {
    /// q̇ = k J⁺ (x_d + ẋ_d / k − f) (eq. 7.3 with the correction).
    pub fn pseudoinverse(chain: &R, spec: &ControllerSpec) -> Result<Self> {
        let res = PseudoInverseResolver::new(chain, spec.task, spec.singular_threshold)?;
        let ws = res.workspace();
        Self::with(Resolver::Pseudo(res, ws), chain, spec)
    }

    /// q̇ = k J_a⁻¹ [x_d + ẋ_d / k − f; k_ξ (ξ_d − φ)] (eq. 7.4 with the correction;
    /// `spec.xi_gain` = 0 holds ξ open loop as in the thesis).
    pub fn augmented_inverse(
        chain: &R,
        coords: Coordinates,
        spec: &ControllerSpec,
    ) -> Result<Self> {
        let config = AugmentedResolverConfig {
            task: spec.task,
            xi_gain: spec.xi_gain,
            singular_threshold: spec.singular_threshold,
        };
        let res = AugmentedResolver::new(chain, coords, config)?;
        let ws = res.workspace();
        Self::with(Resolver::Augmented(res, ws), chain, spec)
    }

    fn with(resolver: Resolver<R>, chain: &R, spec: &ControllerSpec) -> Result<Self> {
        let n = chain.dof();
        Ok(ResolvedRate {
            resolver,
            task: spec.task,
            n,
            gain: check_gain(spec.correction_gain)?,
            target: vec![0.0; spec.task.dim()],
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
    spec: &ControllerSpec,
) -> Result<Box<dyn Controller>> {
    Ok(Box::new(ResolvedRate::pseudoinverse(chain, spec)?))
}

fn build_augmented_inverse<R: RobotModel>(
    chain: &R,
    coords: Option<&Coordinates>,
    spec: &ControllerSpec,
) -> Result<Box<dyn Controller>> {
    let coords = required(coords, AUGMENTED_INVERSE_REGISTRATION.name)?.clone();
    Ok(Box::new(ResolvedRate::augmented_inverse(
        chain, coords, spec,
    )?))
}

const RESOLVER_USES: Uses = Uses {
    stiffness: false,
    damping_ratio: false,
    correction_gain: true,
};

/// The registry row of the pseudo-inverse resolved-rate loop (eq. 7.3).
pub(crate) const PSEUDOINVERSE_REGISTRATION: Registration = Registration {
    name: "resolved_rate_pseudoinverse",
    aliases: &["pseudoinverse_resolver"],
    summary: "resolved rate with the pseudo-inverse, q̇ = J⁺(ẋ_d + k (x_d − f)) (eq. 7.3)",
    command: Command::Velocity,
    coordinates: NeedsCoordinates::No,
    trajectory: false,
    uses: RESOLVER_USES,
    options: &[],
    gains: GainLayout::Task,
    build: build_fns!(build_pseudoinverse),
};

/// The registry row of the augmented-inverse resolved-rate loop (eq. 7.4).
pub(crate) const AUGMENTED_INVERSE_REGISTRATION: Registration = Registration {
    name: "resolved_rate_augmented_inverse",
    aliases: &["augmented_resolver"],
    summary: "resolved rate with J_a⁻¹, ξ open loop (eq. 7.4)",
    command: Command::Velocity,
    coordinates: NeedsCoordinates::Required,
    trajectory: false,
    uses: RESOLVER_USES,
    options: &[],
    gains: GainLayout::Task,
    build: build_fns!(build_augmented_inverse),
};
