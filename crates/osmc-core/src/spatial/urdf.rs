//! URDF → [`SpatialChain`], with urdf-rs.
//!
//! The chain is the path of joints from the root link to the tip link (the caller's, or
//! the only leaf). On the path, `revolute`/`continuous` and `prismatic` joints move;
//! `fixed` joints are merged: their child link's inertia joins the body before them and
//! their origin joins the next joint's origin (or the tip frame). Links before the first
//! moving joint are fixed to the world. Subtrees that branch off the path (a gripper's
//! fingers) are merged rigidly into the body they hang from, with their joints locked at
//! q = 0 — the same model as Pinocchio's `buildReducedModel` locking those joints at 0.
//! Inertias: `<inertial>` origin xyz is the centre of mass, its rpy the axes of the
//! tensor (URDF's R = Rz(yaw) Ry(pitch) Rx(roll)). Joint limits where given (not for
//! `continuous`). Gravity is (0, 0, −[`STANDARD_GRAVITY`]) in the root frame.
//!
//! Refused with an [`OsmcError::Urdf`](crate::OsmcError::Urdf) naming the element: a root
//! element other than `<robot>`, `floating` or `planar` joints on the path, `<mimic>`
//! joints, limits with lower > upper, a zero axis, non-finite numbers or numbers beyond
//! [`MAX_URDF_MAGNITUDE`](crate::planar::urdf::MAX_URDF_MAGNITUDE), a negative mass, an inertia
//! that is not positive semi-definite or violates the triangle inequality, no moving joint,
//! a tip that is not a link, several leaves and no tip given, loops, duplicate names.
//! A link without `<inertial>` is massless (zero mass and inertia), as in Pinocchio's URDF
//! parser; a chain whose moving bodies are all massless then has a singular mass matrix,
//! which the dynamics refuse.

use crate::error::Result;
use crate::planar::urdf::{check_size_and_depth, finite, joint_el, link_el, urdf_err};
use crate::robot::STANDARD_GRAVITY;
use crate::spatial::model::{BodyInertia, JointKind, SpatialChain, SpatialJoint};
use nalgebra::{Isometry3, Matrix3, Rotation3, Translation3, UnitQuaternion, Vector3};
use std::collections::HashMap;
use std::path::Path;

/// A three-joint spatial arm (yaw, pitch, pitch, then a fixed tool) for examples and docs.
pub const EXAMPLE_URDF: &str = r#"<robot name="example_arm">
  <link name="base"/>
  <link name="l1"><inertial><origin xyz="0 0 0.15"/><mass value="2.0"/>
    <inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.004"/></inertial></link>
  <link name="l2"><inertial><origin xyz="0.2 0 0" rpy="0 0.3 0"/><mass value="1.5"/>
    <inertia ixx="0.002" ixy="0.0001" ixz="0" iyy="0.03" iyz="0" izz="0.03"/></inertial></link>
  <link name="l3"><inertial><origin xyz="0.15 0.01 0"/><mass value="1.0"/>
    <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>
  <link name="tool"><inertial><origin xyz="0.02 0 0"/><mass value="0.3"/>
    <inertia ixx="0.0002" ixy="0" ixz="0" iyy="0.0002" iyz="0" izz="0.0002"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <origin xyz="0 0 0.1"/><axis xyz="0 0 1"/><limit lower="-2.8" upper="2.8" effort="50" velocity="2"/></joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0 0 0.3" rpy="1.5707963267948966 0 0"/><axis xyz="0 0 1"/><limit lower="-1.7" upper="1.7" effort="50" velocity="2"/></joint>
  <joint name="j3" type="continuous"><parent link="l2"/><child link="l3"/>
    <origin xyz="0.4 0 0"/><axis xyz="0 0.6 0.8"/></joint>
  <joint name="tool_mount" type="fixed"><parent link="l3"/><child link="tool"/>
    <origin xyz="0.3 0 0" rpy="0 0 0.2"/></joint>
</robot>"#;

fn pose_of(el: &str, origin: &urdf_rs::Pose) -> Result<Isometry3<f64>> {
    let (xyz, rpy) = (origin.xyz.0, origin.rpy.0);
    finite(el, "origin xyz", &xyz)?;
    finite(el, "origin rpy", &rpy)?;
    Ok(Isometry3::from_parts(
        Translation3::new(xyz[0], xyz[1], xyz[2]),
        UnitQuaternion::from_rotation_matrix(&Rotation3::from_euler_angles(rpy[0], rpy[1], rpy[2])),
    ))
}

