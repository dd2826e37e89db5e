//! The robot models osmc chooses between at run time, in one list.
//!
//! Every algorithm is written against [`RobotModel`](crate::RobotModel); only where a
//! front end picks the model at run time — a scenario's `robot.kind`, a model file's record,
//! the Python class a user passed — is a closed set needed. That set is the list in
//! [`for_each_robot_model!`]: it generates the run-time [`AnyRobot`] (whose
//! [`AnyRobot::visit`] hands the concrete model to code generic over it) and the
//! controller registry's per-model constructor table
//! ([`BuildFns`](crate::control::registry::BuildFns)). Adding a robot model is its
//! `RobotModel` implementation plus one line in that list (docs/ARCHITECTURE.md's worked
//! example).
//!
//! This module sits above `control/` (a visitor gets a model the registry can build every
//! controller for); the robot models themselves import nothing from `control/`.

use crate::control::registry::RegistryRobot;

/// Expands `$callback! { ($($args)*) Variant field Type, … }` over every robot model osmc
/// dispatches over at run time: the one list of them.
#[macro_export]
#[doc(hidden)]
macro_rules! for_each_robot_model {
    ($callback:ident ! ( $($args:tt)* )) => {
        $crate::$callback! { ($($args)*)
            Planar planar $crate::planar::PlanarChain,
            Spatial spatial $crate::spatial::SpatialChain,
        }
    };
}
pub use for_each_robot_model;

/// Code generic over the robot model, run on the model an [`AnyRobot`] holds.
pub trait RobotVisitor {
    /// What the visit returns.
    type Output;
    /// Runs on the concrete model.
    fn visit<R: RegistryRobot>(self, robot: &R) -> Self::Output;
}

#[doc(hidden)]
#[macro_export]
macro_rules! define_any_robot {
    (() $($variant:ident $field:ident $ty:path),* $(,)?) => {
        /// A robot model chosen at run time: one variant per model of
        /// [`for_each_robot_model!`](crate::robots::for_each_robot_model).
        #[derive(Debug, Clone)]
        pub enum AnyRobot {
            $(
                #[doc = concat!("A [`", stringify!($ty), "`].")]
                $variant($ty),
            )*
        }

        impl AnyRobot {
            /// Runs `visitor` on the model this holds.
            pub fn visit<V: RobotVisitor>(&self, visitor: V) -> V::Output {
                match self {
                    $( AnyRobot::$variant(robot) => visitor.visit(robot), )*
                }
            }
        }

        $(
            impl From<$ty> for AnyRobot {
                fn from(robot: $ty) -> Self {
                    AnyRobot::$variant(robot)
                }
            }
        )*
    };
}

for_each_robot_model!(define_any_robot!());

struct Kind;
impl RobotVisitor for Kind {
    type Output = &'static str;
    fn visit<R: RegistryRobot>(self, robot: &R) -> &'static str {
        robot.kind()
    }
}

struct Dof;
impl RobotVisitor for Dof {
    type Output = usize;
    fn visit<R: RegistryRobot>(self, robot: &R) -> usize {
        robot.dof()
    }
}

impl AnyRobot {
    /// The model's kind (`"planar"`, `"spatial"`).
    pub fn kind(&self) -> &'static str {
        self.visit(Kind)
    }

    /// n, the number of joints.
    pub fn dof(&self) -> usize {
        self.visit(Dof)
    }

    /// The robot a URDF file describes: a spatial chain ending at `tip` when a tip is given,
    /// else a planar chain if the file is one (joints about parallel axes in one plane), else a
    /// spatial chain. A file that is neither is refused with both readers' reasons; the
    /// error names the file.
    pub fn from_urdf(path: &std::path::Path, tip: Option<&str>) -> crate::Result<Self> {
        crate::planar::urdf::load_with(path, |xml| Self::parse_urdf(xml, tip))
    }

    /// [`Self::from_urdf`] on URDF text (a front end that holds the document, not a file).
    pub fn parse_urdf(xml: &str, tip: Option<&str>) -> crate::Result<Self> {
        if tip.is_some() {
            return crate::spatial::urdf::parse_spatial_urdf(xml, tip).map(Self::from);
        }
        match crate::planar::urdf::parse_urdf(xml, None) {
            Ok(chain) => Ok(chain.into()),
            Err(planar) => crate::spatial::urdf::parse_spatial_urdf(xml, None)
                .map(Self::from)
                .map_err(|spatial| crate::OsmcError::Urdf {
                    element: "file".into(),
                    reason: format!("not a planar chain ({planar}), nor a spatial one ({spatial})"),
                }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn urdf_text_and_file_give_the_same_robot_and_a_missing_file_is_named() {
        let arm = AnyRobot::parse_urdf(crate::spatial::urdf::EXAMPLE_URDF, None).expect("arm");
        assert_eq!(arm.kind(), "spatial");
        let dir = tempfile::tempdir().expect("scratch");
        let path = dir.path().join("arm.urdf");
        std::fs::write(&path, crate::spatial::urdf::EXAMPLE_URDF).expect("write");
        let from_file = AnyRobot::from_urdf(&path, None).expect("file");
        assert_eq!((from_file.kind(), from_file.dof()), (arm.kind(), arm.dof()));
        let missing = dir.path().join("none.urdf");
        let e = AnyRobot::from_urdf(&missing, None).expect_err("missing");
        assert!(matches!(e, crate::OsmcError::Io { .. }), "{e}");
        assert!(e.to_string().contains("none.urdf"), "{e}");
        let e = AnyRobot::parse_urdf("<robot name='r'/>", None).expect_err("no joints");
        assert!(e.to_string().contains("nor a spatial one"), "{e}");
    }
}
