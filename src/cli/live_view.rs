//! `pivot teleop --view HOST:PORT`: the session's live view, started before the loop and
//! stopped after it.

use std::net::SocketAddr;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use pivot_twin::Scene;

use super::CliError;

#[cfg(feature = "render")]
pub use pivot_view::live::LiveView;

/// Without the `render` feature there is no page to serve.
#[cfg(not(feature = "render"))]
pub use super::without_render::Unavailable as LiveView;

/// Serves the view at `address` (none without the flag) and says where.
pub fn start(
    scene: &Scene,
    address: Option<SocketAddr>,
    watchdog: Arc<AtomicBool>,
) -> Result<Option<LiveView>, CliError> {
    let Some(address) = address else {
        return Ok(None);
    };
    #[cfg(feature = "render")]
    {
        let view = LiveView::serve(address, scene)
            .map_err(|e| super::input_error(format!("--view {address}: {e}")))?
            .with_watchdog(watchdog);
        // Always said, also with --quiet: with port 0 this is the only way to know it.
        eprintln!("pivot teleop: live view on http://{}/", view.address());
        Ok(Some(view))
    }
    #[cfg(not(feature = "render"))]
    {
        let _ = (scene, watchdog);
        Err(super::input_error(format!(
            "--view {address}: this pivot was built without the `render` feature; rebuild \
             with default features to serve the live view"
        )))
    }
}

pub fn finish(view: Option<LiveView>) {
    #[cfg(feature = "render")]
    if let Some(v) = view {
        let skipped = v.finish();
        if skipped > 0 {
            eprintln!(
                "pivot teleop: the live view skipped {skipped} frames (its broadcaster was busy)"
            );
        }
    }
    #[cfg(not(feature = "render"))]
    if let Some(v) = view {
        match v {}
    }
}
