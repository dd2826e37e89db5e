//! The scalar a trained network is evaluated in ([`Precision`]) and the workspace that
//! runs a network in f32 inside the f64 robot math ([`WidenedWorkspace`]: q rounded in,
//! φ, N and Ṅq̇ widened out, allocation-free).

use crate::coords::SelfMotionCoordinates;
use crate::coords::mlp::{Mlp, MlpScalar, MlpWorkspace};
use crate::error::{OsmcError, Result};
use nalgebra::DMatrix;
use serde::{Deserialize, Serialize};

/// The scalar a trained network is evaluated in, inside the f64 robot math — the one
/// statement of precision: scenario files (`coordinates.precision`) and Python
/// (`Coordinates.load(path, precision=…)`) read it by [`Precision::parse`]'s names.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Precision {
    /// Double precision (the default).
    #[default]
    F64,
    /// The network in f32 — its weights as trained: q (and q̇) rounded to f32 on the way
    /// in, φ, N and the derivatives widened on the way out. The fastest evaluation; φ
    /// carries f32's rounding (|φ| reaches tens on the shipped models, where one ulp is
    /// ≈ 4·10⁻⁶).
    F32,
    /// [`Precision::F32`] with φ in f64: N and the derivatives from the f32 sweeps, φ from
    /// the same f32 weights widened exactly, in the same pass over W
    /// (`mlp/panel/mixed.rs`), as the f64 network computes it. Why: an f32 φ moves the
    /// equilibrium φ(q) = ξ_d by its rounding over σ_min(N) — 1.6·10⁻⁵ rad on the demo —
    /// while derivatives rounded to f32 only perturb the torque (3·10⁻⁷ rad). The widening
    /// costs ≈ 8 µs per evaluation of the 512 × 256 layer (benches/BASELINES.md).
    Mixed,
}

impl Precision {
    /// Every precision, in the order of [`Precision::name`]'s documentation.
    pub const ALL: [Precision; 3] = [Precision::F64, Precision::F32, Precision::Mixed];

    /// `"f64"`, `"f32"` or `"mixed"`.
    pub fn name(self) -> &'static str {
        match self {
            Precision::F64 => "f64",
            Precision::F32 => "f32",
            Precision::Mixed => "mixed",
        }
    }

    /// The precision named `name`; `UnknownName` lists the three.
    pub fn parse(name: &str) -> Result<Self> {
        Precision::ALL
            .into_iter()
            .find(|p| p.name() == name)
            .ok_or_else(|| OsmcError::UnknownName {
                what: "precision".into(),
                got: name.to_string(),
                known: "f64, f32, mixed".into(),
            })
    }
}

/// The scratch of a network in [`Precision::F32`] and [`Precision::Mixed`]: the f32 network workspace and f32 buffers for q,
/// q̇, φ, N and Ṅq̇, so that the rounding in and the widening out allocate nothing.
#[derive(Debug)]
pub struct WidenedWorkspace {
    ws: MlpWorkspace<f32>,
    q: Vec<f32>,
    qd: Vec<f32>,
    phi: Vec<f32>,
    out: Vec<f32>,
    jac: DMatrix<f32>,
    jac_dot: DMatrix<f32>,
    /// q widened back (the f64 value sweep's input: the caller's q, not its f32 rounding).
    q64: Vec<f64>,
}

impl WidenedWorkspace {
    /// With `value64`, φ comes from the f64 value column ([`Precision::Mixed`]).
    pub(crate) fn new(mlp: &Mlp, value64: bool) -> Self {
        let (n, r) = (mlp.input_dim(), mlp.output_dim());
        WidenedWorkspace {
            ws: if value64 {
                mlp.workspace_mixed()
            } else {
                mlp.workspace_in::<f32>()
            },
            q: vec![0.0; n],
            qd: vec![0.0; n],
            phi: vec![0.0; r],
            out: vec![0.0; r],
            jac: DMatrix::zeros(r, n),
            jac_dot: DMatrix::zeros(r, n),
            q64: vec![0.0; n],
        }
    }

    fn round_in<T: MlpScalar>(what: &str, dst: &mut [f32], src: &[T]) -> Result<()> {
        if src.len() != dst.len() {
            return Err(OsmcError::dim(what, dst.len(), src.len()));
        }
        for (d, s) in dst.iter_mut().zip(src) {
            *d = s.widen() as f32;
        }
        Ok(())
    }

