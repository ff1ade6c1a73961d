//! Figures of a run as PNG and SVG, laid out like the paper's: RCM error and deviation
//! (Fig. 3), task scales and tip speed (Fig. 4), joint positions and velocities with their
//! limits dashed (Fig. 5). The font ships in crates/twin/fonts, so no system font library is needed.

use std::path::Path;
use std::sync::Once;

use plotters::coord::Shift;
use plotters::prelude::*;

use crate::record::summary::Summary;
use crate::record::trace::Trace;
use crate::record::trace::TASK_NAMES;

use crate::record::font::FONT;
/// Points per drawn series: enough for a page, small enough for a light SVG.
pub const MAX_POINTS: usize = 2400;

fn register_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        // The bundled file is a valid TTF; a failure would only drop the text.
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, FONT);
    });
}

/// One curve.
pub struct Line {
    pub label: String,
    pub color: RGBColor,
    pub dashed: bool,
    pub points: Vec<(f64, f64)>,
}

/// One chart: curves over time.
pub struct Panel {
    pub title: String,
    pub y_label: String,
    pub lines: Vec<Line>,
}

const PALETTE: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(23, 190, 207),
];
/// The i-th colour of the figure palette (cycling).
pub fn color(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

const LIMIT: RGBColor = RGBColor(90, 90, 90);

/// Keeps the first, lowest and highest point of each bucket so peaks survive thinning.
pub fn thin(points: &[(f64, f64)], max_points: usize) -> Vec<(f64, f64)> {
    if points.len() <= max_points {
        return points.to_vec();
    }
    let buckets = max_points / 3;
    let size = points.len().div_ceil(buckets);
    let mut out = Vec::with_capacity(3 * buckets + 1);
    for chunk in points.chunks(size) {
        let lo = chunk
            .iter()
            .enumerate()
            .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1));
        let hi = chunk
            .iter()
            .enumerate()
            .max_by(|a, b| a.1 .1.total_cmp(&b.1 .1));
        let mut picks = [0, lo.map_or(0, |p| p.0), hi.map_or(0, |p| p.0)];
        picks.sort_unstable();
        let mut last = usize::MAX;
        for i in picks {
            if i != last {
                out.push(chunk[i]);
                last = i;
            }
        }
    }
    let last = *points.last().unwrap();
    if out.last() != Some(&last) {
        out.push(last);
    }
    out
}

fn series(t: &[f64], f: impl Fn(usize) -> f64) -> Vec<(f64, f64)> {
    thin(
        &t.iter()
            .enumerate()
            .map(|(k, &t)| (t, f(k)))
            .collect::<Vec<_>>(),
        MAX_POINTS,
    )
}

fn line(label: &str, color: RGBColor, points: Vec<(f64, f64)>) -> Line {
    Line {
        label: label.into(),
        color,
        dashed: false,
        points,
    }
}

fn limit(label: &str, t: &[f64], value: f64) -> Option<Line> {
    let (t0, t1) = (*t.first()?, *t.last()?);
    value.is_finite().then(|| Line {
        label: label.into(),
        color: LIMIT,
        dashed: true,
        points: vec![(t0, value), (t1, value)],
    })
}

fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    panel: &Panel,
) -> Result<(), String> {
    let xs = panel
        .lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.0));
    let (x0, x1) = xs.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    let ys = panel
        .lines
        .iter()
        .flat_map(|l| l.points.iter().map(|p| p.1));
    let (mut y0, mut y1) = ys.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), y| {
        (a.min(y), b.max(y))
    });
    if !(x0.is_finite() && x1.is_finite() && y0.is_finite() && y1.is_finite()) {
        return Ok(());
    }
    let pad = ((y1 - y0) * 0.06).max(1e-12 * (1.0 + y1.abs()));
    y0 -= pad;
    y1 += pad;
    // Enough decimals that the ticks (about ten over the span) read apart.
    let decimals = (1.0 - ((y1 - y0) / 10.0).log10().floor()).clamp(1.0, 12.0) as usize;
    let tick = move |v: &f64| format!("{v:.decimals$}");
    if !(y0.is_finite() && y1.is_finite()) {
        return Ok(());
    }
    let x1 = if x1 > x0 { x1 } else { x0 + 1.0 };
    let mut chart = ChartBuilder::on(area)
        .caption(&panel.title, ("sans-serif", 15))
        .margin(6)
        .x_label_area_size(28)
        .y_label_area_size(64)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|e| e.to_string())?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc(panel.y_label.as_str())
        .y_label_formatter(&tick)
        .label_style(("sans-serif", 11))
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|e| e.to_string())?;
    for l in &panel.lines {
        let style = l.color.stroke_width(1);
        let color = l.color;
        let anno = if l.dashed {
            chart.draw_series(DashedLineSeries::new(l.points.iter().copied(), 6, 4, style))
        } else {
            chart.draw_series(LineSeries::new(l.points.iter().copied(), style))
        }
        .map_err(|e| e.to_string())?;
        if !l.label.is_empty() {
            anno.label(l.label.as_str()).legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 16, y)], color.stroke_width(2))
            });
        }
    }
    if panel.lines.iter().any(|l| !l.label.is_empty()) {
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.85))
            .border_style(RGBColor(180, 180, 180))
            .label_font(("sans-serif", 11))
            .draw()
            .map_err(|e| e.to_string())?;
    }
    Ok(())
}

