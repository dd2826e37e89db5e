//! The prefilter of a robot's task on the rotation group, as the simulator runs it: the set
//! point [x; rest] is filtered in the chart s = [x ⊖ x₀; rest] around the initial task set
//! point x₀ (orientation rows: log(R R₀ᵀ), [`RobotModel::trajectory_chart`]), and the chart's
//! trajectory (s, ṡ, s̈) is handed out as the pose, its velocity and acceleration
//! (orientation: R_d = exp(s) R₀ as a rotation vector, ω_d = J_l(s) ṡ and its rate,
//! [`RobotModel::trajectory_from_chart`]). Filtering rotation vectors componentwise goes wrong
//! where they wrap at a half turn (the Panda's ready pose sits on it); in the chart nothing
//! wraps for turns below π from the start. Rows beyond the task (ξ, posture joints) and every
//! row of a position-only task are filtered as they are, exactly as [`PrefilterState`].

use crate::control::prefilter::{Prefilter, PrefilterState};
use crate::error::{OsmcError, Result, check_vec};
use crate::robot::{RobotModel, TaskRows};
use crate::task::Task;

/// The chart map of one robot's task (object-safe, so the prefilter is one type for every
/// robot model).
trait Chart: Send + Sync + std::fmt::Debug {
    fn to_chart(&self, base: &[f64], x: &[f64], out: &mut [f64]);
    fn chart_to_task(
        &self,
        base: &[f64],
        s: (&[f64], &[f64], &[f64]),
        out: (&mut [f64], &mut [f64], &mut [f64]),
    );
}

#[derive(Debug)]
struct RobotChart<R: RobotModel> {
    robot: R,
    rows: TaskRows,
}

impl<R: RobotModel> Chart for RobotChart<R> {
    fn to_chart(&self, base: &[f64], x: &[f64], out: &mut [f64]) {
        self.robot.trajectory_chart(&self.rows, base, x, out);
    }
    fn chart_to_task(
        &self,
        base: &[f64],
        (s, sd, sdd): (&[f64], &[f64], &[f64]),
        out: (&mut [f64], &mut [f64], &mut [f64]),
    ) {
        self.robot
            .trajectory_from_chart(&self.rows, base, s, sd, sdd, out);
    }
}

/// A prefilter of a task set point [x (m); rest] on the task's chart (module documentation).
#[derive(Debug)]
pub struct ChartPrefilter {
    chart: Box<dyn Chart>,
    m: usize,
    base: Vec<f64>,
    state: PrefilterState,
    input: Vec<f64>,
    traj: [Vec<f64>; 3],
}

impl ChartPrefilter {
    /// At rest at `x0` = [x₀ (m task coordinates of `task`); rest], the base of the chart.
    pub fn new<R: RobotModel>(
        robot: &R,
        task: &Task,
        x0: &[f64],
        omega0: f64,
        zeta: f64,
    ) -> Result<Self> {
        let rows = robot.task_rows(task)?;
        let m = task.dim();
        if x0.len() < m {
            return Err(OsmcError::dim(
                "prefilter x0 (the task's m rows first)",
                m,
                x0.len(),
            ));
        }
        crate::error::check_finite("prefilter x0", x0)?;
        let d = x0.len();
        let chart = RobotChart {
            robot: robot.clone(),
            rows,
        };
        let mut s0 = x0.to_vec();
        chart.to_chart(&x0[..m], &x0[..m], &mut s0[..m]);
        Ok(ChartPrefilter {
            state: PrefilterState::new(Prefilter::new(d, omega0, zeta)?, &s0)?,
            chart: Box::new(chart),
            m,
            base: x0[..m].to_vec(),
            input: vec![0.0; d],
            traj: std::array::from_fn(|_| vec![0.0; d]),
        })
    }

    /// The length of the set point.
    pub fn dim(&self) -> usize {
        self.input.len()
    }

    fn chart_input(&mut self, target: &[f64]) -> Result<()> {
        check_vec("prefilter target", target, self.input.len())?;
        self.input.copy_from_slice(target);
        let m = self.m;
        self.chart
            .to_chart(&self.base, &target[..m], &mut self.input[..m]);
        Ok(())
    }

    /// One RK4 step of `dt` toward `target` (held over the step); allocation-free.
    pub fn step_rk4(&mut self, target: &[f64], dt: f64) -> Result<()> {
        self.chart_input(target)?;
        self.state.step_rk4(&self.input, dt)
    }

    /// (x_d, ẋ_d, ẍ_d) of the current state for the input `target` (no step): the pose as a
    /// task vector, the angular velocity and acceleration on orientation rows.
    pub fn desired(
        &mut self,
        target: &[f64],
        out: (&mut [f64], &mut [f64], &mut [f64]),
    ) -> Result<()> {
        self.chart_input(target)?;
        let d = self.input.len();
        for (what, o) in [
            ("x_d", &*out.0),
            ("x_d_dot", &*out.1),
            ("x_d_ddot", &*out.2),
        ] {
            if o.len() != d {
                return Err(OsmcError::dim(what, d, o.len()));
            }
        }
        let [s, sd, sdd] = &mut self.traj;
        self.state
            .filter()
            .desired(self.state.state(), &self.input, s, sd, sdd)?;
        let m = self.m;
        out.0[m..].copy_from_slice(&s[m..]);
        out.1[m..].copy_from_slice(&sd[m..]);
        out.2[m..].copy_from_slice(&sdd[m..]);
        let (p, v, a) = out;
        self.chart.chart_to_task(
            &self.base,
            (&s[..m], &sd[..m], &sdd[..m]),
            (&mut p[..m], &mut v[..m], &mut a[..m]),
        );
        Ok(())
    }

    /// The filter's ω₀ and ζ.
    pub fn filter(&self) -> &Prefilter {
        self.state.filter()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PlanarChain;

    /// On a position-only task the chart is the identity: the same trajectory as the plain
    /// prefilter, to the last bit.
    #[test]
    fn without_orientation_it_is_the_plain_prefilter() {
        let chain = PlanarChain::thesis(3).expect("chain");
        let task = Task::parse("xy").expect("task");
        let x0 = [0.4, 0.2, 0.1];
        let mut charted = ChartPrefilter::new(&chain, &task, &x0, 6.0, 0.7).expect("charted");
        let mut plain =
            PrefilterState::new(Prefilter::new(3, 6.0, 0.7).expect("f"), &x0).expect("s");
        let target = [0.5, 0.0, -0.2];
        for _ in 0..100 {
            charted.step_rk4(&target, 1e-3).expect("step");
            plain.step_rk4(&target, 1e-3).expect("step");
        }
        let (mut p, mut v, mut a) = ([0.0; 3], [0.0; 3], [0.0; 3]);
        charted
            .desired(&target, (&mut p, &mut v, &mut a))
            .expect("desired");
        assert_eq!(&p[..], plain.position());
        assert_eq!(&v[..], plain.velocity());
        let e = charted.step_rk4(&[0.0; 2], 1e-3).expect_err("short");
        assert!(e.to_string().contains("prefilter target"), "{e}");
    }
}
