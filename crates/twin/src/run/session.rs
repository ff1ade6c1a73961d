//! A run driven one period at a time by its caller — a script, a device's SDK, a learning
//! loop — with the caller's tip twist in place of the scene's input. It is [`run`]'s own
//! loop (`Periods`), so every safety behaviour of a run holds: the limits, the insertion
//! range, the RCM watch and its stop, the e-stop. It writes no files; the trace keeps the
//! rows a log would hold.
//!
//! ```
//! use std::path::Path;
//! use nalgebra::Vector6;
//! use pivot_twin::{Scene, Session};
//!
//! let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-velocity.toml");
//! let scene = Scene::load(&file, &[r#"plant="ideal""#.to_string()])?;
//! let mut session = Session::new(scene)?;
//! // 100 ms pushing the tip along x at 1 cm/s.
//! for _ in 0..100 {
//!     assert!(session.step(&Vector6::new(0.01, 0.0, 0.0, 0.0, 0.0, 0.0))?.is_none());
//! }
//! assert_eq!(session.trace().len(), 100);
//! assert!(session.trace().rcm_error_m[99] < 1e-4);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```
//!
//! [`run`]: super::run

use nalgebra::Vector6;

use super::outputs::Files;
use super::periods::Periods;
use super::rcm_watch::StopKind;
use super::{new_trace, start, summarize, LiveInput, PacedTiming, RunError, RunOptions};
use crate::record::summary::Summary;
use crate::record::trace::{Retention, Trace};
use crate::scene::Scene;

/// A scene's run, one period per [`Session::step`].
pub struct Session {
    periods: Periods<Box<Scene>>,
    trace: Trace,
    retention: Retention,
    /// Periods done.
    k: usize,
    /// Why the run ended, once it has: no period runs after it.
    ended: Option<(StopKind, String)>,
}

/// The caller's twist of the period, handed to the loop as its live input.
struct Given(Vector6<f64>);

impl LiveInput for Given {
    fn twist(&mut self, _t_s: f64, _late: bool) -> Vector6<f64> {
        self.0
    }

    fn report(&self, _timing: &PacedTiming) -> serde_json::Value {
        serde_json::Value::Null
    }
}

impl Session {
    /// The scene at its start, keeping every period's row.
    pub fn new(scene: Scene) -> Result<Self, RunError> {
        Self::with_retention(scene, Retention::Every)
    }

    /// The scene at its start, keeping the rows `retention` says (a session of hours keeps
    /// a bounded number; the summary sees every period either way).
    pub fn with_retention(scene: Scene, retention: Retention) -> Result<Self, RunError> {
        let (controller, plant) = start(&scene)?;
        let trace = new_trace(&scene, retention);
        Ok(Self {
            periods: Periods::new(Box::new(scene), controller, plant),
            trace,
            retention,
            k: 0,
            ended: None,
        })
    }

    /// Back to the scene's start, the physics plant's encoder noise drawn from `seed`
    /// when one is given.
    pub fn reset(&mut self, seed: Option<u64>) -> Result<(), RunError> {
        let mut scene = self.scene().clone();
        if let (Some(seed), Some(physics)) = (seed, scene.physics.as_mut()) {
            physics.encoder.seed = seed;
        }
        *self = Self::with_retention(scene, self.retention)?;
        Ok(())
    }

    /// One period with the commanded tip twist `[v (m/s); ω (rad/s)]` (base frame). The
    /// answer is why the run ended, in this period or before (then nothing ran); the
    /// period's numbers are the trace's last row.
    pub fn step(&mut self, twist: &Vector6<f64>) -> Result<Option<&(StopKind, String)>, RunError> {
        if self.ended.is_none() {
            let mut given = Given(*twist);
            let mut options = RunOptions {
                live: Some(&mut given),
                ..RunOptions::default()
            };
            let flow = self.periods.period(
                self.k,
                &mut options,
                &mut self.trace,
                &mut Files::default(),
            )?;
            self.k += 1;
            self.ended = flow;
        }
        Ok(self.ended.as_ref())
    }

    pub fn scene(&self) -> &Scene {
        self.periods.scene()
    }

    /// The rows so far (see [`Trace`]).
    pub fn trace(&self) -> &Trace {
        &self.trace
    }

    /// Why the run ended, once it has.
    pub fn ended(&self) -> Option<&(StopKind, String)> {
        self.ended.as_ref()
    }

    /// Periods run so far.
    pub fn periods(&self) -> usize {
        self.k
    }

    /// The summary of the periods so far, as `summary.json` would hold it; `completed` is
    /// false while fewer than the scene's periods have run.
    pub fn summary(&self) -> Summary {
        let options = RunOptions::default();
        let stopped = self.ended.clone();
        let timing = PacedTiming::default();
        summarize(self.scene(), &options, &self.trace, stopped, timing, 0.0)
    }
}
