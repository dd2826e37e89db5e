//! Where exact orthogonal self-motion coordinates exist: the *twist* of the distribution
//! Δ = span(A Jᵀ) at a configuration, and a survey of it over many configurations.
//!
//! **Why.** Coordinates ξ = φ(q) with J A Nᵀ = 0 (N = ∂φ/∂q, A = M⁻¹ for dynamic decoupling
//! or I for kinematic decoupling) have level sets whose tangent spaces are ker N =
//! span(A Jᵀ): the m columns of A Jᵀ must be tangent to the level sets of φ. By Frobenius'
//! theorem (thesis Thm. 1) such level sets exist — locally — if and only if Δ is
//! *involutive*: the Lie bracket of any two fields in Δ stays in Δ.
//!
//! * m = 1: Δ is one-dimensional and always involutive; exact coordinates exist locally
//!   (they are constant along the flow of A Jᵀ).
//! * m ≥ 2: Δ is involutive only for special robots (a Cartesian gantry, say); generically
//!   not — a 3-DoF arm with task xy, a 7-DoF arm with a pose task. The thesis's existence
//!   argument (sec. 4.2.1, Observation 3) applies Frobenius to the tangent spaces of the
//!   self-motion manifolds, ker J — the distribution of f's level sets, which is always
//!   involutive — not to span(A Jᵀ), the distribution of φ's level sets. Where Δ is not
//!   involutive no φ has J A Nᵀ = 0 on an open set: a learned model's residual angle has a
//!   floor that no training removes, and feedback alone cannot decouple (the projected
//!   controller or the null-space projector keep the task decoupled instead).
//!
//! **The measure.** With X₁ … X_m an orthonormal frame of Δ in the metric B = A⁻¹ (the
//! kinetic-energy metric M for A = M⁻¹): U = A Jᵀ, G = Uᵀ B U = J A Jᵀ = L Lᵀ (Cholesky,
//! smooth in q), X = U L⁻ᵀ, the twist is
//!
//! ```text
//! twist(q) = max_{i<j} ‖ (I − X Xᵀ B) [Xᵢ, Xⱼ] ‖_B,   [Xᵢ, Xⱼ] = (∂Xⱼ/∂q) Xᵢ − (∂Xᵢ/∂q) Xⱼ,
//! ```
//!
//! the largest B-norm of the part of a bracket normal to Δ. It does not depend on the frame
//! (the normal part of a bracket is tensorial) and is 0 exactly where Δ is involutive.
//! Physically: a small loop of area S traced inside Δ ends a distance ≈ twist · S off the
//! leaf it started on (lengths in the metric B: radians for A = I, √(kg·m²)·rad — kinetic
//! energy — for A = M⁻¹, so the two metrics' figures are not comparable with each other).
//! For m = 2 in three joints and A = I it is |n · (∇ × n)| of the unit normal n of Δ — the
//! classical condition for a field of planes to be integrable (the tests check the two
//! against each other).
//!
//! The derivatives ∂Xᵢ/∂q come from central differences of the frame with step [`H`] (J and
//! M by the robot's own algorithms), so a value ≲ 1e-7 means "involutive, up to the
//! difference quotient"; [`INVOLUTIVE_TOL`] is the verdict's threshold.
//!
//! ```
//! use osmc_core::{PlanarChain, Task, coords::Metric, integrability};
//! let arm = PlanarChain::thesis(3)?;
//! let q = [0.3, 0.9, -0.7, 0.2, 1.1, 0.5]; // two configurations, row-major
//! let x = integrability::survey(&arm, &Task::parse("x")?, Metric::InverseMass, &q)?;
//! assert!(x.involutive && x.max == 0.0); // one task coordinate: always
//! let xy = integrability::survey(&arm, &Task::parse("xy")?, Metric::Identity, &q)?;
//! assert!(!xy.involutive && xy.median > 0.1);
//! # Ok::<(), osmc_core::OsmcError>(())
//! ```

