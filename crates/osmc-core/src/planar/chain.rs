//! The planar chain model (immutable) and its preallocated workspace.
//!
//! Conventions (thesis appendix B, docs/ARCHITECTURE.md): n revolute joints with relative angles qᵢ;
//! link i has length lᵢ along its own x axis, its frame rotated by θᵢ = q₁ + … + qᵢ
//! against the base. Joint i sits at p_{i−1}, p₀ = 0, pᵢ = p_{i−1} + lᵢ (cos θᵢ, sin θᵢ).
//! Link i has mass mᵢ, centre of mass cᵢ = p_{i−1} + R(θᵢ)(c_x, c_y) (link frame, default
//! (lᵢ/2, 0)) and inertia Iᵢ about that centre (default mᵢlᵢ²/12, so mᵢlᵢ²/3 about the
//! joint as in thesis Fig. 6.9). Gravity acts along −y of the base with magnitude `gravity`.

use crate::error::{OsmcError, Result, check_finite};
use crate::limits::JointLimits;
use nalgebra::{DMatrix, DVector};

pub use crate::robot::{MAX_DOF, STANDARD_GRAVITY};

/// Inertial and geometric parameters of one link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Link {
    /// Length lᵢ (m): distance from joint i to joint i+1 (or the tip) along the link's x axis.
    pub length: f64,
    /// Mass mᵢ (kg).
    pub mass: f64,
    /// Centre of mass in the link frame (m), origin at joint i.
    pub com: [f64; 2],
    /// Moment of inertia about the centre of mass, about z (kg·m²).
    pub inertia: f64,
}

impl Link {
    /// A uniform slender rod: centre of mass in the middle, I = m l²/12.
    pub fn rod(length: f64, mass: f64) -> Self {
        Link {
            length,
            mass,
            com: [0.5 * length, 0.0],
            inertia: mass * length * length / 12.0,
        }
    }
}

/// An immutable planar serial chain of revolute joints (the "Model" of Pinocchio's
/// Model/Data split). Build it once with [`PlanarChain::new`] (validated), then evaluate
/// algorithms with a [`Workspace`].
#[derive(Debug, Clone, PartialEq)]
pub struct PlanarChain {
    links: Vec<Link>,
    gravity: f64,
    joint_names: Vec<String>,
    joint_limits: JointLimits,
    placement: Placement,
}

/// How a chain read from a URDF sits in the plane, beyond the plain convention of
/// appendix B (which is the default: base at the origin, no offsets, all axes +z).
///
/// θᵢ = Σ_{k≤i} (s_k q_k + o_k) with axis signs s_k = ±1 (a joint about −z turns the other
/// way) and constant angle offsets o_k (from joint-origin yaws and links whose next
/// joint is not on their x axis); p₀ = `base`; the tip orientation is φ = θ_n + `phi_offset`.
#[derive(Debug, Clone, PartialEq)]
pub struct Placement {
    /// Position of joint 1 in the base frame (m).
    pub base: [f64; 2],
    /// Constant offsets o_k added to each joint angle (rad).
    pub offsets: Vec<f64>,
    /// Axis signs s_k ∈ {+1, −1}.
    pub signs: Vec<f64>,
    /// Tip-frame orientation minus the direction of the last link (rad).
    pub phi_offset: f64,
}

impl Placement {
    /// The plain convention for n joints.
    pub fn identity(n: usize) -> Self {
        Placement {
            base: [0.0; 2],
            offsets: vec![0.0; n],
            signs: vec![1.0; n],
            phi_offset: 0.0,
        }
    }

    /// True when this is the plain convention (no URDF offsets).
    pub fn is_identity(&self) -> bool {
        *self == Self::identity(self.signs.len())
    }
}

