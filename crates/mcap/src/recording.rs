//! A run recorded as MCAP while it goes: the channels, what each period writes, and the
//! close that adds the summary and the file's index. Chunks of about 1 MiB are zstd-
//! compressed as they fill, so memory stays bounded however long the run, and a file cut
//! short is readable up to its last complete chunk.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use pivot_kinematics::{Chain, ChainData, LinkId};
use pivot_twin::record::trace::{Trace, TASK_NAMES};
use pivot_twin::run::observe::PeriodSink;
use pivot_twin::Scene;

use crate::cdr::Cdr;
use crate::messages::{self, nanoseconds};
use crate::scene_markers::scene_markers;
use crate::schemas::{self, Schema};

/// Target uncompressed size of a chunk (bytes).
const CHUNK_BYTES: u64 = 1 << 20;

/// Why a recording could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{path}: {message}")]
pub struct RecordingError {
    pub path: String,
    pub message: String,
}

/// Channel ids, one per topic.
struct Channels {
    joint_states: u16,
    joint_commands: u16,
    tf: u16,
    tip_commanded: u16,
    tip_achieved: u16,
    period: u16,
    events: u16,
    summary: u16,
}

/// The JSON Schema of `/pivot/period`'s messages.
pub const PERIOD_SCHEMA: &str = include_str!("period.schema.json");

/// An MCAP file being written as a run goes (a [`PeriodSink`]).
///
/// ```
/// use pivot_mcap::McapRecording;
/// use pivot_twin::{run, RunOptions, Scene};
///
/// let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../../scenes/paper-velocity.toml");
/// let set = ["duration_s=1.5".to_string(), "plant=\"ideal\"".to_string()];
/// let scene = Scene::load(std::path::Path::new(dir), &set)?;
/// let path = std::env::temp_dir().join(format!("pivot-doc-{}.mcap", std::process::id()));
/// let mut recording = McapRecording::create(&path, &scene)?;
/// let options = RunOptions { sink: Some(&mut recording), ..RunOptions::default() };
/// let result = run(&scene, options)?;
/// recording.close(Some(&serde_json::to_value(&result.summary)?))?;
/// assert!(std::fs::metadata(&path)?.len() > 1000);
/// # std::fs::remove_file(&path)?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct McapRecording {
    writer: mcap::Writer<BufWriter<File>>,
    path: PathBuf,
    channels: Channels,
    sequence: u32,
    chain: Chain,
    data: ChainData,
    joints: Vec<String>,
    links: Vec<String>,
    /// Link i (i ≥ 1) hangs on a moving joint: its transform changes, /tf carries it;
    /// the others are on /tf_static.
    moving: Vec<bool>,
    cdr: Cdr,
    json: String,
    /// Last period's event flags: e-stop, RCM lost, insertion limited.
    flags: [bool; 3],
}

