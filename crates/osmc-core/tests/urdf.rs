//! URDF import: the shipped robots, equivalence with parameters, placements, and every
//! refused case with a message that names the culprit.

use crate::common::*;
use nalgebra::DMatrix;
use osmc_core::planar::urdf::{load_urdf, parse_urdf};
use osmc_core::{
    OsmcError, PlanarChain, Workspace, planar::dynamics as dyn_, planar::kinematics as kin,
};
use std::path::PathBuf;

/// Parameters parsed from decimal text agree with computed ones to rounding.
const PARSE_TOL: f64 = 1e-14;
const EXACT_TOL: f64 = 1e-12;

fn repo_file(rel: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .join(rel)
}

/// Asserts that f, J, J̇, M, C, g of two chains agree at random states.
fn assert_same_model(a: &PlanarChain, b: &PlanarChain, seed: u64) {
    let n = a.dof();
    assert_eq!(n, b.dof());
    let (mut wa, mut wb) = (Workspace::new(a), Workspace::new(b));
    let mut r = rng(seed);
    for _ in 0..10 {
        let q = random_vec(&mut r, n, 3.0);
        let qd = random_vec(&mut r, n, 2.0);
        let fa = kin::forward_kinematics(a, &mut wa, &q).expect("f");
        let fb = kin::forward_kinematics(b, &mut wb, &q).expect("f");
        for i in 0..3 {
            assert!((fa[i] - fb[i]).abs() < EXACT_TOL, "f[{i}]");
        }
        let pairs: [(&str, DMatrix<f64>, DMatrix<f64>); 5] = [
            (
                "J",
                kin::jacobian(a, &mut wa, &q).expect("J").clone(),
                kin::jacobian(b, &mut wb, &q).expect("J").clone(),
            ),
            (
                "Jdot",
                kin::jacobian_dot(a, &mut wa, &q, &qd).expect("Jd").clone(),
                kin::jacobian_dot(b, &mut wb, &q, &qd).expect("Jd").clone(),
            ),
            (
                "M",
                dyn_::crba(a, &mut wa, &q).expect("M").clone(),
                dyn_::crba(b, &mut wb, &q).expect("M").clone(),
            ),
            (
                "C",
                dyn_::coriolis_matrix(a, &mut wa, &q, &qd)
                    .expect("C")
                    .clone(),
                dyn_::coriolis_matrix(b, &mut wb, &q, &qd)
                    .expect("C")
                    .clone(),
            ),
            (
                "g",
                DMatrix::from_column_slice(
                    n,
                    1,
                    dyn_::gravity_torques(a, &mut wa, &q).expect("g").as_slice(),
                ),
                DMatrix::from_column_slice(
                    n,
                    1,
                    dyn_::gravity_torques(b, &mut wb, &q).expect("g").as_slice(),
                ),
            ),
        ];
        for (name, x, y) in pairs {
            assert!(rel_err(&x, &y) < EXACT_TOL, "{name}: {:e}", rel_err(&x, &y));
        }
    }
}

#[test]
fn shipped_robots_are_the_thesis_robots() {
    for n in 2..=4 {
        let chain = load_urdf(&repo_file(&format!("models/urdf/planar{n}.urdf")), None)
            .expect("shipped URDF");
        assert_eq!(chain.dof(), n);
        assert!((chain.reach() - 1.0).abs() < PARSE_TOL);
        assert!(chain.placement().is_identity(), "{:?}", chain.placement());
        let thesis = PlanarChain::thesis(n).expect("thesis");
        for (a, b) in chain.links().iter().zip(thesis.links()) {
            assert!((a.length - b.length).abs() < PARSE_TOL);
            assert!((a.mass - b.mass).abs() < PARSE_TOL);
            assert!((a.com[0] - b.com[0]).abs() < PARSE_TOL && a.com[1] == 0.0);
            assert!((a.inertia - b.inertia).abs() < PARSE_TOL);
        }
        assert_eq!(chain.joint_names()[0], "joint1");
        assert_same_model(&chain, &thesis, n as u64);
    }
}

/// One joint of a test URDF: (origin x, origin y, origin yaw, axis z, CoM x, CoM y, mass, izz).
type JointSpec = (f64, f64, f64, f64, f64, f64, f64, f64);

