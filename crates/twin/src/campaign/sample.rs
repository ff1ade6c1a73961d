//! Case i of a campaign, from (seed, i) alone: its overrides, drawn in spec order from a
//! stream seeded by both, so any case can be rerun on its own and no case depends on how
//! many ran before it, on which worker, or in which shard.

use super::spec::{format_float, CampaignSpec, JointLimitsDraw, StartPlacement, Variation};

/// SplitMix64: small, fast, and well mixed from any seed (Steele, Lea, Flood 2014).
struct Stream(u64);

impl Stream {
    fn new(seed: u64, case: u64) -> Self {
        let mut s = Stream(seed ^ 0x5851_f42d_4c95_7f2d);
        s.next_u64();
        s.0 ^= case.wrapping_mul(0x9e37_79b9_7f4a_7c15);
        s.next_u64();
        s
    }

    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [0, 1).
    fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    fn log_uniform(&mut self, lo: f64, hi: f64) -> f64 {
        (lo.ln() + (hi.ln() - lo.ln()) * self.unit())
            .exp()
            .clamp(lo, hi)
    }

    /// Uniform over lo..=hi.
    fn integer(&mut self, lo: i64, hi: i64) -> i64 {
        let span = (hi - lo) as u64 + 1;
        lo + (self.next_u64() % span) as i64
    }
}

/// The `--set` overrides of case `case`: the spec's fixed ones, then each variation's.
pub fn case_overrides(spec: &CampaignSpec, case: u64) -> Vec<String> {
    let mut rng = Stream::new(spec.seed, case);
    let mut out = spec.set.clone();
    for v in &spec.vary {
        match v {
            Variation::Uniform { key, lo, hi } => {
                out.push(format!("{key}={}", format_float(rng.uniform(*lo, *hi))))
            }
            Variation::LogUniform { key, lo, hi } => {
                out.push(format!("{key}={}", format_float(rng.log_uniform(*lo, *hi))))
            }
            Variation::Integers { key, lo, hi } => {
                out.push(format!("{key}={}", rng.integer(*lo, *hi)))
            }
            Variation::Choice { key, values } => {
                let k = rng.integer(0, values.len() as i64 - 1) as usize;
                out.push(format!("{key}={}", values[k]));
            }
            Variation::JointLimits(j) => joint_limits(j, &mut rng, &mut out),
        }
    }
    out
}

fn joint_limits(j: &JointLimitsDraw, rng: &mut Stream, out: &mut Vec<String>) {
    let count = rng.integer(j.joints.0 as i64, j.joints.1 as i64) as usize;
    // A partial Fisher–Yates shuffle: `count` distinct joints.
    let mut order: Vec<usize> = (0..j.names.len()).collect();
    for k in 0..count {
        let pick = rng.integer(k as i64, order.len() as i64 - 1) as usize;
        order.swap(k, pick);
    }
    for &i in &order[..count] {
        let name = &j.names[i];
        let q0 = j.initial_q[i];
        let width = rng.log_uniform(j.width_rad.0, j.width_rad.1);
        let on_bound = match j.start {
            StartPlacement::Inside => false,
            StartPlacement::OnBound => true,
            StartPlacement::Mixed => rng.unit() < 0.5,
        };
        // A start on a bound is that bound exactly (q0 − w + w need not be q0).
        let (lower, upper) = if on_bound {
            if rng.unit() < 0.5 {
                (q0, q0 + width)
            } else {
                (q0 - width, q0)
            }
        } else {
            let lower = q0 - width * rng.uniform(0.05, 0.95);
            (lower, lower + width)
        };
        let (lo, hi) = (format_float(lower), format_float(upper));
        out.push(format!("limits.joints.{name}.position=[{lo}, {hi}]"));
        if let Some((a, b)) = j.velocity_rad_s {
            let v = format_float(rng.log_uniform(a, b));
            out.push(format!("limits.joints.{name}.velocity={v}"));
        }
        if let Some((a, b)) = j.acceleration_rad_s2 {
            let v = format_float(rng.log_uniform(a, b));
            out.push(format!("limits.joints.{name}.acceleration={v}"));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Stream;

    #[test]
    fn streams_depend_on_seed_and_case_only_and_draw_in_range() {
        let draw = |seed, case| {
            let mut s = Stream::new(seed, case);
            (0..4).map(|_| s.next_u64()).collect::<Vec<_>>()
        };
        assert_eq!(draw(1, 7), draw(1, 7));
        assert_ne!(draw(1, 7), draw(1, 8));
        assert_ne!(draw(1, 7), draw(2, 7));
        let mut s = Stream::new(3, 0);
        let mut hits = [0usize; 4];
        for _ in 0..40_000 {
            let u = s.unit();
            assert!((0.0..1.0).contains(&u));
            hits[(u * 4.0) as usize] += 1;
            let k = s.integer(-2, 2);
            assert!((-2..=2).contains(&k));
            let l = s.log_uniform(1e-3, 1.0);
            assert!((1e-3..=1.0).contains(&l));
        }
        // Each quarter within 3 % of 10,000.
        assert!(
            hits.iter().all(|&h| (9_700..=10_300).contains(&h)),
            "{hits:?}"
        );
    }
}
