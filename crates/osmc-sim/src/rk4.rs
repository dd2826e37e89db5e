//! Classical fixed-step fourth-order Runge–Kutta (thesis §6.2 uses "an explicit fourth-order
//! Runge-Kutta method \[26\]"), allocation-free after construction.
//!
//! One step of ẏ = F(t, y) with step h:
//! k₁ = F(t, y), k₂ = F(t + h/2, y + h/2 k₁), k₃ = F(t + h/2, y + h/2 k₂), k₄ = F(t + h, y + h k₃),
//! y ← y + h/6 (k₁ + 2k₂ + 2k₃ + k₄). The local error is O(h⁵), the global error O(h⁴).

/// A first-order system ẏ = F(t, y) of fixed dimension.
pub trait OdeSystem {
    /// The error a derivative evaluation may return.
    type Error;
    /// Writes F(t, y) into `dy` (same length as `y`).
    fn derivative(&mut self, t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), Self::Error>;
}

/// Scratch of the RK4 stages for a state of fixed length.
#[derive(Debug, Clone)]
pub struct Rk4 {
    k1: Vec<f64>,
    k2: Vec<f64>,
    k3: Vec<f64>,
    k4: Vec<f64>,
    stage: Vec<f64>,
}

impl Rk4 {
    /// Allocates the stages for states of length `dim`.
    pub fn new(dim: usize) -> Self {
        Rk4 {
            k1: vec![0.0; dim],
            k2: vec![0.0; dim],
            k3: vec![0.0; dim],
            k4: vec![0.0; dim],
            stage: vec![0.0; dim],
        }
    }

    /// Advances `y` from `t` to `t + h` in place. On error `y` is left unchanged.
    pub fn step<S: OdeSystem>(
        &mut self,
        sys: &mut S,
        t: f64,
        h: f64,
        y: &mut [f64],
    ) -> Result<(), S::Error> {
        let n = y.len();
        debug_assert_eq!(n, self.k1.len());
        sys.derivative(t, y, &mut self.k1)?;
        for i in 0..n {
            self.stage[i] = y[i] + 0.5 * h * self.k1[i];
        }
        sys.derivative(t + 0.5 * h, &self.stage, &mut self.k2)?;
        for i in 0..n {
            self.stage[i] = y[i] + 0.5 * h * self.k2[i];
        }
        sys.derivative(t + 0.5 * h, &self.stage, &mut self.k3)?;
        for i in 0..n {
            self.stage[i] = y[i] + h * self.k3[i];
        }
        sys.derivative(t + h, &self.stage, &mut self.k4)?;
        for i in 0..n {
            y[i] += h / 6.0 * (self.k1[i] + 2.0 * self.k2[i] + 2.0 * self.k3[i] + self.k4[i]);
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// ẏ = A y with A = [[0, 1], [−ω², −2ζω]]: a damped oscillator with a closed-form solution.
    struct Oscillator {
        omega: f64,
        zeta: f64,
    }

    impl OdeSystem for Oscillator {
        type Error = ();
        fn derivative(&mut self, _t: f64, y: &[f64], dy: &mut [f64]) -> Result<(), ()> {
            dy[0] = y[1];
            dy[1] = -self.omega * self.omega * y[0] - 2.0 * self.zeta * self.omega * y[1];
            Ok(())
        }
    }

    fn exact(o: &Oscillator, t: f64) -> f64 {
        // y(0) = 1, ẏ(0) = 0, underdamped.
        let wd = o.omega * (1.0 - o.zeta * o.zeta).sqrt();
        let s = o.zeta * o.omega;
        (-s * t).exp() * ((wd * t).cos() + s / wd * (wd * t).sin())
    }

    fn error_with_step(h: f64) -> f64 {
        let mut o = Oscillator {
            omega: 2.0 * std::f64::consts::PI,
            zeta: 0.2,
        };
        let t_end = 2.0;
        let steps = (t_end / h).round() as usize;
        let mut y = [1.0, 0.0];
        let mut rk = Rk4::new(2);
        for k in 0..steps {
            rk.step(&mut o, k as f64 * h, h, &mut y).expect("no error");
        }
        (y[0] - exact(&o, t_end)).abs()
    }

    /// Halving the step must divide the global error by 2⁴ = 16 (within the asymptotic range).
    #[test]
    fn global_error_is_fourth_order() {
        const RATIO_LOW: f64 = 14.0;
        const RATIO_HIGH: f64 = 18.0;
        let e1 = error_with_step(0.02);
        let e2 = error_with_step(0.01);
        let e3 = error_with_step(0.005);
        for (a, b) in [(e1, e2), (e2, e3)] {
            let ratio = a / b;
            assert!(
                (RATIO_LOW..RATIO_HIGH).contains(&ratio),
                "error ratio {ratio} (errors {a:e}, {b:e}) is not ≈ 16"
            );
        }
    }
}
