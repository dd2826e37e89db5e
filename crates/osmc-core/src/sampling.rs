//! Rejection sampling of training configurations, thesis Algorithm 1 (ch. 5.2).
//!
//! Draw q uniformly in the box `bounds` (default [−π, π]ⁿ); reject it when the task
//! Jacobian is (nearly) row-rank deficient, σ_min(J(q)) < `threshold`
//! ([`crate::singular`]); keep it when the task coordinates x = f(q) lie in the optional
//! axis-aligned `region`.
//!
//! **Threshold convention.** osmc compares the smallest singular value itself,
//! σ_min ≥ threshold. The thesis's Algorithm 1 tests √σ_min ≥ α (i.e. σ_min ≥ α²; the text
//! around eq. 5.12 says "smaller than α²"); to reproduce a thesis run with α, pass
//! `threshold = α²` (α = 0.2 → 0.04).
//!
//! **Determinism.** Draws are made in fixed chunks of [`SAMPLING_CHUNK`]; chunk c uses its
//! own ChaCha8 stream (seed `seed`, stream c). Chunks are evaluated in parallel (rayon),
//! but the accepted samples are concatenated in chunk order and the first `count` are
//! returned, so the result depends on the seed only — not on the number of threads or on
//! how many chunks were evaluated speculatively.
//!
//! **Termination.** At most `max_draws` draws (default [`default_max_draws`]) are made;
//! if fewer than `count` samples were accepted by then, the result is
//! [`OsmcError::SamplingExhausted`], never an endless loop.

use crate::error::{OsmcError, Result};
use crate::linalg::singular::pose_rows_min_singular_value;
use crate::robot::{RobotModel, TaskSpace};
use crate::task::Task;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Draws per chunk (and per random stream).
pub const SAMPLING_CHUNK: usize = 1024;

/// Most chunks evaluated in one parallel wave.
const MAX_WAVE: usize = 64;

/// The default draw budget for `count` samples: 1000·count + 10⁶.
pub fn default_max_draws(count: usize) -> usize {
    count.saturating_mul(1000).saturating_add(1_000_000)
}

/// Parameters of [`sample_configurations`].
#[derive(Debug, Clone, PartialEq)]
pub struct SamplingOptions {
    /// Number of configurations wanted.
    pub count: usize,
    /// Smallest accepted σ_min(J(q)) (≥ 0); see the module docs for the convention.
    pub threshold: f64,
    /// Joint box [lo, hi] per joint (n entries); `None` = [−π, π]ⁿ.
    pub bounds: Option<Vec<[f64; 2]>>,
    /// Task-space box [lo, hi] per task coordinate (m entries, task order); `None` = all.
    /// Infinite ends are allowed (e.g. [0, ∞] for x ≥ 0).
    pub region: Option<Vec<[f64; 2]>>,
    /// Seed of the random streams.
    pub seed: u64,
    /// Draw budget; `None` = [`default_max_draws`]`(count)`.
    pub max_draws: Option<usize>,
}

impl SamplingOptions {
    /// `count` samples with threshold 0.2, default bounds, no region, seed 0.
    pub fn new(count: usize) -> Self {
        SamplingOptions {
            count,
            threshold: 0.2,
            bounds: None,
            region: None,
            seed: 0,
            max_draws: None,
        }
    }
}

fn check_boxes(what: &str, b: &[[f64; 2]], len: usize, allow_infinite: bool) -> Result<()> {
    if b.len() != len {
        return Err(OsmcError::dim(
            what,
            format!("({len}, 2)"),
            format!("({}, 2)", b.len()),
        ));
    }
    for (i, &[lo, hi]) in b.iter().enumerate() {
        for (j, v) in [lo, hi].into_iter().enumerate() {
            if v.is_nan() || (!allow_infinite && v.is_infinite()) {
                return Err(OsmcError::NonFinite {
                    what: format!("{what}[{i}]"),
                    index: j,
                    value: v,
                });
            }
        }
        if lo > hi {
            return Err(OsmcError::InvalidParameter {
                what: what.into(),
                index: i,
                value: lo,
                reason: format!("lower end {lo} must be <= upper end {hi}"),
            });
        }
    }
    Ok(())
}

