//! Watching a period allocates nothing on the run's thread: the replay appends to columns
//! reserved at the start (thinning in place when a run outgrows them), the live view
//! copies into its one slot.

use std::path::Path;

use nalgebra::Isometry3;
use pivot_testkit::CountingAllocator;
use pivot_twin::record::trace::Trace;
use pivot_twin::run::observe::PeriodSink;
use pivot_twin::{run, RunOptions, Scene};
use pivot_view::live::LiveView;
use pivot_view::ReplayRecorder;

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

/// Counts what a sink allocates in its period calls, on this thread.
struct Counted<S> {
    inner: S,
    periods: usize,
    allocations: usize,
}

impl<S: PeriodSink> PeriodSink for Counted<S> {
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

fn scene(set: &[String]) -> Scene {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-velocity.toml");
    Scene::load(&file, set).unwrap()
}

fn counted_run<S: PeriodSink>(scene: &Scene, inner: S) -> Counted<S> {
    let mut sink = Counted {
        inner,
        periods: 0,
        allocations: 0,
    };
    run(
        scene,
        RunOptions {
            sink: Some(&mut sink),
            ..RunOptions::default()
        },
    )
    .unwrap();
    sink
}

#[test]
fn a_replayed_period_allocates_nothing() {
    // 90 s on the ideal plant: the series outgrow their 40,000 rows twice.
    for set in [
        vec!["duration_s=3".to_string()],
        vec!["duration_s=90".to_string(), "plant=\"ideal\"".to_string()],
    ] {
        let scene = scene(&set);
        let path =
            std::env::temp_dir().join(format!("pivot-view-alloc-{}.html", std::process::id()));
        let sink = counted_run(&scene, ReplayRecorder::new(&scene, path.clone()).unwrap());
        assert_eq!(sink.periods, scene.steps, "{set:?}");
        assert_eq!(
            sink.allocations, 0,
            "{set:?}: {} allocations",
            sink.allocations
        );
        sink.inner.finish(None).unwrap();
        let _ = std::fs::remove_file(&path);
    }
}

#[test]
fn a_live_viewed_period_allocates_nothing() {
    let scene = scene(&["duration_s=3".to_string()]);
    let view = LiveView::serve("127.0.0.1:0".parse().unwrap(), &scene).unwrap();
    let address = view.address();
    // A viewer connected all along, reading nothing: its queue fills and drops.
    let (_socket, _) = tungstenite::connect(format!("ws://{address}/ws")).unwrap();
    let sink = counted_run(&scene, view);
    assert_eq!(sink.allocations, 0, "{} allocations", sink.allocations);
    sink.inner.finish();
}
