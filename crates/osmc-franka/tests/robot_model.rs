//! The scenario on a robot: the URDF and tip, gravity left to the robot, the torque limits,
//! and the refusals.

use crate::{Q0, panda_urdf, repo, swivel_scenario};
use osmc_core::RobotModel;
use osmc_franka::FrankaController;
use osmc_franka::robot_model::{RobotUrdf, adapt_scenario};
use osmc_sim::RunOptions;
use osmc_sim::measured_loop::MeasuredLoop;

/// The FR3's URDF as franka-sim serves it, reduced to its chain: the Panda's joint origins,
/// no hand, a flange `link8`, accelerometer links hanging off links 1–6 as extra leaves.
fn fr3_like_urdf() -> RobotUrdf {
    let panda = std::fs::read_to_string(repo().join("models/urdf/panda.urdf")).expect("panda");
    let doc = roxmltree::Document::parse(&panda).expect("parses");
    let mut out = String::from("<robot name=\"fr3\">\n<link name=\"link0\"/>\n");
    for k in 1..=7 {
        let joint = doc
            .descendants()
            .find(|n| n.attribute("name") == Some(&format!("panda_joint{k}")))
            .expect("joint");
        let origin = joint
            .children()
            .find(|n| n.has_tag_name("origin"))
            .expect("origin");
        out += &format!(
            "<link name=\"link{k}\"><inertial><origin xyz=\"0 0 0.05\"/><mass value=\"2\"/>\
             <inertia ixx=\"0.01\" ixy=\"0\" ixz=\"0\" iyy=\"0.01\" iyz=\"0\" izz=\"0.01\"/></inertial></link>\n\
             <joint name=\"joint{k}\" type=\"revolute\"><parent link=\"link{}\"/><child link=\"link{k}\"/>\
             <origin xyz=\"{}\" rpy=\"{}\"/><axis xyz=\"0 0 1\"/>\
             <limit effort=\"{}\" lower=\"-2.7\" upper=\"2.7\" velocity=\"2.6\"/></joint>\n",
            k - 1,
            origin.attribute("xyz").unwrap_or("0 0 0"),
            origin.attribute("rpy").unwrap_or("0 0 0"),
            if k <= 4 { 87 } else { 12 },
        );
        if k < 7 {
            out += &format!(
                "<link name=\"link{k}_accelerometer\"/><joint name=\"link{k}_accelerometer_joint\" \
                 type=\"fixed\"><parent link=\"link{k}\"/><child link=\"link{k}_accelerometer\"/></joint>\n"
            );
        }
    }
    out += "<link name=\"link8\"/><joint name=\"joint8\" type=\"fixed\"><parent link=\"link7\"/>\
            <child link=\"link8\"/><origin xyz=\"0 0 0.107\"/></joint>\n</robot>\n";
    RobotUrdf::served(out, "test").expect("written")
}

#[test]
fn the_tip_falls_back_to_the_flange_of_a_urdf_without_the_scenarios() {
    let urdf = fr3_like_urdf();
    assert_eq!(urdf.flange().as_deref(), Some("link8"));
    let sc = swivel_scenario();
    let (adapted_sc, adapted) = adapt_scenario(&sc, &urdf, None, &Q0).expect("adapted");
    assert_eq!(adapted.tip, "link8");
    assert!(
        adapted.tip_reason.contains("panda_hand_tcp"),
        "{}",
        adapted.tip_reason
    );
    assert_eq!(adapted_sc.spec.robot.gravity, Some(0.0));
    assert_eq!(adapted_sc.spec.initial.q0.as_deref(), Some(&Q0[..]));
    let ctl =
        FrankaController::new(&sc, urdf, None, &Q0, None).expect("builds on the FR3-like URDF");
    assert_eq!(
        ctl.limits.effort,
        vec![87.0, 87.0, 87.0, 87.0, 12.0, 12.0, 12.0]
    );
    assert_eq!(ctl.lp.controller_name(), "projected_osmc");
    // The scenario's tip where the URDF has it; --tip where given.
    let (_, a) = adapt_scenario(&sc, &panda_urdf(), None, &Q0).expect("adapted");
    assert_eq!(a.tip, "panda_hand_tcp");
    let (_, a) = adapt_scenario(&sc, &panda_urdf(), Some("panda_link8"), &Q0).expect("adapted");
    assert_eq!(a.tip, "panda_link8");
    let e = adapt_scenario(&sc, &panda_urdf(), Some("nope"), &Q0).expect_err("no such link");
    assert!(
        e.to_string().contains("--tip") && e.to_string().contains("nope"),
        "{e}"
    );
}