use crate::coords::Metric;
use crate::error::{OsmcError, Result, check_vec};
use crate::linalg::symmetric_eigen::SymmetricEigen;
use crate::linalg::{cholesky_in_place, cholesky_solve_in_place};
use crate::robot::{RobotData, RobotModel, TaskRows, TaskSpace};
use crate::task::Task;
use nalgebra::DMatrix;

/// Central-difference step (rad, or m for a prismatic joint) of the Lie brackets.
pub const H: f64 = 1e-6;

/// Twist at or below which Δ counts as involutive: the difference quotient's error of a
/// bracket of O(1) fields with [`H`] = 1e-6 is ≈ 1e-9 – 1e-8.
pub const INVOLUTIVE_TOL: f64 = 1e-6;

/// Smallest σ_min(J) at which the twist is evaluated: below it J is (numerically) rank
/// deficient, Δ has no m-dimensional frame, and [`twist`] refuses the configuration
/// ([`OsmcError::Singular`]). Sample with a larger threshold (the survey's callers use 1e-3).
pub const MIN_SIGMA: f64 = 1e-9;

/// What to use where exact orthogonal coordinates exist ([`IntegrabilityReport::recommendation`]).
pub const RECOMMEND_INVOLUTIVE: &str = "exact orthogonal coordinates exist: train a model and use the augmented impedance (augmented_impedance) or projected_osmc with projection off";

/// What to use where they do not ([`IntegrabilityReport::recommendation`]).
pub const RECOMMEND_NOT_INVOLUTIVE: &str = "no exact orthogonal coordinates: use projected_osmc (learned or swivel coordinates; the projector keeps the task decoupled) or the null-space projector (nullspace)";

/// The preallocated buffers of [`twist`] for one robot and one task dimension m: made once,
/// after which [`twist`] allocates nothing.
#[derive(Debug, Clone)]
pub struct IntegrabilityWorkspace<R: RobotModel> {
    robot: R::Workspace,
    n: usize,
    m: usize,
    /// The task Jacobian (m × n).
    j: DMatrix<f64>,
    /// M(q), then its Cholesky factor.
    chol: DMatrix<f64>,
    /// The metric B = M at the configuration itself (A = M⁻¹).
    metric: DMatrix<f64>,
    /// U = A Jᵀ (n × m).
    u: DMatrix<f64>,
    /// G = J A Jᵀ, then its Cholesky factor L (m × m).
    gram: DMatrix<f64>,
    /// The frame X at the configuration (n × m).
    x: DMatrix<f64>,
    /// The frames at q ± H e_k (n × m each).
    x_plus: DMatrix<f64>,
    x_minus: DMatrix<f64>,
    /// The brackets [Xᵢ, Xⱼ], one column per pair i < j (n × m(m−1)/2).
    brackets: DMatrix<f64>,
    /// The displaced configuration.
    q: Vec<f64>,
    /// Row and vector scratch (max(n, m) entries each).
    row: Vec<f64>,
    bx: Vec<f64>,
    coef: Vec<f64>,
    normal: Vec<f64>,
    /// J Jᵀ and the eigen solver of σ_min(J) (m × m).
    sigma_gram: DMatrix<f64>,
    eigen: SymmetricEigen,
}

