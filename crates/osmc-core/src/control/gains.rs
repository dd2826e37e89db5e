//! Diagonal gains of the controllers: a stiffness kᵢ > 0 and a damping ratio ζᵢ ≥ 0 per
//! coordinate (thesis §3.4.2: K diagonal, D_ζ = diag{ζᵢ}), validated once at
//! construction so the control step never sees a bad gain.

use crate::error::{OsmcError, Result};

/// Diagonal stiffness K = diag(kᵢ), every kᵢ finite and > 0.
#[derive(Debug, Clone, PartialEq)]
pub struct Stiffness {
    k: Vec<f64>,
}

impl Stiffness {
    /// Validates K; `InvalidParameter { what: "stiffness", index, .. }` or `NonFinite`
    /// names the first bad entry.
    pub fn new(k: &[f64]) -> Result<Self> {
        if k.is_empty() {
            return Err(OsmcError::dim("stiffness", "at least 1 entry", 0));
        }
        for (i, &v) in k.iter().enumerate() {
            if !v.is_finite() {
                return Err(OsmcError::NonFinite {
                    what: "stiffness".into(),
                    index: i,
                    value: v,
                });
            }
            if v <= 0.0 {
                return Err(OsmcError::InvalidParameter {
                    what: "stiffness".into(),
                    index: i,
                    value: v,
                    reason: "must be > 0".into(),
                });
            }
        }
        Ok(Stiffness { k: k.to_vec() })
    }

    /// The same stiffness k for `dim` coordinates.
    pub fn uniform(k: f64, dim: usize) -> Result<Self> {
        Self::new(&vec![k; dim])
    }

    /// The diagonal entries kᵢ.
    pub fn values(&self) -> &[f64] {
        &self.k
    }

    /// The number of coordinates.
    pub fn dim(&self) -> usize {
        self.k.len()
    }
}

/// Diagonal stiffness and damping ratios for an impedance with damping design (3.29).
#[derive(Debug, Clone, PartialEq)]
pub struct Gains {
    stiffness: Stiffness,
    zeta: Vec<f64>,
}

impl Gains {
    /// Validates K (kᵢ > 0, finite) and ζ (ζᵢ ≥ 0, finite, same length).
    pub fn new(k: &[f64], zeta: &[f64]) -> Result<Self> {
        let stiffness = Stiffness::new(k)?;
        if zeta.len() != k.len() {
            return Err(OsmcError::dim("damping ratios", k.len(), zeta.len()));
        }
        for (i, &z) in zeta.iter().enumerate() {
            if !z.is_finite() {
                return Err(OsmcError::NonFinite {
                    what: "damping ratios".into(),
                    index: i,
                    value: z,
                });
            }
            if z < 0.0 {
                return Err(OsmcError::InvalidParameter {
                    what: "damping ratios".into(),
                    index: i,
                    value: z,
                    reason: "must be >= 0".into(),
                });
            }
        }
        Ok(Gains {
            stiffness,
            zeta: zeta.to_vec(),
        })
    }

    /// The same k and ζ for `dim` coordinates.
    pub fn uniform(k: f64, zeta: f64, dim: usize) -> Result<Self> {
        Self::new(&vec![k; dim], &vec![zeta; dim])
    }

    /// kᵢ.
    pub fn stiffness(&self) -> &[f64] {
        self.stiffness.values()
    }

    /// ζᵢ.
    pub fn damping_ratios(&self) -> &[f64] {
        &self.zeta
    }

    /// The number of coordinates.
    pub fn dim(&self) -> usize {
        self.zeta.len()
    }
}

/// A diagonal joint impedance τ₀ = −K₀ (q − q_d) − D₀ q̇ (thesis eq. 3.25): stiffness
/// k₀ᵢ > 0 and damping d₀ᵢ ≥ 0 (N·m·s/rad), finite.
#[derive(Debug, Clone, PartialEq)]
pub struct JointImpedance {
    stiffness: Stiffness,
    damping: Vec<f64>,
}

