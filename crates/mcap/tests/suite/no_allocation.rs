//! Recording a period allocates nothing on the run's thread: it copies the trace's last
//! row into a recycled one and hands it to the writer thread (whose own allocations, in
//! the MCAP and zstd libraries, are not the loop's). The one exception is once per run:
//! the first time the writer falls behind and the run waits for a free row, std's channel
//! makes the thread's wait context and grows its list of waiting threads (two
//! allocations at most), and reuses both after.

use std::path::Path;

use nalgebra::Isometry3;
use pivot_mcap::McapRecording;
use pivot_testkit::CountingAllocator;
use pivot_twin::record::trace::Trace;
use pivot_twin::run::observe::PeriodSink;
use pivot_twin::{run, RunOptions, Scene};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Counts what the recording allocates in each period call, on this thread.
struct Counted {
    inner: McapRecording,
    periods: usize,
    allocations: usize,
}

impl PeriodSink for Counted {
    fn period(&mut self, trace: &Trace, cannula: Option<&Isometry3<f64>>) -> Result<(), String> {
        let (result, allocations) = CountingAllocator::count(|| self.inner.period(trace, cannula));
        self.periods += 1;
        self.allocations += allocations;
        result
    }

    fn flush(&mut self) -> Result<(), String> {
        self.inner.flush()
    }
}

#[test]
fn a_recorded_period_allocates_nothing_on_the_runs_thread() {
    let scene_file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-velocity.toml");
    for plant in ["physics", "ideal"] {
        let set = ["duration_s=3".to_string(), format!("plant=\"{plant}\"")];
        let scene = Scene::load(&scene_file, &set).unwrap();
        let path = std::env::temp_dir().join(format!(
            "pivot-mcap-alloc-{}-{plant}.mcap",
            std::process::id()
        ));
        let mut sink = Counted {
            inner: McapRecording::create(&path, &scene).unwrap(),
            periods: 0,
            allocations: 0,
        };
        run(
            &scene,
            RunOptions {
                sink: Some(&mut sink),
                ..RunOptions::default()
            },
        )
        .unwrap();
        assert_eq!(sink.periods, 3000, "{plant}");
        // The first wait: std's channel makes this thread's wait context and its list of
        // waiting threads, once (none when the writer never falls behind).
        assert!(
            sink.allocations <= 2,
            "{plant}: {} allocations in 3000 periods",
            sink.allocations
        );
        sink.inner.close(None).unwrap();
        let _ = std::fs::remove_file(&path);
    }
}