impl<R: RobotModel> IntegrabilityWorkspace<R> {
    /// The buffers for `robot` and a task of `task.dim()` coordinates.
    pub fn new(robot: &R, task: &impl TaskSpace) -> Self {
        let n = robot.dof();
        let m = task.dim();
        let pairs = m * m.saturating_sub(1) / 2;
        IntegrabilityWorkspace {
            robot: robot.workspace(),
            n,
            m,
            j: DMatrix::zeros(m, n),
            chol: DMatrix::zeros(n, n),
            metric: DMatrix::zeros(n, n),
            u: DMatrix::zeros(n, m),
            gram: DMatrix::zeros(m, m),
            x: DMatrix::zeros(n, m),
            x_plus: DMatrix::zeros(n, m),
            x_minus: DMatrix::zeros(n, m),
            brackets: DMatrix::zeros(n, pairs),
            q: vec![0.0; n],
            row: vec![0.0; n.max(m)],
            bx: vec![0.0; n],
            coef: vec![0.0; m],
            normal: vec![0.0; n],
            sigma_gram: DMatrix::zeros(m, m),
            eigen: SymmetricEigen::new(m),
        }
    }
}

/// Which of the frame's buffers [`frame`] writes.
#[derive(Clone, Copy)]
enum Slot {
    Centre,
    Plus,
    Minus,
}

/// The B-orthonormal frame X = U L⁻ᵀ of span(A Jᵀ) at `ws.q` into the buffer `slot`; at the
/// centre also σ_min(J) (refused below [`MIN_SIGMA`]) and the metric B = M.
fn frame<R: RobotModel>(
    robot: &R,
    ws: &mut IntegrabilityWorkspace<R>,
    task: &TaskRows,
    metric: Metric,
    slot: Slot,
) -> Result<()> {
    let (n, m) = (ws.n, ws.m);
    robot.stage_positions(&mut ws.robot, &ws.q);
    {
        let full = ws.robot.jacobian();
        for i in 0..m {
            let r = task.pose_row(i);
            for c in 0..n {
                ws.j[(i, c)] = full[(r, c)];
            }
        }
    }
    crate::error::check_finite("task Jacobian J(q)", ws.j.as_slice())?;
    if let Slot::Centre = slot {
        let sigma = crate::linalg::singular::sigma_min(&ws.j, &mut ws.sigma_gram, &mut ws.eigen)?;
        if sigma < MIN_SIGMA {
            return Err(OsmcError::Singular {
                what: "task Jacobian J(q)".into(),
                sigma_min: sigma,
                threshold: MIN_SIGMA,
            });
        }
    }
    // U = A Jᵀ: the columns of Jᵀ, solved with M for A = M⁻¹. DMatrix is column-major, so
    // column i of U is the slice [i n, (i + 1) n).
    for i in 0..m {
        for c in 0..n {
            ws.u[(c, i)] = ws.j[(i, c)];
        }
    }
    if metric == Metric::InverseMass {
        robot.stage_mass(&mut ws.robot);
        ws.chol.copy_from(ws.robot.mass());
        if let Slot::Centre = slot {
            ws.metric.copy_from(&ws.chol);
        }
        if !cholesky_in_place(&mut ws.chol) {
            return Err(OsmcError::NotPositiveDefinite {
                what: "M(q)".into(),
            });
        }
        let u = ws.u.as_mut_slice();
        for i in 0..m {
            cholesky_solve_in_place(&ws.chol, &mut u[i * n..(i + 1) * n]);
        }
    }
    // G = Uᵀ B U = J A Jᵀ = J U (for either metric), G = L Lᵀ.
    for a in 0..m {
        for b in 0..m {
            let mut s = 0.0;
            for c in 0..n {
                s += ws.j[(a, c)] * ws.u[(c, b)];
            }
            ws.gram[(a, b)] = s;
        }
    }
    if !cholesky_in_place(&mut ws.gram) {
        return Err(OsmcError::Singular {
            what: "J A Jᵀ (the Gram matrix of span(A Jᵀ))".into(),
            sigma_min: 0.0,
            threshold: MIN_SIGMA,
        });
    }
    // X = U L⁻ᵀ, row by row: L xᵣᵀ = uᵣᵀ (forward substitution).
    let out = match slot {
        Slot::Centre => &mut ws.x,
        Slot::Plus => &mut ws.x_plus,
        Slot::Minus => &mut ws.x_minus,
    };
    for r in 0..n {
        for i in 0..m {
            let mut s = ws.u[(r, i)];
            for k in 0..i {
                s -= ws.gram[(i, k)] * ws.row[k];
            }
            ws.row[i] = s / ws.gram[(i, i)];
        }
        for i in 0..m {
            out[(r, i)] = ws.row[i];
        }
    }
    Ok(())
}

