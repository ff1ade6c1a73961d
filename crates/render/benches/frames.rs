//! Frames per second of `pivot run --video` at 1280×720: rendering (with and without 4×
//! MSAA), H.264 encoding alone, and both together as the recorder runs them (render on this
//! thread, encode on the writer's), each per frame. The robot moves every frame and the tip
//! path holds 300 segments, as at the end of a 10 s run at 30 fps. The robot is drawn with
//! Kinova's meshes simplified to half a pixel (the default) and, side by side, as
//! primitives (its collision capsules) and with the meshes as the files have them.

use std::path::{Path, PathBuf};

use criterion::{criterion_group, criterion_main, Criterion};
use nalgebra::Point3;
use pivot_render::robot_view::BACKGROUND_SRGB;
use pivot_render::video::{H264Mp4, Mp4Writer, VideoFormat};
use pivot_render::{Camera, FrameContent, Gpu, RenderSize, Renderer, RobotView};
use pivot_twin::Scene;

const WIDTH: u32 = 1280;
const HEIGHT: u32 = 720;
const FORMAT: VideoFormat = VideoFormat {
    width: WIDTH,
    height: HEIGHT,
    fps: 30.0,
    bitrate_bps: 6_000_000,
};

/// paper-velocity on the ideal plant with `set` (the robot drawn as its meshes unless it
/// says otherwise).
fn scene(set: &[&str]) -> Scene {
    let path = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-velocity.toml");
    let mut all = vec!["plant=\"ideal\"".to_string()];
    all.extend(set.iter().map(|s| s.to_string()));
    Scene::load(&path, &all).unwrap()
}

/// A pose per frame: the start pose with every joint swinging.
fn pose(scene: &Scene, k: usize) -> Vec<f64> {
    scene
        .initial_q
        .iter()
        .enumerate()
        .map(|(i, q)| q + 0.15 * (0.07 * k as f64 + i as f64).sin())
        .collect()
}

struct Bench {
    scene: Scene,
    view: RobotView,
    camera: Camera,
    content: FrameContent,
    path: Vec<Point3<f64>>,
    k: usize,
}

impl Bench {
    fn new(set: &[&str]) -> Bench {
        let scene = scene(set);
        let mut view = RobotView::new(&scene).unwrap();
        let path = (0..301)
            .map(|k| {
                view.set_pose(&pose(&scene, k)).unwrap();
                Point3::from(view.tip().translation.vector)
            })
            .collect();
        Bench {
            camera: Camera::new(&scene.video.camera, WIDTH, HEIGHT),
            view,
            scene,
            content: FrameContent::default(),
            path,
            k: 0,
        }
    }

    /// The next frame's draw list.
    fn next(&mut self) -> &mut FrameContent {
        self.k = (self.k + 1) % 300;
        self.view.set_pose(&pose(&self.scene, self.k)).unwrap();
        self.view.fill(&mut self.content, None, &self.path);
        &mut self.content
    }
}

fn renderer(msaa: u32) -> Renderer {
    let size = RenderSize {
        width: WIDTH,
        height: HEIGHT,
        msaa,
    };
    Renderer::new(Gpu::headless().unwrap(), size, BACKGROUND_SRGB).unwrap()
}

fn frames(c: &mut Criterion) {
    let out = std::env::temp_dir().join(format!("pivot-bench-{}", std::process::id()));
    std::fs::create_dir_all(&out).unwrap();
    let mut group = c.benchmark_group("frame_1280x720");
    group.sample_size(30);
    let mut bench = Bench::new(&[]);
    let mut primitives = Bench::new(&["video.robot=\"collision\""]);
    let mut unsimplified = Bench::new(&["video.mesh_tolerance_m=0"]);
    eprintln!("adapter: {}", Gpu::headless().unwrap().adapter);
    let mut rgba = Vec::new();
    for msaa in [1, 4] {
        let mut r = renderer(msaa);
        group.bench_function(format!("render msaa{msaa}, meshes"), |b| {
            b.iter(|| {
                let camera = bench.camera.clone();
                r.render(&camera, bench.next(), &mut rgba).unwrap()
            })
        });
    }
    let mut r = renderer(4);
    group.bench_function("render msaa4, primitives", |b| {
        b.iter(|| {
            let camera = primitives.camera.clone();
            r.render(&camera, primitives.next(), &mut rgba).unwrap()
        })
    });

    // Encoding alone, on 30 different pictures in turn.
    let mut r = renderer(4);
    let pictures: Vec<Vec<u8>> = (0..30)
        .map(|_| {
            let mut p = Vec::new();
            let camera = bench.camera.clone();
            r.render(&camera, bench.next(), &mut p).unwrap();
            p
        })
        .collect();
    let mut encoder = H264Mp4::create(&out.join("encode.mp4"), FORMAT).unwrap();
    let mut i = 0;
    group.bench_function("encode h264", |b| {
        b.iter(|| {
            i = (i + 1) % pictures.len();
            encoder.push(&pictures[i]).unwrap()
        })
    });
    encoder.finish().unwrap();

    // What the recorder does: render here, encode on the writer's thread.
    let robots = [
        ("meshes", &mut bench),
        ("primitives", &mut primitives),
        ("meshes unsimplified", &mut unsimplified),
    ];
    for (name, robot) in robots {
        let mut writer = Mp4Writer::create(&out.join(format!("{name}.mp4")), FORMAT).unwrap();
        group.bench_function(format!("render msaa4 + encode (recorder), {name}"), |b| {
            b.iter(|| {
                let mut frame = writer.buffer();
                let camera = robot.camera.clone();
                r.render(&camera, robot.next(), &mut frame).unwrap();
                writer.push(frame).unwrap()
            })
        });
        writer.finish().unwrap();
    }
    group.finish();
    let _ = std::fs::remove_dir_all(Path::new(&out));
}

/// The machine's speed during the run (see BENCHMARKS.md).
fn calibration(c: &mut Criterion) {
    c.bench_function("calibration/200 dependent multiply-adds", |b| {
        b.iter(|| pivot_testkit::dependent_chain(200, std::hint::black_box(1.0)))
    });
}

criterion_group!(benches, calibration, frames);
criterion_main!(benches);
