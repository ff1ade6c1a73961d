//! H.264 in an MP4 file, made in-process: RGBA frames → YUV 4:2:0 → openh264 (built from
//! its bundled source) → length-prefixed NAL units → the `mp4` crate's muxer. Encoding
//! runs on its own thread so that the next frame renders meanwhile.

use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::mpsc::{sync_channel, Receiver, SyncSender};
use std::thread::JoinHandle;

use openh264::encoder::{
    BitRate, Encoder, EncoderConfig, FrameRate, FrameType, IntraFramePeriod, RateControlMode,
    UsageType,
};
use openh264::formats::{RgbaSliceU8, YUVBuffer};
use openh264::OpenH264API;

use crate::RenderError;

/// Ticks per second of the video track: 90 kHz, as MPEG streams use.
pub const TIMESCALE: u32 = 90_000;

/// The NAL units of an Annex B stream (start codes removed).
pub fn annex_b_units(stream: &[u8]) -> impl Iterator<Item = &[u8]> {
    let mut starts = Vec::new();
    let mut i = 0;
    while i + 3 <= stream.len() {
        if stream[i] == 0 && stream[i + 1] == 0 && stream[i + 2] == 1 {
            starts.push((i, i + 3));
            i += 3;
        } else {
            i += 1;
        }
    }
    let ends: Vec<usize> = starts
        .iter()
        .skip(1)
        .map(|&(code, _)| {
            // A four-byte start code's leading zero belongs to it, not to the unit before.
            if code > 0 && stream[code - 1] == 0 {
                code - 1
            } else {
                code
            }
        })
        .chain(std::iter::once(stream.len()))
        .collect();
    starts
        .into_iter()
        .zip(ends)
        .map(move |((_, begin), end)| &stream[begin..end])
}

/// What a video is made of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct VideoFormat {
    /// Pixels; both even.
    pub width: u32,
    pub height: u32,
    pub fps: f64,
    pub bitrate_bps: u32,
}

/// A synchronous encoder and muxer; [`Mp4Writer`] runs one on a thread.
pub struct H264Mp4 {
    path: PathBuf,
    width: u32,
    height: u32,
    frame_ticks: u64,
    encoder: Encoder,
    yuv: YUVBuffer,
    mp4: Option<mp4::Mp4Writer<BufWriter<File>>>,
    file: Option<BufWriter<File>>,
    frames: u64,
    /// The encoder's Annex B output and the MP4 sample made of it, reused.
    bits: Vec<u8>,
    sample: Vec<u8>,
}

fn file_error(path: &Path, e: impl std::fmt::Display) -> RenderError {
    RenderError::File {
        path: path.display().to_string(),
        message: e.to_string(),
    }
}

impl H264Mp4 {
    pub fn create(path: &Path, format: VideoFormat) -> Result<H264Mp4, RenderError> {
        let VideoFormat {
            width,
            height,
            fps,
            bitrate_bps,
        } = format;
        if !width.is_multiple_of(2) || !height.is_multiple_of(2) {
            return Err(RenderError::Size(format!(
                "{width}×{height}: H.264 4:2:0 needs even sides"
            )));
        }
        let config = EncoderConfig::new()
            .bitrate(BitRate::from_bps(bitrate_bps))
            .max_frame_rate(FrameRate::from_hz(fps as f32))
            .usage_type(UsageType::CameraVideoRealTime)
            .intra_frame_period(IntraFramePeriod::from_num_frames((2.0 * fps).ceil() as u32))
            // Every frame is kept (video time = simulated time); with skipping off, the
            // buffer-based rate control is the one openh264 runs without complaint.
            .rate_control_mode(RateControlMode::Bufferbased)
            .skip_frames(false)
            .background_detection(false)
            .adaptive_quantization(false);
        let encoder = Encoder::with_api_config(OpenH264API::from_source(), config)
            .map_err(|e| RenderError::Encoder(e.to_string()))?;
        let file = File::create(path).map_err(|e| file_error(path, e))?;
        Ok(H264Mp4 {
            path: path.to_path_buf(),
            width,
            height,
            frame_ticks: (TIMESCALE as f64 / fps).round() as u64,
            encoder,
            yuv: YUVBuffer::new(width as usize, height as usize),
            mp4: None,
            file: Some(BufWriter::new(file)),
            frames: 0,
            bits: Vec::new(),
            sample: Vec::new(),
        })
    }

    /// Encodes one frame (width × height × 4 bytes, rows top to bottom).
    pub fn push(&mut self, rgba: &[u8]) -> Result<(), RenderError> {
        let (w, h) = (self.width as usize, self.height as usize);
        if rgba.len() != w * h * 4 {
            return Err(RenderError::Size(format!(
                "frame of {} bytes for {w}×{h}",
                rgba.len()
            )));
        }
        self.yuv.read_rgba8(RgbaSliceU8::new(rgba, (w, h)));
        let stream = self
            .encoder
            .encode(&self.yuv)
            .map_err(|e| RenderError::Encoder(e.to_string()))?;
        let sync = matches!(stream.frame_type(), FrameType::IDR | FrameType::I);
        self.bits.clear();
        stream.write_vec(&mut self.bits);
        let (mut sps, mut pps) = (None, None);
        self.sample.clear();
        for unit in annex_b_units(&self.bits) {
            match unit.first().map(|b| b & 0x1f) {
                Some(7) => sps = Some(unit.to_vec()),
                Some(8) => pps = Some(unit.to_vec()),
                Some(_) => {
                    self.sample
                        .extend_from_slice(&(unit.len() as u32).to_be_bytes());
                    self.sample.extend_from_slice(unit);
                }
                None => {}
            }
        }
        if self.mp4.is_none() {
            let (Some(sps), Some(pps)) = (sps, pps) else {
                return Err(RenderError::Encoder(
                    "the first frame carries no SPS/PPS".into(),
                ));
            };
            self.start(sps, pps)?;
        }
        if self.sample.is_empty() {
            return Err(RenderError::Encoder(format!(
                "frame {} produced no picture",
                self.frames
            )));
        }
        let sample = mp4::Mp4Sample {
            start_time: self.frames * self.frame_ticks,
            duration: self.frame_ticks as u32,
            rendering_offset: 0,
            is_sync: sync,
            bytes: bytes::Bytes::copy_from_slice(&self.sample),
        };
        let mp4 = self.mp4.as_mut().expect("started above");
        mp4.write_sample(1, &sample)
            .map_err(|e| file_error(&self.path, e))?;
        self.frames += 1;
        Ok(())
    }

