//! A prepared run's controller on the measured states of a plant outside osmc (a robot, another
//! simulator): the scenario's set-point schedule on the plant's clock, the prefilter (if the
//! scenario has one) integrated with RK4 over each measured period, and one controller step per
//! measured state. The same [`ClosedLoop`] the simulator integrates, with the plant left out;
//! nothing allocates per step.
//!
//! ```text
//! let mut lp = MeasuredLoop::new(build::prepare(&scenario, &opts, robot)?);
//! loop { let tau = lp.step(t, period, &q, &qd)?; /* send tau */ }
//! ```

use crate::build::Prepared;
use crate::closed_loop::{ClosedLoop, Desired, LoopFailure};
use crate::rk4::{OdeSystem, Rk4};
use crate::robot::SimRobot;
use osmc_core::Task;
use osmc_core::control::StepView;

/// The controller of a prepared run, stepped on measured states.
#[derive(Debug)]
pub struct MeasuredLoop<R: SimRobot> {
    lp: ClosedLoop<R>,
    q0: Vec<f64>,
    xa0: Vec<f64>,
    changes: Vec<(f64, Vec<f64>)>,
    next_change: usize,
    /// The prefilter state (2n, in the prefilter's chart), empty without a prefilter.
    pf: Vec<f64>,
    rk: Rk4,
    controller_parameters: serde_json::Value,
    /// Time of the last step (s), None before the first.
    last_t: Option<f64>,
}

/// The prefilter alone as an ODE (the set point held).
struct PrefilterOde<'a, R: SimRobot>(&'a mut ClosedLoop<R>);

impl<R: SimRobot> OdeSystem for PrefilterOde<'_, R> {
    type Error = LoopFailure;
    fn derivative(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), LoopFailure> {
        self.0.prefilter_derivative(y, dy)
    }
}

impl<R: SimRobot> MeasuredLoop<R> {
    /// Takes a prepared run (its initial state is the plant's: prepare the scenario with the
    /// plant's q as `initial.q0`, so the schedule's offsets start from where the plant is). The
    /// set point starts at the initial [x₀; ξ₀] and the prefilter at rest there.
    pub fn new(prepared: Prepared<R>) -> Self {
        let Prepared {
            mut lp,
            q0,
            xa0,
            changes,
            controller_parameters,
            ..
        } = prepared;
        let n = lp.dof();
        // At rest at the initial set point, in the prefilter's chart around it.
        let pf = if lp.has_prefilter() {
            let mut pf = vec![0.0; 2 * n];
            pf[..n].copy_from_slice(lp.start_chart(&xa0));
            pf
        } else {
            Vec::new()
        };
        lp.setpoint.copy_from_slice(&xa0);
        let rk = Rk4::new(pf.len());
        MeasuredLoop {
            lp,
            q0,
            xa0,
            changes,
            next_change: 0,
            pf,
            rk,
            controller_parameters,
            last_t: None,
        }
    }

    /// One step at plant time `t` (s, from the start) on the measured (q, q̇): the prefilter
    /// advanced from the last step's time, the set points due by then, the controller stepped.
    /// Returns the controller's command (torques for a torque controller). `period` is the
    /// plant's step (s), the half-step tolerance with which a scheduled change is due.
    pub fn step(
        &mut self,
        t: f64,
        period: f64,
        q: &[f64],
        qd: &[f64],
    ) -> Result<&[f64], LoopFailure> {
        // The prefilter over [t_last, t] under the set point held since t_last (as the
        // simulator integrates a step), then the changes due at t.
        if let Some(t_last) = self.last_t
            && !self.pf.is_empty()
            && t > t_last
        {
            self.rk.step(
                &mut PrefilterOde(&mut self.lp),
                t_last,
                t - t_last,
                &mut self.pf,
            )?;
        }
        self.last_t = Some(t);
        while self.next_change < self.changes.len()
            && self.changes[self.next_change].0 <= t + 0.5 * period
        {
            self.lp
                .setpoint
                .copy_from_slice(&self.changes[self.next_change].1);
            self.next_change += 1;
        }
        self.lp.control_measured(t, q, qd, &self.pf)?;
        Ok(self.lp.command())
    }

    /// The controller's output of the last step (command, x, ξ, …).
    pub fn output(&self) -> StepView<'_> {
        self.lp.output()
    }

    /// The desired trajectory of the last step ([x_d; ξ_d] and its rates, after the prefilter).
    pub fn desired(&self) -> &Desired {
        self.lp.desired()
    }

    /// The raw set point [x̂_d; ξ̂_d] in force (the schedule's value, before the prefilter).
    pub fn setpoint(&self) -> &[f64] {
        self.lp.setpoint.as_slice()
    }

    /// f_a(q) = [x; ξ] at q, by the loop's robot model and coordinates (allocation-free).
    pub fn augmented_at(&mut self, q: &[f64]) -> Result<&[f64], LoopFailure> {
        self.lp.fill_kin(q)?;
        Ok(self.lp.xa().as_slice())
    }

    /// The robot model the controller runs on.
    pub fn robot(&self) -> &R {
        self.lp.robot()
    }

    /// The task space.
    pub fn task(&self) -> &Task {
        self.lp.task()
    }

    /// The controller's registered name.
    pub fn controller_name(&self) -> &'static str {
        self.lp.controller_name()
    }

    /// Whether a prefilter shapes the set points.
    pub fn has_prefilter(&self) -> bool {
        self.lp.has_prefilter()
    }

    /// The initial configuration the run was prepared on.
    pub fn q0(&self) -> &[f64] {
        &self.q0
    }

    /// The initial [x₀; ξ₀].
    pub fn xa0(&self) -> &[f64] {
        &self.xa0
    }

    /// The schedule: (time, absolute [x_d; ξ_d]) of every set-point change.
    pub fn changes(&self) -> &[(f64, Vec<f64>)] {
        &self.changes
    }

    /// Every declared controller parameter at the value it runs with.
    pub fn controller_parameters(&self) -> &serde_json::Value {
        &self.controller_parameters
    }
}
