//! Analytic self-motion coordinates: derivatives against finite differences and the
//! exact orthogonality the closed forms promise (thesis eq. 4.8, 4.14).

#![allow(clippy::let_unit_value)] // analytic coordinates have `()` workspaces

use crate::control_support::{FD_TOL, fd_check_coords, rng, uniform};
use nalgebra::DMatrix;
use osmc_core::coords::{
    JointDifferences, JointSubset, SelfMotionCoordinates, TwoLinkInverseMassPhi,
};
use osmc_core::planar::chain::Placement;
use osmc_core::{
    Link, OsmcError, PlanarChain, Task, Workspace,
    planar::{dynamics, kinematics},
};

/// J M⁻¹ Nᵀ relative to |J| |M⁻¹| |N|: rounding level.
const ORTHOGONALITY_TOL: f64 = 1e-13;
const SAMPLES: usize = 200;

fn offset_chain() -> PlanarChain {
    // A centre of mass off the link axis makes δ ≠ 0.
    let mut l2 = Link::rod(0.6, 0.8);
    l2.com = [0.25, 0.07];
    l2.inertia = 0.03;
    let mut l1 = Link::rod(0.5, 1.3);
    l1.com = [0.2, -0.03];
    PlanarChain::new(vec![l1, l2], 9.81).expect("valid")
}

#[test]
fn derivatives_match_finite_differences() {
    let mut r = rng(31);
    let two = TwoLinkInverseMassPhi::new(&offset_chain()).expect("alpha > beta");
    let thesis2 = TwoLinkInverseMassPhi::new(&PlanarChain::thesis(2).expect("valid")).expect("ok");
    let diff = JointDifferences::new(4).expect("valid");
    let sub = JointSubset::new(4, &[3, 1]).expect("valid");
    for _ in 0..SAMPLES {
        // Wider than (−π, π): the chart must be smooth across the branch of tan(u/2).
        let q2 = uniform(&mut r, 2, -7.0, 7.0);
        let qd2 = uniform(&mut r, 2, -2.0, 2.0);
        for c in [&two, &thesis2] {
            let (en, ed) = fd_check_coords(c, &q2, &qd2);
            assert!(
                en < FD_TOL && ed < FD_TOL,
                "two-link at {q2:?}: N {en:e}, Ndot qd {ed:e}"
            );
        }
        let q4 = uniform(&mut r, 4, -3.0, 3.0);
        let qd4 = uniform(&mut r, 4, -2.0, 2.0);
        let (en, ed) = fd_check_coords(&diff, &q4, &qd4);
        assert!(en < FD_TOL && ed < FD_TOL);
        let (en, ed) = fd_check_coords(&sub, &q4, &qd4);
        assert!(en < FD_TOL && ed < FD_TOL);
    }
}

#[test]
fn two_link_coordinate_is_continuous_across_the_branch_of_tan() {
    let c = TwoLinkInverseMassPhi::new(&offset_chain()).expect("ok");
    let (_, _, delta) = c.parameters();
    let mut ws = c.workspace();
    let (mut a, mut b) = ([0.0], [0.0]);
    for turns in [-2.0, -1.0, 0.0, 1.0] {
        // u = q₂ + δ = (2·turns + 1)π is where the principal tan(u/2) jumps.
        let q2 = (2.0 * turns + 1.0) * std::f64::consts::PI - delta;
        let eps = 1e-9;
        c.value(&mut ws, &[0.3, q2 - eps], &mut a).expect("valid");
        c.value(&mut ws, &[0.3, q2 + eps], &mut b).expect("valid");
        // Slope of φ is at most 1 + α/(α − β); a jump would be O(2π).
        assert!(
            (a[0] - b[0]).abs() < 1e-6,
            "jump at u = {}π: {} vs {}",
            2.0 * turns + 1.0,
            a[0],
            b[0]
        );
    }
}

