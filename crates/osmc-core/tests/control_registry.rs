//! Every registered controller, built from a spec through the registry on the run-time
//! `Coordinates` (a network and analytic ones): the uniform step agrees with the
//! controller's own API, and it does not allocate (counting global allocator).

use osmc_core::control::{
    self, AugmentedImpedance, AugmentedImpedanceConfig, Controller, ControllerSpec, Gains,
    REGISTRY, Setpoint, State,
};
use osmc_core::coords::{Coordinates, Mlp};
use osmc_core::{PlanarChain, Task};

use crate::counting_alloc::allocations_in;

const STEPS: usize = 50;

/// One spec for every controller, cut to what `name` declares.
fn spec(name: &str, task: Task, q0: &[f64]) -> ControllerSpec {
    let reg = control::registration(name).expect("registered");
    ControllerSpec::new(task)
        .with("stiffness", 40.0)
        .with("damping_ratio", 0.7)
        .with("joint_gains_at", q0)
        .with("joints", vec![2usize]) // the null-space baseline drives joint 3
        .for_controller(reg)
}

fn step(ctl: &mut dyn Controller, i: usize) {
    let n = ctl.dof();
    let d = ctl.setpoint_dim();
    let mut q = [0.0; 16];
    let base = [0.3, 0.8, -0.5, 0.4];
    for k in 0..n {
        q[k] = base[k] + 0.01 * ((i + k) as f64).sin();
    }
    let pos = [0.1, 0.2, 0.3, 0.1];
    ctl.step(
        State {
            q: &q[..n],
            qd: &[0.1, -0.2, 0.3, 0.0][..n],
        },
        Setpoint {
            pos: &pos[..d],
            vel: &[0.0; 4][..d],
            acc: &[0.0; 4][..d],
        },
    )
    .expect("regular state");
}

#[test]
fn every_registered_controller_steps_without_allocating() {
    let chain = PlanarChain::thesis(3).expect("chain");
    let task = Task::parse("xy").expect("task");
    let q0 = [0.3, 0.8, -0.5];
    let mlp = Coordinates::from(Mlp::random(&[3, 32, 32, 1], 3).expect("mlp"));
    let subset = Coordinates::analytic("joint_subset", &chain, Some(&[2])).expect("subset");
    for coords in [&mlp, &subset] {
        for reg in REGISTRY {
            let mut ctl =
                control::build(reg.name, &chain, Some(coords), &spec(reg.name, task, &q0))
                    .unwrap_or_else(|e| panic!("{}: {e}", reg.name));
            assert_eq!(ctl.name(), reg.name);
            assert_eq!(ctl.command(), reg.command);
            step(ctl.as_mut(), 0); // warm-up outside the count
            let n = allocations_in(|| {
                for i in 0..STEPS {
                    step(ctl.as_mut(), i);
                }
            });
            assert_eq!(
                n,
                0,
                "{} on {} allocated {n} times",
                reg.name,
                coords.kind()
            );
            assert_eq!(ctl.output().command.len(), 3);
        }
    }

    // The same table builds every controller for a spatial chain (position task x, y).
    let arm =
        osmc_core::spatial::urdf::parse_spatial_urdf(osmc_core::spatial::urdf::EXAMPLE_URDF, None)
            .expect("spatial arm");
    for reg in REGISTRY {
        let mut ctl = control::build(reg.name, &arm, Some(&mlp), &spec(reg.name, task, &q0))
            .unwrap_or_else(|e| panic!("{} on the spatial arm: {e}", reg.name));
        step(ctl.as_mut(), 0);
        let n = allocations_in(|| {
            for i in 0..STEPS {
                step(ctl.as_mut(), i);
            }
        });
        assert_eq!(n, 0, "{} on the spatial arm allocated {n} times", reg.name);
        assert!(
            ctl.output().command.iter().all(|t| t.is_finite()),
            "{}",
            reg.name
        );
    }
    let e = control::build(
        "task_impedance",
        &arm,
        None,
        &spec("task_impedance", Task::parse("xphi").expect("task"), &q0),
    )
    .expect_err("a spatial chain has no phi");
    assert!(e.to_string().contains("phi"), "{e}");

    // The uniform step is the controller's own step.
    let mut ctl = control::build(
        "augmented_impedance",
        &chain,
        Some(&mlp),
        &spec("augmented_impedance", task, &q0),
    )
    .expect("ok");
    step(ctl.as_mut(), 7);
    let direct = AugmentedImpedance::new(
        &chain,
        mlp.clone(),
        AugmentedImpedanceConfig::new(task, Gains::uniform(40.0, 0.7, 3).expect("gains")),
    )
    .expect("ok");
    let mut ws = direct.workspace();
    let mut q = [0.0; 3];
    for (k, b) in [0.3, 0.8, -0.5].iter().enumerate() {
        q[k] = b + 0.01 * ((7 + k) as f64).sin();
    }
    let o = direct
        .torque(&mut ws, &q, &[0.1, -0.2, 0.3], &[0.1, 0.2], &[0.3])
        .expect("ok");
    assert_eq!(ctl.output().command, &o.tau[..]);
    assert_eq!(ctl.output().xi, Some(&o.xi[..]));
    let mut names = Vec::new();
    ctl.diagnostics(&mut |k, _| names.push(k));
    assert!(names.contains(&"xdd_err") && names.contains(&"sigma_min_ja"));

    // Wrong set-point sizes are errors, not panics.
    let e = ctl
        .step(
            State {
                q: &q,
                qd: &[0.0; 3],
            },
            Setpoint {
                pos: &[0.0; 2],
                vel: &[0.0; 3],
                acc: &[0.0; 3],
            },
        )
        .expect_err("short set point");
    assert!(e.to_string().contains("set-point position"), "{e}");
}