impl McapRecording {
    /// Creates `path` and writes what a viewer needs first: the URDF, the static frames
    /// and the scene's markers.
    pub fn create(path: &Path, scene: &Scene) -> Result<McapRecording, RecordingError> {
        let fail = |e: &dyn std::fmt::Display| RecordingError {
            path: path.display().to_string(),
            message: e.to_string(),
        };
        let file = File::create(path).map_err(|e| fail(&e))?;
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(CHUNK_BYTES))
            .profile("ros2")
            .library(concat!("pivot ", env!("CARGO_PKG_VERSION")));
        let mut writer = options.create(BufWriter::new(file)).map_err(|e| fail(&e))?;
        let mut add = |topic: &str, schema: &Schema| -> Result<u16, RecordingError> {
            let id = writer
                .add_schema(schema.name, "ros2msg", schema.text().as_bytes())
                .map_err(|e| fail(&e))?;
            writer
                .add_channel(id, topic, "cdr", &BTreeMap::new())
                .map_err(|e| fail(&e))
        };
        let description = add("/robot_description", &schemas::STRING)?;
        let tf_static = add("/tf_static", &schemas::TF_MESSAGE)?;
        let markers = add("/pivot/markers", &schemas::MARKER_ARRAY)?;
        let channels = Channels {
            joint_states: add("/joint_states", &schemas::JOINT_STATE)?,
            joint_commands: add("/joint_commands", &schemas::JOINT_STATE)?,
            tf: add("/tf", &schemas::TF_MESSAGE)?,
            tip_commanded: add("/pivot/tip_twist/commanded", &schemas::TWIST_STAMPED)?,
            tip_achieved: add("/pivot/tip_twist/achieved", &schemas::TWIST_STAMPED)?,
            period: json_channel(&mut writer, "/pivot/period", "pivot/Period", PERIOD_SCHEMA)
                .map_err(|e| fail(&e))?,
            events: json_channel(&mut writer, "/pivot/events", "pivot/Event", "{}")
                .map_err(|e| fail(&e))?,
            summary: json_channel(&mut writer, "/pivot/summary", "pivot/Summary", "{}")
                .map_err(|e| fail(&e))?,
        };
        let chain = scene.chain.clone();
        let mut recording = McapRecording {
            writer,
            path: path.to_path_buf(),
            channels,
            sequence: 0,
            data: chain.new_data(),
            links: chain.link_names().to_vec(),
            moving: (0..chain.link_names().len())
                .map(|i| i > 0 && chain.dofs_moving(LinkId(i)) > chain.dofs_moving(LinkId(i - 1)))
                .collect(),
            joints: scene.joint_names(),
            chain,
            cdr: Cdr::default(),
            json: String::new(),
            flags: [false; 3],
        };
        recording.write_start(scene, [description, tf_static, markers])?;
        Ok(recording)
    }

    fn error(&self, e: impl std::fmt::Display) -> RecordingError {
        RecordingError {
            path: self.path.display().to_string(),
            message: e.to_string(),
        }
    }

    fn send(
        &mut self,
        channel: u16,
        t_s: f64,
        bytes_from_json: bool,
    ) -> Result<(), RecordingError> {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: nanoseconds(t_s),
            publish_time: nanoseconds(t_s),
        };
        self.sequence = self.sequence.wrapping_add(1);
        let data = if bytes_from_json {
            self.json.as_bytes()
        } else {
            self.cdr.bytes()
        };
        self.writer
            .write_to_known_channel(&header, data)
            .map_err(|e| RecordingError {
                path: self.path.display().to_string(),
                message: e.to_string(),
            })
    }

    /// The URDF, the registered RCM point as a static frame, the scene's markers.
    fn write_start(
        &mut self,
        scene: &Scene,
        [description, tf_static, markers]: [u16; 3],
    ) -> Result<(), RecordingError> {
        let urdf = std::fs::read_to_string(&scene.urdf).map_err(|e| self.error(e))?;
        messages::string(&mut self.cdr, &urdf);
        self.send(description, 0.0, false)?;
        let base = self.links[0].clone();
        let rcm = Isometry3::from_parts(
            Translation3::from(scene.trocar.coords),
            UnitQuaternion::identity(),
        );
        self.chain
            .forward_kinematics(&scene.initial_q, &mut self.data)
            .map_err(|e| self.error(e))?;
        let fixed = (1..self.links.len()).filter(|&i| !self.moving[i]);
        messages::tf_message(&mut self.cdr, 1 + fixed.clone().count());
        messages::transform(&mut self.cdr, 0.0, &base, "rcm_point", &rcm);
        for i in fixed {
            let relative = self.relative_pose(i);
            messages::transform(
                &mut self.cdr,
                0.0,
                &self.links[i - 1],
                &self.links[i],
                &relative,
            );
        }
        self.send(tf_static, 0.0, false)?;
        let list = scene_markers(scene);
        messages::marker_array(&mut self.cdr, 0.0, &base, &list);
        self.send(markers, 0.0, false)
    }

    /// Writes the summary and the file's index, and closes it.
    pub fn close(mut self, summary: Option<&serde_json::Value>) -> Result<(), RecordingError> {
        if let Some(s) = summary {
            self.json.clear();
            self.json.push_str(&s.to_string());
            let t = s["duration_s"].as_f64().unwrap_or(0.0);
            self.send(self.channels.summary, t, true)?;
        }
        self.writer.finish().map_err(|e| self.error(e))?;
        Ok(())
    }

    fn write_period(
        &mut self,
        trace: &Trace,
        cannula: Option<&Isometry3<f64>>,
    ) -> Result<(), RecordingError> {
        let k = trace.len() - 1;
        let n = trace.joints;
        let t = trace.t_s[k];
        let row = k * n..(k + 1) * n;
        let (q, dq) = match trace.q_true.len() >= (k + 1) * n {
            true => (&trace.q_true[row.clone()], &trace.dq_true[row.clone()]),
            false => (&trace.q_cmd[row.clone()], &trace.dq_cmd[row.clone()]),
        };
        messages::joint_state(&mut self.cdr, t, &self.joints, q, dq);
        self.send(self.channels.joint_states, t, false)?;
        messages::joint_state(
            &mut self.cdr,
            t,
            &self.joints,
            &trace.q_cmd[row.clone()],
            &trace.dq_cmd[row],
        );
        self.send(self.channels.joint_commands, t, false)?;
        self.write_tf(t, q, cannula)?;
        messages::twist_stamped(
            &mut self.cdr,
            t,
            &self.links[0],
            trace.twist_cmd[k].as_slice(),
        );
        self.send(self.channels.tip_commanded, t, false)?;
        messages::twist_stamped(
            &mut self.cdr,
            t,
            &self.links[0],
            trace.twist_ach[k].as_slice(),
        );
        self.send(self.channels.tip_achieved, t, false)?;
        period_json(&mut self.json, trace, k);
        self.send(self.channels.period, t, true)?;
        self.write_events(trace, k)
    }

    /// Each chain link in its parent link's frame, and the cannula in the base frame.
    fn write_tf(
        &mut self,
        t: f64,
        q: &[f64],
        cannula: Option<&Isometry3<f64>>,
    ) -> Result<(), RecordingError> {
        self.chain
            .forward_kinematics(q, &mut self.data)
            .map_err(|e| self.error(e))?;
        let moving = self.moving.iter().filter(|&&m| m).count();
        messages::tf_message(&mut self.cdr, moving + cannula.is_some() as usize);
        for i in (1..self.links.len()).filter(|&i| self.moving[i]) {
            let relative = self.relative_pose(i);
            messages::transform(
                &mut self.cdr,
                t,
                &self.links[i - 1],
                &self.links[i],
                &relative,
            );
        }
        if let Some(c) = cannula {
            messages::transform(&mut self.cdr, t, &self.links[0], "cannula", c);
        }
        self.send(self.channels.tf, t, false)
    }

    /// Link `i` in link `i − 1`'s frame at the last forward kinematics.
    fn relative_pose(&self, i: usize) -> Isometry3<f64> {
        let pose = |i: usize| {
            let m = self.data.link_pose(LinkId(i));
            Isometry3::from_parts(
                m.translation,
                UnitQuaternion::from_rotation_matrix(&m.rotation),
            )
        };
        pose(i - 1).inverse() * pose(i)
    }

    /// A JSON event when an e-stop, an RCM loss or an insertion limit starts or ends.
    fn write_events(&mut self, trace: &Trace, k: usize) -> Result<(), RecordingError> {
        let now = [
            trace.estop[k],
            trace.rcm_lost[k],
            trace.insertion_limited[k],
        ];
        for (i, name) in ["estop", "rcm_lost", "insertion_limited"]
            .iter()
            .enumerate()
        {
            if now[i] != self.flags[i] {
                self.json.clear();
                let phase = if now[i] { "start" } else { "end" };
                let _ = write!(
                    self.json,
                    r#"{{"t_s":{},"event":"{name}","phase":"{phase}"}}"#,
                    trace.t_s[k]
                );
                self.send(self.channels.events, trace.t_s[k], true)?;
            }
        }
        self.flags = now;
        Ok(())
    }
}