/// Thesis Algorithm 1; returns `count` configurations, row-major (count × n).
///
/// ```
/// use osmc_core::{PlanarChain, Task, sampling::{sample_configurations, SamplingOptions}};
/// let chain = PlanarChain::thesis(3)?;
/// let mut opts = SamplingOptions::new(100);
/// opts.region = Some(vec![[0.0, f64::INFINITY], [-0.5, 0.5]]); // x ≥ 0, |y| ≤ 0.5
/// let q = sample_configurations(&chain, &Task::parse("xy")?, &opts)?;
/// assert_eq!(q.len(), 100 * 3);
/// # Ok::<(), osmc_core::OsmcError>(())
/// ```
pub fn sample_configurations<R: RobotModel>(
    chain: &R,
    task: &Task,
    opts: &SamplingOptions,
) -> Result<Vec<f64>> {
    sample_configurations_until(chain, task, opts, &|| false)
}

/// [`sample_configurations`] that asks `stop` between two waves of draws (a fraction of a
/// second apart) and returns [`OsmcError::Interrupted`] once it answers true — the Python
/// binding passes a check for a pending KeyboardInterrupt.
pub fn sample_configurations_until<R: RobotModel>(
    chain: &R,
    task: &Task,
    opts: &SamplingOptions,
    stop: &(dyn Fn() -> bool + Sync),
) -> Result<Vec<f64>> {
    let task = &chain.task_rows(task)?;
    let n = chain.dof();
    let m = task.dim();
    if !(opts.threshold.is_finite()) {
        return Err(OsmcError::NonFinite {
            what: "threshold".into(),
            index: 0,
            value: opts.threshold,
        });
    }
    if opts.threshold < 0.0 {
        return Err(OsmcError::InvalidParameter {
            what: "threshold".into(),
            index: 0,
            value: opts.threshold,
            reason: "must be >= 0".into(),
        });
    }
    let bounds = match &opts.bounds {
        Some(b) => {
            check_boxes("bounds", b, n, false)?;
            b.clone()
        }
        None => vec![[-PI, PI]; n],
    };
    if let Some(r) = &opts.region {
        check_boxes("region", r, m, true)?;
    }
    let max_draws = opts
        .max_draws
        .unwrap_or_else(|| default_max_draws(opts.count));
    let max_chunks = max_draws.div_ceil(SAMPLING_CHUNK);

    // The result must fit in one Vec<f64> (≤ isize::MAX bytes); anything larger is refused
    // up front instead of running (practically) forever.
    let total = opts
        .count
        .checked_mul(n)
        .filter(|t| {
            t.checked_mul(size_of::<f64>())
                .is_some_and(|b| b <= isize::MAX as usize)
        })
        .ok_or_else(|| OsmcError::InvalidParameter {
            what: "count".into(),
            index: 0,
            value: opts.count as f64,
            reason: format!("count × {n} joints does not fit in memory"),
        })?;
    // The whole result is reserved up front (address space only: pages are touched as
    // samples arrive), so a count that cannot fit under the process's memory limit is
    // refused at once with OutOfMemory (Python: MemoryError) instead of aborting later.
    let mut out: Vec<f64> = Vec::new();
    out.try_reserve_exact(total)
        .map_err(|_| OsmcError::OutOfMemory {
            what: format!(
                "sample_configurations: {} configurations × {n} joints",
                opts.count
            ),
            bytes: total * size_of::<f64>(),
        })?;
    let mut chunks_done = 0usize;
    let mut accepted_total = 0usize;
    while out.len() < total {
        if stop() {
            return Err(OsmcError::Interrupted {
                what: "sample_configurations".into(),
            });
        }
        if chunks_done >= max_chunks {
            return Err(OsmcError::SamplingExhausted {
                wanted: opts.count,
                got: out.len() / n,
                draws: chunks_done * SAMPLING_CHUNK,
            });
        }
        let remaining = opts.count - out.len() / n;
        // Estimate the chunks still needed from the acceptance so far (with 25 % slack);
        // this only sets how much work is done speculatively, never the result.
        let rate = if chunks_done == 0 {
            1.0
        } else {
            (accepted_total as f64 / (chunks_done * SAMPLING_CHUNK) as f64).max(1e-4)
        };
        let wanted_chunks =
            ((remaining as f64 / (rate * SAMPLING_CHUNK as f64)) * 1.25).ceil() as usize;
        let wave = wanted_chunks
            .clamp(2, MAX_WAVE)
            .min(max_chunks - chunks_done);
        let results: Vec<Vec<f64>> = (chunks_done..chunks_done + wave)
            .into_par_iter()
            .map(|c| sample_chunk(chain, task, opts, &bounds, c as u64))
            .collect::<Result<_>>()?;
        chunks_done += wave;
        for r in results {
            accepted_total += r.len() / n;
            let need = total - out.len();
            out.extend_from_slice(&r[..need.min(r.len())]);
        }
    }
    Ok(out)
}