/// A URDF of a chain given per joint.
fn urdf_text(joints: &[JointSpec], tip: (f64, f64, f64)) -> String {
    let mut s = String::from("<robot name=\"r\"><link name=\"base\"/>\n");
    let mut parent = "base".to_string();
    for (i, &(x, y, yaw, az, cx, cy, m, izz)) in joints.iter().enumerate() {
        s += &format!(
            "<joint name=\"j{i}\" type=\"revolute\"><parent link=\"{parent}\"/><child link=\"l{i}\"/>\
             <origin xyz=\"{x} {y} 0.1\" rpy=\"0 0 {yaw}\"/><axis xyz=\"0 0 {az}\"/>\
             <limit lower=\"-2\" upper=\"2.5\" effort=\"1\" velocity=\"1\"/></joint>\n\
             <link name=\"l{i}\"><inertial><origin xyz=\"{cx} {cy} 0\" rpy=\"0 0 0.3\"/><mass value=\"{m}\"/>\
             <inertia ixx=\"{izz}\" ixy=\"0\" ixz=\"0\" iyy=\"{izz}\" iyz=\"0\" izz=\"{izz}\"/></inertial></link>\n"
        );
        parent = format!("l{i}");
    }
    s += &format!(
        "<joint name=\"tip_joint\" type=\"fixed\"><parent link=\"{parent}\"/><child link=\"tip\"/>\
         <origin xyz=\"{} {} 0\" rpy=\"0 0 {}\"/></joint><link name=\"tip\"/></robot>",
        tip.0, tip.1, tip.2
    );
    s
}

#[test]
fn urdf_equals_the_same_chain_from_parameters() {
    let mut r = rng(40);
    for n in [2, 3, 5] {
        let chain = random_chain(&mut r, n);
        let ls = chain.links();
        let joints: Vec<_> = (0..n)
            .map(|i| {
                let x = if i == 0 { 0.0 } else { ls[i - 1].length };
                (
                    x,
                    0.0,
                    0.0,
                    1.0,
                    ls[i].com[0],
                    ls[i].com[1],
                    ls[i].mass,
                    ls[i].inertia,
                )
            })
            .collect();
        let xml = urdf_text(&joints, (ls[n - 1].length, 0.0, 0.0));
        let parsed = parse_urdf(&xml, None).expect("valid URDF");
        assert!(parsed.placement().is_identity());
        assert_eq!(parsed.limits()[0], Some((-2.0, 2.5)));
        assert_same_model(&parsed, &chain, 41 + n as u64);
    }
}

#[test]
fn mirrored_axes_flip_the_joint_variables() {
    // All axes −z: the arm turns the other way, so f(q) = f₊(−q), J = −J₊(−q), M = M₊(−q), g = −g₊(−q).
    let plus = urdf_text(
        &[
            (0.0, 0.0, 0.0, 1.0, 0.2, 0.0, 1.0, 0.01),
            (0.4, 0.0, 0.0, 1.0, 0.1, 0.02, 2.0, 0.02),
        ],
        (0.3, 0.0, 0.0),
    );
    let minus = plus.replace("axis xyz=\"0 0 1\"", "axis xyz=\"0 0 -1\"");
    let (p, m) = (
        parse_urdf(&plus, None).expect("+z"),
        parse_urdf(&minus, None).expect("-z"),
    );
    let (mut wp, mut wm) = (Workspace::new(&p), Workspace::new(&m));
    let q = [0.4, -1.1];
    let nq = [-0.4, 1.1];
    let fp = kin::forward_kinematics(&p, &mut wp, &nq).expect("f");
    let fm = kin::forward_kinematics(&m, &mut wm, &q).expect("f");
    assert!((fp[0] - fm[0]).abs() < EXACT_TOL && (fp[1] - fm[1]).abs() < EXACT_TOL);
    let jp = kin::jacobian(&p, &mut wp, &nq).expect("J").clone();
    let jm = kin::jacobian(&m, &mut wm, &q).expect("J").clone();
    assert!(rel_err(&jm, &(-jp)) < EXACT_TOL);
    let mp = dyn_::crba(&p, &mut wp, &nq).expect("M").clone();
    let mm = dyn_::crba(&m, &mut wm, &q).expect("M").clone();
    assert!(rel_err(&mm, &mp) < EXACT_TOL);
    let gp = dyn_::gravity_torques(&p, &mut wp, &nq).expect("g").clone();
    let gm = dyn_::gravity_torques(&m, &mut wm, &q).expect("g").clone();
    assert!((gm + gp).amax() < EXACT_TOL);
}