fn draw_figure<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    title: &str,
    panels: &[Panel],
    cols: usize,
) -> Result<(), String> {
    root.fill(&WHITE).map_err(|e| e.to_string())?;
    let root = root
        .titled(title, ("sans-serif", 18))
        .map_err(|e| e.to_string())?;
    let rows = panels.len().div_ceil(cols);
    for (area, panel) in root.split_evenly((rows, cols)).iter().zip(panels) {
        draw_panel(area, panel)?;
    }
    root.present().map_err(|e| e.to_string())
}

/// A figure that could not be drawn or written: the file and why.
#[derive(Debug, thiserror::Error)]
#[error("plot {}: {message}", path.display())]
pub struct PlotError {
    pub path: std::path::PathBuf,
    pub message: String,
}

/// Writes `stem.png` and `stem.svg`.
pub fn save(
    stem: &Path,
    title: &str,
    panels: &[Panel],
    cols: usize,
    size: (u32, u32),
) -> Result<(), PlotError> {
    register_font();
    let failed = |path: &Path| {
        let path = path.to_path_buf();
        move |message| PlotError { path, message }
    };
    let png = stem.with_extension("png");
    let area = BitMapBackend::new(&png, size).into_drawing_area();
    draw_figure(area, title, panels, cols).map_err(failed(&png))?;
    let svg = stem.with_extension("svg");
    let area = SVGBackend::new(&svg, size).into_drawing_area();
    draw_figure(area, title, panels, cols).map_err(failed(&svg))
}

/// RCM error and deviation angle over time (paper Figs. 3 and 8).
fn task_error_panels(trace: &Trace) -> Vec<Panel> {
    let t = &trace.t_s;
    vec![
        Panel {
            title: "RCM error (controller model)".into(),
            y_label: "|e_rcm| (mm)".into(),
            lines: vec![line(
                "",
                PALETTE[0],
                series(t, |k| trace.rcm_error_m[k] * 1e3),
            )],
        },
        Panel {
            title: "Deviation of achieved from commanded tip velocity".into(),
            y_label: "angle (deg)".into(),
            lines: vec![line(
                "",
                PALETTE[1],
                series(t, |k| trace.deviation_rad[k].to_degrees()),
            )],
        },
    ]
}

/// A joint quantity drawn per joint with its limits dashed (paper Figs. 5 and 7).
#[derive(Clone, Copy)]
enum Quantity {
    Position,
    Velocity,
    /// The commanded acceleration, (q̇ₖ − q̇ₖ₋₁)/T.
    Acceleration,
}

/// One panel per joint and quantity, joint by joint.
fn joint_panels(trace: &Trace, summary: &Summary, quantities: &[Quantity]) -> Vec<Panel> {
    let t = &trace.t_s;
    let l = &summary.limits;
    let mut panels = Vec::with_capacity(trace.joints * quantities.len());
    for j in 0..trace.joints {
        for &quantity in quantities {
            let dq = |k: usize| trace.at(&trace.dq_cmd, k, j);
            let (what, unit, color, points, lo, hi) = match quantity {
                Quantity::Position => (
                    "position",
                    "q (rad)",
                    PALETTE[0],
                    series(t, |k| trace.at(&trace.q_cmd, k, j)),
                    l.position_min[j],
                    l.position_max[j],
                ),
                Quantity::Velocity => (
                    "velocity",
                    "dq (rad/s)",
                    PALETTE[1],
                    series(t, dq),
                    -l.velocity_max[j],
                    l.velocity_max[j],
                ),
                Quantity::Acceleration => (
                    "acceleration",
                    "ddq (rad/s²)",
                    PALETTE[2],
                    series(t, |k| {
                        let prev = if k == 0 { 0.0 } else { dq(k - 1) };
                        (dq(k) - prev) / summary.period_s
                    }),
                    -l.acceleration_max[j],
                    l.acceleration_max[j],
                ),
            };
            // A limit far outside the data (a speed limit of 1e308, say) would set the
            // axis and hide the data: it is drawn only when it is near it.
            let (d0, d1) = points
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
                    (a.min(p.1), b.max(p.1))
                });
            let reach = 10.0 * (d1 - d0).max(d0.abs()).max(d1.abs()).max(1.0);
            let near = |v: f64| v >= d0 - reach && v <= d1 + reach;
            let mut lines = vec![line("", color, points)];
            lines.extend(limit("", t, lo).filter(|_| near(lo)));
            lines.extend(limit("", t, hi).filter(|_| near(hi)));
            panels.push(Panel {
                title: format!("{} {what}", summary.joints[j]),
                y_label: unit.into(),
                lines,
            });
        }
    }
    panels
}

