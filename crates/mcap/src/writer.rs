//! The MCAP file itself, on the writer thread: the channels, what each period writes,
//! and the close that adds the summary and the file's index. Chunks of about 1 MiB are
//! zstd-compressed as they fill, so memory stays bounded however long the run.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Translation3, UnitQuaternion};
use pivot_kinematics::{Chain, ChainData, LinkId};
use pivot_twin::Scene;

use crate::cdr::Cdr;
use crate::messages::{self, nanoseconds};
use crate::row::PeriodRow;
use crate::scene_markers::scene_markers;
use crate::schemas::{self, Schema};
use crate::RecordingError;

/// Target uncompressed size of a chunk (bytes).
const CHUNK_BYTES: u64 = 1 << 20;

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
    /// The port's load on the body wall (physics plant).
    wrench: Option<u16>,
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
    /// Last period's event flags: e-stop, RCM lost, insertion limited, watchdog.
    flags: [bool; 4],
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
            period: add("/pivot/period", &schemas::PERIOD)?,
            events: add("/pivot/events", &schemas::EVENT)?,
            summary: add("/pivot/summary", &schemas::STRING)?,
            wrench: match scene.physics {
                Some(_) => Some(add("/pivot/trocar/wrench", &schemas::WRENCH_STAMPED)?),
                None => None,
            },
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
            flags: [false; 4],
            publish_ns: None,
        };
        recording.write_start(scene, [description, tf_static, markers])?;
        Ok(recording)
    }

    fn error(&self, e: impl std::fmt::Display) -> RecordingError {
        failed(&self.path, e)
    }

    /// Writes the message in the CDR buffer on `channel` at simulated time `t_s`.
    fn send(&mut self, channel: u16, t_s: f64) -> Result<(), RecordingError> {
        let header = mcap::records::MessageHeader {
            channel_id: channel,
            sequence: self.sequence,
            log_time: nanoseconds(t_s),
            publish_time: self.publish_ns.unwrap_or(nanoseconds(t_s)),
        };
        self.sequence = self.sequence.wrapping_add(1);
        self.writer
            .write_to_known_channel(&header, self.cdr.bytes())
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
        self.send(description, 0.0)?;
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
        self.send(tf_static, 0.0)?;
        let list = scene_markers(scene);
        messages::marker_array(&mut self.cdr, 0.0, &base, &list);
        self.send(markers, 0.0)
    }

    /// Writes the summary (its JSON text, at simulated time `t_s`) and the file's index,
    /// and closes it.
    pub fn close(mut self, summary: Option<(f64, String)>) -> Result<(), RecordingError> {
        if let Some((t_s, text)) = summary {
            messages::string(&mut self.cdr, &text);
            self.send(self.channels.summary, t_s)?;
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
        self.send(self.channels.joint_states, t)?;
        messages::joint_state(&mut self.cdr, t, &self.joints, &row.q_cmd, &row.dq_cmd);
        self.send(self.channels.joint_commands, t)?;
        self.write_tf(t, q, row.cannula.as_ref())?;
        messages::twist_stamped(&mut self.cdr, t, &self.links[0], &row.twist_cmd);
        self.send(self.channels.tip_commanded, t)?;
        messages::twist_stamped(&mut self.cdr, t, &self.links[0], &row.twist_ach);
        self.send(self.channels.tip_achieved, t)?;
        messages::period(&mut self.cdr, row);
        self.send(self.channels.period, t)?;
        if let (Some(channel), Some((force, torque))) = (self.channels.wrench, &row.wall_wrench) {
            messages::wrench_stamped(&mut self.cdr, t, "cannula", force, torque);
            self.send(channel, t)?;
        }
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
        self.send(self.channels.tf, t)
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

    /// An event when an e-stop, an RCM loss, an insertion limit or the tele-op
    /// watchdog's hold starts or ends.
    fn write_events(&mut self, row: &PeriodRow) -> Result<(), RecordingError> {
        let now = [row.estop, row.rcm_lost, row.insertion_limited, row.watchdog];
        for (i, name) in ["estop", "rcm_lost", "insertion_limited", "watchdog"]
            .iter()
            .enumerate()
        {
            if now[i] != self.flags[i] {
                let phase = if now[i] { "start" } else { "end" };
                messages::event(&mut self.cdr, row.t_s, name, phase);
                self.send(self.channels.events, row.t_s)?;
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
