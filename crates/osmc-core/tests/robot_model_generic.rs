//! The controllers, resolvers, IK and batch calls are generic over [`RobotModel`]: run on a
//! second robot model — the same planar arm whose mass matrix and gravity come from a
//! different algorithm (RNEA columns, M e_j = RNEA(q, 0, e_j) − g and g = RNEA(q, 0, 0),
//! instead of the CRBA and the closed-form gravity) — they give the planar chain's
//! commands to rounding. This exercises the seam (nothing in a controller names
//! `PlanarChain`) and checks the controllers' dynamics by a second route.

use nalgebra::{DMatrix, DVector};
use osmc_core::control::{
    AugmentedImpedance, AugmentedImpedanceConfig, FeedforwardConfig, FeedforwardController, Gains,
    JointImpedance, NullspaceImpedance, NullspaceImpedanceConfig, PseudoInverseResolver,
    TaskImpedanceConfig, solve_task_ik,
};
use osmc_core::coords::{JointSubset, RobotRecord};
use osmc_core::robot::RobotData;
use osmc_core::{
    PlanarChain, Result, RobotModel, Task, TaskAxis, TaskSpace, Workspace, batch, planar::dynamics,
};

/// Two routes to M and g agree to rounding; the commands built on them too.
const ROUTE_TOL: f64 = 1e-11;

/// The thesis arm with M and g by RNEA.
#[derive(Debug, Clone)]
struct RneaArm(PlanarChain);

#[derive(Debug, Clone)]
struct RneaData {
    inner: Workspace,
    q: Vec<f64>,
    zero: Vec<f64>,
    unit: Vec<f64>,
    mass: DMatrix<f64>,
    gravity: DVector<f64>,
}

impl RobotData for RneaData {
    fn jacobian(&self) -> &DMatrix<f64> {
        &self.inner.jacobian
    }
    fn jacobian_dot(&self) -> &DMatrix<f64> {
        &self.inner.jacobian_dot
    }
    fn mass(&self) -> &DMatrix<f64> {
        &self.mass
    }
    fn coriolis(&self) -> &DMatrix<f64> {
        &self.inner.coriolis
    }
    fn gravity(&self) -> &DVector<f64> {
        &self.gravity
    }
}

impl RneaArm {
    fn rnea_gravity(&self, ws: &mut RneaData) {
        let g = dynamics::rnea(&self.0, &mut ws.inner, &ws.q, &ws.zero, &ws.zero).expect("valid");
        ws.gravity.copy_from(g);
    }
}

impl RobotModel for RneaArm {
    type Workspace = RneaData;

