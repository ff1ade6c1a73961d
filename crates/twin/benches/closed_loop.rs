//! The whole loop per control period on the paper-velocity scene (goal: ≥ 15× real
//! time without rendering, i.e. ≤ 66.7 µs per 1 ms period), and its stages measured in the
//! same run: the physics plant's period (gravity compensation, Rapier step, Parry
//! measurement), the controller's step (kinematics, tasks, box, SNS), and the same loop on
//! the ideal plant.

use std::hint::black_box;
use std::path::Path;

use criterion::{criterion_group, criterion_main, Criterion};
use pivot_control::Controller;
use pivot_twin::run::input::InputCursor;
use pivot_twin::run::physics_plant::PhysicsPlant;
use pivot_twin::run::plant::Plant;
use pivot_twin::{run, RunOptions, Scene, Session};

const SECONDS: f64 = 2.0;

fn scene(plant: &str) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-velocity.toml");
    Scene::load(
        &path,
        &[
            format!("duration_s={SECONDS}"),
            format!("plant=\"{plant}\""),
        ],
    )
    .unwrap()
}

fn whole_runs(c: &mut Criterion) {
    c.bench_function("calibration/200 dependent multiply-adds", |b| {
        b.iter(|| pivot_testkit::dependent_chain(200, black_box(1.0)))
    });
    let mut g = c.benchmark_group("run 2 s of paper-velocity (2000 periods)");
    g.sample_size(10);
    for plant in ["physics", "ideal"] {
        let s = scene(plant);
        g.bench_function(plant, |b| {
            b.iter(|| black_box(run(&s, RunOptions::default()).unwrap().summary.steps))
        });
        // The same periods stepped one by one with the scene's twists, as the Python
        // package's Twin steps them (its benchmark is crates/python/bench/bench.py).
        let twists = input_twists(&s);
        g.bench_function(format!("{plant}, stepped (Session)"), |b| {
            b.iter(|| {
                let mut session = Session::new(s.clone()).unwrap();
                for twist in &twists {
                    black_box(session.step(twist).unwrap());
                }
                session.periods()
            })
        });
    }
    g.finish();
}

/// The scene's commanded twist of every period.
fn input_twists(s: &Scene) -> Vec<nalgebra::Vector6<f64>> {
    let mut cursor = InputCursor::default();
    (0..s.steps)
        .map(|k| s.input.twist(k as f64 * s.period_s(), &mut cursor))
        .collect()
}

/// One period's stages, stepping a live scene forward (wrapping round its input).
fn stages(c: &mut Criterion) {
    let s = scene("physics");
    let setup = s.physics.as_ref().unwrap();
    let mut plant = PhysicsPlant::new(setup, &s.robot, &s.initial_q).unwrap();
    let mut ctl = Controller::new(s.chain.clone(), s.limits.clone(), s.controller.clone()).unwrap();
    let n = s.chain.dof();
    let (mut q, mut dq) = (vec![0.0; n], vec![0.0; n]);
    let (mut q_cmd, mut dq_cmd) = (s.initial_q.clone(), vec![0.0; n]);
    let mut k = 0usize;
    let mut cursor = InputCursor::default();
    let mut g = c.benchmark_group("one period's stages");
    g.bench_function("controller step (kinematics, tasks, box, SNS)", |b| {
        b.iter(|| {
            let t = (k % s.steps) as f64 * s.period_s();
            if k.is_multiple_of(s.steps) {
                cursor = InputCursor::default();
            }
            k += 1;
            let twist = s.input.twist(t, &mut cursor);
            plant.read(&mut q, &mut dq);
            let r = ctl.step(&q, &dq, &s.trocar, &twist).unwrap();
            q_cmd.copy_from_slice(&r.q_command);
            dq_cmd.copy_from_slice(&r.dq_command);
        })
    });
    g.bench_function(
        "physics plant period (Rapier step, port measurement)",
        |b| b.iter(|| plant.command(black_box(&q_cmd), black_box(&dq_cmd))),
    );
    // The acceleration-level controller on its own scene, closed on its own command.
    closed_step(
        &mut g,
        "controller step, acceleration level (box, biased tasks, SNS)",
        "paper-acceleration.toml",
        &[],
    );
    g.finish();
}

