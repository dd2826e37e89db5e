//! [`Coordinates`]: the one run-time coordinate type — a trained [`Mlp`] or one of the
//! analytic coordinates — used wherever the choice is made at run time (scenario files,
//! the Python classes). Dispatch is a `match` on a closed enum, so the workspace needs no
//! downcast and a call costs one branch. Evaluates in f64 (the default) or f32: the network
//! through its f32 evaluation (the weights as trained), the analytic coordinates through
//! their f32 implementations.

use crate::coords::SelfMotionCoordinates;
use crate::coords::analytic::{JointDifferences, JointSubset, TwoLinkInverseMassPhi};
use crate::coords::mlp::{Mlp, MlpScalar, MlpWorkspace};
pub use crate::coords::precision::{Precision, WidenedWorkspace};
use crate::error::{OsmcError, Result};
use crate::robot::RobotModel;
use crate::spatial::swivel::{SwivelAngle, SwivelWorkspace};
use nalgebra::DMatrix;
use std::sync::Arc;

/// Names of the analytic coordinates, as scenario files and Python spell them.
pub const ANALYTIC_NAMES: [&str; 3] = [
    "joint_subset",
    "joint_differences",
    "two_link_inverse_mass_phi",
];

/// Self-motion coordinates chosen at run time. Cheap to clone (a network is shared).
#[derive(Debug, Clone)]
pub enum Coordinates {
    /// A trained network (eq. 5.5), evaluated in the [`Precision`] it carries
    /// ([`Coordinates::with_precision`]).
    Mlp(Arc<Mlp>, Precision),
    /// ξ = (q_k)_k, the naive augmentation of §7.4.
    JointSubset(JointSubset),
    /// ξ_k = q_k − q_{k+1}: exactly orthogonal to the task "phi" under the identity metric.
    JointDifferences(JointDifferences),
    /// The closed-form coordinate orthogonal to "phi" under M⁻¹ on a 2-link chain.
    TwoLinkInverseMassPhi(TwoLinkInverseMassPhi),
    /// The elbow swivel angle of a 7-DoF spatial arm, with its exact Jacobian
    /// ([`SwivelAngle`]; r = 1).
    Swivel(Arc<SwivelAngle>),
}

/// The kind name of [`Coordinates::Swivel`], as scenario files and Python spell it.
pub const SWIVEL_NAME: &str = "swivel";

/// The analytic coordinates every robot has (they need only n).
const JOINT_SPACE_NAMES: [&str; 2] = [ANALYTIC_NAMES[0], ANALYTIC_NAMES[1]];

/// The workspace of [`Coordinates`] evaluated in `T`.
#[derive(Debug)]
pub enum CoordinatesWorkspace<T = f64> {
    /// The network's scratch.
    Mlp(MlpWorkspace<T>),
    /// Analytic coordinates need none.
    None,
    /// The f32 network's scratch and its f32 copies of the inputs and outputs.
    Widened(Box<WidenedWorkspace>),
    /// The swivel angle's chain workspace.
    Swivel(Box<SwivelWorkspace>),
}

impl From<Mlp> for Coordinates {
    fn from(m: Mlp) -> Self {
        Coordinates::Mlp(Arc::new(m), Precision::F64)
    }
}

impl From<JointSubset> for Coordinates {
    fn from(c: JointSubset) -> Self {
        Coordinates::JointSubset(c)
    }
}

impl From<JointDifferences> for Coordinates {
    fn from(c: JointDifferences) -> Self {
        Coordinates::JointDifferences(c)
    }
}

impl From<SwivelAngle> for Coordinates {
    fn from(c: SwivelAngle) -> Self {
        Coordinates::Swivel(Arc::new(c))
    }
}

impl From<TwoLinkInverseMassPhi> for Coordinates {
    fn from(c: TwoLinkInverseMassPhi) -> Self {
        Coordinates::TwoLinkInverseMassPhi(c)
    }
}

