//! The elbow swivel (arm) angle of a 7-DoF arm as a self-motion coordinate, with its exact
//! Jacobian — the classic redundancy parameter of anthropomorphic arms (Kreutz-Delgado,
//! Long, Seraji, "Kinematic analysis of 7-DOF manipulators", IJRR 11(5), 1992; Shimizu et
//! al., "Analytical inverse kinematic computation for 7-DOF redundant manipulators with
//! joint limits", IEEE T-RO 24(5), 2008).
//!
//! With the shoulder S, elbow E and wrist W the origins of three joint frames, the swivel
//! angle ψ is the angle of the elbow about the shoulder–wrist axis u = (W − S)/‖W − S‖,
//! measured from the plane through u and a fixed world reference direction a (default the
//! world z axis, the "vertical" reference plane):
//!
//! ψ = atan2(y, x),  p = E − S,  y = u · (a × p),  x = a · p − (p · u)(a · u).
//!
//! (x, y) are the coordinates of the elbow's offset from the axis, p − (p·u)u, in the
//! frame (r, u × r) of that plane, r = a − (a·u)u, up to the common factor ‖r‖.) Its
//! Jacobian N = ∂ψ/∂q (1 × n) follows from the point Jacobians J_S, J_E, J_W of the three
//! joint origins (column i of a point P behind joint i: zᵢ × (P − oᵢ), or zᵢ for a
//! prismatic joint):
//!
//! N = (x ∂y − y ∂x)/(x² + y²),
//! ∂y = (a × p)ᵀ ∂u + (u × a)ᵀ ∂p,
//! ∂x = aᵀ ∂p − (a·u) uᵀ ∂p − (a·u) pᵀ ∂u − (p·u) aᵀ ∂u,
//! ∂p = J_E − J_S,  ∂u = (I − u uᵀ)(J_W − J_S)/‖W − S‖.
//!
//! The chart ends where the elbow lies on the shoulder–wrist axis (a stretched arm) or the
//! axis is parallel to a: there x² + y² → 0 and the evaluation refuses with
//! `OsmcError::Singular`. Ṅq̇ is the central difference of the exact N along q̇ (only the
//! feed-forward controller uses it).

use crate::coords::{MlpScalar, SelfMotionCoordinates};
use crate::error::{OsmcError, Result};
use crate::spatial::model::{JointKind, SpatialChain};
use crate::spatial::workspace::SpatialWorkspace;
use nalgebra::{DMatrix, Vector3};

/// The default joints (0-based) whose origins are shoulder, elbow and wrist of a 7-DoF
/// arm: joints 2, 4 and 6 (the Panda's, the xArm7's).
pub const DEFAULT_SWIVEL_JOINTS: [usize; 3] = [1, 3, 5];

/// x² + y² (m⁴ scale: the squared elbow offset times ‖r‖²) below which the swivel angle
/// is undefined (the elbow on the shoulder–wrist axis, or the axis along the reference).
pub const SWIVEL_SINGULAR_THRESHOLD: f64 = 1e-12;

/// Relative step of the central difference of N along q̇ (for Ṅq̇): the error is
/// O(h²) ≈ 1e-10 relative, rounding O(ε/h) ≈ 1e-11.
const RATE_STEP: f64 = 1e-5;

/// The swivel angle ψ(q) of a spatial arm (r = 1).
#[derive(Debug, Clone)]
pub struct SwivelAngle {
    chain: SpatialChain,
    joints: [usize; 3],
    reference: Vector3<f64>,
}

/// Scratch of [`SwivelAngle`]: the chain's workspace and f64 copies of q, q̇ and N.
#[derive(Debug, Clone)]
pub struct SwivelWorkspace {
    ws: SpatialWorkspace,
    q: Vec<f64>,
    qd: Vec<f64>,
    jac: Vec<f64>,
    jac_b: Vec<f64>,
}

