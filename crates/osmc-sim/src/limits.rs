//! Limits on the size of a run, so that an absurd step or duration is refused up front
//! (naming the limit) instead of running for ever or filling the memory.

/// Most integration steps of one run (duration / step): 10⁸, about a day of wall time for
/// the cheapest loop. `step = 1e-300` or `--duration 1e15` exceed it.
pub const MAX_STEPS: u64 = 100_000_000;

/// Most logged samples a run keeps in memory for its caller (Python's `osmc.simulate`
/// returns them as arrays; the CLI keeps none and streams them to the log): 2·10⁶, a few
/// hundred MB. Longer runs write a log (`out=`) and read it back.
pub const MAX_KEPT_SAMPLES: u64 = 2_000_000;

/// Most runs of one sweep (`osmc sweep --samples`, `osmc.simulate_many(samples=)`): 10⁶.
/// Its table holds ≈ 0.3 kB per run, and a million runs of even the cheapest scenario take
/// hours; `--samples 99999999999` would otherwise ask for terabytes before the first run.
pub const MAX_SWEEP_RUNS: usize = 1_000_000;

/// The number of steps of `duration` at `step`, or why it is refused.
pub fn step_count(duration: f64, step: f64) -> Result<usize, String> {
    let steps = (duration / step).round();
    if duration < step * (1.0 - 1e-9) {
        return Err(format!(
            "{} s is shorter than one step ({} s): nothing would be simulated",
            osmc_core::fmt_num(duration),
            osmc_core::fmt_num(step)
        ));
    }
    if steps.is_nan() || steps > MAX_STEPS as f64 {
        return Err(format!(
            "duration {} s / step {} s = {} steps exceeds the limit of {} steps (osmc_sim::limits::MAX_STEPS)",
            osmc_core::fmt_num(duration),
            osmc_core::fmt_num(step),
            osmc_core::fmt_num(steps),
            osmc_core::fmt_num(MAX_STEPS as f64)
        ));
    }
    // A duration between two step multiples would run to the next one (0.2005 s at 1 ms
    // ran 201 steps, to 0.201 s): refused, as `log.every` is, naming the nearest multiples.
    if ((duration / step) - steps).abs() > STEP_MULTIPLE_TOLERANCE {
        let lo = (duration / step).floor() * step;
        return Err(format!(
            "{} s is not a multiple of the step ({} s); the nearest are {} s and {} s",
            osmc_core::fmt_num(duration),
            osmc_core::fmt_num(step),
            osmc_core::fmt_num(lo),
            osmc_core::fmt_num(lo + step)
        ));
    }
    Ok(steps as usize)
}

/// How far from a whole number of steps (in steps) a duration may be and still count as a
/// multiple of the step: decimal durations such as 0.05 s / 1 ms are 50.000000000000004.
pub const STEP_MULTIPLE_TOLERANCE: f64 = 1e-6;

/// The largest joint speed (rad/s, or m/s for a prismatic joint) a kinematic run may
/// command: far beyond any arm (a Panda's fastest joint is 2.6 rad/s), so a command above it
/// means the first-order loop q̇ = u has diverged — its explicit step is stable only for
/// h·K < 2 — and the run stops saying so, before the jump it would integrate makes J_a
/// singular and takes the blame.
pub const MAX_KINEMATIC_SPEED: f64 = 1e4;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn absurd_step_counts_are_refused_with_the_limit() {
        let e = step_count(1.0, 1e-300).expect_err("1e300 steps");
        assert!(e.contains("MAX_STEPS") && e.contains("e299 steps"), "{e}");
        assert!(step_count(1e15, 1e-3).is_err());
        assert!(step_count(0.0004, 1e-3).is_err());
        let e = step_count(0.2005, 1e-3).expect_err("between two steps");
        assert!(
            e.contains("not a multiple") && e.contains("0.2 s and 0.201 s"),
            "{e}"
        );
        assert_eq!(step_count(0.05, 1e-3), Ok(50));
        assert_eq!(step_count(1.0, 1e-3), Ok(1000));
    }
}