#[test]
fn two_link_coordinate_is_exactly_inverse_mass_orthogonal() {
    let mut r = rng(32);
    for chain in [offset_chain(), PlanarChain::thesis(2).expect("valid")] {
        let c = TwoLinkInverseMassPhi::new(&chain).expect("ok");
        let mut ws = Workspace::new(&chain);
        let mut cws = c.workspace();
        let mut xi = [0.0];
        let mut n_mat = DMatrix::zeros(1, 2);
        let j = DMatrix::from_row_slice(1, 2, &[1.0, 1.0]); // task "phi"
        let mut identity_max: f64 = 0.0;
        for _ in 0..SAMPLES {
            let q = uniform(&mut r, 2, -7.0, 7.0);
            c.value_and_jacobian(&mut cws, &q, &mut xi, &mut n_mat)
                .expect("valid");
            let m = dynamics::crba(&chain, &mut ws, &q).expect("valid").clone();
            let minv = m.try_inverse().expect("spd");
            let prod = (&j * &minv * n_mat.transpose())[(0, 0)];
            let scale = j.norm() * minv.norm() * n_mat.norm();
            assert!(
                prod.abs() < ORTHOGONALITY_TOL * scale,
                "J M⁻¹ Nᵀ = {prod:e} at {q:?}"
            );
            // Not orthogonal in the identity metric (J Nᵀ = 2 − α/(α + b) ≥ 1 − …): the
            // metric matters, so this is not a trivially orthogonal N.
            identity_max = identity_max.max((&j * n_mat.transpose())[(0, 0)].abs());
        }
        assert!(identity_max > 0.1, "J Nᵀ never far from 0: {identity_max}");
    }
}

#[test]
fn closed_forms_stay_orthogonal_on_a_placed_chain() {
    // A URDF-like placement: a joint about −z and angle offsets. J of "phi" becomes the
    // sign vector; the coordinates must follow.
    let placement = Placement {
        base: [0.1, -0.2],
        offsets: vec![0.3, -0.2],
        signs: vec![-1.0, 1.0],
        phi_offset: 0.05,
    };
    let chain = offset_chain()
        .with_placement(placement)
        .expect("valid placement");
    let c = TwoLinkInverseMassPhi::new(&chain).expect("ok");
    let d = JointDifferences::for_chain(&chain).expect("ok");
    let phi = Task::parse("phi").expect("task");
    let mut ws = Workspace::new(&chain);
    let mut r = rng(33);
    for _ in 0..SAMPLES {
        let q = uniform(&mut r, 2, -7.0, 7.0);
        let qd = uniform(&mut r, 2, -2.0, 2.0);
        let (en, ed) = fd_check_coords(&c, &q, &qd);
        assert!(
            en < FD_TOL && ed < FD_TOL,
            "placed two-link: {en:e}, {ed:e}"
        );
        let mut j = DMatrix::zeros(1, 2);
        kinematics::task_jacobian(&chain, &mut ws, &q, &phi, &mut j).expect("valid");
        let minv = dynamics::crba(&chain, &mut ws, &q)
            .expect("valid")
            .clone()
            .try_inverse()
            .expect("spd");
        for (nm, metric) in [
            (c.clone_jacobian(&q), &minv),
            (d.clone_jacobian(&q), &DMatrix::identity(2, 2)),
        ] {
            let prod = (&j * metric * nm.transpose())[(0, 0)];
            assert!(
                prod.abs() < ORTHOGONALITY_TOL * j.norm() * metric.norm() * nm.norm(),
                "{prod:e}"
            );
        }
    }
}

/// N(q) of any coordinates as a fresh matrix (for the tests).
trait CloneJacobian {
    fn clone_jacobian(&self, q: &[f64]) -> DMatrix<f64>;
}

impl<C: SelfMotionCoordinates> CloneJacobian for C {
    fn clone_jacobian(&self, q: &[f64]) -> DMatrix<f64> {
        let mut ws = self.workspace();
        let mut phi = vec![0.0; self.output_dim()];
        let mut nm = DMatrix::zeros(self.output_dim(), self.input_dim());
        self.value_and_jacobian(&mut ws, q, &mut phi, &mut nm)
            .expect("valid");
        nm
    }
}