impl SwivelAngle {
    /// The swivel angle of `chain` with shoulder, elbow and wrist at the origins of
    /// `joints` (0-based, strictly increasing) and the reference direction `reference`
    /// (world frame, normalised here). Refuses joints out of range or out of order and a
    /// zero or non-finite reference.
    pub fn new(chain: &SpatialChain, joints: [usize; 3], reference: [f64; 3]) -> Result<Self> {
        let n = chain.dof();
        if !(joints[0] < joints[1] && joints[1] < joints[2] && joints[2] < n) {
            return Err(OsmcError::InvalidParameter {
                what: "swivel joints (shoulder, elbow, wrist)".into(),
                index: 0,
                value: (joints[2] + 1) as f64,
                // Joint numbers 1..=n, as the front ends take them.
                reason: format!(
                    "must be strictly increasing joint numbers in 1..={n}, got {:?}",
                    crate::joint_numbers::joint_numbers(&joints)
                ),
            });
        }
        crate::error::check_finite("swivel reference", &reference)?;
        let a = Vector3::from(reference);
        let norm = a.norm();
        if norm <= f64::EPSILON {
            return Err(OsmcError::InvalidParameter {
                what: "swivel reference".into(),
                index: 0,
                value: norm,
                reason: "must be a non-zero direction".into(),
            });
        }
        Ok(SwivelAngle {
            chain: chain.clone(),
            joints,
            reference: a / norm,
        })
    }

    /// The swivel angle with [`DEFAULT_SWIVEL_JOINTS`] and the world z axis as reference.
    pub fn seven_dof(chain: &SpatialChain) -> Result<Self> {
        Self::new(chain, DEFAULT_SWIVEL_JOINTS, [0.0, 0.0, 1.0])
    }

    /// Shoulder, elbow and wrist joints (0-based).
    pub fn joints(&self) -> [usize; 3] {
        self.joints
    }

    /// The unit reference direction a.
    pub fn reference(&self) -> [f64; 3] {
        self.reference.into()
    }

    fn check_q<T: MlpScalar>(&self, what: &str, q: &[T], out: &mut [f64]) -> Result<()> {
        let n = self.chain.dof();
        if q.len() != n {
            return Err(OsmcError::dim(what, n, q.len()));
        }
        for (i, (o, &v)) in out.iter_mut().zip(q).enumerate() {
            let w = v.widen();
            if !w.is_finite() {
                return Err(OsmcError::NonFinite {
                    what: what.into(),
                    index: i,
                    value: w,
                });
            }
            *o = w;
        }
        Ok(())
    }

    /// Column `i` of the point Jacobian of the origin of joint `k` (zero for i > k).
    fn point_column(&self, ws: &SpatialWorkspace, k: usize, i: usize) -> Vector3<f64> {
        if i > k {
            return Vector3::zeros();
        }
        match self.chain.joints[i].kind {
            JointKind::Revolute => ws.axis[i].cross(&(ws.origin[k] - ws.origin[i])),
            JointKind::Prismatic => ws.axis[i],
        }
    }

    /// ψ at the positions in `ws`, and N into `jac` when given (n entries).
    fn evaluate(&self, ws: &SpatialWorkspace, jac: Option<&mut [f64]>) -> Result<f64> {
        let [s, e, w] = self.joints;
        let (ps, pe, pw) = (ws.origin[s], ws.origin[e], ws.origin[w]);
        let a = self.reference;
        let d = pw - ps;
        let len = d.norm();
        if len <= f64::EPSILON {
            return Err(OsmcError::Singular {
                what: "swivel angle (shoulder and wrist coincide)".into(),
                sigma_min: len,
                threshold: f64::EPSILON,
            });
        }
        let u = d / len;
        let p = pe - ps;
        let (au, pu) = (a.dot(&u), p.dot(&u));
        let a_x_p = a.cross(&p);
        let u_x_a = u.cross(&a);
        let y = u.dot(&a_x_p);
        let x = a.dot(&p) - pu * au;
        let rho2 = x * x + y * y;
        if rho2.is_nan() || rho2 < SWIVEL_SINGULAR_THRESHOLD {
            return Err(OsmcError::Singular {
                what: "swivel angle (elbow on the shoulder-wrist axis, or the axis along the reference)".into(),
                sigma_min: rho2.sqrt(),
                threshold: SWIVEL_SINGULAR_THRESHOLD.sqrt(),
            });
        }
        if let Some(jac) = jac {
            for (i, out) in jac.iter_mut().enumerate() {
                let js = self.point_column(ws, s, i);
                let dp = self.point_column(ws, e, i) - js;
                let dd = self.point_column(ws, w, i) - js;
                let du = (dd - u * u.dot(&dd)) / len;
                let dy = a_x_p.dot(&du) + u_x_a.dot(&dp);
                let dx = a.dot(&dp) - au * u.dot(&dp) - au * p.dot(&du) - pu * a.dot(&du);
                *out = (x * dy - y * dx) / rho2;
            }
        }
        Ok(y.atan2(x))
    }

