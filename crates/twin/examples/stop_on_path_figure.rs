//! The stop-on-path figure: the paper's controller beside the stop on the path, on the same
//! scenes. Writes `docs/stop-on-path.{png,svg}`:
//!
//! ```sh
//! cargo run --release -p pivot-twin --example stop_on_path_figure
//! ```

use std::path::Path;

use pivot_twin::record::plot::{color, save, thin, Line, Panel};
use pivot_twin::record::trace::Trace;
use pivot_twin::{run, RunOptions, Scene};

fn trace(file: &str, sets: &[&str]) -> Trace {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(file);
    let sets: Vec<String> = sets.iter().map(|s| s.to_string()).collect();
    let scene = Scene::load(&path, &sets).expect("a bundled scene");
    run(&scene, RunOptions::default()).expect("the run").trace
}

/// The angle (deg) between the commanded and achieved tip linear velocity while the tip
/// moves faster than 1 mm/s (0 otherwise; 180 against a zero command).
fn off_angle(t: &Trace) -> Vec<(f64, f64)> {
    let points: Vec<(f64, f64)> = (0..t.len())
        .map(|k| {
            let c = t.twist_cmd[k].fixed_rows::<3>(0).into_owned();
            let a = t.twist_ach[k].fixed_rows::<3>(0).into_owned();
            let angle = if a.norm() <= 1e-3 {
                0.0
            } else if c.norm() <= 1e-9 {
                180.0
            } else {
                a.angle(&c).to_degrees()
            };
            (t.t_s[k], angle)
        })
        .collect();
    thin(&points, 4000)
}

fn line(label: &str, i: usize, points: Vec<(f64, f64)>) -> Line {
    Line {
        label: label.into(),
        color: color(i),
        dashed: false,
        points,
    }
}

fn main() {
    let paper = [
        "controller.synchronized_stop=false",
        "controller.tip_infeasible=\"release\"",
        "controller.null_space_damping_per_s=0",
    ];
    let (v_before, v_after) = (
        trace("paper-velocity.toml", &paper),
        trace("paper-velocity.toml", &[]),
    );
    let (a_before, a_after) = (
        trace("paper-acceleration.toml", &[]),
        trace(
            "paper-acceleration.toml",
            &[
                "controller.estop=\"on-path\"",
                "controller.synchronized_stop=true",
                "controller.tip_infeasible=\"stop\"",
                "controller.velocity_feedback=\"command\"",
                "controller.tip_accel_gain=100",
                "controller.null_space_damping_per_s=20",
            ],
        ),
    );
    let series = |t: &Trace, f: &dyn Fn(usize) -> f64| {
        thin(
            &(0..t.len()).map(|k| (t.t_s[k], f(k))).collect::<Vec<_>>(),
            4000,
        )
    };
    let panels = vec![
        Panel {
            title: "paper-velocity: tip direction error".into(),
            y_label: "deg from command".into(),
            lines: vec![
                line("paper's SNS", 1, off_angle(&v_before)),
                line("stop on the path", 0, off_angle(&v_after)),
            ],
        },
        Panel {
            title: "paper-velocity: tip task scale".into(),
            y_label: "scale".into(),
            lines: vec![
                line(
                    "paper's SNS",
                    1,
                    series(&v_before, &|k| v_before.scale[k][1]),
                ),
                line(
                    "stop on the path",
                    0,
                    series(&v_after, &|k| v_after.scale[k][1]),
                ),
            ],
        },
        Panel {
            title: "paper-acceleration: model RCM error (e-stops)".into(),
            y_label: "mm".into(),
            lines: vec![
                line(
                    "paper's (per-joint e-stop)",
                    1,
                    series(&a_before, &|k| a_before.rcm_error_m[k] * 1e3),
                ),
                line(
                    "stop on the path (on-path e-stop)",
                    0,
                    series(&a_after, &|k| a_after.rcm_error_m[k] * 1e3),
                ),
            ],
        },
        Panel {
            title: "paper-acceleration: tip direction error".into(),
            y_label: "deg from command".into(),
            lines: vec![
                line("paper's", 1, off_angle(&a_before)),
                line("stop on the path", 0, off_angle(&a_after)),
            ],
        },
    ];
    let stem = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/stop-on-path");
    save(
        &stem,
        "Stop on the path: the paper's controller (red) and pivot's (blue)",
        &panels,
        2,
        (1400, 900),
    )
    .expect("the figure is written");
    println!("wrote {}", stem.with_extension("png").display());
}
