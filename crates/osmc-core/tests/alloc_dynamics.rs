//! Once the workspace exists, f, J, J̇, J̇q̇, M, C, g, RNEA, forward dynamics and the
//! energies allocate nothing, for planar and spatial chains (a counting global allocator
//! proves it).

use osmc_core::{
    PlanarChain, Task, Workspace, planar::dynamics as dyn_, planar::kinematics as kin,
};

use crate::counting_alloc::allocations_in as allocations;

#[test]
fn chain_algorithms_do_not_allocate() {
    for n in [2, 3, 7, 16] {
        let chain = PlanarChain::thesis(n).expect("chain");
        let mut ws = Workspace::new(&chain);
        let task = Task::parse("xy").expect("task");
        let mut jt = nalgebra::DMatrix::zeros(2, n);
        let q: Vec<f64> = (0..n).map(|i| 0.3 * i as f64 - 0.5).collect();
        let qd: Vec<f64> = (0..n).map(|i| 0.1 * i as f64 + 0.2).collect();
        let tau = vec![0.1; n];
        // Sanity: the counter sees an allocation when there is one.
        assert_eq!(allocations(|| drop(std::hint::black_box(vec![1u8; 8]))), 1);
        let count = allocations(|| {
            for _ in 0..3 {
                kin::forward_kinematics(&chain, &mut ws, &q).expect("f");
                kin::joint_positions(&chain, &mut ws, &q).expect("p");
                kin::jacobian(&chain, &mut ws, &q).expect("J");
                kin::task_jacobian(&chain, &mut ws, &q, &task, &mut jt).expect("task J");
                kin::jacobian_dot(&chain, &mut ws, &q, &qd).expect("Jdot");
                kin::jacobian_dot_times_qdot(&chain, &mut ws, &q, &qd).expect("Jdot qd");
                dyn_::crba(&chain, &mut ws, &q).expect("M");
                dyn_::coriolis_matrix(&chain, &mut ws, &q, &qd).expect("C");
                dyn_::gravity_torques(&chain, &mut ws, &q).expect("g");
                dyn_::rnea(&chain, &mut ws, &q, &qd, &tau).expect("rnea");
                dyn_::forward_dynamics(&chain, &mut ws, &q, &qd, &tau).expect("fd");
                dyn_::kinetic_energy(&chain, &mut ws, &q, &qd).expect("T");
                dyn_::potential_energy(&chain, &mut ws, &q).expect("V");
            }
        });
        assert_eq!(count, 0, "n={n}: {count} allocations");
    }
}

#[test]
fn spatial_chain_algorithms_do_not_allocate() {
    use osmc_core::RobotModel;
    use osmc_core::spatial::{SpatialWorkspace, dynamics as sd, kinematics as sk, urdf};
    let chain = urdf::parse_spatial_urdf(urdf::EXAMPLE_URDF, None).expect("chain");
    let n = chain.dof();
    let mut ws = SpatialWorkspace::new(&chain);
    let task = Task::parse("xyz").expect("task");
    let rows = chain.task_rows(&task).expect("rows");
    let mut jt = nalgebra::DMatrix::zeros(3, n);
    let mut pose = [0.0; 6];
    let (q, qd, tau) = (vec![0.3, -0.4, 0.8], vec![0.2, 0.5, -0.1], vec![0.1; 3]);
    let count = allocations(|| {
        for _ in 0..3 {
            sk::frame_pose(&chain, &mut ws, &q).expect("pose");
            sk::jacobian(&chain, &mut ws, &q).expect("J");
            sk::jacobian_dot(&chain, &mut ws, &q, &qd).expect("Jdot");
            sk::jacobian_dot_times_qdot(&chain, &mut ws, &q, &qd).expect("Jdot qd");
            chain.tip_pose(&mut ws, &q, &mut pose).expect("pose vector");
            chain
                .task_jacobian(&mut ws, &q, &rows, &mut jt)
                .expect("task J");
            sd::mass_matrix(&chain, &mut ws, &q).expect("M");
            sd::coriolis_matrix(&chain, &mut ws, &q, &qd).expect("C");
            sd::gravity_torques(&chain, &mut ws, &q).expect("g");
            sd::rnea(&chain, &mut ws, &q, &qd, &tau).expect("rnea");
            sd::forward_dynamics(&chain, &mut ws, &q, &qd, &tau).expect("fd");
            sd::kinetic_energy(&chain, &mut ws, &q, &qd).expect("T");
            sd::potential_energy(&chain, &mut ws, &q).expect("V");
        }
    });
    assert_eq!(count, 0, "{count} allocations");
}
