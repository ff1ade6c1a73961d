//! A hand-controller stand-in for `pivot teleop`, in Rust with the standard library only:
//! a figure-eight tip velocity as JSON datagrams (scenes/README.md, "Live
//! tele-operation"), paced to the wall clock, with optional loss, jitter and a pause;
//! `--binary` sends the compact 69-byte layout instead (`PVT1`, then little-endian seq,
//! t, v, w, clutch).
//!
//! ```sh
//! cargo run --release --example teleop-figure-eight -- --to 127.0.0.1:5005 --rate 1000 \
//!     --seconds 20 --radius 0.02 --lap 5 --loss 0.1 --jitter-ms 2 --pause-at 8 --pause-s 1
//! ```

use std::f64::consts::TAU;
use std::net::UdpSocket;
use std::process::ExitCode;
use std::time::{Duration, Instant};

const USAGE: &str = "usage: teleop-figure-eight [--to HOST:PORT] [--rate HZ] [--seconds S] \
[--radius M] [--lap S] [--axis A,B] [--loss SHARE] [--jitter-ms MS] [--pause-at S] \
[--pause-s S] [--seed N] [--binary]";

/// What to send; the defaults are the Python sender's.
#[derive(Debug)]
struct Options {
    to: String,
    rate_hz: f64,
    seconds: f64,
    /// Figure-eight half-width (m) and the time of one lap (s).
    radius_m: f64,
    lap_s: f64,
    /// The two base axes (0 = x, 1 = y, 2 = z) of the figure's plane.
    axes: [usize; 2],
    /// Share of datagrams not sent, and the largest extra delay before each (s).
    loss: f64,
    jitter_s: f64,
    /// Silence from `pause_at_s` for `pause_s` (the watchdog's test).
    pause_at_s: Option<f64>,
    pause_s: f64,
    seed: u64,
    /// The binary layout instead of JSON.
    binary: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            to: "127.0.0.1:5005".into(),
            rate_hz: 1000.0,
            seconds: 20.0,
            radius_m: 0.02,
            lap_s: 5.0,
            axes: [1, 2],
            loss: 0.0,
            jitter_s: 0.0,
            pause_at_s: None,
            pause_s: 0.0,
            seed: 1,
            binary: false,
        }
    }
}

fn parse(args: &[String]) -> Result<Options, String> {
    let mut o = Options::default();
    let mut it = args.iter();
    while let Some(flag) = it.next() {
        if flag == "-h" || flag == "--help" {
            return Err(USAGE.into());
        }
        if flag == "--binary" {
            o.binary = true;
            continue;
        }
        let value = it
            .next()
            .ok_or_else(|| format!("{flag} needs a value\n{USAGE}"))?;
        let number = |lo: f64, hi: f64| -> Result<f64, String> {
            let v: f64 = value
                .parse()
                .map_err(|_| format!("{flag}: \"{value}\" is not a number"))?;
            if v.is_finite() && (lo..=hi).contains(&v) {
                Ok(v)
            } else {
                Err(format!("{flag}: {value} is outside [{lo}, {hi}]"))
            }
        };
        match flag.as_str() {
            "--to" => o.to = value.clone(),
            "--rate" => o.rate_hz = number(1.0, 1e5)?,
            "--seconds" => o.seconds = number(0.0, 1e6)?,
            "--radius" => o.radius_m = number(0.0, 1.0)?,
            "--lap" => o.lap_s = number(1e-3, 1e6)?,
            "--loss" => o.loss = number(0.0, 1.0)?,
            "--jitter-ms" => o.jitter_s = number(0.0, 1e4)? * 1e-3,
            "--pause-at" => o.pause_at_s = Some(number(0.0, 1e6)?),
            "--pause-s" => o.pause_s = number(0.0, 1e6)?,
            "--seed" => {
                o.seed = value
                    .parse()
                    .map_err(|_| format!("--seed: \"{value}\" is not a whole number"))?
            }
            "--axis" => {
                let axes: Vec<Option<usize>> = value
                    .split(',')
                    .map(|a| "xyz".find(a.trim()).filter(|_| a.trim().len() == 1))
                    .collect();
                match axes[..] {
                    [Some(a), Some(b)] if a != b => o.axes = [a, b],
                    _ => return Err(format!("--axis: \"{value}\" is not two of x, y, z")),
                }
            }
            _ => return Err(format!("unknown option {flag}\n{USAGE}")),
        }
    }
    Ok(o)
}

