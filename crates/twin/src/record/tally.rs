//! The run's figures kept as it goes, one period at a time, so that the summary costs the
//! same memory after ten hours as after ten seconds: peaks with their times, sums for
//! root-mean-squares, counts, episodes, and a histogram for wall-clock times. Each
//! accumulates in period order, as a fold over the whole series would (bit for bit).

use serde::Serialize;

/// The largest value of a series and when it came (the first time, on ties); 0 at time 0
/// for a series that never exceeds 0.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Peak {
    pub value: f64,
    pub at_s: f64,
}

impl Peak {
    pub fn add(&mut self, x: f64, t_s: f64) {
        if x > self.value {
            (self.value, self.at_s) = (x, t_s);
        }
    }
}

/// Σ x² and the count, for a root-mean-square.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SquareSum {
    sum: f64,
    count: usize,
}

impl SquareSum {
    pub fn add(&mut self, x: f64) {
        self.sum += x * x;
        self.count += 1;
    }

    /// 0 for an empty series.
    pub fn rms(&self) -> f64 {
        if self.count == 0 {
            return 0.0;
        }
        (self.sum / self.count as f64).sqrt()
    }
}

/// One run of consecutive flagged periods and the largest value seen in it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Episode {
    pub start_s: f64,
    /// The time of its last period; `None` while the run is still inside it.
    pub end_s: Option<f64>,
    pub periods: usize,
    pub max: f64,
}

/// Episodes of a per-period flag (e-stops, RCM losses), with the largest value of a series
/// (the model RCM error) inside each.
#[derive(Clone, Debug, PartialEq)]
pub struct Episodes {
    pub list: Vec<Episode>,
    /// The time of the last flagged period, while an episode is open.
    last_on_s: Option<f64>,
}

impl Default for Episodes {
    /// Room for a few dozen episodes, so that periods do not allocate in any usual run.
    fn default() -> Self {
        Self {
            list: Vec::with_capacity(64),
            last_on_s: None,
        }
    }
}

impl Episodes {
    pub fn add(&mut self, on: bool, t_s: f64, value: f64) {
        match (on, self.last_on_s) {
            (true, None) => self.list.push(Episode {
                start_s: t_s,
                end_s: None,
                periods: 1,
                max: 0.0f64.max(value),
            }),
            (true, Some(_)) => {
                let e = self.list.last_mut().expect("an open episode");
                e.periods += 1;
                e.max = e.max.max(value);
            }
            (false, Some(last)) => {
                self.list.last_mut().expect("an open episode").end_s = Some(last);
            }
            (false, None) => {}
        }
        self.last_on_s = on.then_some(t_s);
    }

    /// Periods flagged in all.
    pub fn periods(&self) -> usize {
        self.list.iter().map(|e| e.periods).sum()
    }
}

/// A scale at or above this is high, at or below [`OSCILLATION_LOW`] dropped; a drop and
/// its recovery each within [`OSCILLATION_WINDOW_S`] make one oscillation.
pub const OSCILLATION_HIGH: f64 = 0.9;
pub const OSCILLATION_LOW: f64 = 0.1;
pub const OSCILLATION_WINDOW_S: f64 = 0.2;

/// Drop-and-recover cycles of a scale: from ≥ [`OSCILLATION_HIGH`] to ≤
/// [`OSCILLATION_LOW`] and back, each step within `window_s`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Oscillations {
    high_at: Option<f64>,
    dropped_at: Option<f64>,
    pub count: usize,
}

impl Oscillations {
    pub fn add(&mut self, scale: f64, t_s: f64, window_s: f64) {
        if scale >= OSCILLATION_HIGH {
            if let Some(d) = self.dropped_at.take() {
                if t_s - d <= window_s {
                    self.count += 1;
                }
            }
            self.high_at = Some(t_s);
        } else if scale <= OSCILLATION_LOW && self.dropped_at.is_none() {
            if let Some(h) = self.high_at {
                if t_s - h <= window_s {
                    self.dropped_at = Some(t_s);
                }
            }
        }
    }
}

/// Changes of a task's status (met, scaled, infeasible, conflict) from one period to the
/// next, and the longest run of periods that each changed it: chatter between two box
/// corners shows as long runs, a clean entry into and out of saturation as runs of one.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StatusFlips {
    last: Option<u8>,
    run: usize,
    pub flips: usize,
    pub longest_run: usize,
}

impl StatusFlips {
    pub fn add(&mut self, status: pivot_sns::TaskStatus) {
        use pivot_sns::TaskStatus::*;
        let kind = match status {
            Met => 0,
            Scaled(_) => 1,
            Infeasible => 2,
            Conflict => 3,
        };
        if self.last.is_some_and(|l| l != kind) {
            self.flips += 1;
            self.run += 1;
            self.longest_run = self.longest_run.max(self.run);
        } else {
            self.run = 0;
        }
        self.last = Some(kind);
    }
}

/// Median, 99th percentile and maximum of a sample.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Spread {
    pub median: f64,
    pub p99: f64,
    pub max: f64,
}

/// Non-negative samples in bins 1 % wide on a log scale from [`Histogram::FLOOR`] up: a
/// percentile comes out as the upper edge of its bin (at most 1 % above the sample it
/// stands for, never above the largest sample), in fixed memory for any number of
/// samples. For wall-clock times (µs), which differ from run to run anyway.
#[derive(Clone, Debug, PartialEq)]
pub struct Histogram {
    counts: Vec<u64>,
    samples: u64,
    max: f64,
}

impl Default for Histogram {
    fn default() -> Self {
        Self::new()
    }
}