/// y = B v for the metric B (M at the centre for A = M⁻¹, I for A = I).
fn metric_times(metric: Metric, b: &DMatrix<f64>, v: &[f64], y: &mut [f64]) {
    match metric {
        Metric::Identity => y.copy_from_slice(v),
        Metric::InverseMass => crate::linalg::dense::mat_vec(b, v, y),
    }
}

/// The twist of Δ = span(A Jᵀ) at q (see the module docs): the largest B-norm (B = A⁻¹) of
/// the part of a Lie bracket [Xᵢ, Xⱼ] of a B-orthonormal frame normal to Δ; 0 exactly where
/// Δ is involutive, and 0 for m = 1. Allocation-free once `ws` exists.
///
/// Errors: `ws` made for another robot or task dimension, q of the wrong length or not
/// finite (`DimensionMismatch`, `NonFinite`), J (nearly) rank deficient at q (`Singular`,
/// σ_min(J) below [`MIN_SIGMA`]), M not positive definite (`NotPositiveDefinite`).
pub fn twist<R: RobotModel>(
    robot: &R,
    ws: &mut IntegrabilityWorkspace<R>,
    task: &TaskRows,
    q: &[f64],
    metric: Metric,
) -> Result<f64> {
    let n = robot.dof();
    if ws.n != n {
        return Err(OsmcError::dim("integrability workspace (joints)", n, ws.n));
    }
    if ws.m != task.dim() {
        return Err(OsmcError::dim(
            "integrability workspace (task coordinates)",
            task.dim(),
            ws.m,
        ));
    }
    robot.check_workspace(&ws.robot)?;
    check_vec("q", q, n)?;
    let m = ws.m;
    ws.q.copy_from_slice(q);
    frame(robot, ws, task, metric, Slot::Centre)?;
    if m < 2 {
        return Ok(0.0);
    }
    // [Xᵢ, Xⱼ] = Σ_k (∂Xⱼ/∂q_k Xᵢ[k] − ∂Xᵢ/∂q_k Xⱼ[k]), one column per pair.
    ws.brackets.fill(0.0);
    for k in 0..n {
        ws.q[k] = q[k] + H;
        frame(robot, ws, task, metric, Slot::Plus)?;
        ws.q[k] = q[k] - H;
        frame(robot, ws, task, metric, Slot::Minus)?;
        ws.q[k] = q[k];
        let mut p = 0;
        for i in 0..m {
            for j in (i + 1)..m {
                let (xi, xj) = (ws.x[(k, i)], ws.x[(k, j)]);
                for r in 0..n {
                    let dxj = (ws.x_plus[(r, j)] - ws.x_minus[(r, j)]) / (2.0 * H);
                    let dxi = (ws.x_plus[(r, i)] - ws.x_minus[(r, i)]) / (2.0 * H);
                    ws.brackets[(r, p)] += dxj * xi - dxi * xj;
                }
                p += 1;
            }
        }
    }
    let mut worst: f64 = 0.0;
    for p in 0..ws.brackets.ncols() {
        // normal = β − X (Xᵀ B β), its B-norm.
        let beta = &ws.brackets.as_slice()[p * n..(p + 1) * n];
        metric_times(metric, &ws.metric, beta, &mut ws.bx);
        for i in 0..m {
            ws.coef[i] = (0..n).map(|r| ws.x[(r, i)] * ws.bx[r]).sum();
        }
        for r in 0..n {
            ws.normal[r] = beta[r] - (0..m).map(|i| ws.x[(r, i)] * ws.coef[i]).sum::<f64>();
        }
        metric_times(metric, &ws.metric, &ws.normal, &mut ws.bx);
        let sq: f64 = ws.normal.iter().zip(&ws.bx).map(|(a, b)| a * b).sum();
        worst = worst.max(sq.max(0.0).sqrt());
    }
    Ok(worst)
}

