//! The time each torque callback took, as a distribution: recorded into a buffer sized for the
//! run before it starts (no allocation in the loop), summarised at the end as percentiles.

use serde::Serialize;

/// Callback durations of one run (ns).
#[derive(Debug, Clone)]
pub struct CallbackTimes {
    ns: Vec<u32>,
}

/// The percentiles of a run's callback times (µs).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct TimingSummary {
    /// Callbacks timed.
    pub count: usize,
    /// Median (µs).
    pub p50_us: f64,
    /// 99th percentile (µs).
    pub p99_us: f64,
    /// 99.9th percentile (µs).
    pub p999_us: f64,
    /// Longest (µs).
    pub max_us: f64,
}

impl CallbackTimes {
    /// Room for `capacity` callbacks; more are dropped (counted in none of the percentiles).
    pub fn with_capacity(capacity: usize) -> Self {
        CallbackTimes {
            ns: Vec::with_capacity(capacity),
        }
    }

    /// Records one callback's duration (no allocation while there is room).
    pub fn push(&mut self, d: std::time::Duration) {
        if self.ns.len() < self.ns.capacity() {
            self.ns
                .push(u32::try_from(d.as_nanos()).unwrap_or(u32::MAX));
        }
    }

    /// The recorded durations (ns), in callback order.
    pub fn as_nanos(&self) -> &[u32] {
        &self.ns
    }

    /// p50, p99, p99.9 and max (nearest rank); None before the first callback.
    pub fn summary(&self) -> Option<TimingSummary> {
        if self.ns.is_empty() {
            return None;
        }
        let mut sorted = self.ns.clone();
        sorted.sort_unstable();
        let rank = |p: f64| {
            let k = ((p * sorted.len() as f64).ceil() as usize).clamp(1, sorted.len());
            f64::from(sorted[k - 1]) * 1e-3
        };
        Some(TimingSummary {
            count: sorted.len(),
            p50_us: rank(0.5),
            p99_us: rank(0.99),
            p999_us: rank(0.999),
            max_us: f64::from(sorted[sorted.len() - 1]) * 1e-3,
        })
    }
}

impl std::fmt::Display for TimingSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "callback time over {} callbacks: p50 {:.1} µs, p99 {:.1} µs, p99.9 {:.1} µs, max {:.1} µs",
            self.count, self.p50_us, self.p99_us, self.p999_us, self.max_us
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Duration;

    #[test]
    fn nearest_rank_percentiles() {
        let mut t = CallbackTimes::with_capacity(1000);
        assert!(t.summary().is_none());
        for k in 1..=1000u64 {
            t.push(Duration::from_nanos(k * 1000));
        }
        t.push(Duration::from_secs(1)); // beyond the capacity: dropped
        let s = t.summary().expect("timed");
        assert_eq!(s.count, 1000);
        assert_eq!(
            (s.p50_us, s.p99_us, s.p999_us, s.max_us),
            (500.0, 990.0, 999.0, 1000.0)
        );
    }
}
