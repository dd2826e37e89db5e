//! Type-erased self-motion coordinates: [`DynCoords`] implements the core's
//! [`SelfMotionCoordinates`] for any coordinate function chosen at run time (a trained
//! model or an analytic one), so the core's generic controllers can be instantiated once
//! with `C = DynCoords`. The workspace is a boxed `Any` downcast on every call (cheap
//! against a network evaluation).

use nalgebra::DMatrix;
use osmc_core::coords::SelfMotionCoordinates;
use osmc_core::{OsmcError, Result};
use std::any::Any;
use std::sync::Arc;

/// Object-safe mirror of [`SelfMotionCoordinates`].
pub trait ErasedCoordinates: Send + Sync {
    /// n.
    fn input_dim(&self) -> usize;
    /// r.
    fn output_dim(&self) -> usize;
    /// A fresh workspace.
    fn workspace(&self) -> Box<dyn Any + Send>;
    /// ξ.
    fn value(&self, ws: &mut dyn Any, q: &[f64], phi: &mut [f64]) -> Result<()>;
    /// ξ and N.
    fn value_and_jacobian(
        &self,
        ws: &mut dyn Any,
        q: &[f64],
        phi: &mut [f64],
        jac: &mut DMatrix<f64>,
    ) -> Result<()>;
    /// Ṅ q̇.
    fn jacobian_dot_times(
        &self,
        ws: &mut dyn Any,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<()>;
}

fn wrong_workspace() -> OsmcError {
    OsmcError::DimensionMismatch {
        what: "coordinate workspace".into(),
        expected: "the workspace made by these coordinates".into(),
        got: "another type".into(),
    }
}

impl<C> ErasedCoordinates for C
where
    C: SelfMotionCoordinates + Send + Sync,
    C::Workspace: Send + 'static,
{
    fn input_dim(&self) -> usize {
        SelfMotionCoordinates::input_dim(self)
    }
    fn output_dim(&self) -> usize {
        SelfMotionCoordinates::output_dim(self)
    }
    fn workspace(&self) -> Box<dyn Any + Send> {
        Box::new(SelfMotionCoordinates::workspace(self))
    }
    fn value(&self, ws: &mut dyn Any, q: &[f64], phi: &mut [f64]) -> Result<()> {
        let ws = ws
            .downcast_mut::<C::Workspace>()
            .ok_or_else(wrong_workspace)?;
        SelfMotionCoordinates::value(self, ws, q, phi)
    }
    fn value_and_jacobian(
        &self,
        ws: &mut dyn Any,
        q: &[f64],
        phi: &mut [f64],
        jac: &mut DMatrix<f64>,
    ) -> Result<()> {
        let ws = ws
            .downcast_mut::<C::Workspace>()
            .ok_or_else(wrong_workspace)?;
        SelfMotionCoordinates::value_and_jacobian(self, ws, q, phi, jac)
    }
    fn jacobian_dot_times(
        &self,
        ws: &mut dyn Any,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        let ws = ws
            .downcast_mut::<C::Workspace>()
            .ok_or_else(wrong_workspace)?;
        SelfMotionCoordinates::jacobian_dot_times(self, ws, q, qd, out)
    }
}

/// Coordinates chosen at run time, cheap to clone (shared).
#[derive(Clone)]
pub struct DynCoords {
    inner: Arc<dyn ErasedCoordinates>,
    label: String,
}

impl std::fmt::Debug for DynCoords {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("DynCoords")
            .field("label", &self.label)
            .finish()
    }
}

impl DynCoords {
    /// Wraps concrete coordinates; `label` describes them in logs.
    pub fn new<C>(coords: C, label: impl Into<String>) -> Self
    where
        C: SelfMotionCoordinates + Send + Sync + 'static,
        C::Workspace: Send + 'static,
    {
        DynCoords {
            inner: Arc::new(coords),
            label: label.into(),
        }
    }

    /// The description given at construction.
    pub fn label(&self) -> &str {
        &self.label
    }
}

impl SelfMotionCoordinates for DynCoords {
    type Workspace = Box<dyn Any + Send>;
    fn input_dim(&self) -> usize {
        self.inner.input_dim()
    }
    fn output_dim(&self) -> usize {
        self.inner.output_dim()
    }
    fn workspace(&self) -> Self::Workspace {
        self.inner.workspace()
    }
    fn value(&self, ws: &mut Self::Workspace, q: &[f64], phi: &mut [f64]) -> Result<()> {
        self.inner.value(ws.as_mut(), q, phi)
    }
    fn value_and_jacobian(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        phi: &mut [f64],
        jac: &mut DMatrix<f64>,
    ) -> Result<()> {
        self.inner.value_and_jacobian(ws.as_mut(), q, phi, jac)
    }
    fn jacobian_dot_times(
        &self,
        ws: &mut Self::Workspace,
        q: &[f64],
        qd: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        self.inner.jacobian_dot_times(ws.as_mut(), q, qd, out)
    }
}
