//! `osmc_controller_step` allocates nothing: every controller of the registry that builds on
//! the Panda for the pose task (with the shipped model, the swivel angle, or none), stepped
//! through the C entry point under osmc-core's counting global allocator.

use crate::counting_alloc::allocations_in;
use osmc_c::*;
use osmc_core::control::params;
use std::ffi::CString;
use std::ptr;

const STEPS: usize = 200;

fn c(s: &str) -> CString {
    CString::new(s).expect("no NUL")
}

fn ok(status: OsmcStatus, what: &str) {
    if status != OsmcStatus::Ok {
        // SAFETY: osmc_last_error_message returns a valid NUL-terminated string.
        let msg = unsafe { std::ffi::CStr::from_ptr(osmc_last_error_message()) };
        panic!("{what}: {status:?}: {}", msg.to_string_lossy());
    }
}

#[test]
fn the_c_step_does_not_allocate() {
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let (urdf, model) = (
        c(&format!("{root}/models/urdf/panda.urdf")),
        c(&format!("{root}/models/panda_pose_inverse_mass")),
    );
    let (tip, pose, swivel) = (c("panda_hand_tcp"), c("pose"), c("swivel"));
    let mut robot = ptr::null_mut();
    let (mut learned, mut analytic) = (ptr::null_mut(), ptr::null_mut());
    // SAFETY: valid strings and out-pointers; the handles are freed below.
    unsafe {
        ok(
            osmc_robot_from_urdf_file(urdf.as_ptr(), tip.as_ptr(), &mut robot),
            "robot",
        );
        ok(osmc_coordinates_load(model.as_ptr(), &mut learned), "model");
        ok(
            osmc_coordinates_analytic(robot, swivel.as_ptr(), ptr::null(), 0, &mut analytic),
            "swivel",
        );
    }
    let q0 = [0.0, -0.3, 0.0, -2.2, 0.0, 0.8, -1.6];
    let mut built = 0;
    for reg in osmc_core::control::REGISTRY {
        for coords in [learned, analytic, ptr::null_mut()] {
            let name = c(reg.name);
            // The values every controller's required parameters need, those it declares.
            let given: Vec<String> = [
                ("stiffness", "100".to_string()),
                ("joints", "[3]".to_string()),
                ("joint_gains_at", format!("{q0:?}")),
            ]
            .into_iter()
            .filter(|(k, _)| params::declaration(reg, k).is_some())
            .map(|(k, v)| format!("\"{k}\": {v}"))
            .collect();
            let json = c(&format!("{{{}}}", given.join(", ")));
            let mut ctrl = ptr::null_mut();
            // SAFETY: valid handles and strings.
            let status = unsafe {
                osmc_controller_new(
                    name.as_ptr(),
                    robot,
                    coords,
                    pose.as_ptr(),
                    json.as_ptr(),
                    &mut ctrl,
                )
            };
            if status != OsmcStatus::Ok {
                continue; // needs coordinates, or other parameters than the defaults
            }
            built += 1;
            // SAFETY: a live controller.
            let (n, m) = unsafe {
                (
                    osmc_controller_dof(ctrl),
                    osmc_controller_setpoint_dim(ctrl),
                )
            };
            let pos = vec![0.1; m];
            let mut tau = vec![0.0; n];
            let mut q = q0;
            let qd = [0.05; 7];
            let mut step = |k: usize| {
                q[0] = 0.001 * k as f64;
                // SAFETY: arrays of the lengths passed; vel and acc NULL (zeros).
                let s = unsafe {
                    osmc_controller_step(
                        ctrl,
                        q.as_ptr(),
                        qd.as_ptr(),
                        n,
                        pos.as_ptr(),
                        ptr::null(),
                        ptr::null(),
                        m,
                        tau.as_mut_ptr(),
                        n,
                    )
                };
                ok(s, reg.name);
            };
            step(0); // warm-up outside the count
            let count = allocations_in(|| (1..=STEPS).for_each(&mut step));
            assert_eq!(
                count, 0,
                "{} allocated {count} times in {STEPS} C steps",
                reg.name
            );
            // SAFETY: freed once, not used afterwards.
            unsafe { osmc_controller_free(ctrl) };
        }
    }
    assert!(built >= 6, "only {built} controllers built on the Panda");
    // SAFETY: freed once, not used afterwards.
    unsafe {
        osmc_coordinates_free(learned);
        osmc_coordinates_free(analytic);
        osmc_robot_free(robot);
    }
}