impl Histogram {
    /// Samples at or below this share the first bin.
    pub const FLOOR: f64 = 1e-3;
    /// Relative bin width.
    pub const GROWTH: f64 = 1.01;
    /// Bins: from the floor up to about 10¹² times it (1 ns to 17 minutes for times in µs).
    const BINS: usize = 2780;

    pub fn new() -> Self {
        Self {
            counts: vec![0; Self::BINS],
            samples: 0,
            max: 0.0,
        }
    }

    fn bin(x: f64) -> usize {
        if x.is_nan() || x <= Self::FLOOR {
            return 0;
        }
        let mut i = ((x / Self::FLOOR).ln() / Self::GROWTH.ln()).ceil() as usize;
        // Rounding in the logarithm must not leave x above its bin's edge.
        if Self::upper_edge(i) < x {
            i += 1;
        }
        i.clamp(1, Self::BINS - 1)
    }

    fn upper_edge(bin: usize) -> f64 {
        Self::FLOOR * Self::GROWTH.powi(bin as i32)
    }

    pub fn add(&mut self, x: f64) {
        self.counts[Self::bin(x)] += 1;
        self.samples += 1;
        if x > self.max {
            self.max = x;
        }
    }

    /// The nearest-rank `p`-th percentile (0 < p ≤ 100), to the bin; 0 without samples.
    pub fn percentile(&self, p: f64) -> f64 {
        if self.samples == 0 {
            return 0.0;
        }
        let rank = ((p / 100.0) * self.samples as f64).ceil().max(1.0) as u64;
        let mut seen = 0u64;
        for (bin, &c) in self.counts.iter().enumerate() {
            seen += c;
            if seen >= rank {
                return Self::upper_edge(bin).min(self.max);
            }
        }
        self.max
    }

    pub fn spread(&self) -> Spread {
        Spread {
            median: self.percentile(50.0),
            p99: self.percentile(99.0),
            max: self.max,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_flips_count_changes_and_their_longest_run() {
        use pivot_sns::TaskStatus::{Infeasible, Met, Scaled};
        let mut f = StatusFlips::default();
        // Met, then chatter met/scaled four times, then a held infeasible stretch.
        for s in [
            Met,
            Met,
            Scaled(0.5),
            Met,
            Scaled(0.4),
            Met,
            Met,
            Infeasible,
            Infeasible,
        ] {
            f.add(s);
        }
        assert_eq!((f.flips, f.longest_run), (5, 4));
    }

    #[test]
    fn peaks_sums_and_episodes_fold_in_order() {
        let values = [0.5, 3.0, 3.0, 1.0];
        let mut p = Peak::default();
        let mut s = SquareSum::default();
        for (k, &v) in values.iter().enumerate() {
            p.add(v, k as f64);
            s.add(v);
        }
        assert_eq!((p.value, p.at_s), (3.0, 1.0));
        let direct = (values.iter().map(|x| x * x).sum::<f64>() / 4.0).sqrt();
        assert_eq!(s.rms(), direct);
        assert_eq!(SquareSum::default().rms(), 0.0);

        let flags = [false, true, true, false, true];
        let err = [9.0, 1.0, 4.0, 7.0, 2.0];
        let mut e = Episodes::default();
        for k in 0..5 {
            e.add(flags[k], k as f64 * 0.1, err[k]);
        }
        assert_eq!(e.list.len(), 2);
        assert_eq!((e.list[0].start_s, e.list[0].end_s), (0.1, Some(0.2)));
        assert_eq!((e.list[0].periods, e.list[0].max), (2, 4.0));
        assert_eq!((e.list[1].start_s, e.list[1].end_s), (0.4, None));
        assert_eq!(e.periods(), 3);
    }

    #[test]
    fn scale_drops_that_recover_within_the_window_count() {
        let scale = [1.0, 0.05, 1.0, 0.5, 0.0, 0.95, 1.0, 0.0];
        let count = |window: f64| {
            let mut o = Oscillations::default();
            for (k, &s) in scale.iter().enumerate() {
                o.add(s, k as f64 * 0.01, window);
            }
            o.count
        };
        assert_eq!(count(0.2), 2);
        assert_eq!(count(0.005), 0);
    }

    /// Against exact nearest-rank percentiles of seeded samples: within one bin (1 %) above,
    /// never below, and the maximum exact.
    #[test]
    fn histogram_percentiles_are_within_a_bin_of_the_exact_ones() {
        let mut state = 0x9e37_79b9_7f4a_7c15u64;
        let mut h = Histogram::new();
        let mut all = Vec::new();
        for _ in 0..20_000 {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            let x = 2.0 * (8.0 * u).exp(); // 2 µs to 6 ms, log-spread
            h.add(x);
            all.push(x);
        }
        all.sort_unstable_by(f64::total_cmp);
        for p in [1.0, 50.0, 90.0, 99.0, 99.9, 100.0] {
            let rank = ((p / 100.0) * all.len() as f64).ceil() as usize;
            let exact = all[rank.clamp(1, all.len()) - 1];
            let got = h.percentile(p);
            assert!(
                got >= exact && got <= exact * Histogram::GROWTH * (1.0 + 1e-12),
                "p{p}: {got} vs {exact}"
            );
        }
        assert_eq!(h.spread().max, all[all.len() - 1]);
        assert_eq!(Histogram::new().spread(), Spread::default());
        let mut tiny = Histogram::new();
        tiny.add(0.0);
        assert_eq!(tiny.percentile(50.0), 0.0);
    }
}
