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
            // ζ = 0 is an undamped oscillator: the filtered set point would never settle.
            ("prefilter zeta", zeta, zeta > 0.0, "must be > 0"),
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
        x_d_dot: &mut [f64],
        x_d_ddot: &mut [f64],
    ) -> Result<()> {
        let d = self.dim;
        check_vec("prefilter state", state, 2 * d)?;
        check_vec("prefilter input", input, d)?;
        for (what, o) in [
            ("x_d", &*x_d),
            ("x_d_dot", &*x_d_dot),
            ("x_d_ddot", &*x_d_ddot),
        ] {
            if o.len() != d {
                return Err(OsmcError::dim(what, d, o.len()));
            }
        }
        let (w, z) = (self.omega0, self.zeta);
        for i in 0..d {
            let (x, v) = (state[i], state[d + i]);
            x_d[i] = x;
            x_d_dot[i] = v;
            x_d_ddot[i] = w * w * (input[i] - x) - 2.0 * z * w * v;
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

    /// One classical RK4 step of length `dt` with the input held constant. A `dt` for which
    /// RK4 amplifies one of the filter's modes (|R(dt·λ)| > 1, see [`rk4_growth`]) is refused:
    /// the state would diverge instead of settling.
    pub fn step_rk4(&mut self, input: &[f64], dt: f64) -> Result<()> {
        let n = self.state.len();
        let f = self.filter;
        let growth = rk4_growth(&f, dt);
        if !(dt.is_finite() && dt > 0.0) || growth > 1.0 {
            return Err(OsmcError::InvalidParameter {
                what: "prefilter dt".into(),
                index: 0,
                value: dt,
                reason: if dt.is_finite() && dt > 0.0 {
                    format!(
                        "RK4 amplifies the filter's fastest mode by {growth:.3} per step \
                         (omega0 = {}, zeta = {}): the state would diverge; use dt <= {:.4e} s",
                        f.omega0,
                        f.zeta,
                        rk4_max_stable_dt(&f)
                    )
                } else {
                    "must be a finite time > 0".into()
                },
            });
        }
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

/// The largest |R(dt·λ)| over the filter's two poles λ = ω₀(−ζ ± √(ζ² − 1)), where
/// R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 is RK4's amplification of the linear mode. Above 1 the
/// integrated filter grows without bound.
pub fn rk4_growth(f: &Prefilter, dt: f64) -> f64 {
    let (w, z) = (f.omega0, f.zeta);
    let disc = z * z - 1.0;
    let poles: [(f64, f64); 2] = if disc >= 0.0 {
        let r = disc.sqrt();
        [(w * (-z + r), 0.0), (w * (-z - r), 0.0)]
    } else {
        let r = (-disc).sqrt();
        [(-w * z, w * r), (-w * z, -w * r)]
    };
    poles
        .iter()
        .map(|&(re, im)| {
            let (a, b) = (dt * re, dt * im);
            // Horner in complex arithmetic: R = 1 + z(1 + z/2(1 + z/3(1 + z/4))).
            let (mut pr, mut pi) = (1.0, 0.0);
            for k in [4.0, 3.0, 2.0, 1.0] {
                let (nr, ni) = ((a * pr - b * pi) / k, (a * pi + b * pr) / k);
                pr = 1.0 + nr;
                pi = ni;
            }
            (pr * pr + pi * pi).sqrt()
        })
        .fold(0.0, f64::max)
}

/// The largest step for which [`rk4_growth`] stays ≤ 1 (bisection; ≈ 2.6/ω₀ for ζ = 0.7).
pub fn rk4_max_stable_dt(f: &Prefilter) -> f64 {
    let (mut lo, mut hi) = (0.0, 4.0 / f.omega0.max(f64::MIN_POSITIVE));
    while rk4_growth(f, hi) <= 1.0 && hi < 1e12 {
        hi *= 2.0;
    }
    for _ in 0..60 {
        let mid = 0.5 * (lo + hi);
        if rk4_growth(f, mid) <= 1.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    lo
}

#[cfg(test)]
mod stability_tests {
    use super::*;

    #[test]
    fn a_step_that_diverges_is_refused_with_the_stable_bound() {
        let f = Prefilter::thesis(1).expect("filter");
        let mut s = PrefilterState::new(f, &[0.0]).expect("state");
        let e = s.step_rk4(&[1.0], 0.5).expect_err("dt = 0.5 diverges");
        assert!(e.to_string().contains("use dt <="), "{e}");
        let max = rk4_max_stable_dt(&f);
        assert!(max > 0.1 && max < 0.5, "{max}");
        s.step_rk4(&[1.0], 0.9 * max).expect("stable step");
        assert!(rk4_growth(&f, 1e-3) < 1.0);
    }
}