impl PlanarChain {
    /// Builds and validates a chain. Lengths and masses must be > 0, inertias ≥ 0,
    /// everything finite, gravity finite (0 allowed: a horizontal plane), 1 ≤ n ≤ 16.
    pub fn new(links: Vec<Link>, gravity: f64) -> Result<Self> {
        let n = links.len();
        if n == 0 || n > MAX_DOF {
            return Err(OsmcError::DofOutOfRange {
                got: n,
                max: MAX_DOF,
            });
        }
        for (i, l) in links.iter().enumerate() {
            positive("lengths", i, l.length)?;
            positive("masses", i, l.mass)?;
            check_finite("com", &l.com).map_err(|e| match e {
                OsmcError::NonFinite { value, .. } => OsmcError::NonFinite {
                    what: format!("com[{i}]"),
                    index: i,
                    value,
                },
                e => e,
            })?;
            if !l.inertia.is_finite() {
                return Err(OsmcError::NonFinite {
                    what: "inertia".into(),
                    index: i,
                    value: l.inertia,
                });
            }
            if l.inertia < 0.0 {
                return Err(OsmcError::InvalidParameter {
                    what: "inertia".into(),
                    index: i,
                    value: l.inertia,
                    reason: "must be >= 0".into(),
                });
            }
        }
        if !gravity.is_finite() {
            return Err(OsmcError::NonFinite {
                what: "gravity".into(),
                index: 0,
                value: gravity,
            });
        }
        Ok(PlanarChain {
            joint_names: (1..=n).map(|i| format!("joint{i}")).collect(),
            joint_limits: JointLimits::positions(vec![None; n]),
            placement: Placement::identity(n),
            links,
            gravity,
        })
    }

    /// A chain of uniform rods with the given lengths and masses (defaults of the thesis).
    pub fn from_lengths_masses(lengths: &[f64], masses: &[f64], gravity: f64) -> Result<Self> {
        if lengths.len() != masses.len() {
            return Err(OsmcError::dim("masses", lengths.len(), masses.len()));
        }
        check_finite("lengths", lengths)?;
        check_finite("masses", masses)?;
        Self::new(
            lengths
                .iter()
                .zip(masses)
                .map(|(&l, &m)| Link::rod(l, m))
                .collect(),
            gravity,
        )
    }

    /// The thesis's robots (Fig. 6.1): n equal links summing to length 1 m, 1 kg each,
    /// uniform rods.
    pub fn thesis(n: usize) -> Result<Self> {
        if n == 0 || n > MAX_DOF {
            return Err(OsmcError::DofOutOfRange {
                got: n,
                max: MAX_DOF,
            });
        }
        let l = 1.0 / n as f64;
        Self::from_lengths_masses(&vec![l; n], &vec![1.0; n], STANDARD_GRAVITY)
    }

    /// Attaches joint names and position limits (as read from a URDF).
    pub fn with_joint_info(
        mut self,
        names: Vec<String>,
        limits: Vec<Option<(f64, f64)>>,
    ) -> Result<Self> {
        let n = self.dof();
        if names.len() != n {
            return Err(OsmcError::dim("joint names", n, names.len()));
        }
        if limits.len() != n {
            return Err(OsmcError::dim("joint limits", n, limits.len()));
        }
        for (i, lim) in limits.iter().enumerate() {
            if let Some((lo, hi)) = *lim
                && !(lo.is_finite() && hi.is_finite() && lo <= hi)
            {
                return Err(OsmcError::InvalidParameter {
                    what: "limits".into(),
                    index: i,
                    value: lo,
                    reason: format!("lower {lo} must be finite and <= upper {hi}"),
                });
            }
        }
        self.joint_names = names;
        self.joint_limits = JointLimits::positions(limits);
        Ok(self)
    }

    /// The velocity, effort and effort-rate limits of every joint (one entry per joint,
    /// each absent where not given), beside the position limits. The error names the joint.
    pub fn with_rate_limits(
        mut self,
        velocity: Vec<Option<f64>>,
        effort: Vec<Option<f64>>,
        effort_rate: Vec<Option<f64>>,
    ) -> Result<Self> {
        self.joint_limits = self
            .joint_limits
            .with_rates(velocity, effort, effort_rate)?;
        Ok(self)
    }

    /// Every limit of every joint.
    pub fn joint_limits(&self) -> &JointLimits {
        &self.joint_limits
    }