    /// q into the f32 buffer and, widened, into the f64 value sweep's input.
    fn load_q<T: MlpScalar>(&mut self, mlp: &Mlp, q: &[T]) -> Result<()> {
        Self::round_in("q", &mut self.q, q)?;
        for (d, s) in self.q64.iter_mut().zip(q) {
            *d = s.widen();
        }
        mlp.load_value_input(&mut self.ws, &self.q64);
        Ok(())
    }

    /// φ of the last evaluation: from the f64 value column when the workspace has one,
    /// else the f32 value widened.
    fn phi_out<T: MlpScalar>(&self, mlp: &Mlp, phi: &mut [T]) -> Result<()> {
        match mlp.mixed_value(&self.ws) {
            Some(v) => {
                if phi.len() != v.len() {
                    return Err(OsmcError::dim("phi", v.len(), phi.len()));
                }
                for (d, &s) in phi.iter_mut().zip(v) {
                    *d = T::cast_f64(s);
                }
                Ok(())
            }
            None => Self::widen_out("phi", phi, &self.phi),
        }
    }

    fn widen_out<T: MlpScalar>(what: &str, dst: &mut [T], src: &[f32]) -> Result<()> {
        if src.len() != dst.len() {
            return Err(OsmcError::dim(what, src.len(), dst.len()));
        }
        for (d, s) in dst.iter_mut().zip(src) {
            *d = T::cast_f64(f64::from(*s));
        }
        Ok(())
    }

    pub(crate) fn value<T: MlpScalar>(&mut self, mlp: &Mlp, q: &[T], phi: &mut [T]) -> Result<()> {
        self.load_q(mlp, q)?;
        SelfMotionCoordinates::<f32>::value(mlp, &mut self.ws, &self.q, &mut self.phi)?;
        self.phi_out(mlp, phi)
    }

    pub(crate) fn value_and_jacobian<T: MlpScalar>(
        &mut self,
        mlp: &Mlp,
        q: &[T],
        phi: &mut [T],
        jac: &mut DMatrix<T>,
    ) -> Result<()> {
        self.load_q(mlp, q)?;
        if jac.shape() != self.jac.shape() {
            return Err(OsmcError::dim(
                "N",
                format!("{:?}", self.jac.shape()),
                format!("{:?}", jac.shape()),
            ));
        }
        SelfMotionCoordinates::<f32>::value_and_jacobian(
            mlp,
            &mut self.ws,
            &self.q,
            &mut self.phi,
            &mut self.jac,
        )?;
        Self::widen_out("N", jac.as_mut_slice(), self.jac.as_slice())?;
        self.phi_out(mlp, phi)
    }

    pub(crate) fn value_jacobian_and_rate<T: MlpScalar>(
        &mut self,
        mlp: &Mlp,
        (q, qd): (&[T], &[T]),
        phi: &mut [T],
        jac: &mut DMatrix<T>,
        jac_dot: &mut DMatrix<T>,
    ) -> Result<()> {
        self.load_q(mlp, q)?;
        Self::round_in("qd", &mut self.qd, qd)?;
        for (what, m) in [("N", &*jac), ("Ndot", &*jac_dot)] {
            if m.shape() != self.jac.shape() {
                return Err(OsmcError::dim(
                    what,
                    format!("{:?}", self.jac.shape()),
                    format!("{:?}", m.shape()),
                ));
            }
        }
        SelfMotionCoordinates::<f32>::value_jacobian_and_rate(
            mlp,
            &mut self.ws,
            &self.q,
            &self.qd,
            &mut self.phi,
            &mut self.jac,
            &mut self.jac_dot,
        )?;
        Self::widen_out("N", jac.as_mut_slice(), self.jac.as_slice())?;
        Self::widen_out("Ndot", jac_dot.as_mut_slice(), self.jac_dot.as_slice())?;
        self.phi_out(mlp, phi)
    }

    pub(crate) fn jacobian_dot_times<T: MlpScalar>(
        &mut self,
        mlp: &Mlp,
        q: &[T],
        qd: &[T],
        out: &mut [T],
    ) -> Result<()> {
        self.load_q(mlp, q)?;
        Self::round_in("qd", &mut self.qd, qd)?;
        SelfMotionCoordinates::<f32>::jacobian_dot_times(
            mlp,
            &mut self.ws,
            &self.q,
            &self.qd,
            &mut self.out,
        )?;
        Self::widen_out("Ndot qd", out, &self.out)
    }
}