impl JointImpedance {
    /// Validates K₀ and D₀ (same length, named errors `"joint stiffness"` /
    /// `"joint damping"`).
    pub fn new(k: &[f64], d: &[f64]) -> Result<Self> {
        let stiffness = Stiffness::new(k).map_err(|e| rename(e, "joint stiffness"))?;
        if d.len() != k.len() {
            return Err(OsmcError::dim("joint damping", k.len(), d.len()));
        }
        for (i, &v) in d.iter().enumerate() {
            if !v.is_finite() {
                return Err(OsmcError::NonFinite {
                    what: "joint damping".into(),
                    index: i,
                    value: v,
                });
            }
            if v < 0.0 {
                return Err(OsmcError::InvalidParameter {
                    what: "joint damping".into(),
                    index: i,
                    value: v,
                    reason: "must be >= 0".into(),
                });
            }
        }
        Ok(JointImpedance {
            stiffness,
            damping: d.to_vec(),
        })
    }

    /// k₀ᵢ.
    pub fn stiffness(&self) -> &[f64] {
        self.stiffness.values()
    }

    /// d₀ᵢ.
    pub fn damping(&self) -> &[f64] {
        &self.damping
    }

    /// The number of joints.
    pub fn dim(&self) -> usize {
        self.damping.len()
    }
}

fn rename(e: OsmcError, what: &str) -> OsmcError {
    match e {
        OsmcError::NonFinite { index, value, .. } => OsmcError::NonFinite {
            what: what.into(),
            index,
            value,
        },
        OsmcError::InvalidParameter {
            index,
            value,
            reason,
            ..
        } => OsmcError::InvalidParameter {
            what: what.into(),
            index,
            value,
            reason,
        },
        OsmcError::DimensionMismatch { expected, got, .. } => OsmcError::DimensionMismatch {
            what: what.into(),
            expected,
            got,
        },
        e => e,
    }
}

/// Checks that a gain vector has the size the controller needs.
pub(crate) fn check_gain_dim(what: &str, got: usize, expected: usize) -> Result<()> {
    if got != expected {
        return Err(OsmcError::dim(what, expected, got));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_gains_are_refused_by_name() {
        let e = Gains::new(&[1.0, 0.0], &[0.7, 0.7]).expect_err("k = 0");
        assert!(
            matches!(e, OsmcError::InvalidParameter { ref what, index: 1, .. } if what == "stiffness"),
            "{e}"
        );
        let e = Gains::new(&[1.0, -2.0], &[0.7, 0.7]).expect_err("k < 0");
        assert!(
            matches!(e, OsmcError::InvalidParameter { index: 1, .. }),
            "{e}"
        );
        let e = Gains::new(&[1.0, f64::NAN], &[0.7, 0.7]).expect_err("k NaN");
        assert!(matches!(e, OsmcError::NonFinite { index: 1, .. }), "{e}");
        let e = Gains::new(&[1.0], &[-0.1]).expect_err("zeta < 0");
        assert!(
            matches!(e, OsmcError::InvalidParameter { ref what, .. } if what == "damping ratios"),
            "{e}"
        );
        let e = Gains::new(&[1.0], &[f64::INFINITY]).expect_err("zeta inf");
        assert!(matches!(e, OsmcError::NonFinite { .. }), "{e}");
        let e = Gains::new(&[1.0, 2.0], &[0.7]).expect_err("length");
        assert!(matches!(e, OsmcError::DimensionMismatch { .. }), "{e}");
        assert!(Stiffness::new(&[]).is_err());
        let g = Gains::new(&[1.0, 2.0], &[0.0, 1.5]).expect("valid");
        assert_eq!(g.stiffness(), &[1.0, 2.0]);
        assert_eq!(g.damping_ratios(), &[0.0, 1.5]);
    }
}