impl Coordinates {
    /// Analytic coordinates by name for `robot`: the joint-space ones every robot has
    /// (`"joint_subset"`, which needs `joints`, 0-based, and `"joint_differences"`) and the
    /// ones the model itself offers ([`RobotModel::own_analytic_coordinates`]: a planar
    /// chain's `"two_link_inverse_mass_phi"`, a spatial arm's `"swivel"`). An unknown name is
    /// refused with the names this robot knows.
    pub fn analytic<R: RobotModel>(
        name: &str,
        robot: &R,
        joints: Option<&[usize]>,
    ) -> Result<Self> {
        if let Some(own) = robot.own_analytic_coordinates(name, joints) {
            return own;
        }
        let refuse_joints = || -> Result<()> {
            match joints {
                Some(_) => Err(OsmcError::Missing {
                    what: format!("joints of the {name} coordinates"),
                    reason: "only joint_subset and swivel take joints".into(),
                }),
                None => Ok(()),
            }
        };
        match name {
            "joint_subset" => {
                let j = joints.ok_or_else(|| {
                    OsmcError::dim("joint_subset joints", "a list of joints", "none")
                })?;
                Ok(JointSubset::new(robot.dof(), j)?.into())
            }
            "joint_differences" => {
                refuse_joints()?;
                Ok(JointDifferences::new(robot.dof())?.into())
            }
            other => {
                let known: Vec<&str> = JOINT_SPACE_NAMES
                    .iter()
                    .chain(robot.own_analytic_names())
                    .copied()
                    .collect();
                let elsewhere = match other {
                    SWIVEL_NAME => " (swivel needs a 7-DoF spatial arm)",
                    n if ANALYTIC_NAMES.contains(&n) => " (it needs a 2-link planar chain)",
                    _ => "",
                };
                Err(OsmcError::UnknownName {
                    what: format!(
                        "analytic coordinate for a {} robot{elsewhere}",
                        robot.kind()
                    ),
                    got: other.to_string(),
                    known: known.join(", "),
                })
            }
        }
    }