/// The twist of span(A Jᵀ) over many configurations and what it means for the controller.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct IntegrabilityReport {
    /// The task, as a task string (`"pose"`, `"xy"`, …).
    pub task: String,
    /// A: `"inverse_mass"` (M⁻¹) or `"identity"`.
    pub metric: Metric,
    /// The number of configurations.
    pub samples: usize,
    /// Median twist.
    pub median: f64,
    /// 95th percentile (linear interpolation between order statistics, as NumPy's default).
    pub p95: f64,
    /// Largest twist.
    pub max: f64,
    /// `max <= INVOLUTIVE_TOL`: exact orthogonal coordinates exist locally everywhere sampled.
    pub involutive: bool,
    /// Which controller to use ([`RECOMMEND_INVOLUTIVE`] or [`RECOMMEND_NOT_INVOLUTIVE`]).
    pub recommendation: &'static str,
}

impl IntegrabilityReport {
    /// The verdict in words.
    pub fn verdict(&self) -> &'static str {
        if self.involutive {
            "involutive: exact orthogonal coordinates exist locally"
        } else {
            "not involutive: no exact orthogonal coordinates (a learned model's angle has a floor)"
        }
    }
}

/// The p-quantile of sorted values, linear between order statistics (NumPy's default,
/// Hyndman–Fan type 7): every median and p95 the library prints is this one, so a CLI's
/// figure and the same statistic of its table in NumPy agree. `sorted` is not empty.
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// Names configuration `i` in an error from [`twist`].
fn at_configuration(e: OsmcError, i: usize) -> OsmcError {
    let here = |what: String| format!("{what} at configuration {i}");
    match e {
        OsmcError::Singular {
            what,
            sigma_min,
            threshold,
        } => OsmcError::Singular {
            what: here(what),
            sigma_min,
            threshold,
        },
        OsmcError::NotPositiveDefinite { what } => {
            OsmcError::NotPositiveDefinite { what: here(what) }
        }
        OsmcError::NonFinite { what, index, value } => OsmcError::NonFinite {
            what: if what == "q" {
                format!("configurations[{i}]")
            } else {
                here(what)
            },
            index,
            value,
        },
        other => other,
    }
}

