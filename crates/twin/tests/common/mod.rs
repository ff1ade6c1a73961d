//! What several scene tests check from a trace, independently of the summary's counts.

use pivot_twin::record::trace::Trace;
use pivot_twin::Scene;

/// A commanded value counts as beyond its limit when past it by more than this.
pub const TOLERANCE: f64 = 1e-9;

/// The first commanded position, speed or acceleration beyond the scene's limits, named
/// with its time and joint; accelerations only where the scene bounds them (both levels,
/// or the velocity level with its acceleration window).
pub fn first_crossing(scene: &Scene, trace: &Trace) -> Option<String> {
    let t = scene.period_s();
    let bounded_acceleration = scene.controller.level == pivot_control::Level::Acceleration
        || scene.controller.acceleration_window;
    for k in 0..trace.len() {
        for (j, l) in scene.limits.iter().enumerate() {
            let q = trace.at(&trace.q_cmd, k, j);
            let dq = trace.at(&trace.dq_cmd, k, j);
            let prev = if k == 0 {
                0.0
            } else {
                trace.at(&trace.dq_cmd, k - 1, j)
            };
            let ddq = (dq - prev) / t;
            let at = format!("{}: t = {:.4} s, joint {j}", scene.name, trace.t_s[k]);
            if !(q.is_finite() && dq.is_finite()) {
                return Some(format!("{at}: non-finite command"));
            }
            if q < l.position_min - TOLERANCE || q > l.position_max + TOLERANCE {
                return Some(format!(
                    "{at}: q_cmd {q} outside [{}, {}]",
                    l.position_min, l.position_max
                ));
            }
            if dq.abs() > l.velocity_max + TOLERANCE {
                return Some(format!("{at}: dq_cmd {dq} beyond {}", l.velocity_max));
            }
            if bounded_acceleration && ddq.abs() > l.acceleration_max + TOLERANCE {
                return Some(format!("{at}: ddq {ddq} beyond {}", l.acceleration_max));
            }
        }
    }
    None
}