    fn dof(&self) -> usize {
        self.0.dof()
    }
    fn pose_dim(&self) -> usize {
        3
    }
    fn pose_row(&self, axis: TaskAxis) -> Option<usize> {
        self.0.pose_row(axis)
    }
    fn workspace(&self) -> RneaData {
        let n = self.0.dof();
        RneaData {
            inner: Workspace::new(&self.0),
            q: vec![0.0; n],
            zero: vec![0.0; n],
            unit: vec![0.0; n],
            mass: DMatrix::zeros(n, n),
            gravity: DVector::zeros(n),
        }
    }
    fn check_workspace(&self, ws: &RneaData) -> Result<()> {
        self.0.check_workspace(&ws.inner)
    }
    fn stage_positions(&self, ws: &mut RneaData, q: &[f64]) {
        ws.q.copy_from_slice(q);
        self.0.stage_positions(&mut ws.inner, q);
    }
    fn staged_task_pose(&self, ws: &RneaData, task: &impl TaskSpace, out: &mut [f64]) {
        self.0.staged_task_pose(&ws.inner, task, out);
    }
    fn stage_velocities(&self, ws: &mut RneaData, qd: &[f64]) {
        self.0.stage_velocities(&mut ws.inner, qd);
    }
    fn stage_mass(&self, ws: &mut RneaData) {
        self.rnea_gravity(ws);
        for j in 0..self.0.dof() {
            ws.unit.fill(0.0);
            ws.unit[j] = 1.0;
            let tau =
                dynamics::rnea(&self.0, &mut ws.inner, &ws.q, &ws.zero, &ws.unit).expect("valid");
            for i in 0..self.0.dof() {
                ws.mass[(i, j)] = tau[i] - ws.gravity[i];
            }
        }
    }
    fn stage_coriolis(&self, ws: &mut RneaData) {
        self.0.stage_coriolis(&mut ws.inner);
    }
    fn stage_gravity(&self, ws: &mut RneaData) {
        self.rnea_gravity(ws);
    }
    fn tip_pose(&self, ws: &mut RneaData, q: &[f64], pose: &mut [f64]) -> Result<()> {
        self.0.tip_pose(&mut ws.inner, q, pose)
    }
    fn pose_jacobian<'w>(&self, ws: &'w mut RneaData, q: &[f64]) -> Result<&'w DMatrix<f64>> {
        self.0.pose_jacobian(&mut ws.inner, q)
    }
    fn pose_jacobian_dot_times(
        &self,
        ws: &mut RneaData,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.0.pose_jacobian_dot_times(&mut ws.inner, q, qd, out)
    }
    fn mass_matrix<'w>(&self, ws: &'w mut RneaData, q: &[f64]) -> Result<&'w DMatrix<f64>> {
        self.stage_positions(ws, q);
        self.stage_mass(ws);
        Ok(&ws.mass)
    }
    fn coriolis_matrix<'w>(
        &self,
        ws: &'w mut RneaData,
        q: &[f64],
        qd: &[f64],
    ) -> Result<&'w DMatrix<f64>> {
        self.0.coriolis_matrix(&mut ws.inner, q, qd)
    }
    fn gravity_torques<'w>(&self, ws: &'w mut RneaData, q: &[f64]) -> Result<&'w DVector<f64>> {
        self.stage_positions(ws, q);
        self.rnea_gravity(ws);
        Ok(&ws.gravity)
    }
    fn inverse_dynamics<'w>(
        &self,
        ws: &'w mut RneaData,
        q: &[f64],
        qd: &[f64],
        qdd: &[f64],
    ) -> Result<&'w DVector<f64>> {
        self.0.inverse_dynamics(&mut ws.inner, q, qd, qdd)
    }
    fn forward_dynamics<'w>(
        &self,
        ws: &'w mut RneaData,
        q: &[f64],
        qd: &[f64],
        tau: &[f64],
    ) -> Result<&'w DVector<f64>> {
        self.0.forward_dynamics(&mut ws.inner, q, qd, tau)
    }
    fn kinetic_energy(&self, ws: &mut RneaData, q: &[f64], qd: &[f64]) -> Result<f64> {
        self.0.kinetic_energy(&mut ws.inner, q, qd)
    }
    fn potential_energy(&self, ws: &mut RneaData, q: &[f64]) -> Result<f64> {
        self.0.potential_energy(&mut ws.inner, q)
    }
    fn skeleton(&self, ws: &mut RneaData, q: &[f64], out: &mut Vec<[f64; 3]>) -> Result<()> {
        self.0.skeleton(&mut ws.inner, q, out)
    }
    fn kind(&self) -> &'static str {
        "planar (M and g by RNEA)"
    }
    fn check_record(&self, record: &RobotRecord) -> Result<()> {
        self.0.check_record(record)
    }
}

fn close(a: &[f64], b: &[f64], what: &str) {
    assert_eq!(a.len(), b.len(), "{what}");
    let scale = b.iter().fold(1.0f64, |s, x| s.max(x.abs()));
    for (i, (x, y)) in a.iter().zip(b).enumerate() {
        assert!(
            (x - y).abs() <= ROUTE_TOL * scale,
            "{what}[{i}]: {x} (RNEA route) vs {y} (planar chain)"
        );
    }
}

fn setup() -> (PlanarChain, RneaArm, Task, JointSubset) {
    let chain = PlanarChain::thesis(3).expect("chain");
    let arm = RneaArm(chain.clone());
    let task = Task::parse("xy").expect("task");
    let coords = JointSubset::new(3, &[1]).expect("coords");
    (chain, arm, task, coords)
}

const Q: [f64; 3] = [0.4, 0.9, -0.6];
const QD: [f64; 3] = [0.3, -0.5, 0.8];

