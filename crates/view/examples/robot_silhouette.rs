//! The robot alone, drawn by the wgpu renderer at one time of a run on disk, black on
//! white at the scene's camera (one sample a pixel, as the page's canvas): the reference
//! the browser tests hold the replay page's WebGL2 silhouette to
//! (tests/browser/replay.test.js).
//!
//! `robot_silhouette SCENE RUN_DIR T_S OUT.png`

use std::io::{BufRead, BufReader};
use std::path::PathBuf;

use pivot_render::camera::Camera;
use pivot_render::content::FrameContent;
use pivot_render::record::write_png;
use pivot_render::{Gpu, RenderSize, Renderer, RobotView};
use pivot_twin::Scene;

fn main() {
    if let Err(e) = run() {
        eprintln!("robot_silhouette: {e}");
        std::process::exit(2);
    }
}

fn run() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [scene, run_dir, t, out] = args.as_slice() else {
        return Err("usage: robot_silhouette SCENE RUN_DIR T_S OUT.png".into());
    };
    let scene = Scene::load(std::path::Path::new(scene), &[]).map_err(|e| e.to_string())?;
    let t: f64 = t
        .parse()
        .map_err(|_| format!("{t:?} is not a time in seconds"))?;
    let q = pose_at(&PathBuf::from(run_dir).join("log.csv"), &scene, t)?;
    let (width, height) = (scene.video.width, scene.video.height);
    let size = RenderSize {
        width,
        height,
        msaa: 1,
    };
    let gpu = Gpu::headless().map_err(|e| e.to_string())?;
    let mut renderer = Renderer::new(gpu, size, [1.0; 3]).map_err(|e| e.to_string())?;
    let mut view = RobotView::new(&scene).map_err(|e| e.to_string())?;
    view.set_pose(&q).map_err(|e| e.to_string())?;
    let mut content = FrameContent::default();
    content.set_meshes(view.meshes());
    view.each_part(|pose, solid, _| content.solid(&pose, solid, [0.0, 0.0, 0.0, 1.0]));
    let camera = Camera::new(&scene.video.camera, width, height);
    let mut rgba = Vec::new();
    renderer
        .render(&camera, &mut content, &mut rgba)
        .map_err(|e| e.to_string())?;
    write_png(std::path::Path::new(out), width, height, &rgba).map_err(|e| e.to_string())
}

/// The joint positions drawn at `t_s`: the first logged period ending at or after it (as
/// frames are chosen), the plant's truth when the log has it.
fn pose_at(log: &std::path::Path, scene: &Scene, t_s: f64) -> Result<Vec<f64>, String> {
    let file = std::fs::File::open(log).map_err(|e| format!("{}: {e}", log.display()))?;
    let mut lines = BufReader::new(file).lines().map_while(Result::ok);
    let header: Vec<String> = lines
        .next()
        .ok_or("empty log")?
        .split(',')
        .map(String::from)
        .collect();
    let measured = header.iter().any(|h| h.starts_with("q_meas."));
    let prefix = if measured { "q_meas" } else { "q_cmd" };
    let columns: Vec<usize> = scene
        .joint_names()
        .iter()
        .map(|j| {
            let name = format!("{prefix}.{j}");
            header.iter().position(|h| *h == name).ok_or(name)
        })
        .collect::<Result<_, _>>()
        .map_err(|c| format!("log.csv has no column {c}"))?;
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        let t: f64 = cells[0].parse().map_err(|_| "bad t_s".to_string())?;
        if t + 5e-7 >= t_s {
            return columns
                .iter()
                .map(|&c| cells[c].parse().map_err(|_| format!("bad cell {c}")))
                .collect();
        }
    }
    Err(format!("the log ends before t = {t_s} s"))
}