/// A link's `<inertial>` in the link frame.
fn link_inertia(link: &urdf_rs::Link) -> Result<BodyInertia> {
    let el = link_el(&link.name);
    let i = &link.inertial;
    finite(&el, "mass", &[i.mass.value])?;
    let t = &i.inertia;
    finite(&el, "inertia", &[t.ixx, t.ixy, t.ixz, t.iyy, t.iyz, t.izz])?;
    crate::urdf_checks::check_inertia(&el, i.mass.value, t)?;
    let frame = pose_of(&el, &i.origin)?;
    let body = BodyInertia {
        mass: i.mass.value,
        com: Vector3::zeros(),
        inertia: Matrix3::new(
            t.ixx, t.ixy, t.ixz, t.ixy, t.iyy, t.iyz, t.ixz, t.iyz, t.izz,
        ),
    };
    Ok(body.transformed(&frame))
}

/// Reads a URDF file; see the module documentation.
pub fn load_spatial_urdf(path: &Path, tip: Option<&str>) -> Result<SpatialChain> {
    crate::planar::urdf::load_with(path, |xml| parse_spatial_urdf(xml, tip))
}

/// Parses URDF text; see the module documentation.
pub fn parse_spatial_urdf(xml: &str, tip: Option<&str>) -> Result<SpatialChain> {
    check_size_and_depth(xml)?;
    let doc = roxmltree::Document::parse(xml)
        .map_err(|e| urdf_err("file", format!("XML does not parse: {e}")))?;
    crate::urdf_checks::check_root(&doc)?;
    let robot = urdf_rs::read_from_string(xml)
        .map_err(|e| urdf_err("file", format!("not a valid URDF: {e}")))?;
    let links = crate::planar::urdf::index_links(&robot)?;
    // The joint that has each link as its child, and each link's child joints.
    let mut parent_joint: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    let mut children: HashMap<&str, Vec<&urdf_rs::Joint>> = HashMap::new();
    for j in &robot.joints {
        crate::urdf_checks::check_limits(j)?;
        if parent_joint.insert(j.child.link.as_str(), j).is_some() {
            return Err(urdf_err(
                link_el(&j.child.link),
                "is the child of two joints; a URDF must be a tree",
            ));
        }
        children.entry(j.parent.link.as_str()).or_default().push(j);
    }
    let roots: Vec<&str> = robot
        .links
        .iter()
        .map(|l| l.name.as_str())
        .filter(|n| !parent_joint.contains_key(n))
        .collect();
    let [root] = roots.as_slice() else {
        return Err(urdf_err(
            "file",
            format!("needs exactly one root link, found {roots:?} (a loop or a forest)"),
        ));
    };
    let tip = match tip {
        Some(t) if links.contains_key(t) => t,
        Some(t) => {
            return Err(urdf_err(
                link_el(t),
                "the requested tip link does not exist",
            ));
        }
        None => {
            let leaves: Vec<&str> = robot
                .links
                .iter()
                .map(|l| l.name.as_str())
                .filter(|n| !children.contains_key(n))
                .collect();
            match leaves.as_slice() {
                [one] => *one,
                many => {
                    return Err(urdf_err(
                        "file",
                        format!("several leaf links {many:?}; name the tip link"),
                    ));
                }
            }
        }
    };
    // The path root → tip, by walking up from the tip.
    let mut path: Vec<&urdf_rs::Joint> = Vec::new();
    let mut cur = tip;
    while let Some(j) = parent_joint.get(cur) {
        if path.len() > robot.joints.len() {
            return Err(urdf_err("file", "the joints form a loop"));
        }
        path.push(j);
        cur = j.parent.link.as_str();
    }
    path.reverse();
    let on_path: std::collections::HashSet<&str> = path.iter().map(|j| j.name.as_str()).collect();

    // Inertia of `link` and everything hanging off it that is not on the path, in the frame
    // `pose` (the link frame in the current body frame), joints locked at 0.
    fn subtree<'a>(
        link: &'a str,
        pose: Isometry3<f64>,
        links: &HashMap<&str, &'a urdf_rs::Link>,
        children: &HashMap<&str, Vec<&'a urdf_rs::Joint>>,
        on_path: &std::collections::HashSet<&str>,
        depth: usize,
    ) -> Result<BodyInertia> {
        let mut total = link_inertia(links[link])?.transformed(&pose);
        if depth > links.len() {
            return Err(urdf_err("file", "the joints form a loop"));
        }
        for j in children.get(link).map(Vec::as_slice).unwrap_or(&[]) {
            if on_path.contains(j.name.as_str()) {
                continue;
            }
            let child_pose = pose * pose_of(&joint_el(&j.name), &j.origin)?;
            let sub = subtree(
                &j.child.link,
                child_pose,
                links,
                children,
                on_path,
                depth + 1,
            )?;
            total = total.merged(&sub);
        }
        Ok(total)
    }

    let mut joints: Vec<SpatialJoint> = Vec::new();
    let mut rates: Vec<(Option<f64>, Option<f64>)> = Vec::new();
    // The current link frame in the current body frame (the world before the first joint).
    let mut acc = Isometry3::identity();
    for j in &path {
        let el = joint_el(&j.name);
        let origin = pose_of(&el, &j.origin)?;
        use urdf_rs::JointType as T;
        let kind = match j.joint_type {
            T::Revolute | T::Continuous => Some(JointKind::Revolute),
            T::Prismatic => Some(JointKind::Prismatic),
            T::Fixed => None,
            ref other => {
                return Err(urdf_err(
                    el,
                    format!("joint type {other:?} is not supported on the chain"),
                ));
            }
        };
        match kind {
            None => acc *= origin,
            Some(kind) => {
                crate::urdf_checks::check_not_mimic(j)?;
                let a = j.axis.xyz.0;
                finite(&el, "axis", &a)?;
                let axis = Vector3::new(a[0], a[1], a[2]);
                if axis.norm() == 0.0 {
                    return Err(urdf_err(el, "axis is zero"));
                }
                let limits = match j.joint_type {
                    T::Continuous => None,
                    _ => {
                        let (lo, hi) = (j.limit.lower, j.limit.upper);
                        if !(lo.is_finite() && hi.is_finite()) {
                            return Err(urdf_err(
                                el,
                                format!("limit holds a non-finite number ({lo}, {hi})"),
                            ));
                        }
                        (lo < hi).then_some((lo, hi))
                    }
                };
                rates.push(crate::urdf_checks::rate_limits(j)?);
                joints.push(SpatialJoint {
                    name: j.name.clone(),
                    kind,
                    origin: acc * origin,
                    axis: axis.normalize(),
                    body: BodyInertia::zero(),
                    limits,
                });
                acc = Isometry3::identity();
            }
        }
        if let Some(body) = joints.last_mut() {
            let link = j.child.link.as_str();
            let sub = subtree(link, acc, &links, &children, &on_path, 0)?;
            body.body = body.body.merged(&sub);
        }
    }
    if joints.is_empty() {
        return Err(urdf_err(
            "file",
            format!("no revolute or prismatic joint between the root '{root}' and the tip '{tip}'"),
        ));
    }
    let rate = crate::limits::data_sheet_effort_rate(&robot.name);
    let n = joints.len();
    SpatialChain::new(joints, acc, tip, Vector3::new(0.0, 0.0, -STANDARD_GRAVITY))?
        .with_rate_limits(
            rates.iter().map(|r| r.0).collect(),
            rates.iter().map(|r| r.1).collect(),
            vec![rate; n],
        )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_example_arm_loads_with_the_tool_merged() {
        let arm = parse_spatial_urdf(EXAMPLE_URDF, None).expect("valid");
        assert_eq!(arm.dof(), 3);
        assert_eq!(arm.joint_names(), ["j1", "j2", "j3"]);
        assert_eq!(arm.tip_name(), "tool");
        // The fixed tool's 0.3 kg joins the last body.
        assert!((arm.joints()[2].body.mass - 1.3).abs() < 1e-12);
        assert!((arm.tip_offset().translation.vector.x - 0.3).abs() < 1e-15);
        assert_eq!(arm.limits()[2], None);
        assert_eq!(arm.limits()[0], Some((-2.8, 2.8)));
        assert!((arm.joints()[2].axis.norm() - 1.0).abs() < 1e-15);
    }

    #[test]
    fn bad_descriptions_name_the_element() {
        let e = parse_spatial_urdf(EXAMPLE_URDF, Some("nope")).expect_err("no such tip");
        assert!(e.to_string().contains("'nope'"), "{e}");
        let zero_axis = EXAMPLE_URDF.replace("0 0.6 0.8", "0 0 0");
        let e = parse_spatial_urdf(&zero_axis, None).expect_err("zero axis");
        assert!(e.to_string().contains("'j3'"), "{e}");
        let floating = EXAMPLE_URDF.replace("type=\"continuous\"", "type=\"floating\"");
        let e = parse_spatial_urdf(&floating, None).expect_err("floating");
        assert!(e.to_string().contains("'j3'"), "{e}");
        let twice = EXAMPLE_URDF.replace("name=\"tool_mount\"", "name=\"j1\"");
        let e = parse_spatial_urdf(&twice, None).expect_err("duplicate joint name");
        assert!(e.to_string().contains("defined twice"), "{e}");
        let e = parse_spatial_urdf(EXAMPLE_URDF, Some("base")).expect_err("no joint");
        assert!(e.to_string().contains("no revolute"), "{e}");
        assert!(parse_spatial_urdf("<robot", None).is_err());
    }
}
