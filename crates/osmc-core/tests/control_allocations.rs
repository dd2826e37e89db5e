//! No controller step allocates: a counting global allocator wraps the system one and
//! every step runs many times between two readings of the counter.
#![allow(unsafe_code)] // a GlobalAlloc impl is unsafe by definition; it only forwards.

use osmc_core::control::{
    AugmentedImpedance, AugmentedImpedanceConfig, Gains, KinematicConfig, KinematicController,
    Stiffness,
};
use osmc_core::coords::{JointSubset, TwoLinkInverseMassPhi};
use osmc_core::{PlanarChain, Task};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: forwards the caller's contract to the system allocator.
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: as above.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        // SAFETY: as above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

const STEPS: usize = 100;

/// Runs `f` STEPS times and returns the number of allocations it made.
fn count(mut f: impl FnMut(usize)) -> usize {
    f(0); // warm-up outside the count (lazy statics, if any)
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for i in 0..STEPS {
        f(i);
    }
    ALLOCATIONS.load(Ordering::SeqCst) - before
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
}
