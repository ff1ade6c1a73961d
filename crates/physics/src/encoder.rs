//! The joint encoders between the plant and the controller: optional Gaussian noise,
//! quantization and a one-period delay, deterministic for a given seed.
//!
//! ```
//! use pivot_physics::encoder::{Encoder, EncoderConfig};
//!
//! // A 1e-3 rad resolution and a one-period delay on two joints.
//! let config = EncoderConfig { quantum_rad: 1e-3, delay: true, ..Default::default() };
//! let mut encoder = Encoder::new(config, 2);
//! let (mut q, mut dq) = ([0.0; 2], [0.0; 2]);
//! encoder.read(&[0.1234, -0.5], &[0.0; 2], &mut q, &mut dq);
//! encoder.read(&[0.2, 0.0], &[0.0; 2], &mut q, &mut dq);
//! // The second reading reports the first state, to the resolution.
//! assert!((q[0] - 0.123).abs() < 1e-12 && (q[1] + 0.5).abs() < 1e-12);
//! ```

/// Encoder settings (rad or m).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EncoderConfig {
    /// Standard deviation of the position noise (rad).
    pub noise_rad: f64,
    /// Position resolution (rad); 0 = exact.
    pub quantum_rad: f64,
    /// Report the previous period's reading.
    pub delay: bool,
    pub seed: u64,
}

/// Per-joint encoder state.
#[derive(Clone, Debug)]
pub struct Encoder {
    config: EncoderConfig,
    state: u64,
    held_q: Vec<f64>,
    held_dq: Vec<f64>,
    primed: bool,
}

impl Encoder {
    pub fn new(config: EncoderConfig, joints: usize) -> Self {
        Self {
            config,
            state: config.seed,
            held_q: vec![0.0; joints],
            held_dq: vec![0.0; joints],
            primed: false,
        }
    }

    /// SplitMix64, then Box–Muller: a standard normal sample.
    fn normal(&mut self) -> f64 {
        let mut next = || {
            self.state = self.state.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.state;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64
        };
        let (u, v) = (next().max(f64::MIN_POSITIVE), next());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }

    /// Turns the true joint state into what the controller reads.
    pub fn read(&mut self, q_true: &[f64], dq_true: &[f64], q: &mut [f64], dq: &mut [f64]) {
        let c = self.config;
        for j in 0..q.len() {
            let mut v = q_true[j];
            if c.noise_rad > 0.0 {
                v += c.noise_rad * self.normal();
            }
            if c.quantum_rad > 0.0 {
                v = (v / c.quantum_rad).round() * c.quantum_rad;
            }
            q[j] = v;
            dq[j] = dq_true[j];
        }
        if c.delay {
            if !self.primed {
                self.held_q.copy_from_slice(q);
                self.held_dq.copy_from_slice(dq);
                self.primed = true;
            }
            for j in 0..q.len() {
                std::mem::swap(&mut q[j], &mut self.held_q[j]);
                std::mem::swap(&mut dq[j], &mut self.held_dq[j]);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn delay_quantization_and_noise() {
        let mut e = Encoder::new(
            EncoderConfig {
                delay: true,
                quantum_rad: 0.01,
                ..Default::default()
            },
            1,
        );
        let (mut q, mut dq) = ([0.0], [0.0]);
        e.read(&[0.123], &[1.0], &mut q, &mut dq);
        assert_eq!((q[0], dq[0]), (0.12, 1.0)); // first reading: nothing older to show
        e.read(&[0.5], &[2.0], &mut q, &mut dq);
        assert_eq!((q[0], dq[0]), (0.12, 1.0));
        e.read(&[0.7], &[3.0], &mut q, &mut dq);
        assert_eq!((q[0], dq[0]), (0.5, 2.0));

        let cfg = EncoderConfig {
            noise_rad: 1e-3,
            seed: 5,
            ..Default::default()
        };
        let mut e = Encoder::new(cfg, 1);
        let samples: Vec<f64> = (0..20_000)
            .map(|_| {
                e.read(&[0.0], &[0.0], &mut q, &mut dq);
                q[0]
            })
            .collect();
        let mean = samples.iter().sum::<f64>() / samples.len() as f64;
        let sd =
            (samples.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / samples.len() as f64).sqrt();
        assert!(mean.abs() < 3e-5 && (sd - 1e-3).abs() < 3e-5, "{mean} {sd}");
        // Same seed, same readings.
        let mut again = Encoder::new(cfg, 1);
        again.read(&[0.0], &[0.0], &mut q, &mut dq);
        assert_eq!(q[0], samples[0]);
    }
}