#[test]
fn offset_origins_and_yaws_place_the_chain_like_the_urdf_transforms() {
    // Joint origins off the x axis, with yaws, a base offset and a tip yaw: the tip pose must
    // equal the URDF's own chain of homogeneous transforms.
    let joints = [
        (0.1, -0.2, 0.3, 1.0, 0.2, 0.05, 1.0, 0.01),
        (0.4, 0.1, -0.5, -1.0, 0.1, -0.02, 2.0, 0.02),
        (0.3, -0.05, 0.2, 1.0, 0.15, 0.0, 0.5, 0.005),
    ];
    let tip = (0.25, 0.07, 0.4);
    let chain = parse_urdf(&urdf_text(&joints, tip), None).expect("valid URDF");
    let mut ws = Workspace::new(&chain);
    let mut r = rng(43);
    for _ in 0..10 {
        let q = random_vec(&mut r, 3, 3.0);
        let mut t = nalgebra::Matrix3::<f64>::identity();
        let tf = |x: f64, y: f64, a: f64| {
            let (s, c) = a.sin_cos();
            nalgebra::Matrix3::new(c, -s, x, s, c, y, 0.0, 0.0, 1.0)
        };
        for (i, &(x, y, yaw, az, ..)) in joints.iter().enumerate() {
            t = t * tf(x, y, yaw) * tf(0.0, 0.0, az * q[i]);
        }
        t *= tf(tip.0, tip.1, tip.2);
        let f = kin::forward_kinematics(&chain, &mut ws, &q).expect("f");
        assert!((f[0] - t[(0, 2)]).abs() < EXACT_TOL && (f[1] - t[(1, 2)]).abs() < EXACT_TOL);
        let phi = t[(1, 0)].atan2(t[(0, 0)]);
        let dphi = (f[2] - phi + std::f64::consts::PI).rem_euclid(2.0 * std::f64::consts::PI)
            - std::f64::consts::PI;
        assert!(dphi.abs() < EXACT_TOL, "phi {} vs {}", f[2], phi);
    }
    // The CoM of link 1 (URDF frame (0.2, 0.05)) sits where the transforms put it.
    let q = [0.7, -0.3, 0.2];
    kin::forward_kinematics(&chain, &mut ws, &q).expect("f");
    let t1 = {
        let (s, c) = (0.3f64 + 0.7).sin_cos();
        (0.1 + c * 0.2 - s * 0.05, -0.2 + s * 0.2 + c * 0.05)
    };
    let c1 = ws.centres_of_mass()[0];
    assert!((c1[0] - t1.0).abs() < EXACT_TOL && (c1[1] - t1.1).abs() < EXACT_TOL);
}

fn refused(xml: &str, tip: Option<&str>) -> String {
    match parse_urdf(xml, tip) {
        Err(e @ OsmcError::Urdf { .. }) => e.to_string(),
        other => panic!("expected a URDF error, got {other:?}"),
    }
}

fn base_xml() -> String {
    urdf_text(
        &[
            (0.0, 0.0, 0.0, 1.0, 0.2, 0.0, 1.0, 0.01),
            (0.4, 0.0, 0.0, 1.0, 0.1, 0.0, 1.0, 0.01),
        ],
        (0.3, 0.0, 0.0),
    )
}

#[test]
fn base_document_is_accepted() {
    assert_eq!(parse_urdf(&base_xml(), None).expect("base").dof(), 2);
    assert_eq!(
        parse_urdf(&base_xml(), Some("tip"))
            .expect("named tip")
            .dof(),
        2
    );
}

#[test]
fn refuses_non_revolute_joints() {
    for kind in ["prismatic", "floating", "planar"] {
        let xml = base_xml()
            .replacen("type=\"revolute\"", &format!("type=\"{kind}\""), 2)
            .replacen(&format!("type=\"{kind}\""), "type=\"revolute\"", 1);
        let msg = refused(&xml, None);
        assert!(msg.contains("joint 'j1'") && msg.contains(kind), "{msg}");
    }
}

