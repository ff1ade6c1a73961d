//! Live tele-operation: the tip twist from a hand controller over UDP, one JSON object per
//! datagram (format in scenes/README.md, "Live tele-operation"), with a watchdog. Every
//! bad datagram is dropped (or, over speed, clamped) and counted; none stops the loop.
//! What the controller used, period by period, is recorded for an exact replay through
//! `input.kind = "csv"`.

use std::io::{self, Write};
use std::net::{IpAddr, SocketAddr, UdpSocket};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use nalgebra::{Vector3, Vector6};
use serde::{Deserialize, Serialize};

use crate::run::observe::{Observer, PeriodState};
use crate::run::{LiveInput, PacedTiming};

/// The datagram sent by a hand controller (or a script).
#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct Datagram {
    seq: u64,
    /// The sender's clock (s); recorded in no way that affects control.
    #[allow(dead_code)]
    t: f64,
    /// Tip linear velocity (m/s) and angular velocity (rad/s), in the tip task's frame.
    v: [f64; 3],
    #[serde(default)]
    w: [f64; 3],
    clutch: bool,
}

/// The compact binary datagram for 1 kHz senders: the magic `PVT1`, then little-endian
/// `seq` (u64), `t` (f64, s), `v` (3 × f64, m/s), `w` (3 × f64, rad/s) and `clutch` (u8,
/// 0 or 1): 69 bytes.
pub const BINARY_MAGIC: &[u8; 4] = b"PVT1";
pub const BINARY_LEN: usize = 69;

impl Datagram {
    /// A datagram in either layout: binary when it starts with [`BINARY_MAGIC`], else JSON.
    /// `None` when it is neither (the `malformed` count).
    fn parse(bytes: &[u8]) -> Option<Self> {
        if !bytes.starts_with(BINARY_MAGIC) {
            return serde_json::from_slice(bytes).ok();
        }
        if bytes.len() != BINARY_LEN {
            return None;
        }
        let word = |i: usize| -> [u8; 8] {
            bytes[4 + 8 * i..12 + 8 * i]
                .try_into()
                .expect("eight bytes")
        };
        let f = |i: usize| f64::from_le_bytes(word(i));
        let clutch = match bytes[BINARY_LEN - 1] {
            0 => false,
            1 => true,
            _ => return None,
        };
        Some(Self {
            seq: u64::from_le_bytes(word(0)),
            t: f(1),
            v: [f(2), f(3), f(4)],
            w: [f(5), f(6), f(7)],
            clutch,
        })
    }
}

/// The binary layout of a datagram (for senders and tests): see [`BINARY_MAGIC`].
pub fn binary_datagram(
    seq: u64,
    t: f64,
    v: [f64; 3],
    w: [f64; 3],
    clutch: bool,
) -> [u8; BINARY_LEN] {
    let mut out = [0u8; BINARY_LEN];
    out[..4].copy_from_slice(BINARY_MAGIC);
    out[4..12].copy_from_slice(&seq.to_le_bytes());
    for (i, x) in [t, v[0], v[1], v[2], w[0], w[1], w[2]].iter().enumerate() {
        out[12 + 8 * i..20 + 8 * i].copy_from_slice(&x.to_le_bytes());
    }
    out[BINARY_LEN - 1] = u8::from(clutch);
    out
}

/// Settings of the live input (`[teleop]` in a scene).
#[derive(Clone, Debug, PartialEq)]
pub struct TeleopConfig {
    /// No valid datagram for this long (s): the tip command goes to zero.
    pub timeout_s: f64,
    /// Faster commanded tip speeds (m/s) are clamped to this.
    pub max_speed_m_s: f64,
    /// Datagrams from other addresses are ignored.
    pub allow_from: Vec<IpAddr>,
    /// Larger datagrams are dropped (bytes).
    pub max_datagram_bytes: usize,
}

/// What arrived and what became of it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct TeleopCounts {
    pub received: u64,
    pub accepted: u64,
    /// Not a datagram of the documented form (JSON, fields, types).
    pub malformed: u64,
    pub non_finite: u64,
    /// `seq` not newer than the last accepted one.
    pub stale: u64,
    pub oversized: u64,
    /// Accepted, with the speed clamped to `max_speed_m_s`.
    pub over_speed: u64,
    /// From an address not in `allow_from`.
    pub foreign: u64,
    /// Times the watchdog fired (no valid datagram for `timeout_s`), and periods it held.
    pub watchdog_trips: u64,
    pub watchdog_periods: u64,
    /// Periods that started later than their wall-clock time by more than one period.
    pub late_periods: u64,
}

/// The rows a live run keeps in memory for its figures (about 30 MB for the 9-joint arm on
/// the physics plant): a session of any length is drawn from at most this many periods,
/// evenly spaced; its log, recording and summary hold every period.
pub const LIVE_TRACE_ROWS: usize = 50_000;