#[test]
fn joint_differences_are_identity_orthogonal_to_phi() {
    for n in 2..=6 {
        let c = JointDifferences::new(n).expect("valid");
        let mut ws = c.workspace();
        let mut xi = vec![0.0; n - 1];
        let mut nm = DMatrix::zeros(n - 1, n);
        let q: Vec<f64> = (0..n).map(|i| 0.1 * i as f64).collect();
        c.value_and_jacobian(&mut ws, &q, &mut xi, &mut nm)
            .expect("valid");
        let ones = DMatrix::from_element(1, n, 1.0);
        assert_eq!((&ones * nm.transpose()).amax(), 0.0);
        // Full rank: J_a = [𝟙ᵀ; N] is invertible.
        let mut ja = DMatrix::zeros(n, n);
        ja.row_mut(0).fill(1.0);
        ja.view_mut((1, 0), (n - 1, n)).copy_from(&nm);
        assert!(ja.determinant().abs() > 0.5);
    }
}

#[test]
fn bad_constructions_are_refused() {
    let e =
        TwoLinkInverseMassPhi::new(&PlanarChain::thesis(3).expect("valid")).expect_err("3 links");
    assert!(matches!(e, OsmcError::InvalidParameter { .. }), "{e}");
    // A heavy second link far out: β ≥ α.
    let mut l2 = Link::rod(1.0, 10.0);
    l2.com = [2.0, 0.0];
    let chain = PlanarChain::new(vec![Link::rod(1.0, 0.1), l2], 0.0).expect("valid chain");
    let e = TwoLinkInverseMassPhi::new(&chain).expect_err("alpha <= beta");
    assert!(
        matches!(e, OsmcError::InvalidParameter { ref what, .. } if what.contains("alpha")),
        "{e}"
    );
    assert!(JointSubset::new(3, &[3]).is_err());
    assert!(JointSubset::new(3, &[1, 1]).is_err());
    assert!(JointSubset::new(3, &[]).is_err());
    assert!(JointDifferences::new(1).is_err());
    let c = JointSubset::new(3, &[0]).expect("valid");
    let mut ws = c.workspace();
    let mut out = [0.0; 1];
    assert!(matches!(
        c.value(&mut ws, &[0.0, 1.0], &mut out),
        Err(OsmcError::DimensionMismatch { .. })
    ));
    assert!(matches!(
        c.value(&mut ws, &[0.0, f64::NAN, 1.0], &mut out),
        Err(OsmcError::NonFinite { .. })
    ));
    let mut wrong = DMatrix::zeros(2, 3);
    assert!(
        c.value_and_jacobian(&mut ws, &[0.0; 3], &mut out, &mut wrong)
            .is_err()
    );
}

#[test]
fn default_rate_matches_finite_differences_of_n() {
    // The trait's default Ṅ(q, q̇) (polarisation of Ṅ(q, v) v) on the one analytic chart
    // with curvature, against (N(q + h q̇) − N(q − h q̇)) / 2h.
    const H: f64 = 1e-6;
    let mut r = rng(32);
    let two = TwoLinkInverseMassPhi::new(&offset_chain()).expect("alpha > beta");
    let mut worst = 0.0f64;
    for _ in 0..SAMPLES {
        let q = uniform(&mut r, 2, -3.0, 3.0);
        let qd = uniform(&mut r, 2, -2.0, 2.0);
        let (mut phi, mut nm, mut rate) = ([0.0], DMatrix::zeros(1, 2), DMatrix::zeros(1, 2));
        two.value_jacobian_and_rate(&mut (), &q, &qd, &mut phi, &mut nm, &mut rate)
            .expect("valid");
        let at = |t: f64| two.clone_jacobian(&[q[0] + t * qd[0], q[1] + t * qd[1]]);
        let fd = (at(H) - at(-H)) / (2.0 * H);
        assert!((&nm - two.clone_jacobian(&q)).amax() == 0.0);
        let err = (&rate - &fd).amax() / fd.amax().max(1.0);
        worst = worst.max(err);
        assert!(err < FD_TOL, "at {q:?}, q̇ {qd:?}: Ṅ {rate} vs FD {fd}");
    }
    assert!(worst > 0.0);
}