#[test]
fn refuses_a_branch() {
    let xml = base_xml().replace(
        "<link name=\"tip\"/>",
        "<link name=\"tip\"/><joint name=\"extra\" type=\"revolute\"><parent link=\"l0\"/><child link=\"side\"/>\
         <axis xyz=\"0 0 1\"/></joint><link name=\"side\"/>",
    );
    let msg = refused(&xml, None);
    assert!(
        msg.contains("link 'l0'") && msg.contains("branches") && msg.contains("extra"),
        "{msg}"
    );
}

#[test]
fn refuses_a_tilted_axis_and_a_rolled_origin() {
    let xml = base_xml()
        .replacen("axis xyz=\"0 0 1\"", "axis xyz=\"0 0.1 1\"", 2)
        .replacen("axis xyz=\"0 0.1 1\"", "axis xyz=\"0 0 1\"", 1);
    let msg = refused(&xml, None);
    assert!(
        msg.contains("joint 'j1'") && msg.contains("tilted"),
        "{msg}"
    );
    let xml = base_xml().replacen("rpy=\"0 0 0\"/><axis", "rpy=\"0.2 0 0\"/><axis", 1);
    let msg = refused(&xml, None);
    assert!(
        msg.contains("joint 'j0'") && msg.contains("roll 0.2"),
        "{msg}"
    );
}

#[test]
fn refuses_missing_inertial_and_bad_masses() {
    let xml = base_xml().replacen(
        "<link name=\"l1\"><inertial><origin xyz=\"0.1 0 0\" rpy=\"0 0 0.3\"/><mass value=\"1\"/><inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>",
        "<link name=\"l1\"/>",
        1,
    );
    let msg = refused(&xml, None);
    assert!(
        msg.contains("link 'l1'") && msg.contains("no <inertial>"),
        "{msg}"
    );
    for (mass, what) in [
        ("0", "mass 0 must be > 0"),
        ("-2", "mass -2 must be > 0"),
        ("NaN", "non-finite"),
    ] {
        let xml = base_xml().replacen(
            "<mass value=\"1\"/>",
            &format!("<mass value=\"{mass}\"/>"),
            1,
        );
        let msg = refused(&xml, None);
        assert!(
            msg.contains("link 'l0'") && msg.contains(what),
            "{mass}: {msg}"
        );
    }
    let xml = base_xml().replacen("<origin xyz=\"0.4 0 0.1\"", "<origin xyz=\"inf 0 0.1\"", 1);
    let msg = refused(&xml, None);
    assert!(
        msg.contains("joint 'j1'") && msg.contains("non-finite"),
        "{msg}"
    );
}

#[test]
fn refuses_chains_without_a_fixed_tip_and_other_shapes() {
    // No fixed tip joint: the last link has no length.
    let xml = base_xml().replace("type=\"fixed\">", "type=\"continuous\"><axis xyz=\"0 0 1\"/>").replace("<link name=\"tip\"/>", "<link name=\"tip\"><inertial><mass value=\"1\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/></inertial></link>");
    let msg = refused(&xml, None);
    assert!(
        msg.contains("joint 'tip_joint'") && msg.contains("fixed joint to a tip"),
        "{msg}"
    );
    // Mass beyond the last joint.
    let xml = base_xml().replace("<link name=\"tip\"/>", "<link name=\"tip\"><inertial><mass value=\"0.5\"/><inertia ixx=\"0\" ixy=\"0\" ixz=\"0\" iyy=\"0\" iyz=\"0\" izz=\"0\"/></inertial></link>");
    let msg = refused(&xml, None);
    assert!(
        msg.contains("link 'tip'") && msg.contains("carries mass 0.5"),
        "{msg}"
    );
    // A zero-length link.
    let xml = base_xml().replacen("<origin xyz=\"0.4 0 0.1\"", "<origin xyz=\"0 0 0.1\"", 1);
    let msg = refused(&xml, None);
    assert!(
        msg.contains("joint 'j1'") && msg.contains("zero length"),
        "{msg}"
    );
    // A tip that does not exist, and one that is not on the chain.
    let msg = refused(&base_xml(), Some("gripper"));
    assert!(
        msg.contains("link 'gripper'") && msg.contains("does not exist"),
        "{msg}"
    );
    let msg = refused(&base_xml(), Some("base"));
    assert!(msg.contains("link 'base'"), "{msg}");
}

