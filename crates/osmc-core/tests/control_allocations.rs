//! No controller step allocates: a counting global allocator wraps the system one and
//! every step runs many times between two readings of the counter.

use osmc_core::control::{
    AugmentedImpedance, AugmentedImpedanceConfig, AugmentedResolver, AugmentedResolverConfig,
    FeedforwardConfig, FeedforwardController, FeedforwardVelocity, Gains, JointImpedance,
    KinematicConfig, KinematicController, NullspaceImpedance, NullspaceImpedanceConfig, Prefilter,
    PrefilterState, PseudoInverseResolver, Stiffness, TaskImpedance, TaskImpedanceConfig,
};
use osmc_core::coords::{JointSubset, Mlp, TwoLinkInverseMassPhi};
use osmc_core::{PlanarChain, Task};

use crate::counting_alloc::allocations_in;

const STEPS: usize = 100;

/// Runs `f` STEPS times and returns the number of allocations it made (counted on this
/// thread only, so other tests cannot land in the window).
fn count(mut f: impl FnMut(usize)) -> usize {
    f(0); // warm-up outside the count (lazy statics, if any)
    allocations_in(|| {
        for i in 0..STEPS {
            f(i);
        }
    })
}

fn wiggle(i: usize, base: &[f64]) -> [f64; 16] {
    let mut q = [0.0; 16];
    for (k, b) in base.iter().enumerate() {
        q[k] = b + 0.01 * ((i + k) as f64).sin();
    }
    q
}

