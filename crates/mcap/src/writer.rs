//! The MCAP file itself, on the writer thread: the channels, what each period writes,
//! and the close that adds the summary and the file's index. Chunks of about 1 MiB are
//! zstd-compressed as they fill, so memory stays bounded however long the run.

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use pivot_kinematics::{Chain, ChainData, LinkId};
use pivot_twin::record::trace::TASK_NAMES;
use pivot_twin::Scene;

use crate::cdr::Cdr;
use crate::messages::{self, nanoseconds};
use crate::row::PeriodRow;
use crate::scene_markers::scene_markers;
use crate::schemas::{self, Schema};
use crate::{RecordingError, PERIOD_SCHEMA};

/// Target uncompressed size of a chunk (bytes).
const CHUNK_BYTES: u64 = 1 << 20;

/// Which buffer a message's bytes are in.
#[derive(Clone, Copy)]
enum Body {
    Cdr,
    Json,
}

/// An error writing the file at `path`.
fn failed(path: &Path, e: impl std::fmt::Display) -> RecordingError {
    RecordingError {
        path: path.display().to_string(),
        message: e.to_string(),
    }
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

/// The open file and the buffers its messages are built in.
pub(crate) struct McapFile {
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
    /// The publish time of the period being written (wall clock, live runs); else the
    /// log time.
    publish_ns: Option<u64>,
}

impl McapFile {
    /// Creates `path` and writes what a viewer needs first: the URDF, the static frames
    /// and the scene's markers.
    pub fn create(path: &Path, scene: &Scene) -> Result<McapFile, RecordingError> {
        let fail = |e: &dyn std::fmt::Display| failed(path, e);
        let file = File::create(path).map_err(|e| fail(&e))?;
        let options = mcap::WriteOptions::new()
            .compression(Some(mcap::Compression::Zstd))
            .chunk_size(Some(CHUNK_BYTES))
            .compression_threads(0)
            .compression_level(1)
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
        let mut recording = McapFile {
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
            publish_ns: None,
        };
        recording.write_start(scene, [description, tf_static, markers])?;
        Ok(recording)
    }

    fn error(&self, e: impl std::fmt::Display) -> RecordingError {
        failed(&self.path, e)
    }

    fn send(&mut self, channel: u16, t_s: f64, body: Body) -> Result<(), RecordingError> {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: nanoseconds(t_s),
            publish_time: self.publish_ns.unwrap_or(nanoseconds(t_s)),
        };
        self.sequence = self.sequence.wrapping_add(1);
        let data = match body {
            Body::Cdr => self.cdr.bytes(),
            Body::Json => self.json.as_bytes(),
        };
        self.writer
            .write_to_known_channel(&header, data)
            .map_err(|e| failed(&self.path, e))
    }

    /// The URDF, the registered RCM point as a static frame, the scene's markers.
    fn write_start(
        &mut self,
        scene: &Scene,
        [description, tf_static, markers]: [u16; 3],
    ) -> Result<(), RecordingError> {
        let urdf = std::fs::read_to_string(&scene.urdf).map_err(|e| self.error(e))?;
        messages::string(&mut self.cdr, &urdf);
        self.send(description, 0.0, Body::Cdr)?;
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
        self.send(tf_static, 0.0, Body::Cdr)?;
        let list = scene_markers(scene);
        messages::marker_array(&mut self.cdr, 0.0, &base, &list);
        self.send(markers, 0.0, Body::Cdr)
    }

    /// Writes the summary (JSON, at simulated time `t_s`) and the file's index, and
    /// closes it.
    pub fn close(mut self, summary: Option<(f64, String)>) -> Result<(), RecordingError> {
        if let Some((t_s, text)) = summary {
            self.json = text;
            self.send(self.channels.summary, t_s, Body::Json)?;
        }
        self.writer.finish().map_err(|e| self.error(e))?;
        Ok(())
    }

    /// One period's messages.
    pub fn period(&mut self, row: &PeriodRow) -> Result<(), RecordingError> {
        let t = row.t_s;
        self.publish_ns = row.wall_ns;
        let (q, dq) = match row.q_meas.is_empty() {
            true => (&row.q_cmd, &row.dq_cmd),
            false => (&row.q_meas, &row.dq_meas),
        };
        messages::joint_state(&mut self.cdr, t, &self.joints, q, dq);
        self.send(self.channels.joint_states, t, Body::Cdr)?;
        messages::joint_state(&mut self.cdr, t, &self.joints, &row.q_cmd, &row.dq_cmd);
        self.send(self.channels.joint_commands, t, Body::Cdr)?;
        self.write_tf(t, q, row.cannula.as_ref())?;
        messages::twist_stamped(&mut self.cdr, t, &self.links[0], &row.twist_cmd);
        self.send(self.channels.tip_commanded, t, Body::Cdr)?;
        messages::twist_stamped(&mut self.cdr, t, &self.links[0], &row.twist_ach);
        self.send(self.channels.tip_achieved, t, Body::Cdr)?;
        period_json(&mut self.json, row);
        self.send(self.channels.period, t, Body::Json)?;
        self.write_events(row)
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
        self.send(self.channels.tf, t, Body::Cdr)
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
    fn write_events(&mut self, row: &PeriodRow) -> Result<(), RecordingError> {
        let now = [row.estop, row.rcm_lost, row.insertion_limited];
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
                    row.t_s
                );
                self.send(self.channels.events, row.t_s, Body::Json)?;
            }
        }
        self.flags = now;
        Ok(())
    }

    /// Ends the current chunk: what was written so far is readable.
    pub fn flush(&mut self) -> Result<(), RecordingError> {
        self.writer.flush().map_err(|e| self.error(e))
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
fn period_json(out: &mut String, row: &PeriodRow) {
    out.clear();
    let _ = write!(out, r#"{{"t_s":{}"#, row.t_s);
    for (t, name) in TASK_NAMES.iter().enumerate() {
        let (scale, status) = (row.scale[t], row.status[t].name());
        let _ = write!(out, r#","scale_{name}":{scale},"status_{name}":"{status}""#);
    }
    out.push_str(r#","saturated":["#);
    let mut first = true;
    for j in (0..row.q_cmd.len()).filter(|j| (row.saturated >> j) & 1 == 1) {
        let _ = write!(out, "{}{j}", if first { "" } else { "," });
        first = false;
    }
    let _ = write!(
        out,
        r#"],"rcm_error_m":{},"insertion_depth_m":{},"deviation_rad":{},"estop":{},"held":{},"rcm_lost":{},"insertion_limited":{}"#,
        row.rcm_error_m,
        row.insertion_depth_m,
        row.deviation_rad,
        row.estop,
        row.held,
        row.rcm_lost,
        row.insertion_limited
    );
    for (name, series) in [("box_lo", &row.box_lo), ("box_hi", &row.box_hi)] {
        let _ = write!(out, r#","{name}":["#);
        for (j, v) in series.iter().enumerate() {
            let comma = if j == 0 { "" } else { "," };
            let _ = match v.is_finite() {
                true => write!(out, "{comma}{v}"),
                // JSON has no infinity: an unbounded side of the box is null.
                false => write!(out, "{comma}null"),
            };
        }
        out.push(']');
    }
    if let Some(p) = &row.port {
        let _ = write!(
            out,
            r#","rcm_measured_m":{},"port_depth_m":{},"contact_force_n":{},"trocar_displacement_m":{}"#,
            p.lateral_offset_m, p.insertion_depth_m, p.contact_force_n, p.trocar_displacement_m
        );
    }
    out.push('}');
}