#[test]
fn refuses_broken_files() {
    let msg = refused("<robot name=\"r\"><link name=\"a\"></robot>", None);
    assert!(
        msg.contains("file") && msg.contains("XML does not parse"),
        "{msg}"
    );
    let e = load_urdf(std::path::Path::new("/nonexistent/robot.urdf"), None).expect_err("missing");
    assert!(
        matches!(e, OsmcError::Io { ref path, .. } if path.contains("robot.urdf")),
        "{e}"
    );
    let msg = refused("<robot name=\"r\"><link name=\"a\"/></robot>", None);
    assert!(msg.contains("no revolute"), "{msg}");
    let msg = refused("<notarobot/>", None);
    assert!(msg.contains("file"), "{msg}");
}

/// What both readers once accepted although it means nothing or something else: another
/// root element, a mimic joint, lower > upper limits, a non-physical inertia, an origin
/// beyond the magnitude bound. Each is refused naming the element.
#[test]
fn refuses_what_would_be_misread() {
    use osmc_core::spatial::urdf::{EXAMPLE_URDF, parse_spatial_urdf};
    let spatial = |xml: &str| match parse_spatial_urdf(xml, None) {
        Err(e @ OsmcError::Urdf { .. }) => e.to_string(),
        other => panic!("expected a URDF error, got {other:?}"),
    };
    let cases: Vec<(String, &str, &str)> = vec![
        (
            base_xml()
                .replace("<robot name", "<model name")
                .replace("</robot>", "</model>"),
            "file",
            "not <robot>",
        ),
        (
            base_xml().replacen(
                "<limit lower=\"-2\" upper=\"2.5\" effort=\"1\" velocity=\"1\"/></joint>\n<link name=\"l1\"",
                "<limit lower=\"-2\" upper=\"2.5\" effort=\"1\" velocity=\"1\"/><mimic joint=\"j0\"/></joint>\n<link name=\"l1\"",
                1,
            ),
            "joint 'j1'",
            "mimics joint 'j0'",
        ),
        (
            base_xml().replacen("lower=\"-2\" upper=\"2.5\"", "lower=\"2\" upper=\"-2.5\"", 1),
            "joint 'j0'",
            "lower = 2 is above upper = -2.5",
        ),
        (
            base_xml().replacen("iyy=\"0.01\"", "iyy=\"-0.01\"", 1),
            "link 'l0'",
            "not positive semi-definite",
        ),
        (
            base_xml().replacen("izz=\"0.01\"", "izz=\"0.05\"", 1),
            "link 'l0'",
            "triangle inequality",
        ),
        (
            base_xml().replacen("<origin xyz=\"0.4 0 0.1\"", "<origin xyz=\"1e300 0 0.1\"", 1),
            "joint 'j1'",
            "MAX_URDF_MAGNITUDE",
        ),
    ];
    for (xml, culprit, what) in &cases {
        let msg = refused(xml, None);
        assert!(msg.contains(culprit) && msg.contains(what), "{what}: {msg}");
    }
    let spatial_cases = [
        (
            EXAMPLE_URDF.replacen(
                "upper=\"1.7\" effort=\"50\" velocity=\"2\"/></joint>",
                "upper=\"1.7\" effort=\"50\" velocity=\"2\"/><mimic joint=\"j1\"/></joint>",
                1,
            ),
            "mimics joint 'j1'",
        ),
        (
            EXAMPLE_URDF
                .replace("<robot name", "<model name")
                .replace("</robot>", "</model>"),
            "not <robot>",
        ),
        (
            EXAMPLE_URDF.replacen(
                "lower=\"-2.8\" upper=\"2.8\"",
                "lower=\"2.8\" upper=\"-2.8\"",
                1,
            ),
            "above upper",
        ),
        (
            EXAMPLE_URDF.replacen("<mass value=\"2.0\"/>", "<mass value=\"-2.0\"/>", 1),
            "mass -2 is negative",
        ),
        (
            EXAMPLE_URDF.replacen("izz=\"0.004\"", "izz=\"0.1\"", 1),
            "triangle inequality",
        ),
        (
            EXAMPLE_URDF.replacen(
                "<origin xyz=\"0.4 0 0\"/>",
                "<origin xyz=\"1e300 0 0\"/>",
                1,
            ),
            "MAX_URDF_MAGNITUDE",
        ),
    ];
    for (xml, what) in &spatial_cases {
        assert_ne!(xml.as_str(), EXAMPLE_URDF, "{what}: the edit did not apply");
        let msg = spatial(xml);
        assert!(msg.contains(what), "{what}: {msg}");
    }
}