    /// Places the chain in the plane (base position, angle offsets, axis signs); see
    /// [`Placement`].
    pub fn with_placement(mut self, placement: Placement) -> Result<Self> {
        let n = self.dof();
        if placement.offsets.len() != n {
            return Err(OsmcError::dim(
                "placement offsets",
                n,
                placement.offsets.len(),
            ));
        }
        if placement.signs.len() != n {
            return Err(OsmcError::dim("placement signs", n, placement.signs.len()));
        }
        check_finite("placement base", &placement.base)?;
        check_finite("placement offsets", &placement.offsets)?;
        check_finite("placement phi_offset", &[placement.phi_offset])?;
        if let Some(i) = placement.signs.iter().position(|s| s.abs() != 1.0) {
            return Err(OsmcError::InvalidParameter {
                what: "placement signs".into(),
                index: i,
                value: placement.signs[i],
                reason: "must be +1 or -1".into(),
            });
        }
        self.placement = placement;
        Ok(self)
    }

    /// Where the chain sits in the plane (identity unless read from a URDF).
    pub fn placement(&self) -> &Placement {
        &self.placement
    }

    /// A copy with another gravity constant (a URDF carries none).
    pub fn with_gravity(mut self, gravity: f64) -> Result<Self> {
        if !gravity.is_finite() {
            return Err(OsmcError::NonFinite {
                what: "gravity".into(),
                index: 0,
                value: gravity,
            });
        }
        self.gravity = gravity;
        Ok(self)
    }

    /// n, the number of joints.
    pub fn dof(&self) -> usize {
        self.links.len()
    }

    /// The links, base to tip.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// Gravity magnitude along −y (m/s²).
    pub fn gravity(&self) -> f64 {
        self.gravity
    }

    /// Joint names (`joint1`… unless read from a URDF).
    pub fn joint_names(&self) -> &[String] {
        &self.joint_names
    }

    /// Joint position limits where known.
    pub fn limits(&self) -> &[Option<(f64, f64)>] {
        self.joint_limits.position_limits()
    }

    /// Sum of the link lengths: the reach of the arm.
    pub fn reach(&self) -> f64 {
        self.links.iter().map(|l| l.length).sum()
    }
}

fn positive(what: &str, index: usize, value: f64) -> Result<()> {
    if !value.is_finite() {
        return Err(OsmcError::NonFinite {
            what: what.into(),
            index,
            value,
        });
    }
    if value <= 0.0 {
        return Err(OsmcError::InvalidParameter {
            what: what.into(),
            index,
            value,
            reason: "must be > 0".into(),
        });
    }
    Ok(())
}

/// Preallocated scratch and results of the chain algorithms (Pinocchio's "Data").
///
/// Create one per chain with [`Workspace::new`]; after that no algorithm allocates.
/// Results stay in the public fields until the next call overwrites them.
#[derive(Debug, Clone)]
pub struct Workspace {
    pub(crate) n: usize,
    /// Absolute link angles θᵢ = q₁ + … + qᵢ.
    pub(crate) theta: Vec<f64>,
    /// Absolute link angular velocities ωᵢ = q̇₁ + … + q̇ᵢ.
    pub(crate) omega: Vec<f64>,
    /// Joint positions p₀ … p_n (p_n is the tip).
    pub(crate) p: Vec<[f64; 2]>,
    /// Joint velocities ṗ₀ … ṗ_n.
    pub(crate) pd: Vec<[f64; 2]>,
    /// Link centres of mass c₁ … c_n (world).
    pub(crate) c: Vec<[f64; 2]>,
    /// Centre-of-mass velocities ċ₁ … ċ_n.
    pub(crate) cd: Vec<[f64; 2]>,
    /// RNEA scratch: accelerations of joint origins, angular accelerations, joint forces.
    pub(crate) acc: Vec<[f64; 2]>,
    pub(crate) alpha: Vec<f64>,
    pub(crate) force: Vec<[f64; 2]>,
    /// Composite sums, tip to base (index k = bodies k..n).
    pub(crate) comp_mass: Vec<f64>,
    pub(crate) comp_first: Vec<[f64; 2]>,
    pub(crate) comp_second: Vec<f64>,
    pub(crate) comp_vel: Vec<[f64; 2]>,
    pub(crate) comp_cross: Vec<f64>,
    /// Full tip Jacobian, rows (x, y, φ): 3 × n.
    pub jacobian: DMatrix<f64>,
    /// Its time derivative J̇(q, q̇): 3 × n.
    pub jacobian_dot: DMatrix<f64>,
    /// Mass matrix M(q): n × n.
    pub mass: DMatrix<f64>,
    /// Cholesky factor L of M (lower triangle), filled by forward dynamics.
    pub(crate) chol: DMatrix<f64>,
    /// Coriolis matrix C(q, q̇): n × n.
    pub coriolis: DMatrix<f64>,
    /// Gravity torques g(q).
    pub gravity: DVector<f64>,
    /// Joint torques of the last inverse-dynamics call.
    pub tau: DVector<f64>,
    /// Joint accelerations of the last forward-dynamics call.
    pub qdd: DVector<f64>,
}