    /// The kind, as scenario files spell it (`"mlp"` for a network).
    pub fn kind(&self) -> &'static str {
        match self {
            Coordinates::Mlp(..) => "mlp",
            Coordinates::JointSubset(_) => ANALYTIC_NAMES[0],
            Coordinates::JointDifferences(_) => ANALYTIC_NAMES[1],
            Coordinates::TwoLinkInverseMassPhi(_) => ANALYTIC_NAMES[2],
            Coordinates::Swivel(_) => SWIVEL_NAME,
        }
    }

    /// The same coordinates evaluated in `precision` (a network's weights as trained for
    /// f32; see [`Precision`]). Analytic coordinates are exact in f64 and refuse any other.
    pub fn with_precision(self, precision: Precision) -> Result<Self> {
        match self {
            Coordinates::Mlp(m, _) => {
                if precision != Precision::F64 {
                    m.check_f32_range()?;
                }
                Ok(Coordinates::Mlp(m, precision))
            }
            other if precision == Precision::F64 => Ok(other),
            other => Err(OsmcError::InvalidParameter {
                what: format!(
                    "precision {:?} of the {} coordinates",
                    precision.name(),
                    other.kind()
                ),
                index: 0,
                value: 32.0,
                reason:
                    "f32 evaluation applies to a trained network; analytic coordinates stay f64"
                        .into(),
            }),
        }
    }

    /// The precision of the evaluation ([`Precision::F64`] for analytic coordinates).
    pub fn precision(&self) -> Precision {
        match self {
            Coordinates::Mlp(_, p) => *p,
            _ => Precision::F64,
        }
    }

    /// The selected joints (0-based) when these are joint-subset coordinates.
    pub fn joint_subset(&self) -> Option<&[usize]> {
        match self {
            Coordinates::JointSubset(j) => Some(j.indices()),
            _ => None,
        }
    }

    /// n, the number of joints (the same in every scalar).
    pub fn input_dim(&self) -> usize {
        match self {
            Coordinates::Mlp(c, _) => c.input_dim(),
            Coordinates::JointSubset(c) => c.input_dim(),
            Coordinates::JointDifferences(c) => c.input_dim(),
            Coordinates::TwoLinkInverseMassPhi(c) => c.input_dim(),
            Coordinates::Swivel(c) => SelfMotionCoordinates::<f64>::input_dim(&**c),
        }
    }

    /// r, the number of coordinates (the same in every scalar).
    pub fn output_dim(&self) -> usize {
        match self {
            Coordinates::Mlp(c, _) => c.output_dim(),
            Coordinates::JointSubset(c) => c.output_dim(),
            Coordinates::JointDifferences(c) => c.output_dim(),
            Coordinates::TwoLinkInverseMassPhi(c) => c.output_dim(),
            Coordinates::Swivel(c) => SelfMotionCoordinates::<f64>::output_dim(&**c),
        }
    }

    /// The f64 workspace (`SelfMotionCoordinates::<f32>::workspace` makes the f32 one).
    pub fn workspace(&self) -> CoordinatesWorkspace {
        self.workspace_in::<f64>()
    }

    /// The workspace of an evaluation in `T`.
    pub fn workspace_in<T: MlpScalar>(&self) -> CoordinatesWorkspace<T> {
        match self {
            Coordinates::Mlp(c, Precision::F64) => CoordinatesWorkspace::Mlp(c.workspace_in::<T>()),
            Coordinates::Mlp(c, Precision::F32) => {
                CoordinatesWorkspace::Widened(Box::new(WidenedWorkspace::new(c, false)))
            }
            Coordinates::Mlp(c, Precision::Mixed) => {
                CoordinatesWorkspace::Widened(Box::new(WidenedWorkspace::new(c, true)))
            }
            Coordinates::Swivel(c) => CoordinatesWorkspace::Swivel(Box::new(
                SelfMotionCoordinates::<f64>::workspace(&**c),
            )),
            _ => CoordinatesWorkspace::None,
        }
    }

    /// The network, when these are learned coordinates.
    pub fn mlp(&self) -> Option<&Mlp> {
        match self {
            Coordinates::Mlp(m, _) => Some(m),
            _ => None,
        }
    }
}

macro_rules! dispatch {
    ($self:ident, $ws:ident, $c:ident, $w:ident => $body:expr) => {
        match ($self, $ws) {
            (Coordinates::Mlp($c, _), CoordinatesWorkspace::Mlp($w)) => $body,
            (Coordinates::JointSubset($c), CoordinatesWorkspace::None) => {
                let $w = &mut ();
                $body
            }
            (Coordinates::JointDifferences($c), CoordinatesWorkspace::None) => {
                let $w = &mut ();
                $body
            }
            (Coordinates::TwoLinkInverseMassPhi($c), CoordinatesWorkspace::None) => {
                let $w = &mut ();
                $body
            }
            (Coordinates::Swivel(a), CoordinatesWorkspace::Swivel(b)) => {
                let ($c, $w) = (&**a, &mut **b);
                $body
            }
            _ => Err(OsmcError::dim(
                "coordinate workspace",
                "the workspace made by these coordinates",
                "another kind",
            )),
        }
    };
}

