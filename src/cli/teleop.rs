//! `pivot teleop`: the scene's robot, trocar, limits, controller and plant driven live by a
//! hand controller over UDP, paced to the wall clock, ended by Ctrl-C or `--duration`.
//! Writes what `pivot run` writes, plus `input.csv` (the replayable recording) and
//! `teleop.json` (what arrived and what the watchdog did).

use std::net::SocketAddr;
use std::path::PathBuf;

use pivot_twin::record::trace::Retention;
use pivot_twin::run::observe::Sinks;
use pivot_twin::run::write_json;
use pivot_twin::teleop::{StateSender, Teleop, LIVE_TRACE_ROWS};
use pivot_twin::{RunOptions, Scene};

use super::scene::{failures, install_interrupt, interrupted, non_finite, print_table, STOP};
use super::{input_error, CliError};
use super::{live_view, recording, replay};

#[derive(clap::Args, Debug)]
pub struct TeleopArgs {
    /// The scene file; its `[input]` is replaced by the live stream.
    scene: PathBuf,
    /// Where the hand controller's datagrams arrive, e.g. 127.0.0.1:5005.
    #[arg(long, value_name = "HOST:PORT")]
    listen: SocketAddr,
    /// Output directory (default: the scene's `outputs.dir`, else `out/<scene name>`).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Stop after this many seconds (default: the scene's `duration_s`).
    #[arg(long, value_name = "S")]
    duration: Option<f64>,
    /// Send the state (JSON, one datagram per period) to a viewer or logger here.
    #[arg(long, value_name = "HOST:PORT")]
    state_to: Option<SocketAddr>,
    /// With --state-to: send every K-th period only.
    #[arg(long, value_name = "K", default_value_t = 1)]
    state_every: usize,
    /// Override a scene value (repeatable).
    #[arg(long = "set", value_name = "KEY.PATH=VALUE")]
    set: Vec<String>,
    /// No status line.
    #[arg(long, short)]
    quiet: bool,
    /// Also record the session as MCAP (log time simulated, publish time the wall clock).
    #[arg(long, value_name = "FILE.mcap")]
    mcap: Option<PathBuf>,
    /// Serve a live view of the session (the replay page, fed over a WebSocket) here;
    /// `--view` alone listens on 127.0.0.1:8080. Another address than loopback lets other
    /// machines watch.
    #[arg(long, value_name = "HOST:PORT", num_args = 0..=1, default_missing_value = "127.0.0.1:8080")]
    view: Option<SocketAddr>,
}

pub fn run(args: TeleopArgs) -> Result<(), CliError> {
    install_interrupt();
    // The scene's [input] is replaced by the live stream: a neutral one stands in, so that
    // its checks (e.g. a ramp longer than a short --duration) do not refuse the session.
    let mut set = vec!["input={ kind = \"circle\", radius_m = 0.01, period_s = 1.0 }".to_string()];
    set.extend(args.set.iter().cloned());
    if let Some(d) = args.duration {
        if !d.is_finite() {
            return Err(input_error(format!(
                "--duration {d}: must be a positive number of seconds"
            )));
        }
        set.push(format!("duration_s={d:?}"));
    }
    let scene = Scene::load(&args.scene, &set).map_err(|e| input_error(e.to_string()))?;
    let dir = args.out.clone().unwrap_or_else(|| scene.out_dir.clone());
    let mut live = Teleop::bind(args.listen, scene.teleop.clone())
        .map_err(|e| input_error(format!("--listen {}: {e}", args.listen)))?;
    let written = |e: std::io::Error| CliError::Run(format!("{}: {e}", dir.display()));
    std::fs::create_dir_all(&dir).map_err(written)?;
    live.record_to(&dir.join("input.csv")).map_err(written)?;
    if !args.quiet {
        eprintln!(
            "pivot teleop: listening on {} for {:.1} s (Ctrl-C ends it)",
            live.local_addr().map_or(args.listen, |a| a),
            scene.steps as f64 * scene.period_s()
        );
    }
    let mut state = match args.state_to {
        Some(to) => Some(
            StateSender::new(to, args.state_every, live.watchdog_flag())
                .map_err(|e| input_error(format!("--state-to {to}: {e}")))?,
        ),
        None => None,
    };
    let mcap_path = recording::path(&scene, args.mcap.as_deref(), &dir, None);
    let mut mcap = recording::start(&scene, mcap_path.as_deref())?
        .map(|r| r.with_wall_clock().with_watchdog(live.watchdog_flag()));
    let mut page = replay::start(&scene, &dir).map(|r| r.with_watchdog(live.watchdog_flag()));
    let mut viewer = live_view::start(&scene, args.view, live.watchdog_flag())?;
    let mut sinks = Sinks::default();
    if let Some(r) = mcap.as_mut() {
        sinks.0.push(r);
    }
    if let Some(r) = page.as_mut() {
        sinks.0.push(r);
    }
    if let Some(v) = viewer.as_mut() {
        sinks.0.push(v);
    }
    let options = RunOptions {
        sink: Some(&mut sinks),
        log: scene.file.outputs.log,
        plots: scene.file.outputs.plots,
        timing: scene.file.outputs.timing,
        out_dir: Some(dir.clone()),
        stop: Some(&STOP),
        live: Some(&mut live),
        paced: true,
        // Hours of periods: the figures keep a bounded number of rows.
        retention: Retention::Bounded {
            rows: LIVE_TRACE_ROWS,
        },
        observer: state
            .as_mut()
            .map(|s| -> &mut dyn pivot_twin::run::observe::Observer { s }),
        ..RunOptions::default()
    };
    let result = pivot_twin::run(&scene, options).map_err(|e| CliError::Run(e.to_string()));
    drop(sinks);
    live_view::finish(viewer);
    let summary = result.as_ref().ok().map(|r| &r.summary);
    recording::close(mcap, summary)?;
    replay::close(page, summary)?;
    let result = result?;
    live.finish_recording()
        .map_err(|e| CliError::Run(e.to_string()))?;
    write_json(&dir.join("teleop.json"), &live.counts).map_err(|e| CliError::Run(e.to_string()))?;
    print_table(&result.summary, Some(&dir));
    if let Some(t) = &result.summary.teleop {
        println!(
            "  {:<36} median {:.0} / p99 {:.0} / max {:.0} us, {} overruns",
            "wall-clock period jitter",
            t["period_jitter_us"]["median"].as_f64().unwrap_or(0.0),
            t["period_jitter_us"]["p99"].as_f64().unwrap_or(0.0),
            t["period_jitter_us"]["max"].as_f64().unwrap_or(0.0),
            t["overruns"]
        );
    }
    let c = &live.counts;
    println!(
        "  {:<36} {} received, {} accepted; dropped: {} malformed, {} non-finite, {} stale, {} oversized, {} foreign; {} clamped; watchdog {} times, {} periods; {} late periods",
        "datagrams", c.received, c.accepted, c.malformed, c.non_finite, c.stale, c.oversized,
        c.foreign, c.over_speed, c.watchdog_trips, c.watchdog_periods, c.late_periods
    );
    if let Some(s) = &state {
        println!(
            "  {:<36} {} sent, {} failed",
            "state datagrams", s.sent, s.failed
        );
    }
    non_finite(&result.summary)?;
    if STOP.load(std::sync::atomic::Ordering::Relaxed) {
        return Err(interrupted());
    }
    let failed = failures(&result.summary);
    if failed.is_empty() {
        Ok(())
    } else {
        Err(CliError::Failed(failed))
    }
}
