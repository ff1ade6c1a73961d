//! The live view of a tele-op session: `pivot teleop … --view 127.0.0.1:8080` serves the
//! replay page at `/` and feeds it at the display rate over a WebSocket at `/ws`.
//!
//! The 1 kHz loop only copies the period's numbers into one slot, without waiting (a
//! `try_lock`; a busy slot skips that frame); a broadcaster thread poses the robot and
//! hands each viewer its message through a queue of a few messages that drops the oldest,
//! and each viewer has a thread of its own to write it. A slow or vanished viewer loses
//! frames; the loop never waits for one.

mod feed;
mod server;

use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;

use nalgebra::Isometry3;
use pivot_render::RobotView;
use pivot_twin::record::trace::Trace;
use pivot_twin::run::observe::PeriodSink;
use pivot_twin::Scene;

use crate::frames::{FrameClock, DISPLAY_HZ};
use crate::period::PeriodReader;
use crate::ViewError;

pub use feed::{Snapshot, VIEWER_QUEUE};

/// A running live view: the server, the broadcaster, and the loop's side of the slot.
pub struct LiveView {
    address: SocketAddr,
    slot: Arc<feed::Slot>,
    stop: Arc<AtomicBool>,
    threads: Vec<JoinHandle<()>>,
    clock: FrameClock,
    reader: PeriodReader,
    /// Frames the loop skipped because the broadcaster held the slot.
    busy_skips: u64,
}

impl LiveView {
    /// Binds `address` and starts serving the scene's page.
    pub fn serve(address: SocketAddr, scene: &Scene) -> Result<LiveView, ViewError> {
        let view = RobotView::new(scene)?;
        let data = serde_json::json!({
            "scene": crate::scene_data::scene_data(scene, &view),
            "live": {"ws": "/ws", "display_hz": DISPLAY_HZ},
        });
        let page = Arc::<str>::from(crate::page::page(&data));
        let fail = |e: std::io::Error| ViewError::Serve {
            address: address.to_string(),
            message: e.to_string(),
        };
        let listener = std::net::TcpListener::bind(address).map_err(fail)?;
        let address = listener.local_addr().map_err(fail)?;
        let stop = Arc::new(AtomicBool::new(false));
        let slot = Arc::new(feed::Slot::new(scene.chain.dof()));
        let viewers = Arc::new(feed::Viewers::default());
        let server = server::start(listener, page, viewers.clone(), stop.clone()).map_err(fail)?;
        let broadcaster = feed::start(view, slot.clone(), viewers, stop.clone());
        Ok(LiveView {
            address,
            slot,
            stop,
            threads: vec![server, broadcaster],
            clock: FrameClock::default(),
            reader: PeriodReader::default(),
            busy_skips: 0,
        })
    }

    /// Marks the periods the tele-op watchdog held.
    pub fn with_watchdog(mut self, flag: Arc<AtomicBool>) -> LiveView {
        self.reader = PeriodReader::with_watchdog(flag);
        self
    }

    /// Where it listens (the port chosen when the address asked for port 0).
    pub fn address(&self) -> SocketAddr {
        self.address
    }

    /// Stops serving and waits for the threads; the frames the loop skipped because the
    /// broadcaster held the slot.
    pub fn finish(mut self) -> u64 {
        self.stop.store(true, Ordering::Relaxed);
        for t in self.threads.drain(..) {
            let _ = t.join();
        }
        self.busy_skips
    }
}

impl PeriodSink for LiveView {
    fn period(&mut self, trace: &Trace, cannula: Option<&Isometry3<f64>>) -> Result<(), String> {
        // Every period is read (the crossings are counted); only a due one is offered.
        let p = self.reader.read(trace, cannula);
        if !self.clock.due(p.t_s) {
            return Ok(());
        }
        if !self.slot.offer(&p) {
            self.busy_skips += 1;
        }
        Ok(())
    }

    fn flush(&mut self) -> Result<(), String> {
        Ok(())
    }
}

impl Drop for LiveView {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}