/// The trait in one scalar: every variant implements it in f64 and f32.
macro_rules! coordinates_in {
    ($t:ty) => {
        impl SelfMotionCoordinates<$t> for Coordinates {
            type Workspace = CoordinatesWorkspace<$t>;

            fn input_dim(&self) -> usize {
                Coordinates::input_dim(self)
            }

            fn output_dim(&self) -> usize {
                Coordinates::output_dim(self)
            }

            fn workspace(&self) -> CoordinatesWorkspace<$t> {
                self.workspace_in::<$t>()
            }

            fn value(
                &self,
                ws: &mut CoordinatesWorkspace<$t>,
                q: &[$t],
                phi: &mut [$t],
            ) -> Result<()> {
                if let (Coordinates::Mlp(c, Precision::F32 | Precision::Mixed), CoordinatesWorkspace::Widened(w)) = (self, &mut *ws) {
                    return w.value(c, q, phi);
                }
                dispatch!(self, ws, c, w => c.value(w, q, phi))
            }

            fn value_and_jacobian(
                &self,
                ws: &mut CoordinatesWorkspace<$t>,
                q: &[$t],
                phi: &mut [$t],
                jac: &mut DMatrix<$t>,
            ) -> Result<()> {
                if let (Coordinates::Mlp(c, Precision::F32 | Precision::Mixed), CoordinatesWorkspace::Widened(w)) = (self, &mut *ws) {
                    return w.value_and_jacobian(c, q, phi, jac);
                }
                dispatch!(self, ws, c, w => c.value_and_jacobian(w, q, phi, jac))
            }

            fn jacobian_dot_times(
                &self,
                ws: &mut CoordinatesWorkspace<$t>,
                q: &[$t],
                qd: &[$t],
                out: &mut [$t],
            ) -> Result<()> {
                if let (Coordinates::Mlp(c, Precision::F32 | Precision::Mixed), CoordinatesWorkspace::Widened(w)) = (self, &mut *ws) {
                    return w.jacobian_dot_times(c, q, qd, out);
                }
                dispatch!(self, ws, c, w => c.jacobian_dot_times(w, q, qd, out))
            }

            fn value_jacobian_and_rate(
                &self,
                ws: &mut CoordinatesWorkspace<$t>,
                q: &[$t],
                qd: &[$t],
                phi: &mut [$t],
                jac: &mut DMatrix<$t>,
                jac_dot: &mut DMatrix<$t>,
            ) -> Result<()> {
                if let (Coordinates::Mlp(c, Precision::F32 | Precision::Mixed), CoordinatesWorkspace::Widened(w)) = (self, &mut *ws) {
                    return w.value_jacobian_and_rate(c, (q, qd), phi, jac, jac_dot);
                }
                dispatch!(self, ws, c, w => c.value_jacobian_and_rate(w, q, qd, phi, jac, jac_dot))
            }
        }
    };
}

coordinates_in!(f64);
coordinates_in!(f32);

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PlanarChain;

    #[test]
    fn dispatch_matches_the_concrete_coordinates() {
        let chain = PlanarChain::thesis(3).expect("chain");
        let c = Coordinates::analytic("joint_subset", &chain, Some(&[2])).expect("subset");
        let mut ws = c.workspace();
        let mut phi = [0.0];
        c.value(&mut ws, &[0.1, 0.2, 0.3], &mut phi).expect("value");
        assert_eq!(phi, [0.3]);
        assert_eq!(c.kind(), "joint_subset");
        assert_eq!(c.joint_subset(), Some(&[2usize][..]));
        let d = Coordinates::analytic("joint_differences", &chain, None).expect("diffs");
        assert!(matches!(
            d.value(&mut ws, &[0.1, 0.2, 0.3], &mut [0.0, 0.0]),
            Ok(())
        ));
        assert!(Coordinates::analytic("joint_differences", &chain, Some(&[1])).is_err());
        assert!(Coordinates::analytic("nope", &chain, None).is_err());
        assert!(Coordinates::analytic("two_link_inverse_mass_phi", &chain, None).is_err());
    }

    #[test]
    fn coordinates_can_evaluate_in_f32() {
        use crate::coords::JointSubset;
        let js = JointSubset::new(3, &[1]).expect("subset");
        let mut phi = [0.0f32];
        let mut jac = DMatrix::<f32>::zeros(1, 3);
        SelfMotionCoordinates::<f32>::value_and_jacobian(
            &js,
            &mut (),
            &[0.1f32, 0.2, 0.3],
            &mut phi,
            &mut jac,
        )
        .expect("f32 evaluation");
        assert_eq!(phi, [0.2f32]);
        assert_eq!(jac[(0, 1)], 1.0f32);
        let e = SelfMotionCoordinates::<f32>::value(&js, &mut (), &[f32::NAN, 0.0, 0.0], &mut phi);
        assert!(e.is_err());
    }
}