/// The twist of span(A Jᵀ) at every configuration of `configurations` (row-major,
/// k × n, e.g. from [`crate::sampling::sample_configurations`]), summarised: median, p95,
/// max, the verdict (`max <= INVOLUTIVE_TOL`) and the recommended controller. One workspace
/// for the whole survey.
///
/// Errors: a task the robot cannot control (`InvalidTask`), no configurations or a length
/// that is not a multiple of n (`DimensionMismatch`), and [`twist`]'s errors naming the
/// configuration (0-based), e.g. "task Jacobian J(q) at configuration 3 is singular".
pub fn survey<R: RobotModel>(
    robot: &R,
    task: &Task,
    metric: Metric,
    configurations: &[f64],
) -> Result<IntegrabilityReport> {
    let rows = robot.task_rows(task)?;
    let n = robot.dof();
    if configurations.is_empty() || !configurations.len().is_multiple_of(n) {
        return Err(OsmcError::dim(
            "configurations",
            format!("(k, {n}) with k >= 1, row-major"),
            format!("{} numbers", configurations.len()),
        ));
    }
    let mut ws = IntegrabilityWorkspace::new(robot, &rows);
    let mut values = Vec::with_capacity(configurations.len() / n);
    for (i, q) in configurations.chunks_exact(n).enumerate() {
        values.push(twist(robot, &mut ws, &rows, q, metric).map_err(|e| at_configuration(e, i))?);
    }
    values.sort_by(f64::total_cmp);
    let max = values[values.len() - 1];
    let involutive = max <= INVOLUTIVE_TOL;
    Ok(IntegrabilityReport {
        task: task.to_string(),
        metric,
        samples: values.len(),
        median: quantile(&values, 0.5),
        p95: quantile(&values, 0.95),
        max,
        involutive,
        recommendation: if involutive {
            RECOMMEND_INVOLUTIVE
        } else {
            RECOMMEND_NOT_INVOLUTIVE
        },
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::PlanarChain;
    use crate::sampling::{SamplingOptions, sample_configurations};
    use crate::spatial::SpatialChain;

    fn thesis3() -> PlanarChain {
        PlanarChain::thesis(3).expect("chain")
    }

    fn sampled<R: RobotModel>(robot: &R, task: &str, count: usize, seed: u64) -> Vec<f64> {
        let mut opts = SamplingOptions::new(count);
        opts.threshold = 1e-2;
        opts.seed = seed;
        sample_configurations(robot, &Task::parse(task).expect("task"), &opts).expect("samples")
    }

    #[test]
    fn one_task_coordinate_has_no_twist() {
        let arm = thesis3();
        let qs = sampled(&arm, "x", 5, 1);
        for metric in [Metric::InverseMass, Metric::Identity] {
            let r = survey(&arm, &Task::parse("x").expect("task"), metric, &qs).expect("survey");
            assert!(r.max <= 1e-7 && r.involutive, "{r:?}");
            assert_eq!(r.samples, 5);
            assert_eq!(r.recommendation, RECOMMEND_INVOLUTIVE);
        }
    }

    /// The unit normal n = (∇x × ∇y)/|·| of span(Jᵀ) for the planar 3-link and task xy.
    fn unit_normal(arm: &PlanarChain, q: &[f64]) -> [f64; 3] {
        let mut ws = arm.workspace();
        let j = arm.pose_jacobian(&mut ws, q).expect("J");
        let (a, b) = (
            [j[(0, 0)], j[(0, 1)], j[(0, 2)]],
            [j[(1, 0)], j[(1, 1)], j[(1, 2)]],
        );
        let v = [
            a[1] * b[2] - a[2] * b[1],
            a[2] * b[0] - a[0] * b[2],
            a[0] * b[1] - a[1] * b[0],
        ];
        let s = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        v.map(|x| x / s)
    }

    /// A = I, m = 2 in three joints: the twist is |n · (∇ × n)|, the classical
    /// integrability condition of a field of planes, here by differences of n itself.
    #[test]
    fn twist_is_n_dot_curl_n_for_planes_in_three_joints() {
        let arm = thesis3();
        let task = Task::parse("xy").expect("task");
        let rows = arm.task_rows(&task).expect("rows");
        let mut ws = IntegrabilityWorkspace::new(&arm, &rows);
        let qs = sampled(&arm, "xy", 6, 4);
        for q in qs.chunks_exact(3) {
            let mut d = [[0.0; 3]; 3]; // d[i][k] = ∂n_i/∂q_k
            for k in 0..3 {
                let (mut p, mut m) = ([q[0], q[1], q[2]], [q[0], q[1], q[2]]);
                p[k] += H;
                m[k] -= H;
                let (np, nm) = (unit_normal(&arm, &p), unit_normal(&arm, &m));
                for i in 0..3 {
                    d[i][k] = (np[i] - nm[i]) / (2.0 * H);
                }
            }
            let curl = [d[2][1] - d[1][2], d[0][2] - d[2][0], d[1][0] - d[0][1]];
            let n = unit_normal(&arm, q);
            let want = (n[0] * curl[0] + n[1] * curl[1] + n[2] * curl[2]).abs();
            let got = twist(&arm, &mut ws, &rows, q, Metric::Identity).expect("twist");
            assert!(
                want > 0.01,
                "a configuration without twist tests nothing: {q:?}"
            );
            assert!(
                (got - want).abs() < 1e-6,
                "q {q:?}: twist {got}, n·curl n {want}"
            );
        }
    }

    fn panda() -> SpatialChain {
        let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/urdf");
        crate::spatial::urdf::load_spatial_urdf(&root.join("panda.urdf"), Some("panda_hand_tcp"))
            .expect("panda")
    }

    #[test]
    fn the_panda_pose_task_is_not_involutive() {
        let arm = panda();
        let mut opts = SamplingOptions::new(4);
        opts.threshold = 1e-3;
        opts.seed = 5;
        opts.bounds = Some(
            arm.limits()
                .iter()
                .map(|l| l.map_or([-3.0, 3.0], |(a, b)| [a, b]))
                .collect(),
        );
        let task = Task::parse("pose").expect("task");
        let qs = sample_configurations(&arm, &task, &opts).expect("samples");
        let rows = arm.task_rows(&task).expect("rows");
        let mut ws = IntegrabilityWorkspace::new(&arm, &rows);
        for metric in [Metric::InverseMass, Metric::Identity] {
            for q in qs.chunks_exact(7) {
                let t = twist(&arm, &mut ws, &rows, q, metric).expect("twist");
                assert!(t > 0.3, "{metric:?} at {q:?}: twist {t}");
            }
            let r = survey(&arm, &task, metric, &qs).expect("survey");
            assert!(!r.involutive && r.task == "pose", "{r:?}");
            assert_eq!(r.recommendation, RECOMMEND_NOT_INVOLUTIVE);
        }
    }

    #[test]
    fn bad_input_is_refused_with_its_numbers() {
        let arm = thesis3();
        let xy = Task::parse("xy").expect("task");
        let e = survey(
            &arm,
            &Task::parse("xyz").expect("task"),
            Metric::Identity,
            &[0.1; 3],
        )
        .expect_err("no z");
        assert!(matches!(e, OsmcError::InvalidTask { .. }), "{e}");
        let e = survey(&arm, &xy, Metric::Identity, &[0.1; 4]).expect_err("4 numbers");
        assert!(e.to_string().contains("4 numbers"), "{e}");
        assert!(survey(&arm, &xy, Metric::Identity, &[]).is_err());
        // Stretched straight out (q = 0) ∂x/∂q = 0: J is singular at configuration 1.
        let qs = [0.3, 0.9, -0.7, 0.0, 0.0, 0.0];
        let e = survey(&arm, &xy, Metric::InverseMass, &qs).expect_err("singular");
        assert!(
            matches!(&e, OsmcError::Singular { what, .. } if what.contains("configuration 1")),
            "{e}"
        );
        let e = survey(&arm, &xy, Metric::Identity, &[0.3, f64::NAN, 0.1]).expect_err("NaN");
        assert!(e.to_string().contains("configurations[0][1]"), "{e}");
        let rows = arm.task_rows(&xy).expect("rows");
        let x_rows = arm.task_rows(&Task::parse("x").expect("x")).expect("rows");
        let mut ws = IntegrabilityWorkspace::new(&arm, &x_rows);
        let e = twist(&arm, &mut ws, &rows, &[0.3, 0.9, -0.7], Metric::Identity)
            .expect_err("workspace for m = 1");
        assert!(e.to_string().contains("task coordinates"), "{e}");
    }

    #[test]
    fn the_summary_uses_numpy_percentiles() {
        let v = [0.0, 1.0, 2.0, 3.0, 10.0];
        assert_eq!(quantile(&v, 0.5), 2.0);
        assert!((quantile(&v, 0.95) - 8.6).abs() < 1e-12); // numpy.percentile(v, 95)
        assert_eq!(quantile(&[4.0], 0.95), 4.0);
    }
}