/// The figures of a run: Figs. 3–5, and at acceleration level Figs. 7–8.
/// The run's figures; `stopped` is asked before each one, so a signal during plotting
/// ends it after the figure being drawn.
pub fn run_figures(
    trace: &Trace,
    summary: &Summary,
    dir: &Path,
    stopped: &dyn Fn() -> bool,
) -> Result<(), PlotError> {
    let t = &trace.t_s;
    let scene = &summary.scene;
    let n = trace.joints as u32;
    if stopped() {
        return Ok(());
    }
    save(
        &dir.join("fig3_rcm_deviation"),
        &format!("{scene}: task errors"),
        &task_error_panels(trace),
        1,
        (1000, 700),
    )?;

    let speed = |tw: &[nalgebra::Vector6<f64>], k: usize| tw[k].fixed_rows::<3>(0).norm();
    let fig4 = [
        Panel {
            title: "Task scaling factors".into(),
            y_label: "s".into(),
            lines: (0..2)
                .map(|i| line(TASK_NAMES[i], PALETTE[i], series(t, |k| trace.scale[k][i])))
                .collect(),
        },
        Panel {
            title: "Tip speed".into(),
            y_label: "|v| (m/s)".into(),
            lines: vec![
                line(
                    "commanded",
                    LIMIT,
                    series(t, |k| speed(&trace.twist_cmd, k)),
                ),
                line(
                    "achieved",
                    PALETTE[0],
                    series(t, |k| speed(&trace.twist_ach, k)),
                ),
            ],
        },
    ];
    if stopped() {
        return Ok(());
    }
    save(
        &dir.join("fig4_scales_speed"),
        &format!("{scene}: task scales and tip speed"),
        &fig4,
        1,
        (1000, 700),
    )?;

    use Quantity::{Acceleration, Position, Velocity};
    if stopped() {
        return Ok(());
    }
    save(
        &dir.join("fig5_joints"),
        &format!("{scene}: commanded joint positions and velocities (limits dashed)"),
        &joint_panels(trace, summary, &[Position, Velocity]),
        2,
        (1200, 170 * n + 40),
    )?;
    if summary.level != "acceleration" {
        return Ok(());
    }
    if stopped() {
        return Ok(());
    }
    save(
        &dir.join("fig7_joints"),
        &format!("{scene}: commanded joint position, velocity, acceleration (limits dashed)"),
        &joint_panels(trace, summary, &[Position, Velocity, Acceleration]),
        3,
        (1500, 170 * n + 40),
    )?;
    let mut fig8 = task_error_panels(trace);
    fig8.push(Panel {
        title: "Software e-stop".into(),
        y_label: "on".into(),
        lines: vec![line(
            "e-stop",
            LIMIT,
            series(t, |k| if trace.estop[k] { 1.0 } else { 0.0 }),
        )],
    });
    if stopped() {
        return Ok(());
    }
    save(
        &dir.join("fig8_task_errors"),
        &format!("{scene}: task errors and e-stops"),
        &fig8,
        1,
        (1000, 900),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn thinning_keeps_the_peaks_and_the_ends() {
        let pts: Vec<(f64, f64)> = (0..100_000)
            .map(|i| {
                (
                    i as f64,
                    if i == 51_234 {
                        9.0
                    } else if i == 7 {
                        -4.0
                    } else {
                        0.0
                    },
                )
            })
            .collect();
        let thin = thin(&pts, 600);
        assert!(thin.len() <= 601);
        assert!(thin.contains(&(51_234.0, 9.0)) && thin.contains(&(7.0, -4.0)));
        assert_eq!(thin[0], pts[0]);
        assert_eq!(*thin.last().unwrap(), *pts.last().unwrap());
        assert!(thin.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
