//! A scene's `[sweep]`: one run per value of one key (the paper's Fig. 13), its runs'
//! scenes, and its outputs beside the runs' own: `sweep.json` (one entry per value, run or
//! not) and, with the `plots` feature, the overlay of every run's RCM error.

use std::path::Path;

use crate::run::{write_json, RunError, RunResult};
use crate::scene::{Scene, SceneError};

/// One run of a sweep: its label (`key=value`, also its output directory's name; `None`
/// for a scene without a sweep) and its scene.
pub struct SweepRun {
    pub label: Option<String>,
    pub scene: Scene,
}

/// The runs of a scene: itself, or one per value of its sweep, each loaded with the value
/// as one more override (so a bad value is located like any `--set`). Every value's scene
/// is checked before any runs.
pub fn sweep_runs(path: &Path, overrides: &[String]) -> Result<Vec<SweepRun>, SceneError> {
    let base = Scene::load(path, overrides)?;
    let Some(sweep) = base.file.sweep.clone() else {
        return Ok(vec![SweepRun {
            label: None,
            scene: base,
        }]);
    };
    let mut out = Vec::with_capacity(sweep.values.len());
    for v in &sweep.values {
        let label = format!("{}={v}", sweep.key);
        let mut with_value = overrides.to_vec();
        with_value.push(label.clone());
        let mut scene = Scene::load(path, &with_value)?;
        scene.file.sweep = None;
        out.push(SweepRun {
            label: Some(label),
            scene,
        });
    }
    Ok(out)
}

/// The sweep's index and figure in `dir`, from the runs done (`results`: label and
/// result, in order) and the labels of the values a cut-short sweep did not reach.
#[cfg_attr(not(feature = "plots"), allow(unused_variables))] // `name` titles the figure
pub fn write_sweep(
    dir: &Path,
    name: &str,
    results: &[(String, RunResult)],
    not_run: &[String],
) -> Result<(), RunError> {
    #[cfg(feature = "plots")]
    sweep_figure(dir, name, results)?;
    let index: Vec<serde_json::Value> = results
        .iter()
        .map(|(label, r)| {
            serde_json::json!({
                "run": label,
                "dir": label,
                "rcm_model_max_m": r.summary.rcm.model_max_m,
                "rcm_model_rms_m": r.summary.rcm.model_rms_m,
                "rcm_measured_max_m": r.summary.rcm.measured_max_m,
                "rcm_measured_rms_m": r.summary.rcm.measured_rms_m,
                "passed": r.summary.passed(),
                "completed": r.summary.completed,
                "stop_kind": r.summary.stop_kind,
            })
        })
        .chain(not_run.iter().map(
            |label| serde_json::json!({ "run": label, "completed": false, "stop_kind": "not-run" }),
        ))
        .collect();
    write_json(&dir.join("sweep.json"), &index)
}

/// The overlay of every run's RCM error over time, as the paper's Fig. 13 (the measured
/// error where the plant measures it).
#[cfg(feature = "plots")]
fn sweep_figure(dir: &Path, name: &str, results: &[(String, RunResult)]) -> Result<(), RunError> {
    use crate::record::plot;
    let measured = results.iter().all(|(_, r)| r.trace.measured());
    let lines = results
        .iter()
        .enumerate()
        .map(|(i, (label, r))| {
            let error = |k: usize| match measured {
                true => r.trace.port[k].lateral_offset_m,
                false => r.trace.rcm_error_m[k],
            };
            let points: Vec<(f64, f64)> = r
                .trace
                .t_s
                .iter()
                .enumerate()
                .map(|(k, &t)| (t, error(k) * 1e3))
                .collect();
            plot::Line {
                label: label.clone(),
                color: plot::color(i),
                dashed: false,
                points: plot::thin(&points, plot::MAX_POINTS),
            }
        })
        .collect();
    let panel = plot::Panel {
        title: if measured {
            "RCM error (measured on the twin)".into()
        } else {
            "RCM error (controller model)".into()
        },
        y_label: "offset (mm)".into(),
        lines,
    };
    plot::save(
        &dir.join("sweep_rcm_error"),
        &format!("{name}: RCM error per value"),
        &[panel],
        1,
        (1000, 450),
    )?;
    Ok(())
}