    fn at(&self, sw: &mut SwivelWorkspace, jac: bool) -> Result<f64> {
        crate::spatial::kinematics::update_positions(&self.chain, &mut sw.ws, &sw.q);
        let SwivelWorkspace { ws, jac: j, .. } = sw;
        self.evaluate(ws, if jac { Some(j) } else { None })
    }

    fn check_shape<T>(&self, jac: &DMatrix<T>) -> Result<()> {
        let n = self.chain.dof();
        if jac.shape() != (1, n) {
            return Err(OsmcError::dim(
                "N",
                format!("(1, {n})"),
                format!("{:?}", jac.shape()),
            ));
        }
        Ok(())
    }
}

impl<T: MlpScalar> SelfMotionCoordinates<T> for SwivelAngle {
    type Workspace = SwivelWorkspace;

    fn input_dim(&self) -> usize {
        self.chain.dof()
    }

    fn output_dim(&self) -> usize {
        1
    }

    fn workspace(&self) -> SwivelWorkspace {
        let n = self.chain.dof();
        SwivelWorkspace {
            ws: SpatialWorkspace::new(&self.chain),
            q: vec![0.0; n],
            qd: vec![0.0; n],
            jac: vec![0.0; n],
            jac_b: vec![0.0; n],
        }
    }

    fn value(&self, ws: &mut SwivelWorkspace, q: &[T], phi: &mut [T]) -> Result<()> {
        if phi.len() != 1 {
            return Err(OsmcError::dim("phi", 1, phi.len()));
        }
        self.check_q("q", q, &mut ws.q)?;
        phi[0] = T::cast_f64(self.at(ws, false)?);
        Ok(())
    }

    fn value_and_jacobian(
        &self,
        ws: &mut SwivelWorkspace,
        q: &[T],
        phi: &mut [T],
        jac: &mut DMatrix<T>,
    ) -> Result<()> {
        if phi.len() != 1 {
            return Err(OsmcError::dim("phi", 1, phi.len()));
        }
        self.check_shape(jac)?;
        self.check_q("q", q, &mut ws.q)?;
        phi[0] = T::cast_f64(self.at(ws, true)?);
        for (o, &v) in jac.iter_mut().zip(&ws.jac) {
            *o = T::cast_f64(v);
        }
        Ok(())
    }

    fn jacobian_dot_times(
        &self,
        ws: &mut SwivelWorkspace,
        q: &[T],
        qd: &[T],
        out: &mut [T],
    ) -> Result<()> {
        if out.len() != 1 {
            return Err(OsmcError::dim("Ndot qd", 1, out.len()));
        }
        self.check_q("q", q, &mut ws.q)?;
        self.check_q("qd", qd, &mut ws.qd)?;
        let speed = ws.qd.iter().fold(0.0_f64, |m, v| m.max(v.abs()));
        if speed == 0.0 {
            out[0] = T::zero();
            return Ok(());
        }
        // d/dt N(q + t q̇) q̇ at t = 0 by a central difference of the exact N.
        let h = RATE_STEP / speed;
        let n = self.chain.dof();
        for i in 0..n {
            ws.q[i] += h * ws.qd[i];
        }
        self.at(ws, true)?;
        ws.jac_b.copy_from_slice(&ws.jac);
        for i in 0..n {
            ws.q[i] -= 2.0 * h * ws.qd[i];
        }
        self.at(ws, true)?;
        let mut s = 0.0;
        for i in 0..n {
            s += (ws.jac_b[i] - ws.jac[i]) * ws.qd[i];
        }
        out[0] = T::cast_f64(s / (2.0 * h));
        Ok(())
    }
}