    fn start(&mut self, sps: Vec<u8>, pps: Vec<u8>) -> Result<(), RenderError> {
        let brand = |s: &str| s.parse::<mp4::FourCC>().expect("four characters");
        let config = mp4::Mp4Config {
            major_brand: brand("isom"),
            minor_version: 512,
            compatible_brands: vec![brand("isom"), brand("iso2"), brand("avc1"), brand("mp41")],
            timescale: 1000,
        };
        let file = self.file.take().expect("a file until started");
        let mut mp4 =
            mp4::Mp4Writer::write_start(file, &config).map_err(|e| file_error(&self.path, e))?;
        mp4.add_track(&mp4::TrackConfig {
            track_type: mp4::TrackType::Video,
            timescale: TIMESCALE,
            language: "und".into(),
            media_conf: mp4::MediaConfig::AvcConfig(mp4::AvcConfig {
                width: self.width as u16,
                height: self.height as u16,
                seq_param_set: sps,
                pic_param_set: pps,
            }),
        })
        .map_err(|e| file_error(&self.path, e))?;
        self.mp4 = Some(mp4);
        Ok(())
    }

    /// Writes the index (moov) and flushes. A file without frames is an error.
    pub fn finish(mut self) -> Result<u64, RenderError> {
        let Some(mut mp4) = self.mp4.take() else {
            return Err(file_error(&self.path, "no frames were rendered"));
        };
        mp4.write_end().map_err(|e| file_error(&self.path, e))?;
        use std::io::Write;
        mp4.into_writer()
            .flush()
            .map_err(|e| file_error(&self.path, e))?;
        Ok(self.frames)
    }
}

/// [`H264Mp4`] on its own thread. Frames travel in reused buffers: `buffer()` hands out an
/// empty one, `push` sends it filled.
pub struct Mp4Writer {
    frames: Option<SyncSender<Vec<u8>>>,
    spare: Receiver<Vec<u8>>,
    worker: Option<JoinHandle<Result<u64, RenderError>>>,
}

impl Mp4Writer {
    pub fn create(path: &Path, format: VideoFormat) -> Result<Mp4Writer, RenderError> {
        let (frame_tx, frame_rx) = sync_channel::<Vec<u8>>(2);
        let (spare_tx, spare_rx) = sync_channel::<Vec<u8>>(4);
        let (ready_tx, ready_rx) = sync_channel::<Result<(), RenderError>>(1);
        let path = path.to_path_buf();
        let worker = std::thread::Builder::new()
            .name("h264".into())
            .spawn(move || {
                let mut video = match H264Mp4::create(&path, format) {
                    Ok(v) => {
                        let _ = ready_tx.send(Ok(()));
                        v
                    }
                    Err(e) => {
                        let _ = ready_tx.send(Err(e));
                        return Ok(0);
                    }
                };
                for frame in frame_rx {
                    video.push(&frame)?;
                    let _ = spare_tx.try_send(frame);
                }
                video.finish()
            })
            .map_err(|e| RenderError::Encoder(format!("cannot start the encoder thread: {e}")))?;
        ready_rx
            .recv()
            .map_err(|_| RenderError::Encoder("the encoder thread ended".into()))??;
        Ok(Mp4Writer {
            frames: Some(frame_tx),
            spare: spare_rx,
            worker: Some(worker),
        })
    }

    /// An empty frame buffer, reused when one has come back.
    pub fn buffer(&self) -> Vec<u8> {
        self.spare.try_recv().unwrap_or_default()
    }

    /// Queues a frame; waits while two are queued.
    pub fn push(&mut self, frame: Vec<u8>) -> Result<(), RenderError> {
        let sent = self.frames.as_ref().map(|tx| tx.send(frame));
        match sent {
            Some(Ok(())) => Ok(()),
            // The worker stopped: its own error says why.
            _ => Err(self.join().err().unwrap_or_else(|| {
                RenderError::Encoder("the encoder stopped taking frames".into())
            })),
        }
    }

    fn join(&mut self) -> Result<u64, RenderError> {
        self.frames = None;
        match self.worker.take() {
            Some(w) => w
                .join()
                .map_err(|_| RenderError::Encoder("the encoder thread panicked".into()))?,
            None => Err(RenderError::Encoder("the video is already closed".into())),
        }
    }

    /// Encodes what is queued and closes the file; returns the number of frames.
    pub fn finish(mut self) -> Result<u64, RenderError> {
        self.join()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn annex_b_units_split_on_three_and_four_byte_start_codes() {
        let stream = [
            0, 0, 0, 1, 0x67, 1, 2, 0, 0, 1, 0x68, 3, 0, 0, 0, 1, 0x65, 0, 0, 4,
        ];
        let units: Vec<&[u8]> = annex_b_units(&stream).collect();
        assert_eq!(
            units,
            vec![&[0x67, 1, 2][..], &[0x68, 3][..], &[0x65, 0, 0, 4][..]]
        );
    }
}