/// A scene's controller step closed on its own command (ideal plant), over the whole scene
/// and round again, at the level the scene names.
fn closed_step(
    g: &mut criterion::BenchmarkGroup<criterion::measurement::WallTime>,
    name: &str,
    file: &str,
    sets: &[&str],
) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../scenes")
        .join(file);
    let mut all: Vec<String> = vec!["plant=\"ideal\"".into()];
    all.extend(sets.iter().map(|s| s.to_string()));
    let s = Scene::load(&path, &all).unwrap();
    let n = s.chain.dof();
    let (mut q, mut dq) = (s.initial_q.clone(), vec![0.0; n]);
    let (mut k, mut cursor) = (0usize, InputCursor::default());
    let mut ctl = Controller::new(s.chain.clone(), s.limits.clone(), s.controller.clone()).unwrap();
    g.bench_function(name, |b| {
        b.iter(|| {
            if k.is_multiple_of(s.steps) {
                cursor = InputCursor::default();
                ctl.reset(&s.initial_q);
                q.copy_from_slice(&s.initial_q);
                dq.fill(0.0);
            }
            let t = (k % s.steps) as f64 * s.period_s();
            k += 1;
            let twist = s.input.twist(t, &mut cursor);
            let r = ctl.step(&q, &dq, &s.trocar, &twist).unwrap();
            q.copy_from_slice(&r.q_command);
            dq.copy_from_slice(&r.dq_command);
        })
    });
}

/// The controller step with the stop on the path (pivot's defaults) beside the
/// paper's controller, in the same run, at both levels.
fn stop_on_path(c: &mut Criterion) {
    let paper = [
        "controller.synchronized_stop=false",
        "controller.tip_infeasible=\"release\"",
    ];
    let mut g = c.benchmark_group("controller step: stop on the path vs the paper's");
    closed_step(&mut g, "velocity, paper's", "paper-velocity.toml", &paper);
    closed_step(&mut g, "velocity, on the path", "paper-velocity.toml", &[]);
    closed_step(
        &mut g,
        "acceleration, paper's",
        "paper-acceleration.toml",
        &[],
    );
    closed_step(
        &mut g,
        "acceleration, on the path",
        "paper-acceleration.toml",
        &[
            "controller.synchronized_stop=true",
            "controller.tip_infeasible=\"stop\"",
            "controller.estop=\"on-path\"",
        ],
    );
    g.finish();
}

/// The physics plant's period with each arm model, side by side in one run: the
/// plant replays the commands of a 2 s paper-velocity run (recorded once on the ideal
/// plant), from a fresh plant each iteration; the time per iteration over 2000 periods.
fn arm_models(c: &mut Criterion) {
    let recorded = run(&scene("ideal"), RunOptions::default()).unwrap().trace;
    let n = scene("ideal").chain.dof();
    let periods = recorded.len();
    let mut g = c.benchmark_group("physics plant, 2000 periods of paper-velocity's commands");
    g.sample_size(10);
    for (name, arm, contact) in [
        ("multibody", "multibody", "rapier"),
        ("joint-space", "joint-space", "rapier"),
        ("joint-space, pivot's contact", "joint-space", "pivot"),
    ] {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenes/paper-velocity.toml");
        let s = Scene::load(
            &path,
            &[
                format!("duration_s={SECONDS}"),
                format!("physics.arm=\"{arm}\""),
                format!("physics.contact=\"{contact}\""),
            ],
        )
        .unwrap();
        let setup = s.physics.clone().unwrap();
        g.bench_function(name, |b| {
            b.iter_batched(
                || PhysicsPlant::new(&setup, &s.robot, &s.initial_q).unwrap(),
                |mut plant| {
                    for k in 0..periods {
                        plant.command(
                            &recorded.q_cmd[k * n..(k + 1) * n],
                            &recorded.dq_cmd[k * n..(k + 1) * n],
                        );
                    }
                    plant
                },
                criterion::BatchSize::PerIteration,
            )
        });
    }
    g.finish();
}

/// The controller step with the null-space damping level (pivot's default) beside
/// the same scene without it, in the same run, at both levels (paper-acceleration with
/// pivot's defaults otherwise).
fn null_space_damping(c: &mut Criterion) {
    let off = "controller.null_space_damping_per_s=0";
    let defaults = [
        "controller.synchronized_stop=true",
        "controller.tip_infeasible=\"stop\"",
        "controller.estop=\"on-path\"",
        "controller.null_space_damping_per_s=20",
    ];
    let mut g = c.benchmark_group("controller step: null-space damping");
    closed_step(&mut g, "velocity, without", "paper-velocity.toml", &[off]);
    closed_step(&mut g, "velocity, with", "paper-velocity.toml", &[]);
    let mut without = defaults.to_vec();
    without[3] = off;
    closed_step(
        &mut g,
        "acceleration, without",
        "paper-acceleration.toml",
        &without,
    );
    closed_step(
        &mut g,
        "acceleration, with",
        "paper-acceleration.toml",
        &defaults,
    );
    g.finish();
}

criterion_group!(
    benches,
    whole_runs,
    stages,
    stop_on_path,
    arm_models,
    null_space_damping
);
criterion_main!(benches);
