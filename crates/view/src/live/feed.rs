//! The slot the loop writes, the broadcaster that reads it, and each viewer's queue.

use std::collections::VecDeque;
use std::sync::atomic::{AtomicBool, AtomicU64, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, SystemTime, UNIX_EPOCH};

use pivot_render::RobotView;
use serde_json::json;

use crate::frames::pose_row;
use crate::period::{status_code, ViewPeriod};

/// Messages waiting per viewer; a new one pushes the oldest out.
pub const VIEWER_QUEUE: usize = 4;

/// One display frame's numbers, as the loop left them.
#[derive(Clone, Debug, Default)]
pub struct Snapshot {
    pub t_s: f64,
    /// Wall clock when the period was recorded (ms since the Unix epoch).
    pub wall_ms: f64,
    pub q: Vec<f64>,
    pub q_cmd: Vec<f64>,
    pub cannula: Option<nalgebra::Isometry3<f64>>,
    pub scale: [f64; 2],
    pub status: [u8; 2],
    pub saturated: u32,
    pub rcm_error_m: f64,
    pub rcm_measured_m: Option<f64>,
    pub insertion_depth_m: f64,
    pub deviation_rad: f64,
    pub flags: u8,
}

/// The loop's latest frame and its sequence number.
pub struct Slot {
    latest: Mutex<Snapshot>,
    seq: AtomicU64,
}

impl Slot {
    pub fn new(joints: usize) -> Slot {
        Slot {
            latest: Mutex::new(Snapshot {
                q: vec![0.0; joints],
                q_cmd: vec![0.0; joints],
                ..Snapshot::default()
            }),
            seq: AtomicU64::new(0),
        }
    }

    /// Copies the period in when the slot is free (no allocation, no waiting); `false`
    /// when the broadcaster held it.
    pub fn offer(&self, p: &ViewPeriod) -> bool {
        let Ok(mut s) = self.latest.try_lock() else {
            return false;
        };
        s.t_s = p.t_s;
        s.wall_ms = SystemTime::now()
            .duration_since(UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64() * 1e3);
        let n = s.q.len().min(p.q.len()).min(p.q_cmd.len());
        s.q[..n].copy_from_slice(&p.q[..n]);
        s.q_cmd[..n].copy_from_slice(&p.q_cmd[..n]);
        s.cannula = p.cannula;
        s.scale = p.scale;
        s.status = [status_code(p.status[0]), status_code(p.status[1])];
        s.saturated = p.saturated.count_ones();
        s.rcm_error_m = p.rcm_error_m;
        s.rcm_measured_m = p.rcm_measured_m;
        s.insertion_depth_m = p.insertion_depth_m;
        s.deviation_rad = p.deviation_rad;
        s.flags = p.flags;
        drop(s);
        self.seq.fetch_add(1, Ordering::Release);
        true
    }
}

/// A viewer's queue; `open` turns false when its socket fails.
pub struct Viewer {
    pub queue: Mutex<VecDeque<Arc<str>>>,
    pub ready: Condvar,
    pub open: AtomicBool,
    /// Messages pushed out unsent because the viewer was behind.
    pub dropped: AtomicU64,
}

impl Viewer {
    pub fn new() -> Viewer {
        Viewer {
            queue: Mutex::new(VecDeque::with_capacity(VIEWER_QUEUE)),
            ready: Condvar::new(),
            open: AtomicBool::new(true),
            dropped: AtomicU64::new(0),
        }
    }

    /// Queues a message, dropping the oldest when full.
    pub fn push(&self, message: &Arc<str>) {
        let mut q = self.queue.lock().unwrap_or_else(|e| e.into_inner());
        if q.len() == VIEWER_QUEUE {
            q.pop_front();
            self.dropped.fetch_add(1, Ordering::Relaxed);
        }
        q.push_back(message.clone());
        self.ready.notify_one();
    }

    /// The next message, or `None` after `timeout` without one.
    pub fn next(&self, timeout: Duration) -> Option<Arc<str>> {
        let q = self.queue.lock().unwrap_or_else(|e| e.into_inner());
        let (mut q, _) = self
            .ready
            .wait_timeout_while(q, timeout, |q| q.is_empty())
            .unwrap_or_else(|e| e.into_inner());
        q.pop_front()
    }
}

/// The viewers connected now.
#[derive(Default)]
pub struct Viewers(pub Mutex<Vec<Arc<Viewer>>>);

/// The broadcaster: polls the slot at twice the display rate, poses what is new and
/// hands it to every open viewer.
pub fn start(
    mut view: RobotView,
    slot: Arc<Slot>,
    viewers: Arc<Viewers>,
    stop: Arc<AtomicBool>,
) -> JoinHandle<()> {
    std::thread::spawn(move || {
        let mut seen = 0;
        let mut snapshot = Snapshot::default();
        let mut poses = Vec::new();
        while !stop.load(Ordering::Relaxed) {
            std::thread::sleep(Duration::from_millis(4));
            let seq = slot.seq.load(Ordering::Acquire);
            if seq == seen {
                continue;
            }
            seen = seq;
            snapshot.clone_from(&slot.latest.lock().unwrap_or_else(|e| e.into_inner()));
            let mut list = viewers.0.lock().unwrap_or_else(|e| e.into_inner());
            list.retain(|v| v.open.load(Ordering::Relaxed));
            if list.is_empty() {
                continue;
            }
            let message: Arc<str> = match message(&mut view, &snapshot, &mut poses) {
                Ok(m) => m.into(),
                Err(_) => continue,
            };
            for v in list.iter() {
                v.push(&message);
            }
        }
    })
}

/// One frame as the page's live mode reads it (JSON; `null` where a value is not finite).
fn message(
    view: &mut RobotView,
    s: &Snapshot,
    poses: &mut Vec<f32>,
) -> Result<String, pivot_render::RenderError> {
    poses.clear();
    pose_row(view, &s.q, &s.q_cmd, s.cannula.as_ref(), poses)?;
    let finite = crate::encode::finite;
    Ok(json!({
        "t_s": s.t_s,
        "wall_ms": s.wall_ms,
        "rcm_error_m": finite(s.rcm_error_m),
        "rcm_measured_m": s.rcm_measured_m.map(finite),
        "scale": [finite(s.scale[0]), finite(s.scale[1])],
        "status": s.status,
        "saturated": s.saturated,
        "deviation_rad": finite(s.deviation_rad),
        "insertion_depth_m": finite(s.insertion_depth_m),
        "flags": s.flags,
        "q": s.q.iter().map(|&v| finite(v)).collect::<Vec<_>>(),
        "pose": poses,
    })
    .to_string())
}
