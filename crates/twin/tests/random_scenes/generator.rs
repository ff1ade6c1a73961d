//! Seeded random *valid* scenes, as `--set` overrides of a bundled scene: both robots,
//! both plants, both levels, user limits on random joints (ranges down to 0.1 rad, speeds
//! down to 0.01 rad/s, accelerations down to 0.05 rad/s²), starts inside, on or within an
//! encoder quantum of a bound, encoder noise / quantum / delay, every input kind (helices
//! with a pitch along the shaft withdraw or push in the instrument), periods of 0.5–4 ms.
//! Case i depends on (seed, i) alone.

use std::path::{Path, PathBuf};

use pivot_testkit::Rng;
use pivot_twin::Scene;

/// A bundled scene the cases vary, with what the generator needs to know of it.
pub struct Base {
    pub path: PathBuf,
    joints: Vec<(String, f64, f64, f64)>,
    initial_q: Vec<f64>,
    shaft_m: f64,
    /// The 6-DoF rod: translation-only tip task (its joints leave no room for six rows).
    rod: bool,
}

impl Base {
    fn load(file: &str, rod: bool) -> Base {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../scenes")
            .join(file);
        let s = Scene::load(&path, &[]).unwrap();
        let joints = s
            .chain
            .joints()
            .iter()
            .map(|j| (j.name.clone(), j.lower, j.upper, j.velocity))
            .collect();
        let shaft_m = s.controller.insertion.map_or(0.3, |r| r.max_m + 0.02);
        Base {
            joints,
            initial_q: s.initial_q.clone(),
            shaft_m,
            rod,
            path,
        }
    }

    pub fn both() -> [Base; 2] {
        [
            Base::load("paper-velocity.toml", false),
            Base::load("gen3-6dof-translation.toml", true),
        ]
    }
}

/// One generated case: which base and its overrides.
pub struct Case {
    pub base: usize,
    pub overrides: Vec<String>,
}

fn log_uniform(rng: &mut Rng, lo: f64, hi: f64) -> f64 {
    (rng.uniform(lo.ln(), hi.ln())).exp()
}

fn pick<'a, T>(rng: &mut Rng, items: &'a [T]) -> &'a T {
    &items[rng.below(items.len())]
}

/// What a family may vary.
#[derive(Clone, Copy, Debug)]
pub struct Options {
    /// Only the velocity level with its acceleration window (the path-keeping family).
    pub velocity_window_only: bool,
    /// The smallest user acceleration limit of a joint (rad/s²).
    pub min_acceleration: f64,
    /// A share of the cases starts with the shaft off the registered RCM point (drawn
    /// from a stream of their own, so the rest of each case is as without it).
    pub off_port: bool,
}

impl Default for Options {
    fn default() -> Self {
        Self {
            velocity_window_only: false,
            min_acceleration: 0.05,
            off_port: true,
        }
    }
}

/// Case `index` of the family seeded `seed`, `duration_s` long.
pub fn case(bases: &[Base], seed: u64, index: u64, duration_s: f64) -> Case {
    case_with(bases, seed, index, duration_s, Options::default())
}

/// Case `index` of a family with `options`.
pub fn case_with(bases: &[Base], seed: u64, index: u64, duration_s: f64, options: Options) -> Case {
    let mut rng = Rng::seeded(seed.wrapping_mul(0x1000_0000_01b3) ^ index);
    let b = rng.below(bases.len());
    let base = &bases[b];
    let mut o = vec![format!("duration_s={duration_s}")];
    let physics = rng.unit() < 0.6;
    o.push(format!(
        "plant=\"{}\"",
        if physics { "physics" } else { "ideal" }
    ));
    let acceleration = rng.unit() < 0.4 && !options.velocity_window_only;
    if options.velocity_window_only {
        // The velocity level with its acceleration window (the defaults).
    } else if acceleration {
        o.push("controller.level=\"acceleration\"".into());
        if rng.unit() < 0.15 {
            o.push(format!("controller.look_ahead={}", 1 + rng.below(8)));
        }
    } else if rng.unit() < 0.2 {
        o.push("controller.acceleration_window=false".into());
    }
    if rng.unit() < 0.5 {
        o.push("controller.on_rcm_lost=\"warn\"".into());
    }
    o.push(format!(
        "controller.period_s={:?}",
        log_uniform(&mut rng, 5e-4, 4e-3)
    ));
    if rng.unit() < 0.5 {
        o.push(format!(
            "limits.acceleration_rad_s2={:?}",
            log_uniform(&mut rng, 0.3f64.max(options.min_acceleration), 30.0)
        ));
    }
    // User limits on random joints, the start placed inside, on or near a bound.
    let mut q0 = base.initial_q.clone();
    for (j, (name, lower, upper, _)) in base.joints.iter().enumerate() {
        if rng.unit() < 0.6 {
            continue;
        }
        let key = format!("limits.joints.{name}");
        let roll = rng.unit();
        if roll < 0.7 {
            let width = log_uniform(&mut rng, 0.1, 1.0);
            let (lo, hi) = match rng.below(4) {
                0 => {
                    let lo = q0[j] - rng.uniform(0.05, 0.95) * width;
                    (lo, lo + width)
                }
                1 => (q0[j], q0[j] + width),
                2 => (q0[j] - width, q0[j]),
                _ => {
                    // Within an encoder quantum of a bound; the start stays inside.
                    let d = rng.uniform(0.0, 1e-4);
                    match rng.below(2) {
                        0 => (q0[j] - d, q0[j] - d + width),
                        _ => (q0[j] + d - width, q0[j] + d),
                    }
                }
            };
            let (lo, hi) = (lo.max(*lower), hi.min(*upper));
            o.push(format!("{key}.position=[{lo:?}, {hi:?}]"));
        } else if roll < 0.8 && rng.unit() < 0.5 {
            // A start on a bound through `initial_q` instead of the range.
            let l = if rng.below(2) == 0 { *lower } else { *upper };
            if l.is_finite() && (l - q0[j]).abs() < 0.3 {
                q0[j] = l;
            }
        }
        if rng.unit() < 0.5 {
            o.push(format!(
                "{key}.velocity={:?}",
                log_uniform(&mut rng, 0.01, 0.2)
            ));
        }
        if rng.unit() < 0.5 {
            o.push(format!(
                "{key}.acceleration={:?}",
                log_uniform(
                    &mut rng,
                    options.min_acceleration,
                    3.0f64.max(options.min_acceleration)
                )
            ));
        }
    }
    if q0 != base.initial_q {
        let text: Vec<String> = q0.iter().map(|v| format!("{v:?}")).collect();
        o.push(format!("robot.initial_q=[{}]", text.join(", ")));
    }
    o.push(format!(
        "trocar.insertion_depth_m={:?}",
        rng.uniform(0.05, base.shaft_m - 0.05)
    ));
    if physics {
        o.push(format!(
            "encoder.noise_rad={:?}",
            *pick(&mut rng, &[0.0, 1e-6, 1e-5, 1e-4])
        ));
        o.push(format!(
            "encoder.quantum_rad={:?}",
            *pick(&mut rng, &[0.0, 1e-5, 1e-4])
        ));
        o.push(format!("encoder.delay={}", rng.unit() < 0.3));
        o.push(format!("encoder.seed={}", rng.below(1000)));
    }
    input(&mut rng, base, duration_s, &mut o);
    if options.off_port {
        start_off_port(base, seed, index, physics, &mut o);
    }
    Case {
        base: b,
        overrides: o,
    }
}