// One test function: the counter is global, and tests in one binary run in parallel.
#[test]
fn controller_steps_do_not_allocate() {
    // The counter sees allocations (so a zero below means something).
    let n = count(|_| {
        std::hint::black_box(vec![1u8; 8]);
    });
    assert_eq!(n, STEPS);

    let chain3 = PlanarChain::thesis(3).expect("valid");
    let chain2 = PlanarChain::thesis(2).expect("valid");
    let xy = Task::parse("xy").expect("task");
    let phi = Task::parse("phi").expect("task");

    let aug = AugmentedImpedance::new(
        &chain3,
        JointSubset::new(3, &[2]).expect("ok"),
        AugmentedImpedanceConfig::new(xy, Gains::uniform(30.0, 0.7, 3).expect("ok")),
    )
    .expect("ok");
    let mut ws = aug.workspace();
    let n = count(|i| {
        let q = wiggle(i, &[0.3, 0.8, -0.5]);
        aug.torque(&mut ws, &q[..3], &[0.1, -0.2, 0.3], &[0.2, 0.3], &[0.1])
            .expect("regular");
    });
    assert_eq!(
        n, 0,
        "augmented impedance allocated {n} times in {STEPS} steps"
    );

    let aug2 = AugmentedImpedance::new(
        &chain2,
        TwoLinkInverseMassPhi::new(&chain2).expect("ok"),
        AugmentedImpedanceConfig::new(phi, Gains::uniform(30.0, 0.7, 2).expect("ok")),
    )
    .expect("ok");
    let mut ws2 = aug2.workspace();
    let n = count(|i| {
        let q = wiggle(i, &[0.3, 0.8]);
        aug2.torque(&mut ws2, &q[..2], &[0.1, -0.2], &[0.2], &[0.1])
            .expect("regular");
    });
    assert_eq!(n, 0, "augmented impedance (2-link) allocated {n} times");

    let kin = KinematicController::new(
        &chain3,
        JointSubset::new(3, &[2]).expect("ok"),
        KinematicConfig {
            task: xy,
            stiffness: Stiffness::uniform(3.0, 3).expect("ok"),
        },
    )
    .expect("ok");
    let mut kws = kin.workspace();
    let n = count(|i| {
        let q = wiggle(i, &[0.3, 0.8, -0.5]);
        kin.velocity(&mut kws, &q[..3], &[0.2, 0.3], &[0.1])
            .expect("valid");
        kin.linearisation(&mut kws, &q[..3]).expect("valid");
    });
    assert_eq!(n, 0, "kinematic controller allocated {n} times");

    let imp = TaskImpedance::new(
        &chain3,
        TaskImpedanceConfig::new(xy, Gains::uniform(30.0, 0.7, 2).expect("ok")),
    )
    .expect("ok");
    let mut iws = imp.workspace();
    let n = count(|i| {
        let q = wiggle(i, &[0.3, 0.8, -0.5]);
        imp.torque(
            &mut iws,
            &q[..3],
            &[0.1, -0.2, 0.3],
            &[0.2, 0.3],
            &[0.0, 0.1],
        )
        .expect("regular");
    });
    assert_eq!(n, 0, "task impedance allocated {n} times");

    let ns = NullspaceImpedance::new(
        &chain3,
        NullspaceImpedanceConfig {
            task: TaskImpedanceConfig::new(xy, Gains::uniform(30.0, 0.7, 2).expect("ok")),
            joint: JointImpedance::new(&[2.0; 3], &[0.3; 3]).expect("ok"),
            compensate_velocity: false,
        },
    )
    .expect("ok");
    let mut nws = ns.workspace();
    let n = count(|i| {
        let q = wiggle(i, &[0.3, 0.8, -0.5]);
        ns.torque(
            &mut nws,
            &q[..3],
            &[0.1, -0.2, 0.3],
            &[0.2, 0.3],
            &[0.0; 2],
            &[0.0; 3],
        )
        .expect("regular");
    });
    assert_eq!(n, 0, "null-space baseline allocated {n} times");

    let ff = FeedforwardController::new(
        &chain2,
        TwoLinkInverseMassPhi::new(&chain2).expect("ok"),
        FeedforwardConfig::new(phi, Gains::uniform(30.0, 0.7, 2).expect("ok")),
    )
    .expect("ok");
    let mut fws = ff.workspace();
    let n = count(|i| {
        let q = wiggle(i, &[0.3, 0.8]);
        ff.torque(
            &mut fws,
            &q[..2],
            &[0.1, -0.2],
            &[0.2, 0.1],
            &[0.1, 0.0],
            &[0.0, 0.3],
        )
        .expect("regular");
    });
    assert_eq!(n, 0, "feed-forward allocated {n} times");

    let filter = Prefilter::thesis(3).expect("ok");
    let mut pstate = PrefilterState::new(filter, &[0.0; 3]).expect("ok");
    let mut deriv = [0.0; 6];
    let (mut xd, mut vd, mut ad) = ([0.0; 3], [0.0; 3], [0.0; 3]);
    let n = count(|_| {
        pstate.step_rk4(&[1.0, 0.5, -0.2], 1e-3).expect("ok");
        filter
            .derivative(pstate.state(), &[1.0, 0.5, -0.2], &mut deriv)
            .expect("ok");
        filter
            .desired(pstate.state(), &[1.0, 0.5, -0.2], &mut xd, &mut vd, &mut ad)
            .expect("ok");
    });
    assert_eq!(n, 0, "prefilter allocated {n} times");

    let pinv = PseudoInverseResolver::with_default_threshold(&chain3, xy).expect("ok");
    let mut rws = pinv.workspace();
    let aug_r = AugmentedResolver::new(
        &chain3,
        JointSubset::new(3, &[2]).expect("ok"),
        AugmentedResolverConfig::open_loop(xy),
    )
    .expect("ok");
    let mut arws = aug_r.workspace();
    let n = count(|i| {
        let q = wiggle(i, &[0.3, 0.8, -0.5]);
        pinv.toward(&mut rws, &q[..3], &[0.4, 0.3])
            .expect("regular");
        pinv.delta(&mut rws, &q[..3], &[0.001, 0.0])
            .expect("regular");
        aug_r
            .toward(&mut arws, &q[..3], &[0.4, 0.3], &[-0.5])
            .expect("regular");
    });
    assert_eq!(n, 0, "resolvers allocated {n} times");

    // With the learned coordinates (a random tanh network of the thesis's size).
    let mlp = Mlp::random(&[3, 512, 256, 2], 3).expect("ok");
    let x = Task::parse("x").expect("task");
    let aug_mlp = AugmentedImpedance::new(
        &chain3,
        mlp.clone(),
        AugmentedImpedanceConfig::new(x, Gains::uniform(30.0, 0.7, 3).expect("ok")),
    )
    .expect("ok");
    let mut mws = aug_mlp.workspace();
    let ff_mlp = FeedforwardController::new(
        &chain3,
        mlp.clone(),
        FeedforwardConfig::new(x, Gains::uniform(30.0, 0.7, 3).expect("ok")),
    )
    .expect("ok");
    let mut mfws = ff_mlp.workspace();
    let mut desired = FeedforwardConfig::new(x, Gains::uniform(30.0, 0.7, 3).expect("ok"));
    desired.velocity = FeedforwardVelocity::Desired;
    let ff_des = FeedforwardController::new(&chain3, mlp, desired).expect("ok");
    let mut dfws = ff_des.workspace();
    let n = count(|i| {
        let q = wiggle(i, &[0.3, 0.8, -0.5]);
        aug_mlp
            .torque(&mut mws, &q[..3], &[0.1, -0.2, 0.3], &[0.2], &[0.1, 0.0])
            .expect("regular");
        ff_des
            .torque(
                &mut dfws,
                &q[..3],
                &[0.1, -0.2, 0.3],
                &[0.2, 0.1, 0.0],
                &[0.0; 3],
                &[0.0; 3],
            )
            .expect("regular");
        ff_mlp
            .torque(
                &mut mfws,
                &q[..3],
                &[0.1, -0.2, 0.3],
                &[0.2, 0.1, 0.0],
                &[0.0; 3],
                &[0.0; 3],
            )
            .expect("regular");
    });
    assert_eq!(n, 0, "controllers with the MLP allocated {n} times");
}
