//! The twist of span(A Jᵀ) allocates nothing once its workspace exists, for planar and
//! spatial chains and both metrics (a counting global allocator proves it).

use osmc_core::coords::Metric;
use osmc_core::integrability::{IntegrabilityWorkspace, twist};
use osmc_core::{PlanarChain, RobotModel, Task};

use crate::counting_alloc::allocations_in as allocations;

fn assert_no_allocation<R: RobotModel>(robot: &R, task: &str, q: &[f64]) {
    let task = Task::parse(task).expect("task");
    let rows = robot.task_rows(&task).expect("rows");
    let mut ws = IntegrabilityWorkspace::new(robot, &rows);
    for metric in [Metric::Identity, Metric::InverseMass] {
        twist(robot, &mut ws, &rows, q, metric).expect("warm-up");
        let count = allocations(|| {
            for _ in 0..3 {
                std::hint::black_box(twist(robot, &mut ws, &rows, q, metric).expect("twist"));
            }
        });
        assert_eq!(count, 0, "{task} {metric:?}: {count} allocations");
    }
}

#[test]
fn twist_does_not_allocate() {
    assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 8]))), 1);
    let planar = PlanarChain::thesis(4).expect("chain");
    assert_no_allocation(&planar, "xy", &[0.3, 0.9, -0.7, 0.4]);
    assert_no_allocation(&planar, "xyphi", &[0.3, 0.9, -0.7, 0.4]);
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/urdf");
    let panda = osmc_core::spatial::urdf::load_spatial_urdf(
        &root.join("panda.urdf"),
        Some("panda_hand_tcp"),
    )
    .expect("panda");
    assert_no_allocation(&panda, "pose", &[0.2, -0.3, 0.1, -2.0, 0.3, 1.6, 0.5]);
}
