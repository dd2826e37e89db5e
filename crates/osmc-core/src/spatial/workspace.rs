//! The preallocated data of the spatial chain algorithms (Pinocchio's `Data`).

use crate::error::{OsmcError, Result};
use crate::spatial::model::SpatialChain;
use nalgebra::{DMatrix, DVector, Matrix3, Vector3};

/// Scratch and results of the [`SpatialChain`] algorithms; create one per chain with
/// [`SpatialWorkspace::new`], after which no algorithm allocates. Everything is in the
/// world frame.
#[derive(Debug, Clone)]
pub struct SpatialWorkspace {
    pub(crate) n: usize,
    /// Body frames: rotation Rᵢ and origin oᵢ (the joint origin, after a prismatic
    /// joint's displacement).
    pub(crate) rot: Vec<Matrix3<f64>>,
    pub(crate) origin: Vec<Vector3<f64>>,
    /// Joint axes zᵢ in the world.
    pub(crate) axis: Vec<Vector3<f64>>,
    /// Centres of mass cᵢ and inertias Rᵢ Īᵢ Rᵢᵀ in the world (the inertias filled on
    /// demand: `inertias_current`).
    pub(crate) com: Vec<Vector3<f64>>,
    pub(crate) inertia: Vec<Matrix3<f64>>,
    /// The tip frame.
    pub(crate) tip_rot: Matrix3<f64>,
    pub(crate) tip_pos: Vector3<f64>,
    /// Velocities: ωᵢ, ȯᵢ (of oᵢ as a point of body i), żᵢ = ωᵢ × zᵢ, ċᵢ, the tip's.
    pub(crate) omega: Vec<Vector3<f64>>,
    pub(crate) origin_dot: Vec<Vector3<f64>>,
    pub(crate) axis_dot: Vec<Vector3<f64>>,
    pub(crate) com_dot: Vec<Vector3<f64>>,
    pub(crate) tip_dot: Vector3<f64>,
    /// Body Jacobians at the centres of mass, column j of body i at i·n + j (linear, angular)
    /// and their time derivatives; columns j > i stay zero.
    pub(crate) body_jv: Vec<Vector3<f64>>,
    pub(crate) body_jw: Vec<Vector3<f64>>,
    pub(crate) body_jv_dot: Vec<Vector3<f64>>,
    pub(crate) body_jw_dot: Vec<Vector3<f64>>,
    /// Whether `body_jv`/`body_jw` belong to the current positions.
    pub(crate) bodies_current: bool,
    /// Whether `inertia` belongs to the current positions.
    pub(crate) inertias_current: bool,
    /// RNEA scratch: each body's inertial force fᵢ and its moment about the world origin.
    pub(crate) accel: Vec<Vector3<f64>>,
    pub(crate) force: Vec<Vector3<f64>>,
    /// Tip frame Jacobian, rows (v_x, v_y, v_z, ω_x, ω_y, ω_z) in world-aligned axes at the
    /// tip origin (Pinocchio's LOCAL_WORLD_ALIGNED): 6 × n; filled by `kinematics::jacobian`,
    /// `kinematics::jacobian_dot` and the positions stage (not by the dynamics calls).
    pub jacobian: DMatrix<f64>,
    /// Its time derivative J̇(q, q̇): 6 × n.
    pub jacobian_dot: DMatrix<f64>,
    /// Mass matrix M(q): n × n.
    pub mass: DMatrix<f64>,
    /// Coriolis matrix C(q, q̇) with Ṁ = C + Cᵀ: n × n.
    pub coriolis: DMatrix<f64>,
    /// Gravity torques g(q).
    pub gravity: DVector<f64>,
    /// Joint torques of the last inverse-dynamics call.
    pub tau: DVector<f64>,
    /// Joint accelerations of the last forward-dynamics call.
    pub qdd: DVector<f64>,
    pub(crate) chol: DMatrix<f64>,
    /// n zeros (q̈ = 0 for the bias forces).
    pub(crate) zeros: Vec<f64>,
}

impl SpatialWorkspace {
    /// Allocates everything the algorithms of `chain` need.
    pub fn new(chain: &SpatialChain) -> Self {
        let n = chain.dof();
        let v = |k: usize| vec![Vector3::zeros(); k];
        SpatialWorkspace {
            n,
            rot: vec![Matrix3::identity(); n],
            origin: v(n),
            axis: v(n),
            com: v(n),
            inertia: vec![Matrix3::zeros(); n],
            tip_rot: Matrix3::identity(),
            tip_pos: Vector3::zeros(),
            omega: v(n),
            origin_dot: v(n),
            axis_dot: v(n),
            com_dot: v(n),
            tip_dot: Vector3::zeros(),
            body_jv: v(n * n),
            body_jw: v(n * n),
            body_jv_dot: v(n * n),
            body_jw_dot: v(n * n),
            bodies_current: false,
            inertias_current: false,
            accel: v(n),
            force: v(n),
            jacobian: DMatrix::zeros(6, n),
            jacobian_dot: DMatrix::zeros(6, n),
            mass: DMatrix::zeros(n, n),
            coriolis: DMatrix::zeros(n, n),
            gravity: DVector::zeros(n),
            tau: DVector::zeros(n),
            qdd: DVector::zeros(n),
            chol: DMatrix::zeros(n, n),
            zeros: vec![0.0; n],
        }
    }

    /// The number of joints this workspace was made for.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// The tip frame of the last kinematics call as a homogeneous 4 × 4 matrix.
    pub fn tip_frame(&self) -> nalgebra::Matrix4<f64> {
        let mut t = nalgebra::Matrix4::identity();
        t.fixed_view_mut::<3, 3>(0, 0).copy_from(&self.tip_rot);
        t.fixed_view_mut::<3, 1>(0, 3).copy_from(&self.tip_pos);
        t
    }

    /// Joint origins o₁ … o_n of the last kinematics call, then the tip (for drawing).
    pub fn joint_origins(&self) -> impl Iterator<Item = Vector3<f64>> + '_ {
        self.origin
            .iter()
            .copied()
            .chain(std::iter::once(self.tip_pos))
    }

    pub(crate) fn check(&self, chain: &SpatialChain) -> Result<()> {
        if self.n != chain.dof() {
            return Err(OsmcError::dim("workspace dof", chain.dof(), self.n));
        }
        Ok(())
    }
}
