//! The 3D view's frames at the display rate: for each, the robot's parts at the drawn
//! pose and at the commanded pose (the ghost), the cannula and the tool tip, computed by
//! the wgpu renderer's own [`RobotView`], so that both renderers draw the same poses.

use nalgebra::Isometry3;
use pivot_render::content::Instance;
use pivot_render::{RenderError, RobotView};

use crate::period::ViewPeriod;
use crate::thinning::{keep_even, Take, Thinning};

/// Frames per second of simulated time the page is fed.
pub const DISPLAY_HZ: f64 = 30.0;

/// Frames a page carries at most (at 30 Hz: the first 5 minutes in full).
pub const MAX_FRAMES: usize = 9_000;

/// Floats of one placed solid: its model matrix's first three rows, column by column.
pub const MODEL_FLOATS: usize = 12;

/// When display frames are due: frame i shows the first period ending at or after
/// i / [`DISPLAY_HZ`], as the video's do.
#[derive(Clone, Copy, Debug, Default)]
pub struct FrameClock {
    next_frame: u64,
}

impl FrameClock {
    /// Whether the period ending at `t_s` shows a frame (then the clock moves past it).
    pub fn due(&mut self, t_s: f64) -> bool {
        // Half a microsecond of slack: frame times are not multiples of the period in f64.
        let at = |frame: u64| frame as f64 / DISPLAY_HZ;
        if t_s + 5e-7 < at(self.next_frame) {
            return false;
        }
        while at(self.next_frame) <= t_s + 5e-7 {
            self.next_frame += 1;
        }
        true
    }
}

/// The frames of a run, one flat f32 row each: parts at the pose drawn, parts at the
/// command, the cannula (each [`MODEL_FLOATS`]), the tip (3).
pub struct Frames {
    view: RobotView,
    parts: usize,
    thin: Thinning,
    clock: FrameClock,
    pub t_s: Vec<f64>,
    pub poses: Vec<f32>,
}

impl Frames {
    /// Room for the frames of a run `duration_s` long.
    pub fn new(view: RobotView, duration_s: f64) -> Frames {
        let frames = ((duration_s * DISPLAY_HZ).ceil() as usize + 1).clamp(2, MAX_FRAMES);
        let parts = view.part_count();
        let width = row_floats(parts);
        Frames {
            view,
            parts,
            thin: Thinning::new(frames),
            clock: FrameClock::default(),
            t_s: Vec::with_capacity(frames),
            poses: Vec::with_capacity(frames * width),
        }
    }

    /// Floats per frame.
    pub fn width(&self) -> usize {
        row_floats(self.parts)
    }

    pub fn len(&self) -> usize {
        self.thin.len()
    }

    pub fn is_empty(&self) -> bool {
        self.thin.is_empty()
    }

    /// Takes the period when a frame is due ([`FrameClock`]).
    pub fn push(&mut self, p: &ViewPeriod) -> Result<(), RenderError> {
        if !self.clock.due(p.t_s) {
            return Ok(());
        }
        let width = self.width();
        match self.thin.offer() {
            Take::Skip => return Ok(()),
            Take::Halve => {
                self.halve(width);
                return Ok(());
            }
            Take::Keep { halve: true } => self.halve(width),
            Take::Keep { halve: false } => {}
        }
        self.t_s.push(p.t_s);
        pose_row(
            &mut self.view,
            p.q,
            p.q_cmd,
            p.cannula.as_ref(),
            &mut self.poses,
        )
    }

    fn halve(&mut self, width: usize) {
        keep_even(&mut self.t_s, 1);
        keep_even(&mut self.poses, width);
    }
}

/// Floats of a frame for `parts` robot parts.
pub fn row_floats(parts: usize) -> usize {
    (2 * parts + 1) * MODEL_FLOATS + 3
}

/// Appends one frame's row: the parts at `q`, at `q_cmd`, the cannula, the tip at `q`.
pub fn pose_row(
    view: &mut RobotView,
    q: &[f64],
    q_cmd: &[f64],
    cannula: Option<&Isometry3<f64>>,
    out: &mut Vec<f32>,
) -> Result<(), RenderError> {
    view.set_pose(q)?;
    view.each_part(|pose, solid, colour| push_model(out, &pose, solid, colour));
    let tip = view.tip().translation.vector;
    view.set_pose(q_cmd)?;
    view.each_part(|pose, solid, colour| push_model(out, &pose, solid, colour));
    let (pose, solid, colour) = view.cannula(cannula);
    push_model(out, &pose, &solid, colour);
    out.extend([tip.x as f32, tip.y as f32, tip.z as f32]);
    Ok(())
}

/// A solid's model matrix (unit mesh → world), rows 0–2 of each column.
pub fn push_model(
    out: &mut Vec<f32>,
    pose: &Isometry3<f64>,
    solid: &pivot_render::Solid,
    colour: pivot_render::content::Rgba,
) {
    let (_, scale) = solid.kind_and_scale();
    let instance = Instance::new(pose, &scale, colour);
    for column in &instance.model {
        out.extend_from_slice(&column[..3]);
    }
}