/// The live input: a bound socket, the last good command, the watchdog, the recording.
pub struct Teleop {
    socket: UdpSocket,
    config: TeleopConfig,
    last_seq: Option<u64>,
    last_valid: Option<Instant>,
    command: Vector6<f64>,
    watchdog: bool,
    /// The watchdog's state, shared with a [`StateSender`].
    watchdog_flag: Arc<AtomicBool>,
    pub counts: TeleopCounts,
    /// input.csv, written as the run goes: (t, twist) of every period, as the controller
    /// used it; the first write error, reported by [`Teleop::finish_recording`].
    record: Option<(io::BufWriter<std::fs::File>, PathBuf)>,
    record_error: Option<io::Error>,
    buf: Vec<u8>,
}

impl Teleop {
    /// Binds `listen` (non-blocking).
    pub fn bind(listen: SocketAddr, config: TeleopConfig) -> io::Result<Self> {
        let socket = UdpSocket::bind(listen)?;
        socket.set_nonblocking(true)?;
        Ok(Self {
            socket,
            buf: vec![0; config.max_datagram_bytes + 1],
            config,
            last_seq: None,
            last_valid: None,
            command: Vector6::zeros(),
            watchdog: false,
            watchdog_flag: Arc::new(AtomicBool::new(false)),
            counts: TeleopCounts::default(),
            record: None,
            record_error: None,
        })
    }

    /// Records every period's twist to `path` as an `input.kind = "csv"` file, row by row
    /// as the run goes (values in Rust's shortest round-trip form, so a replay reads the
    /// same numbers): memory stays the same however long the session.
    pub fn record_to(&mut self, path: &Path) -> io::Result<()> {
        let mut w = io::BufWriter::new(std::fs::File::create(path)?);
        writeln!(w, "t_s,vx,vy,vz,wx,wy,wz")?;
        self.record = Some((w, path.to_path_buf()));
        Ok(())
    }

    /// Flushes the recording; the first error met while writing it, naming the file.
    pub fn finish_recording(&mut self) -> io::Result<()> {
        let Some((mut w, path)) = self.record.take() else {
            return Ok(());
        };
        let named = |e: io::Error| io::Error::new(e.kind(), format!("{}: {e}", path.display()));
        if let Some(e) = self.record_error.take() {
            return Err(named(e));
        }
        w.flush().map_err(named)
    }

    fn record_period(&mut self, t_s: f64, twist: &Vector6<f64>) {
        let Some((w, _)) = self.record.as_mut() else {
            return;
        };
        if self.record_error.is_some() {
            return;
        }
        let mut row = || -> io::Result<()> {
            write!(w, "{t_s:?}")?;
            for x in twist.iter() {
                write!(w, ",{x:?}")?;
            }
            writeln!(w)
        };
        if let Err(e) = row() {
            self.record_error = Some(e);
        }
    }

    pub fn local_addr(&self) -> io::Result<SocketAddr> {
        self.socket.local_addr()
    }

    /// A flag that reads true while the watchdog holds the command at zero.
    pub fn watchdog_flag(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.watchdog_flag)
    }

    /// Reads every datagram waiting, keeping the newest valid command.
    fn drain(&mut self, now: Instant) {
        loop {
            let (len, from) = match self.socket.recv_from(&mut self.buf) {
                Ok(x) => x,
                Err(e) if e.kind() == io::ErrorKind::WouldBlock => return,
                // Other errors (e.g. ICMP port unreachable on some systems) say nothing
                // about the hand controller: keep reading next period.
                Err(_) => return,
            };
            self.counts.received += 1;
            if !self.config.allow_from.contains(&from.ip()) {
                self.counts.foreign += 1;
                continue;
            }
            if len > self.config.max_datagram_bytes {
                self.counts.oversized += 1;
                continue;
            }
            let Some(d) = Datagram::parse(&self.buf[..len]) else {
                self.counts.malformed += 1;
                continue;
            };
            if !(d.v.iter().chain(&d.w).all(|x| x.is_finite()) && d.t.is_finite()) {
                self.counts.non_finite += 1;
                continue;
            }
            if self.last_seq.is_some_and(|s| d.seq <= s) {
                self.counts.stale += 1;
                continue;
            }
            self.last_seq = Some(d.seq);
            self.last_valid = Some(now);
            self.counts.accepted += 1;
            let mut v = Vector3::from(d.v);
            let speed = v.norm();
            if speed > self.config.max_speed_m_s {
                v *= self.config.max_speed_m_s / speed;
                self.counts.over_speed += 1;
            }
            self.command = if d.clutch {
                Vector6::new(v.x, v.y, v.z, d.w[0], d.w[1], d.w[2])
            } else {
                Vector6::zeros()
            };
        }
    }
}

