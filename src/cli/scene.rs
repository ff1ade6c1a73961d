//! `pivot run` and `pivot check`: scenes end to end, with a progress bar, outputs, the
//! terminal summary and exit codes.

use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, AtomicI32, Ordering};

use indicatif::{ProgressBar, ProgressStyle};
use pivot_twin::campaign::sweep::sweep_runs;
use pivot_twin::record::assertions::TASK_NAMES;
use pivot_twin::run::observe::{PeriodSink, Sinks};
use pivot_twin::run::rcm_watch::StopKind;
use pivot_twin::{RunOptions, RunResult, Scene, Summary};

use super::junit;
use super::recording;
use super::replay;
use super::video::{self, VideoArgs};
use super::{input_error, CliError};

#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The scene file (TOML; format in scenes/README.md).
    scene: PathBuf,
    /// Output directory (default: the scene's `outputs.dir`, else `out/<scene name>`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Override a scene value, e.g. --set controller.rcm_kp=2.5 (repeatable).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    set: Vec<String>,
    /// No progress bar.
    #[arg(long, short)]
    quiet: bool,
    #[command(flatten)]
    video: VideoArgs,
    /// Also record the run as MCAP (ROS 2 messages: Foxglove, Lichtblick, ros2 bag).
    #[arg(long, value_name = "FILE.mcap")]
    mcap: Option<PathBuf>,
}

#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Scene files to run headless, without logs or plots.
    #[arg(required = true)]
    scenes: Vec<PathBuf>,
    /// Override a value in every scene (repeatable).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    set: Vec<String>,
    /// Also write the verdicts as JUnit XML: one test case per scene run.
    #[arg(long, value_name = "FILE.xml")]
    junit: Option<PathBuf>,
    /// Record each scene run as MCAP in this directory: `DIR/<scene name>.mcap`, or
    /// `DIR/<scene name>-key=value.mcap` for a sweep's run.
    #[arg(long, value_name = "DIR")]
    mcap: Option<PathBuf>,
}

/// Set by SIGINT (Ctrl-C), SIGTERM (schedulers, CI runners) or SIGHUP (a closed terminal);
/// runs stop after the current period and keep what they wrote.
pub(super) static STOP: AtomicBool = AtomicBool::new(false);
/// Which of them arrived first.
static SIGNAL: AtomicI32 = AtomicI32::new(0);

pub(super) fn install_interrupt() {
    use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        for signal in [SIGINT, SIGTERM, SIGHUP] {
            // SAFETY: the handler only stores to atomics, which is async-signal-safe.
            // Should registering fail, the signal keeps its default action (the process
            // ends), which is no worse than before.
            let _ = unsafe {
                signal_hook::low_level::register(signal, move || {
                    let _ = SIGNAL.compare_exchange(0, signal, Ordering::SeqCst, Ordering::SeqCst);
                    STOP.store(true, Ordering::SeqCst);
                })
            };
        }
    });
}

/// The error for a run stopped by a signal.
pub(super) fn interrupted() -> CliError {
    match SIGNAL.load(Ordering::SeqCst) {
        0 => CliError::Interrupted(signal_hook::consts::SIGINT),
        signal => CliError::Interrupted(signal),
    }
}

/// One run of a scene, or one per value of its sweep: (label, scene).
fn variants(path: &Path, set: &[String]) -> Result<Vec<(Option<String>, Scene)>, CliError> {
    let runs = sweep_runs(path, set).map_err(|e| input_error(e.to_string()))?;
    Ok(runs.into_iter().map(|r| (r.label, r.scene)).collect())
}

fn run_one<'s>(
    scene: &Scene,
    out_dir: Option<PathBuf>,
    progress: bool,
    label: &str,
    observer: Option<&mut (dyn pivot_twin::run::observe::Observer + 'static)>,
    sink: Option<&'s mut (dyn PeriodSink + 's)>,
) -> Result<RunResult, CliError> {
    let bar = progress.then(|| {
        let bar = ProgressBar::new(scene.steps as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} [{bar:36}] {pos}/{len} periods  {elapsed_precise} (eta {eta})",
            )
            .expect("valid template")
            .progress_chars("=> "),
        );
        bar.set_prefix(label.to_string());
        bar
    });
    for note in &scene.notes {
        eprintln!("note: {note}");
    }
    let mut tick = |done: usize, _total: usize| {
        if let Some(b) = &bar {
            b.set_position(done as u64);
        }
    };
    let options = RunOptions {
        log: scene.file.outputs.log,
        plots: scene.file.outputs.plots,
        timing: scene.file.outputs.timing,
        out_dir,
        stop: Some(&STOP),
        progress: Some(&mut tick),
        // Each use gets its own reborrow: the run's options live shorter than the recorder.
        observer: observer.map(|o| -> &mut dyn pivot_twin::run::observe::Observer { o }),
        sink: sink.map(|s| -> &mut dyn PeriodSink { s }),
        ..RunOptions::default()
    };
    let result = pivot_twin::run(scene, options).map_err(|e| CliError::Run(e.to_string()));
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    result
}