fn json_channel(
    writer: &mut mcap::Writer<BufWriter<File>>,
    topic: &str,
    name: &str,
    schema: &str,
) -> mcap::McapResult<u16> {
    let id = writer.add_schema(name, "jsonschema", schema.as_bytes())?;
    writer.add_channel(id, topic, "json", &BTreeMap::new())
}

/// `/pivot/period`: the period's controller record, as log.csv has it.
fn period_json(out: &mut String, trace: &Trace, k: usize) {
    out.clear();
    let n = trace.joints;
    let _ = write!(out, r#"{{"t_s":{}"#, trace.t_s[k]);
    for (t, name) in TASK_NAMES.iter().enumerate() {
        let _ = write!(
            out,
            r#","scale_{name}":{},"status_{name}":"{}""#,
            trace.scale[k][t],
            trace.status[k][t].name()
        );
    }
    out.push_str(r#","saturated":["#);
    let mut first = true;
    for j in 0..n {
        if (trace.saturated[k] >> j) & 1 == 1 {
            let _ = write!(out, "{}{j}", if first { "" } else { "," });
            first = false;
        }
    }
    let _ = write!(
        out,
        r#"],"rcm_error_m":{},"insertion_depth_m":{},"deviation_rad":{},"estop":{},"held":{},"rcm_lost":{},"insertion_limited":{}"#,
        trace.rcm_error_m[k],
        trace.insertion_depth_m[k],
        trace.deviation_rad[k],
        trace.estop[k],
        trace.held[k],
        trace.rcm_lost[k],
        trace.insertion_limited[k]
    );
    for (name, series) in [("box_lo", &trace.dq_lo), ("box_hi", &trace.dq_hi)] {
        let _ = write!(out, r#","{name}":["#);
        for (j, v) in series[k * n..(k + 1) * n].iter().enumerate() {
            let comma = if j == 0 { "" } else { "," };
            let _ = match v.is_finite() {
                true => write!(out, "{comma}{v}"),
                // JSON has no infinity: an unbounded side of the box is null.
                false => write!(out, "{comma}null"),
            };
        }
        out.push(']');
    }
    if let Some(p) = trace.port.get(k) {
        let _ = write!(
            out,
            r#","rcm_measured_m":{},"port_depth_m":{},"contact_force_n":{},"trocar_displacement_m":{}"#,
            p.lateral_offset_m, p.insertion_depth_m, p.contact_force_n, p.trocar_displacement_m
        );
    }
    out.push('}');
}

impl PeriodSink for McapRecording {
    fn period(&mut self, trace: &Trace, cannula: Option<&Isometry3<f64>>) -> Result<(), String> {
        self.write_period(trace, cannula).map_err(|e| e.to_string())
    }

    fn flush(&mut self) -> Result<(), String> {
        self.writer.flush().map_err(|e| self.error(e).to_string())
    }
}
