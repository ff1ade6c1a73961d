//! A rendered run read back as a player would: the MP4 parsed by an independent reader,
//! every sample decoded by openh264's decoder, and the pictures compared with the PNG
//! frames rendered alongside.

use std::path::{Path, PathBuf};

use pivot_render::{Recorder, RecorderOptions};
use pivot_twin::{RunOptions, Scene};

fn scene(overrides: &[&str]) -> Scene {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-velocity.toml");
    let overrides: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::load(&path, &overrides).expect("bundled scene loads")
}

fn temp_dir(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pivot-video-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

fn read_png(path: &Path) -> (u32, u32, Vec<u8>) {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    buf.truncate(info.buffer_size());
    (info.width, info.height, buf)
}

/// Peak signal-to-noise ratio of RGB (decoded) against RGBA (rendered), in dB.
fn psnr(rgb: &[u8], rgba: &[u8]) -> f64 {
    let mut sum = 0.0;
    for (p, q) in rgb.chunks(3).zip(rgba.chunks(4)) {
        for k in 0..3 {
            let d = p[k] as f64 - q[k] as f64;
            sum += d * d;
        }
    }
    let mse = sum / (rgb.len() as f64);
    10.0 * (255.0 * 255.0 / mse).log10()
}

#[test]
fn a_rendered_run_is_a_playable_h264_mp4_as_long_as_the_simulation() {
    let dir = temp_dir("playable");
    let (width, height, fps) = (320u32, 240u32, 30.0);
    let scene = scene(&[
        "plant=\"ideal\"",
        "duration_s=1.0",
        "video.size=[320, 240]",
        "video.fps=30",
    ]);
    let video = dir.join("run.mp4");
    let frames_dir = dir.join("frames");
    let mut recorder = Recorder::new(
        &scene,
        RecorderOptions {
            video: Some(video.clone()),
            frames_dir: Some(frames_dir.clone()),
        },
    )
    .expect("a Vulkan or GL adapter (CI installs lavapipe)");
    let options = RunOptions {
        observer: Some(&mut recorder),
        ..Default::default()
    };
    let result = pivot_twin::run(&scene, options).unwrap();
    assert!(result.summary.stopped.is_none());
    assert_eq!(recorder.frames(), 30);

    let size = std::fs::metadata(&video).unwrap().len();
    let file = std::io::BufReader::new(std::fs::File::open(&video).unwrap());
    let mut mp4 = mp4::Mp4Reader::read_header(file, size).unwrap();
    assert_eq!(mp4.tracks().len(), 1);
    let (&id, track) = mp4.tracks().iter().next().unwrap();
    assert_eq!(track.media_type().unwrap(), mp4::MediaType::H264);
    assert_eq!(
        (track.width() as u32, track.height() as u32),
        (width, height)
    );
    assert!((track.frame_rate() - fps).abs() < 1e-6);
    // Video time = simulated time: 30 frames of 1/30 s.
    assert!((track.duration().as_secs_f64() - 1.0).abs() < 1e-3);
    assert_eq!(mp4.sample_count(id).unwrap(), 30);
    let sps = track.sequence_parameter_set().unwrap().to_vec();
    let pps = track.picture_parameter_set().unwrap().to_vec();

    let mut decoder = openh264::decoder::Decoder::new().unwrap();
    let start_code = [0u8, 0, 0, 1];
    let mut packet = Vec::new();
    for parameter_set in [&sps, &pps] {
        packet.extend_from_slice(&start_code);
        packet.extend_from_slice(parameter_set);
    }
    let mut worst = f64::INFINITY;
    for k in 0..30u32 {
        let sample = mp4.read_sample(id, k + 1).unwrap().expect("sample");
        assert_eq!(
            sample.is_sync,
            k == 0,
            "only the first frame is a key frame in 1 s"
        );
        // Length-prefixed units back to an Annex B packet.
        let mut at = 0;
        let bytes = &sample.bytes[..];
        while at < bytes.len() {
            let len = u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap()) as usize;
            packet.extend_from_slice(&start_code);
            packet.extend_from_slice(&bytes[at + 4..at + 4 + len]);
            at += 4 + len;
        }
        assert_eq!(at, bytes.len(), "sample {k} ends on a unit boundary");
        let picture = decoder
            .decode(&packet)
            .unwrap()
            .expect("a picture per sample");
        let mut rgb = vec![0; (width * height * 3) as usize];
        picture.write_rgb8(&mut rgb);
        packet.clear();
        let (w, h, rendered) = read_png(&frames_dir.join(format!("frame_{k:05}.png")));
        assert_eq!((w, h), (width, height));
        worst = worst.min(psnr(&rgb, &rendered));
    }
    // Lossy, but the same pictures: well above the ~30 dB of visible damage.
    eprintln!("worst frame PSNR {worst:.1} dB");
    assert!(worst > 34.0, "worst frame PSNR {worst:.1} dB");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Same scene, same adapter → the same file, byte for byte (no clock or thread timing
/// leaks into the pictures or the stream).
#[test]
fn the_same_run_renders_the_same_video() {
    let dir = temp_dir("deterministic");
    let scene = scene(&["plant=\"ideal\"", "duration_s=1.0", "video.size=[160, 90]"]);
    let render = |name: &str| {
        let path = dir.join(name);
        let mut recorder = Recorder::new(
            &scene,
            RecorderOptions {
                video: Some(path.clone()),
                frames_dir: None,
            },
        )
        .expect("a Vulkan or GL adapter (CI installs lavapipe)");
        let options = RunOptions {
            observer: Some(&mut recorder),
            ..Default::default()
        };
        pivot_twin::run(&scene, options).unwrap();
        std::fs::read(path).unwrap()
    };
    let (a, b) = (render("a.mp4"), render("b.mp4"));
    assert!(a.len() > 1000);
    assert!(a == b, "two renders of one run differ");
    let _ = std::fs::remove_dir_all(&dir);
}