impl Workspace {
    /// Allocates everything the algorithms of `chain` need.
    pub fn new(chain: &PlanarChain) -> Self {
        let n = chain.dof();
        Workspace {
            n,
            theta: vec![0.0; n],
            omega: vec![0.0; n],
            p: vec![[0.0; 2]; n + 1],
            pd: vec![[0.0; 2]; n + 1],
            c: vec![[0.0; 2]; n],
            cd: vec![[0.0; 2]; n],
            acc: vec![[0.0; 2]; n + 1],
            alpha: vec![0.0; n],
            force: vec![[0.0; 2]; n + 1],
            comp_mass: vec![0.0; n + 1],
            comp_first: vec![[0.0; 2]; n + 1],
            comp_second: vec![0.0; n + 1],
            comp_vel: vec![[0.0; 2]; n + 1],
            comp_cross: vec![0.0; n + 1],
            jacobian: DMatrix::zeros(3, n),
            jacobian_dot: DMatrix::zeros(3, n),
            mass: DMatrix::zeros(n, n),
            chol: DMatrix::zeros(n, n),
            coriolis: DMatrix::zeros(n, n),
            gravity: DVector::zeros(n),
            tau: DVector::zeros(n),
            qdd: DVector::zeros(n),
        }
    }

    /// The number of joints this workspace was made for.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Joint positions p₀ … p_n of the last kinematics call (p_n is the tip).
    pub fn joint_positions(&self) -> &[[f64; 2]] {
        &self.p
    }

    /// Link centres of mass of the last kinematics call.
    pub fn centres_of_mass(&self) -> &[[f64; 2]] {
        &self.c
    }

    pub(crate) fn check(&self, chain: &PlanarChain) -> Result<()> {
        if self.n != chain.dof() {
            return Err(OsmcError::dim("workspace dof", chain.dof(), self.n));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn validation_names_the_parameter() {
        let bad = |links: Vec<Link>| PlanarChain::new(links, 9.81).expect_err("must fail");
        let e = bad(vec![Link::rod(0.5, 1.0), Link::rod(-0.1, 1.0)]);
        assert!(
            matches!(e, OsmcError::InvalidParameter { ref what, index: 1, .. } if what == "lengths"),
            "{e}"
        );
        let e = bad(vec![Link::rod(0.5, 0.0)]);
        assert!(
            matches!(e, OsmcError::InvalidParameter { ref what, .. } if what == "masses"),
            "{e}"
        );
        let mut l = Link::rod(0.5, 1.0);
        l.inertia = -1.0;
        assert!(matches!(bad(vec![l]), OsmcError::InvalidParameter { .. }));
        l.inertia = f64::NAN;
        assert!(matches!(bad(vec![l]), OsmcError::NonFinite { .. }));
        let mut l = Link::rod(0.5, 1.0);
        l.com[1] = f64::INFINITY;
        assert!(matches!(bad(vec![l]), OsmcError::NonFinite { .. }));
        assert!(matches!(
            bad(vec![]),
            OsmcError::DofOutOfRange { got: 0, .. }
        ));
        assert!(matches!(
            bad(vec![Link::rod(0.1, 1.0); 17]),
            OsmcError::DofOutOfRange { got: 17, .. }
        ));
        assert!(PlanarChain::new(vec![Link::rod(1.0, 1.0)], f64::NAN).is_err());
        assert!(PlanarChain::new(vec![Link::rod(1.0, 1.0)], 0.0).is_ok());
    }

    #[test]
    fn thesis_robots_have_unit_reach() {
        for n in 2..=4 {
            let c = PlanarChain::thesis(n).expect("valid");
            assert!((c.reach() - 1.0).abs() < 1e-15);
            assert_eq!(c.dof(), n);
        }
    }
}
