//! Object-safe access to any [`SelfMotionCoordinates`] together with its workspace, so a
//! scenario can pick the coordinates at run time (a trained model or an analytic one).

use nalgebra::DMatrix;
use osmc_core::Result;
use osmc_core::coords::SelfMotionCoordinates;

/// ξ = φ(q), N(q) and Ṅq̇ of some coordinate function, with its workspace inside.
pub trait Coordinates: Send {
    /// n, the number of joints.
    fn input_dim(&self) -> usize;
    /// r, the number of coordinates.
    fn output_dim(&self) -> usize;
    /// ξ into `xi` (length r) and N into `jac` (r × n).
    fn value_and_jacobian(&mut self, q: &[f64], xi: &mut [f64], jac: &mut DMatrix<f64>) -> Result<()>;
    /// Ṅ(q, q̇) q̇ into `out` (length r).
    fn jacobian_dot_times(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) -> Result<()>;
    /// A short description for logs and listings.
    fn describe(&self) -> String;
}

/// A [`SelfMotionCoordinates`] bundled with its workspace.
pub struct WithWorkspace<C: SelfMotionCoordinates> {
    coords: C,
    ws: C::Workspace,
    label: String,
}

impl<C: SelfMotionCoordinates> std::fmt::Debug for WithWorkspace<C> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("WithWorkspace").field("label", &self.label).finish()
    }
}

impl<C: SelfMotionCoordinates> WithWorkspace<C> {
    /// Makes the workspace of `coords`.
    pub fn new(coords: C, label: impl Into<String>) -> Self {
        let ws = coords.workspace();
        WithWorkspace {
            coords,
            ws,
            label: label.into(),
        }
    }
}

impl<C> Coordinates for WithWorkspace<C>
where
    C: SelfMotionCoordinates + Send,
    C::Workspace: Send,
{
    fn input_dim(&self) -> usize {
        self.coords.input_dim()
    }
    fn output_dim(&self) -> usize {
        self.coords.output_dim()
    }
    fn value_and_jacobian(&mut self, q: &[f64], xi: &mut [f64], jac: &mut DMatrix<f64>) -> Result<()> {
        self.coords.value_and_jacobian(&mut self.ws, q, xi, jac)
    }
    fn jacobian_dot_times(&mut self, q: &[f64], qd: &[f64], out: &mut [f64]) -> Result<()> {
        self.coords.jacobian_dot_times(&mut self.ws, q, qd, out)
    }
    fn describe(&self) -> String {
        self.label.clone()
    }
}