/// One chunk of draws from stream `chunk`; returns the accepted configurations.
fn sample_chunk<R: RobotModel, T: TaskSpace>(
    robot: &R,
    task: &T,
    opts: &SamplingOptions,
    bounds: &[[f64; 2]],
    chunk: u64,
) -> Result<Vec<f64>> {
    let n = robot.dof();
    let mut rng = ChaCha8Rng::seed_from_u64(opts.seed);
    rng.set_stream(chunk);
    let mut ws = robot.workspace();
    let mut q = vec![0.0; n];
    let mut pose = vec![0.0; robot.pose_dim()];
    let mut accepted = Vec::new();
    for _ in 0..SAMPLING_CHUNK {
        for (qi, &[lo, hi]) in q.iter_mut().zip(bounds) {
            *qi = lo + (hi - lo) * unit_interval(&mut rng);
        }
        let jac = robot.pose_and_jacobian(&mut ws, &q, &mut pose)?;
        if pose_rows_min_singular_value(jac, task)? < opts.threshold {
            continue;
        }
        if let Some(region) = &opts.region {
            let inside = region.iter().enumerate().all(|(i, &[lo, hi])| {
                let v = pose[task.pose_row(i)];
                v >= lo && v <= hi
            });
            if !inside {
                continue;
            }
        }
        accepted.extend_from_slice(&q);
    }
    Ok(accepted)
}