/// The controller runs on a model with g = 0: its command is the same controller's on the
/// model with gravity, less g(q) — what the robot, which compensates gravity itself, needs.
#[test]
fn gravity_is_left_to_the_robot() {
    // The law itself: saturation off (at this q, far from the set point, it would clamp τ − g
    // in one and τ in the other).
    let path = repo().join("scenarios/h_franka_swivel_hold.toml");
    let text = std::fs::read_to_string(&path).expect("scenario");
    let text = text.replace("[controller]\n", "[controller]\nsaturate = \"off\"\n");
    let sc = osmc_sim::Scenario::from_str_in(&text, "h.toml", &repo().join("scenarios"))
        .expect("scenario");
    let mut ctl = FrankaController::new(&sc, panda_urdf(), None, &Q0, None).expect("builds");
    let mut with_g_sc = sc.clone();
    with_g_sc.spec.robot.urdf = Some(repo().join("models/urdf/panda.urdf").display().to_string());
    let chain = osmc_sim::build::build_spatial(&with_g_sc).expect("chain");
    let mut ws = chain.workspace();
    let q = [0.2, -0.4, 0.1, -2.0, 0.3, 1.0, -1.2];
    let qd = [0.1, -0.2, 0.05, 0.3, -0.1, 0.2, 0.4];
    let g = chain.gravity_torques(&mut ws, &q).expect("g").clone();
    assert!(g.norm() > 1.0, "gravity matters at this q: {g}");
    let prepared =
        osmc_sim::build::prepare(&with_g_sc, &RunOptions::default(), chain).expect("prepared");
    let mut with_g = MeasuredLoop::new(prepared);
    let tau_g = with_g.step(0.0, 1e-3, &q, &qd).expect("step").to_vec();
    let tau_0 = ctl.lp.step(0.0, 1e-3, &q, &qd).expect("step").to_vec();
    for i in 0..7 {
        assert!(
            (tau_0[i] - (tau_g[i] - g[i])).abs() < 1e-9 * (1.0 + tau_g[i].abs()),
            "joint {i}: {} against {} - {}",
            tau_0[i],
            tau_g[i],
            g[i]
        );
    }
}

#[test]
fn refuses_what_cannot_run_on_a_franka() {
    let planar =
        osmc_sim::Scenario::from_file(&repo().join("scenarios/b_interleaved_3dof_zeta07.toml"))
            .expect("parses");
    let e = FrankaController::new(&planar, panda_urdf(), None, &Q0, None).expect_err("planar");
    assert!(e.to_string().contains("robot.kind"), "{e}");
    assert_eq!(e.exit_code(), 2);

    let mut kinematic = swivel_scenario();
    kinematic.spec.controller.kind = "resolved_rate_pseudoinverse".into();
    kinematic.spec.controller.params.clear();
    let e = FrankaController::new(&kinematic, panda_urdf(), None, &Q0, None).expect_err("velocity");
    assert!(e.to_string().contains("controller.kind"), "{e}");

    let e = FrankaController::new(&swivel_scenario(), panda_urdf(), None, &[0.0; 6], None)
        .expect_err("six joints");
    assert!(e.to_string().contains("7 finite joint angles"), "{e}");

    // A model trained on the Panda is refused on another robot (its record names the robot).
    let mut learned = swivel_scenario();
    learned.spec.coordinates.analytic = None;
    learned.spec.coordinates.model =
        Some("../models/panda_pose_inverse_mass/model.safetensors".into());
    let e = FrankaController::new(&learned, fr3_like_urdf(), None, &Q0, None)
        .expect_err("another robot");
    assert!(e.to_string().contains("coordinates.model"), "{e}");
    assert_eq!(e.exit_code(), 2);
}