#[test]
fn augmented_and_feedforward_agree_on_a_second_robot_model() {
    let (chain, arm, task, coords) = setup();
    let gains = Gains::new(&[300.0, 300.0, 40.0], &[0.7, 0.7, 0.7]).expect("gains");
    let config = AugmentedImpedanceConfig::new(task, gains.clone());
    let a = AugmentedImpedance::new(&chain, coords.clone(), config.clone()).expect("planar");
    let b = AugmentedImpedance::new(&arm, coords.clone(), config).expect("rnea");
    let (mut wa, mut wb) = (a.workspace(), b.workspace());
    let (xd, xid) = ([0.5, 0.6], [0.7]);
    let oa = a
        .torque(&mut wa, &Q, &QD, &xd, &xid)
        .expect("planar")
        .clone();
    let ob = b.torque(&mut wb, &Q, &QD, &xd, &xid).expect("rnea").clone();
    close(&ob.tau, &oa.tau, "augmented τ");
    close(&ob.xdd_err, &oa.xdd_err, "ẍ_err");
    close(&ob.xdd_cc, &oa.xdd_cc, "ẍ_CC");

    let fa = FeedforwardController::new(
        &chain,
        coords.clone(),
        FeedforwardConfig::new(task, gains.clone()),
    )
    .expect("planar");
    let fb = FeedforwardController::new(&arm, coords, FeedforwardConfig::new(task, gains))
        .expect("rnea");
    let (mut wa, mut wb) = (fa.workspace(), fb.workspace());
    let (pos, vel, acc) = ([0.5, 0.6, 0.7], [0.1, 0.0, -0.2], [0.0, 0.3, 0.1]);
    let ta = fa
        .torque(&mut wa, &Q, &QD, &pos, &vel, &acc)
        .expect("planar")
        .tau
        .clone();
    let tb = fb
        .torque(&mut wb, &Q, &QD, &pos, &vel, &acc)
        .expect("rnea")
        .tau
        .clone();
    close(&tb, &ta, "feed-forward τ");
}

#[test]
fn nullspace_resolver_ik_and_batch_agree_on_a_second_robot_model() {
    let (chain, arm, task, _) = setup();
    let config = NullspaceImpedanceConfig {
        task: TaskImpedanceConfig::new(task, Gains::new(&[300.0, 300.0], &[0.7, 0.7]).expect("g")),
        joint: JointImpedance::new(&[20.0; 3], &[2.0; 3]).expect("joint"),
        compensate_velocity: false,
    };
    let a = NullspaceImpedance::new(&chain, config.clone()).expect("planar");
    let b = NullspaceImpedance::new(&arm, config).expect("rnea");
    let (mut wa, mut wb) = (a.workspace(), b.workspace());
    let qd_set = [0.0, 1.0, 0.0];
    let oa = a
        .torque(&mut wa, &Q, &QD, &[0.5, 0.6], &[0.0, 0.0], &qd_set)
        .expect("planar")
        .clone();
    let ob = b
        .torque(&mut wb, &Q, &QD, &[0.5, 0.6], &[0.0, 0.0], &qd_set)
        .expect("rnea")
        .clone();
    close(&ob.tau, &oa.tau, "null-space τ");
    close(&ob.tau_null, &oa.tau_null, "P τ₀");

    let ra = PseudoInverseResolver::with_default_threshold(&chain, task).expect("planar");
    let rb = PseudoInverseResolver::with_default_threshold(&arm, task).expect("rnea");
    let (mut wa, mut wb) = (ra.workspace(), rb.workspace());
    let da = ra
        .delta(&mut wa, &Q, &[0.01, -0.02])
        .expect("planar")
        .dq
        .clone();
    let db = rb
        .delta(&mut wb, &Q, &[0.01, -0.02])
        .expect("rnea")
        .dq
        .clone();
    close(&db, &da, "J⁺ Δx");

    let cfg = osmc_core::control::IkConfig::default();
    let qa = solve_task_ik(&chain, &task, &Q, &[0.3, 0.7], &cfg).expect("planar");
    let qb = solve_task_ik(&arm, &task, &Q, &[0.3, 0.7], &cfg).expect("rnea");
    close(&qb, &qa, "IK");

    let qs: Vec<f64> = (0..12).map(|i| 0.1 * i as f64 - 0.5).collect();
    let (mut ma, mut mb) = (vec![0.0; 4 * 9], vec![0.0; 4 * 9]);
    batch::inverse_mass_matrices(&chain, &qs, &mut ma).expect("planar");
    batch::inverse_mass_matrices(&arm, &qs, &mut mb).expect("rnea");
    close(&mb, &ma, "batched M⁻¹");
}