impl LiveInput for Teleop {
    fn twist(&mut self, t_s: f64, late: bool) -> Vector6<f64> {
        let now = Instant::now();
        self.counts.late_periods += u64::from(late);
        self.drain(now);
        let timeout = Duration::from_secs_f64(self.config.timeout_s);
        let fresh = self.last_valid.is_some_and(|at| now - at <= timeout);
        if !fresh && self.last_valid.is_some() && !self.watchdog {
            self.counts.watchdog_trips += 1;
        }
        self.watchdog = !fresh && self.last_valid.is_some();
        self.watchdog_flag.store(self.watchdog, Ordering::Relaxed);
        let twist = if fresh {
            self.command
        } else {
            // Nothing heard yet, or silence: the tip comes to rest on the path.
            self.counts.watchdog_periods += u64::from(self.last_valid.is_some());
            Vector6::zeros()
        };
        self.record_period(t_s, &twist);
        twist
    }

    fn report(&self, timing: &PacedTiming) -> serde_json::Value {
        let c = &self.counts;
        serde_json::json!({
            "packets": c.received,
            "accepted": c.accepted,
            "dropped": c.malformed + c.non_finite + c.stale + c.oversized + c.foreign,
            "malformed": c.malformed,
            "non_finite": c.non_finite,
            "stale": c.stale,
            "oversized": c.oversized,
            "clamped": c.over_speed,
            "foreign": c.foreign,
            "watchdog_events": c.watchdog_trips,
            "watchdog_periods": c.watchdog_periods,
            "late_periods": c.late_periods,
            "overruns": timing.overruns,
            "period_jitter_us": timing.period_jitter_us,
        })
    }
}

/// `--state-to`: one JSON datagram every `every`-th period to a viewer or logger, with the
/// time, joint positions, RCM error, task scales and statuses, e-stop and watchdog state.
/// A send that fails (nobody listening) is counted, never fatal.
pub struct StateSender {
    socket: UdpSocket,
    to: SocketAddr,
    every: usize,
    period: usize,
    watchdog: Arc<AtomicBool>,
    text: String,
    pub sent: u64,
    pub failed: u64,
}

impl StateSender {
    pub fn new(to: SocketAddr, every: usize, watchdog: Arc<AtomicBool>) -> io::Result<Self> {
        let local: SocketAddr = if to.is_ipv4() {
            "0.0.0.0:0".parse().expect("an address")
        } else {
            "[::]:0".parse().expect("an address")
        };
        let socket = UdpSocket::bind(local)?;
        socket.set_nonblocking(true)?;
        Ok(Self {
            socket,
            to,
            every: every.max(1),
            period: 0,
            watchdog,
            text: String::with_capacity(512),
            sent: 0,
            failed: 0,
        })
    }
}

impl Observer for StateSender {
    fn period(&mut self, state: &PeriodState) -> Result<(), String> {
        use std::fmt::Write as _;
        let Some(status) = state.status else {
            return Ok(());
        };
        self.period += 1;
        if !(self.period - 1).is_multiple_of(self.every) {
            return Ok(());
        }
        let t = &mut self.text;
        t.clear();
        let _ = write!(t, "{{\"t\": {:?}, \"q\": [", state.t_s);
        for (i, q) in state.q.iter().enumerate() {
            let _ = write!(t, "{}{q:?}", if i > 0 { ", " } else { "" });
        }
        let _ = write!(
            t,
            "], \"rcm_error_m\": {:?}, \"scale\": [{:?}, {:?}], \"status\": [\"{}\", \"{}\"], \"estop\": {}, \"watchdog\": {}}}",
            status.rcm_error_m,
            status.scales[0],
            status.scales[1],
            status.statuses[0].name(),
            status.statuses[1].name(),
            status.estop,
            self.watchdog.load(Ordering::Relaxed)
        );
        match self.socket.send_to(t.as_bytes(), self.to) {
            Ok(_) => self.sent += 1,
            Err(_) => self.failed += 1,
        }
        Ok(())
    }

    fn finish(&mut self) -> Result<(), String> {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_layouts_read_the_same_datagram() {
        let b = binary_datagram(17, 12.345, [0.1, -0.2, 0.3], [0.0, 0.5, -1e-9], true);
        let d = Datagram::parse(&b).expect("binary");
        assert_eq!(
            (d.seq, d.t, d.v, d.w, d.clutch),
            (17, 12.345, [0.1, -0.2, 0.3], [0.0, 0.5, -1e-9], true)
        );
        let j = br#"{"seq": 17, "t": 12.345, "v": [0.1, -0.2, 0.3], "w": [0.0, 0.5, -1e-9], "clutch": true}"#;
        let d = Datagram::parse(j).expect("json");
        assert_eq!(
            (d.seq, d.t, d.v, d.w, d.clutch),
            (17, 12.345, [0.1, -0.2, 0.3], [0.0, 0.5, -1e-9], true)
        );
        // Short, long, or with a clutch byte other than 0 or 1: malformed.
        assert!(Datagram::parse(&b[..68]).is_none());
        assert!(Datagram::parse(&[&b[..], &[0]].concat()).is_none());
        let mut bad = b;
        bad[68] = 2;
        assert!(Datagram::parse(&bad).is_none());
        assert!(
            !Datagram::parse(&binary_datagram(1, 0.0, [0.0; 3], [0.0; 3], false))
                .unwrap()
                .clutch
        );
    }
}