fn fmt_at(at: Option<f64>) -> String {
    at.map_or(String::new(), |t| format!(" at t = {t:.3} s"))
}

/// The short table printed after a run.
pub(super) fn print_table(s: &Summary, out: Option<&Path>) {
    println!(
        "{}: {:.3} s simulated in {:.3} s ({:.1}x real time), {} periods{}",
        s.scene,
        s.duration_s,
        s.wall_s,
        s.realtime_factor,
        s.steps,
        s.stopped
            .as_ref()
            .map_or(String::new(), |r| format!(" — STOPPED: {r}"))
    );
    let rows = [
        (
            "limit violations pos/vel/acc".to_string(),
            format!(
                "{} / {} / {}",
                s.violations.position, s.violations.velocity, s.violations.acceleration
            ),
        ),
        (
            "RCM error max / rms (model)".into(),
            format!(
                "{:.3e} m{} / {:.3e} m",
                s.rcm.model_max_m,
                fmt_at(Some(s.rcm.model_max_at_s)),
                s.rcm.model_rms_m
            ),
        ),
        (
            "tip deviation max / rms".into(),
            format!(
                "{:.3e} rad{} / {:.3e} rad",
                s.tip.deviation_max_rad,
                fmt_at(Some(s.tip.deviation_max_at_s)),
                s.tip.deviation_rms_rad
            ),
        ),
        (
            "min scale (scaled periods)".into(),
            (0..TASK_NAMES.len())
                .map(|t| {
                    format!(
                        "{} {:.4} ({})",
                        TASK_NAMES[t], s.scaling.min_scale[t], s.scaling.scaled_periods[t]
                    )
                })
                .collect::<Vec<_>>()
                .join(", "),
        ),
        (
            "saturation".into(),
            format!(
                "{} periods, joints {:?}",
                s.saturation.periods_with_saturation, s.saturation.joints_saturated
            ),
        ),
        (
            "controller step median / p99 / max".into(),
            format!(
                "{:.1} / {:.1} / {:.1} us",
                s.solver_us.median, s.solver_us.p99, s.solver_us.max
            ),
        ),
    ];
    for (k, v) in rows {
        println!("  {k:<36} {v}");
    }
    for a in &s.assertions {
        if a.skipped {
            println!("  {:<36} skipped (not measured on this plant)", a.name);
            continue;
        }
        println!(
            "  {:<36} {:.6e} {} {}{}",
            a.name,
            a.value,
            a.bound,
            if a.passed { "ok" } else { "FAILED" },
            fmt_at(a.at_s)
        );
    }
    if let Some(dir) = out {
        println!("  outputs in {}", dir.display());
        let page = dir.join("replay.html");
        if page.exists() {
            println!("  open {} in a browser to see the run", page.display());
        }
    }
}

/// A run that stopped on a non-finite value ends the command with its own exit code.
pub(super) fn non_finite(s: &Summary) -> Result<(), CliError> {
    match (s.stop_kind, &s.stopped) {
        (Some(StopKind::NonFinite), Some(why)) => {
            Err(CliError::NonFinite(format!("{}: {why}", s.scene)))
        }
        _ => Ok(()),
    }
}

/// Lines naming each failed assertion: which, when, by how much.
pub(super) fn failures(s: &Summary) -> Vec<String> {
    let mut v: Vec<String> = s
        .assertions
        .iter()
        .filter(|a| !a.passed)
        .map(|a| {
            format!(
                "{}: {} = {:.6e}{}, bound {} (off by {:.3e})",
                s.scene,
                a.name,
                a.value,
                fmt_at(a.at_s),
                a.bound,
                a.excess
            )
        })
        .collect();
    if let Some(r) = &s.stopped {
        v.push(format!("{}: did not complete: {r}", s.scene));
    }
    v
}