/// Seeded uniform numbers in [0, 1) (xorshift64*): the same pattern of loss and jitter on
/// every run with the same seed.
struct Uniform(u64);

impl Uniform {
    fn new(seed: u64) -> Self {
        // A zero state would stay zero.
        Self(seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) | 1)
    }

    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
}

/// The figure-eight's velocity at time t (m/s, base frame), faded in over half a second.
fn velocity(o: &Options, t: f64) -> [f64; 3] {
    let w = TAU / o.lap_s;
    let ramp = (t / 0.5).min(1.0);
    let mut v = [0.0; 3];
    v[o.axes[0]] = o.radius_m * w * (w * t).cos() * ramp;
    v[o.axes[1]] = o.radius_m * w * (2.0 * w * t).cos() * ramp;
    v
}

fn datagram(seq: u64, t: f64, v: [f64; 3], binary: bool) -> Vec<u8> {
    if !binary {
        return format!(
            "{{\"seq\":{seq},\"t\":{t},\"v\":[{},{},{}],\"w\":[0,0,0],\"clutch\":true}}",
            v[0], v[1], v[2]
        )
        .into_bytes();
    }
    // PVT1, seq, t, v, w (zero), clutch closed: 69 bytes, little-endian.
    let mut out = b"PVT1".to_vec();
    out.extend_from_slice(&seq.to_le_bytes());
    for x in [t, v[0], v[1], v[2], 0.0, 0.0, 0.0] {
        out.extend_from_slice(&x.to_le_bytes());
    }
    out.push(1);
    out
}

fn send(o: &Options) -> Result<u64, String> {
    let bind = if o.to.starts_with('[') {
        "[::]:0"
    } else {
        "0.0.0.0:0"
    };
    let socket = UdpSocket::bind(bind).map_err(|e| format!("cannot open a socket: {e}"))?;
    socket
        .connect(&o.to)
        .map_err(|e| format!("--to {}: {e}", o.to))?;
    let mut rng = Uniform::new(o.seed);
    let start = Instant::now();
    let (mut seq, mut sent) = (0u64, 0u64);
    loop {
        let t = start.elapsed().as_secs_f64();
        if t >= o.seconds {
            return Ok(sent);
        }
        seq += 1;
        let paused = o
            .pause_at_s
            .is_some_and(|at| (at..at + o.pause_s).contains(&t));
        if !paused && rng.next() >= o.loss {
            // A refused datagram (nobody listening yet) is a lost one, as on a real link.
            if socket
                .send(&datagram(seq, t, velocity(o, t), o.binary))
                .is_ok()
            {
                sent += 1;
            }
        }
        let due = seq as f64 / o.rate_hz + rng.next() * o.jitter_s;
        let wait = due - start.elapsed().as_secs_f64();
        if wait > 0.0 {
            std::thread::sleep(Duration::from_secs_f64(wait));
        }
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let options = match parse(&args) {
        Ok(o) => o,
        Err(e) => {
            eprintln!("teleop-figure-eight: {e}");
            return ExitCode::from(2);
        }
    };
    match send(&options) {
        Ok(sent) => {
            println!("teleop-figure-eight: {sent} datagrams to {}", options.to);
            ExitCode::SUCCESS
        }
        Err(e) => {
            eprintln!("teleop-figure-eight: {e}");
            ExitCode::from(2)
        }
    }
}
