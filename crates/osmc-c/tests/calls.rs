//! The set-up calls from Rust through their C signatures: URDF text, the task vector,
//! analytic coordinates by joint numbers, a model refused on another robot, the last step's
//! x and ξ, and NULL out-pointers refused before any work.

use osmc_c::*;
use std::ffi::{CStr, CString};
use std::ptr;

fn c(s: &str) -> CString {
    CString::new(s).expect("no NUL")
}

fn message() -> String {
    // SAFETY: osmc_last_error_message returns a valid NUL-terminated string.
    unsafe { CStr::from_ptr(osmc_last_error_message()) }
        .to_string_lossy()
        .into_owned()
}

fn root() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/../..").to_string()
}

fn panda() -> *mut OsmcRobot {
    let text = std::fs::read_to_string(format!("{}/models/urdf/panda.urdf", root()))
        .expect("the shipped Panda");
    let (text, tip) = (c(&text), c("panda_hand_tcp"));
    let mut robot = ptr::null_mut();
    // SAFETY: valid strings and out-pointer.
    let s = unsafe { osmc_robot_from_urdf_string(text.as_ptr(), tip.as_ptr(), &mut robot) };
    assert_eq!(s, OsmcStatus::Ok, "{}", message());
    robot
}

#[test]
fn urdf_text_task_vector_and_analytic_coordinates() {
    let robot = panda();
    let q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 0.8, -1.6];
    let (pose, xyz) = (c("pose"), c("xyz"));
    let mut x = [0.0; 6];
    // SAFETY: a live robot, arrays of the lengths passed.
    unsafe {
        assert_eq!(osmc_robot_dof(robot), 7);
        assert_eq!(osmc_robot_dof(ptr::null()), 0);
        let s = osmc_robot_task_vector(robot, pose.as_ptr(), q0.as_ptr(), 7, x.as_mut_ptr(), 6);
        assert_eq!(s, OsmcStatus::Ok, "{}", message());
        let s = osmc_robot_task_vector(robot, xyz.as_ptr(), q0.as_ptr(), 7, x.as_mut_ptr(), 6);
        assert_eq!(s, OsmcStatus::DimensionMismatch);
        assert_eq!(message(), "x_out: expected 3, got 6");
    }
    let chain = osmc_core::spatial::urdf::load_spatial_urdf(
        std::path::Path::new(&format!("{}/models/urdf/panda.urdf", root())),
        Some("panda_hand_tcp"),
    )
    .expect("panda");
    let mut ws = osmc_core::RobotModel::workspace(&chain);
    let direct = osmc_core::task_error::task_vector(
        &chain,
        &mut ws,
        &q0,
        &osmc_core::Task::parse("pose").expect("pose"),
    )
    .expect("x0");
    assert_eq!(&x[..], &direct[..]);

    let subset = c("joint_subset");
    let mut coords = ptr::null_mut();
    // SAFETY: a live robot, a valid string, arrays of the lengths passed.
    unsafe {
        let s = osmc_coordinates_analytic(robot, subset.as_ptr(), [3, 5].as_ptr(), 2, &mut coords);
        assert_eq!(s, OsmcStatus::Ok, "{}", message());
        assert_eq!(osmc_coordinates_dim(coords), 2);
        osmc_coordinates_free(coords);
        let s = osmc_coordinates_analytic(robot, subset.as_ptr(), [0].as_ptr(), 1, &mut coords);
        assert_eq!(s, OsmcStatus::InvalidArgument);
        assert!(
            message().starts_with("joints[0] = 0 is invalid"),
            "{}",
            message()
        );
        let s = osmc_coordinates_analytic(robot, subset.as_ptr(), ptr::null(), 0, ptr::null_mut());
        assert_eq!(s, OsmcStatus::InvalidArgument);
        assert!(message().contains("out: NULL"), "{}", message());
        osmc_robot_free(robot);
    }
}

#[test]
fn a_model_for_another_robot_is_refused_and_x_xi_come_out() {
    let robot = panda();
    let (xarm, model) = (
        c(&format!("{}/models/xarm7_pose_inverse_mass", root())),
        c(&format!("{}/models/panda_pose_inverse_mass", root())),
    );
    let (name, pose, params) = (c("projected_osmc"), c("pose"), c(r#"{"stiffness": 100}"#));
    let (mut other, mut own, mut ctrl) = (ptr::null_mut(), ptr::null_mut(), ptr::null_mut());
    let q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 0.8, -1.6];
    let (mut tau, mut x, mut xi) = ([0.0; 7], [0.0; 6], [0.0; 1]);
    // SAFETY: live handles, valid strings, arrays of the lengths passed.
    unsafe {
        assert_eq!(
            osmc_coordinates_load(xarm.as_ptr(), &mut other),
            OsmcStatus::Ok
        );
        let s = osmc_controller_new(
            name.as_ptr(),
            robot,
            other,
            pose.as_ptr(),
            ptr::null(),
            &mut ctrl,
        );
        assert_eq!(s, OsmcStatus::ModelMismatch);
        assert!(
            message().contains("xarm7_pose_inverse_mass"),
            "{}",
            message()
        );
        assert!(ctrl.is_null());

        assert_eq!(
            osmc_coordinates_load(model.as_ptr(), &mut own),
            OsmcStatus::Ok
        );
        let s = osmc_controller_new(
            name.as_ptr(),
            robot,
            own,
            pose.as_ptr(),
            params.as_ptr(),
            &mut ctrl,
        );
        assert_eq!(s, OsmcStatus::Ok, "{}", message());
        // The controller keeps what it needs of the robot and the coordinates.
        osmc_coordinates_free(own);
        osmc_coordinates_free(other);
        osmc_robot_free(robot);
        let mut kind = OsmcCommand::Velocity;
        assert_eq!(osmc_controller_command(ctrl, &mut kind), OsmcStatus::Ok);
        assert_eq!(kind, OsmcCommand::Torque);
        assert_eq!(osmc_controller_setpoint_dim(ctrl), 7);
        let pos = [0.0; 7];
        let s = osmc_controller_step(
            ctrl,
            q0.as_ptr(),
            [0.0; 7].as_ptr(),
            7,
            pos.as_ptr(),
            ptr::null(),
            ptr::null(),
            7,
            tau.as_mut_ptr(),
            7,
        );
        assert_eq!(s, OsmcStatus::Ok, "{}", message());
        assert_eq!(osmc_controller_x(ctrl, x.as_mut_ptr(), 6), OsmcStatus::Ok);
        assert_eq!(osmc_controller_xi(ctrl, xi.as_mut_ptr(), 1), OsmcStatus::Ok);
        assert_eq!(
            osmc_controller_xi(ctrl, xi.as_mut_ptr(), 2),
            OsmcStatus::DimensionMismatch
        );
        assert_eq!(message(), "xi: expected 1, got 2");
        osmc_controller_free(ctrl);
    }
    assert!(x[2] > 0.1 && xi[0].is_finite(), "x {x:?}, xi {xi:?}");
    assert!(tau.iter().any(|t| t.abs() > 1.0), "gravity held: {tau:?}");
}