/// The share of cases whose shaft starts off the registered point.
const OFF_PORT_SHARE: f64 = 0.12;

/// With probability `OFF_PORT_SHARE`: the RCM point registered 0.2–9 mm sideways of
/// where the shaft passes (under the 10 mm a start may be off), and on the physics plant
/// the cannula where the shaft really is (the registration was off, not the port).
fn start_off_port(base: &Base, seed: u64, index: u64, physics: bool, o: &mut Vec<String>) {
    let mut rng = Rng::seeded((seed.wrapping_mul(0x9e37_79b9_7f4a_7c15) ^ index) ^ 0x0ff_0207);
    if rng.unit() >= OFF_PORT_SHARE {
        return;
    }
    let scene = Scene::load(&base.path, o).expect("a generated scene loads");
    let axis = scene.port_axis;
    let any = nalgebra::Vector3::new(rng.normal(), rng.normal(), rng.normal());
    let side = (any - axis * any.dot(&axis)).normalize();
    let offset = side * log_uniform(&mut rng, 2e-4, 9e-3);
    let p = scene.trocar.coords + offset;
    o.retain(|s| !s.starts_with("trocar.insertion_depth_m"));
    o.push(format!(
        "trocar.position_m=[{:?}, {:?}, {:?}]",
        p.x, p.y, p.z
    ));
    if physics {
        let b = -offset;
        o.push(format!(
            "trocar.body.offset_m=[{:?}, {:?}, {:?}]",
            b.x, b.y, b.z
        ));
    }
}

fn input(rng: &mut Rng, base: &Base, duration_s: f64, o: &mut Vec<String>) {
    if base.rod && rng.unit() < 0.4 {
        // The recorded hand motion of the bundled scene.
        return;
    }
    let kind = *pick(rng, &["circle", "figure-eight", "helix"]);
    // A fresh input table: the base's own keys are replaced whole.
    o.push(format!("input={{ kind = \"{kind}\" }}"));
    o.push(format!(
        "input.radius_m={:?}",
        log_uniform(rng, 0.003, 0.05)
    ));
    o.push(format!("input.lap_s={:?}", rng.uniform(1.0, 8.0)));
    o.push(format!(
        "input.ramp_s={:?}",
        rng.uniform(0.0, 0.3).min(duration_s / 2.0)
    ));
    if kind == "helix" {
        // Along the shaft (the default normal): in or out by up to 0.3 m per lap.
        o.push(format!("input.pitch_m={:?}", rng.uniform(-0.3, 0.3)));
    } else if rng.unit() < 0.3 {
        let n = [rng.normal(), rng.normal(), rng.normal()];
        o.push(format!("input.normal=[{:?}, {:?}, {:?}]", n[0], n[1], n[2]));
    }
    if !base.rod {
        if rng.unit() < 0.3 {
            o.push("controller.translation_only=true".into());
        } else if rng.unit() < 0.3 {
            let w: Vec<String> = (0..3)
                .map(|_| format!("{:?}", rng.uniform(-0.3, 0.3)))
                .collect();
            o.push(format!("input.angular_rad_s=[{}]", w.join(", ")));
        }
    }
}
