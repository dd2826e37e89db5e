//! Second-order set-point prefilter (thesis eq. 6.13, Fig. 6.14), component-wise:
//!
//! G(s) = ω₀² / (s² + 2ζ_p ω₀ s + ω₀²),  i.e.  ẍ_d = ω₀² (x̂_d − x_d) − 2ζ_p ω₀ ẋ_d,
//!
//! turning a step input x̂_d into a twice differentiable trajectory (x_d, ẋ_d, ẍ_d) for the
//! feed-forward controller. The thesis uses ω₀ = 2π, ζ_p = 0.7.
//!
//! The state is s = [x_d; ẋ_d] (2·dim). [`Prefilter::derivative`] is the vector field, so
//! a simulator can stack s with the plant state and integrate both in one RK4;
//! [`PrefilterState`] is a stand-alone RK4 integrator for the filter alone.

use crate::error::{OsmcError, Result, check_vec};

/// The natural frequency ω₀ of the thesis (rad/s).
pub const THESIS_OMEGA0: f64 = 2.0 * std::f64::consts::PI;
/// The damping ratio ζ_p of the thesis.
pub const THESIS_ZETA: f64 = 0.7;

/// The prefilter's parameters (immutable).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Prefilter {
    dim: usize,
    omega0: f64,
    zeta: f64,
}

impl Prefilter {
    /// A filter for `dim` components with ω₀ > 0 and ζ_p ≥ 0 (finite).
    pub fn new(dim: usize, omega0: f64, zeta: f64) -> Result<Self> {
        if dim == 0 {
            return Err(OsmcError::dim("prefilter dimension", ">= 1", 0));
        }
        for (what, v, ok, reason) in [
            ("prefilter omega0", omega0, omega0 > 0.0, "must be > 0"),
            ("prefilter zeta", zeta, zeta >= 0.0, "must be >= 0"),
        ] {
            if !v.is_finite() {
                return Err(OsmcError::NonFinite {
                    what: what.into(),
                    index: 0,
                    value: v,
                });
            }
            if !ok {
                return Err(OsmcError::InvalidParameter {
                    what: what.into(),
                    index: 0,
                    value: v,
                    reason: reason.into(),
                });
            }
        }
        Ok(Prefilter { dim, omega0, zeta })
    }

    /// The thesis's filter: ω₀ = 2π, ζ_p = 0.7.
    pub fn thesis(dim: usize) -> Result<Self> {
        Self::new(dim, THESIS_OMEGA0, THESIS_ZETA)
    }

    /// Number of filtered components.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// ω₀.
    pub fn omega0(&self) -> f64 {
        self.omega0
    }

    /// ζ_p.
    pub fn zeta(&self) -> f64 {
        self.zeta
    }

    /// ṡ = [ẋ_d; ẍ_d] for the state s = [x_d; ẋ_d] (2·dim) and the input x̂_d (dim),
    /// into `out` (2·dim). Allocation-free.
    pub fn derivative(&self, state: &[f64], input: &[f64], out: &mut [f64]) -> Result<()> {
        let d = self.dim;
        check_vec("prefilter state", state, 2 * d)?;
        check_vec("prefilter input", input, d)?;
        if out.len() != 2 * d {
            return Err(OsmcError::dim("prefilter derivative", 2 * d, out.len()));
        }
        let (w, z) = (self.omega0, self.zeta);
        for i in 0..d {
            let (x, v) = (state[i], state[d + i]);
            out[i] = v;
            out[d + i] = w * w * (input[i] - x) - 2.0 * z * w * v;
        }
        Ok(())
    }

    /// x_d, ẋ_d and ẍ_d (dim each) of the state s for the input x̂_d.
    pub fn desired(
        &self,
        state: &[f64],
        input: &[f64],
        x_d: &mut [f64],
        xd_d: &mut [f64],
        xdd_d: &mut [f64],
    ) -> Result<()> {
        let d = self.dim;
        check_vec("prefilter state", state, 2 * d)?;
        check_vec("prefilter input", input, d)?;
        for (what, o) in [("x_d", &*x_d), ("xd_d", &*xd_d), ("xdd_d", &*xdd_d)] {
            if o.len() != d {
                return Err(OsmcError::dim(what, d, o.len()));
            }
        }
        let (w, z) = (self.omega0, self.zeta);
        for i in 0..d {
            let (x, v) = (state[i], state[d + i]);
            x_d[i] = x;
            xd_d[i] = v;
            xdd_d[i] = w * w * (input[i] - x) - 2.0 * z * w * v;
        }
        Ok(())
    }
}

/// A prefilter state with its own allocation-free RK4 step.
#[derive(Debug, Clone, PartialEq)]
pub struct PrefilterState {
    filter: Prefilter,
    state: Vec<f64>,
    k: [Vec<f64>; 4],
    tmp: Vec<f64>,
}

impl PrefilterState {
    /// At rest at `x0` (dim).
    pub fn new(filter: Prefilter, x0: &[f64]) -> Result<Self> {
        let d = filter.dim();
        check_vec("prefilter x0", x0, d)?;
        let mut state = vec![0.0; 2 * d];
        state[..d].copy_from_slice(x0);
        Ok(PrefilterState {
            filter,
            state,
            k: std::array::from_fn(|_| vec![0.0; 2 * d]),
            tmp: vec![0.0; 2 * d],
        })
    }

    /// s = [x_d; ẋ_d].
    pub fn state(&self) -> &[f64] {
        &self.state
    }

    /// x_d.
    pub fn position(&self) -> &[f64] {
        &self.state[..self.filter.dim()]
    }

    /// ẋ_d.
    pub fn velocity(&self) -> &[f64] {
        &self.state[self.filter.dim()..]
    }

    /// The filter.
    pub fn filter(&self) -> &Prefilter {
        &self.filter
    }

    /// One classical RK4 step of length `dt` with the input held constant.
    pub fn step_rk4(&mut self, input: &[f64], dt: f64) -> Result<()> {
        let n = self.state.len();
        let f = self.filter;
        f.derivative(&self.state, input, &mut self.k[0])?;
        for (stage, h) in [(1, 0.5 * dt), (2, 0.5 * dt), (3, dt)] {
            for i in 0..n {
                self.tmp[i] = self.state[i] + h * self.k[stage - 1][i];
            }
            f.derivative(&self.tmp, input, &mut self.k[stage])?;
        }
        for i in 0..n {
            self.state[i] +=
                dt / 6.0 * (self.k[0][i] + 2.0 * self.k[1][i] + 2.0 * self.k[2][i] + self.k[3][i]);
        }
        Ok(())
    }
}