/// A uniform number in [0, 1) from the top 53 bits (independent of `rand`'s distributions,
/// so the samples stay the same across `rand` versions).
fn unit_interval(rng: &mut ChaCha8Rng) -> f64 {
    (rng.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::linalg::singular::min_singular_value;
    use crate::planar::chain::{PlanarChain, Workspace};
    use crate::planar::kinematics::{forward_kinematics, task_jacobian};
    use crate::task::Task;
    use nalgebra::DMatrix;

    fn thesis3() -> (PlanarChain, Task) {
        (
            PlanarChain::thesis(3).expect("valid"),
            Task::parse("xy").expect("valid"),
        )
    }

    #[test]
    fn samples_pass_their_own_test() {
        let (chain, task) = thesis3();
        let mut opts = SamplingOptions::new(3000);
        opts.region = Some(vec![[0.0, f64::INFINITY], [-0.5, 0.5]]);
        opts.bounds = Some(vec![[-2.0, 2.0], [-3.0, 3.0], [0.0, 3.0]]);
        let qs = sample_configurations(&chain, &task, &opts).expect("enough samples");
        assert_eq!(qs.len(), 3000 * 3);
        let mut ws = Workspace::new(&chain);
        let mut j = DMatrix::zeros(2, 3);
        for q in qs.chunks_exact(3) {
            for (qi, b) in q.iter().zip(opts.bounds.as_ref().expect("set")) {
                assert!(*qi >= b[0] && *qi < b[1]);
            }
            task_jacobian(&chain, &mut ws, q, &task, &mut j).expect("valid q");
            assert!(min_singular_value(&j).expect("2 rows") >= opts.threshold);
            let [x, y, _] = forward_kinematics(&chain, &mut ws, q).expect("valid q");
            assert!(x >= 0.0 && (-0.5..=0.5).contains(&y), "{x} {y}");
        }
    }

    #[test]
    fn exhaustion_is_an_error_not_a_hang() {
        // With a huge threshold nothing passes: SamplingExhausted with the draw count.
        let (chain, task) = thesis3();
        let mut opts = SamplingOptions::new(10);
        opts.threshold = 10.0;
        opts.max_draws = Some(5000);
        let e = sample_configurations(&chain, &task, &opts).expect_err("impossible");
        assert!(
            matches!(e, OsmcError::SamplingExhausted { wanted: 10, got: 0, draws } if draws >= 5000),
            "{e}"
        );
        // A region outside the reach: also exhausted, not a hang.
        let mut opts = SamplingOptions::new(10);
        opts.region = Some(vec![[5.0, 6.0], [-1.0, 1.0]]);
        opts.max_draws = Some(20_000);
        assert!(matches!(
            sample_configurations(&chain, &task, &opts),
            Err(OsmcError::SamplingExhausted { .. })
        ));
    }

    #[test]
    fn deterministic_and_independent_of_thread_count() {
        let (chain, task) = thesis3();
        let mut opts = SamplingOptions::new(5000);
        opts.seed = 42;
        let run = |threads: usize| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .expect("pool")
                .install(|| sample_configurations(&chain, &task, &opts).expect("samples"))
        };
        let a = run(1);
        assert_eq!(a, run(2));
        assert_eq!(a, run(3));
        // A prefix property: fewer samples are the first ones of more samples.
        let mut small = opts.clone();
        small.count = 100;
        assert_eq!(
            &a[..300],
            &sample_configurations(&chain, &task, &small).expect("samples")[..]
        );
        let mut other = opts.clone();
        other.seed = 43;
        assert_ne!(
            a,
            sample_configurations(&chain, &task, &other).expect("samples")
        );
    }

    #[test]
    fn bad_options_name_the_culprit() {
        let (chain, task) = thesis3();
        let mut o = SamplingOptions::new(1);
        o.bounds = Some(vec![[0.0, 1.0]; 2]);
        assert!(
            matches!(sample_configurations(&chain, &task, &o), Err(OsmcError::DimensionMismatch { ref what, .. }) if what == "bounds")
        );
        o.bounds = Some(vec![[0.0, 1.0], [2.0, 1.0], [0.0, 1.0]]);
        assert!(
            matches!(sample_configurations(&chain, &task, &o), Err(OsmcError::InvalidParameter { ref what, index: 1, .. }) if what == "bounds")
        );
        o.bounds = Some(vec![[0.0, f64::INFINITY]; 3]);
        assert!(matches!(
            sample_configurations(&chain, &task, &o),
            Err(OsmcError::NonFinite { .. })
        ));
        let mut o = SamplingOptions::new(1);
        o.region = Some(vec![[0.0, 1.0]; 3]);
        assert!(
            matches!(sample_configurations(&chain, &task, &o), Err(OsmcError::DimensionMismatch { ref what, .. }) if what == "region")
        );
        let mut o = SamplingOptions::new(1);
        o.threshold = -1.0;
        assert!(
            matches!(sample_configurations(&chain, &task, &o), Err(OsmcError::InvalidParameter { ref what, .. }) if what == "threshold")
        );
        o.threshold = f64::NAN;
        assert!(matches!(
            sample_configurations(&chain, &task, &o),
            Err(OsmcError::NonFinite { .. })
        ));
        assert!(
            sample_configurations(&chain, &task, &SamplingOptions::new(0))
                .expect("empty")
                .is_empty()
        );
    }
}