pub fn run(args: RunArgs) -> Result<(), CliError> {
    install_interrupt();
    let mut set = args.set.clone();
    set.extend(args.video.overrides()?);
    let runs = variants(&args.scene, &set)?;
    let base_dir = args
        .out
        .clone()
        .unwrap_or_else(|| runs[0].1.out_dir.clone());
    let sweep = runs[0].0.is_some();
    let mut failed = Vec::new();
    let mut results = Vec::new();
    for (label, scene) in &runs {
        let dir = match label {
            Some(l) => base_dir.join(l),
            None => base_dir.clone(),
        };
        let shown = label.as_deref().unwrap_or(&scene.name).to_string();
        let mut recorder = match args.video.wanted() {
            true => Some(video::Recording::start(
                scene,
                &args.video,
                label.as_deref(),
            )?),
            false => None,
        };
        let observer = recorder.as_mut().map(|r| r.observer());
        let mcap_path = recording::path(scene, args.mcap.as_deref(), &dir, label.as_deref());
        let mut mcap = recording::start(scene, mcap_path.as_deref())?;
        let mut page = replay::start(scene, &dir);
        let mut sinks = Sinks::default();
        if let Some(r) = mcap.as_mut() {
            sinks.0.push(r);
        }
        if let Some(r) = page.as_mut() {
            sinks.0.push(r);
        }
        let result = run_one(
            scene,
            Some(dir.clone()),
            !args.quiet,
            &shown,
            observer,
            Some(&mut sinks),
        );
        drop(sinks);
        let summary = result.as_ref().ok().map(|r| &r.summary);
        recording::close(mcap, summary)?;
        replay::close(page, summary)?;
        let result = result?;
        print_table(&result.summary, Some(&dir));
        if let Some(r) = recorder {
            r.report(scene);
        }
        // A run cut short (a signal, a non-finite value) ends the sweep; its index still
        // lists every value, with the ones that did not run marked so.
        let cut_short = match non_finite(&result.summary) {
            Err(e) => Some(e),
            Ok(()) => STOP.load(Ordering::Relaxed).then(interrupted),
        };
        failed.extend(failures(&result.summary));
        results.push((label.clone().unwrap_or_default(), result));
        if let Some(e) = cut_short {
            if sweep {
                write_sweep(&base_dir, &runs[0].1, &results, &runs[results.len()..])?;
            }
            return Err(e);
        }
    }
    if sweep {
        write_sweep(&base_dir, &runs[0].1, &results, &[])?;
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(CliError::Failed(failed))
    }
}

/// The sweep's outputs (`pivot_twin::campaign::sweep::write_sweep`); `not_run` are the runs a
/// cut-short sweep did not reach.
fn write_sweep(
    dir: &Path,
    scene: &Scene,
    results: &[(String, RunResult)],
    not_run: &[(Option<String>, Scene)],
) -> Result<(), CliError> {
    let not_run: Vec<String> = not_run.iter().filter_map(|(l, _)| l.clone()).collect();
    pivot_twin::campaign::sweep::write_sweep(dir, &scene.name, results, &not_run)
        .map_err(|e| CliError::Run(e.to_string()))
}

pub fn check(args: CheckArgs) -> Result<(), CliError> {
    install_interrupt();
    // Every scene is read before any runs: bad input is reported at once.
    let mut all = Vec::new();
    for path in &args.scenes {
        all.extend(variants(path, &args.set)?);
    }
    let mut failed = Vec::new();
    let mut cases = Vec::new();
    let report = |cases: &[junit::Case]| match &args.junit {
        Some(path) => junit::write(path, "pivot check", cases),
        None => Ok(()),
    };
    for (label, scene) in &all {
        let mcap_path = args.mcap.as_ref().map(|dir| {
            let file = dir.join(format!("{}.mcap", scene.name));
            video::per_run(&file, label.as_deref(), true)
        });
        let mut mcap = recording::start(scene, mcap_path.as_deref())?;
        let sink = mcap.as_mut().map(|r| r as &mut dyn PeriodSink);
        let result = run_one(scene, None, false, &scene.name, None, sink);
        recording::close(mcap, result.as_ref().ok().map(|r| &r.summary))?;
        let result = result?;
        let s = &result.summary;
        let shown = match label {
            Some(l) => format!("{} [{l}]", s.scene),
            None => s.scene.clone(),
        };
        let f = failures(s);
        println!(
            "{} {shown}: {} assertions, {:.1}x real time",
            if f.is_empty() { "PASS" } else { "FAIL" },
            s.assertions.len(),
            s.realtime_factor
        );
        for line in &f {
            println!("  {line}");
        }
        let cut = non_finite(s)
            .err()
            .or_else(|| STOP.load(Ordering::Relaxed).then(interrupted));
        cases.push(junit::Case {
            name: shown,
            time_s: s.wall_s,
            failures: f.clone(),
            error: cut.as_ref().map(|e| e.to_string()),
        });
        failed.extend(f);
        if let Some(e) = cut {
            report(&cases)?;
            return Err(e);
        }
    }
    report(&cases)?;
    if failed.is_empty() {
        Ok(())
    } else {
        Err(CliError::Failed(failed))
    }
}
