//! Seeded mutation tests of every input format (scene, URDF, `pivot solve` JSON, twist CSV,
//! command-line flags): each case runs the binary under a time limit and is classified
//! automatically as
//! - a clean refusal: exit 2 with a message naming the file (or the argument) and a line
//!   or key in it;
//! - a run: exit 0 or 1 (an assertion may fail), or 4 (stopped on a non-finite value, said
//!   so), or a long run that SIGTERM stops cleanly (exit 143) at the time limit;
//! - anything else (a panic, an abort, a hang, a refusal that names nothing): a failure.
//!
//! CI runs a few hundred cases; `PIVOT_MUTATIONS=2000 cargo test --release --test suite
//! mutations -- --nocapture` runs more and prints the counts per format.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

use crate::common::{root, scratch};
use pivot_testkit::Rng;

/// Values a careless or hostile user writes.
pub(crate) const HOSTILE: [&str; 18] = [
    "0",
    "-1",
    "1e308",
    "-1e308",
    "5e-324",
    "nan",
    "inf",
    "-inf",
    "1e20",
    "\"x\"",
    "[]",
    "[1, 2, 3]",
    "{}",
    "true",
    "100000000",
    "-0.0",
    "1e-300",
    "\"\"",
];

/// How a case ended.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
enum Verdict {
    Refused,
    Ran,
    LongRunStopped,
    Failure,
}

struct Outcome {
    verdict: Verdict,
    detail: String,
}

fn wait_with_limit(mut child: Child, limit: Duration) -> (Option<i32>, String, bool) {
    let start = Instant::now();
    let mut signalled = false;
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                use std::io::Read;
                let _ = e.read_to_string(&mut err);
            }
            return (status.code(), err, signalled);
        }
        if !signalled && start.elapsed() > limit {
            let _ = Command::new("kill")
                .args(["-TERM", &child.id().to_string()])
                .status();
            signalled = true;
        }
        if start.elapsed() > limit + Duration::from_secs(15) {
            let _ = child.kill();
            let _ = child.wait();
            return (None, "hung: no exit 15 s after SIGTERM".into(), true);
        }
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// Runs `pivot args` and classifies it; `named` is what a refusal must name (the file).
fn classify(args: &[String], named: &str, limit: Duration) -> Outcome {
    let child = Command::new(env!("CARGO_BIN_EXE_pivot"))
        .args(args)
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    let (code, err, signalled) = wait_with_limit(child, limit);
    let verdict = match code {
        Some(0 | 1 | 4) if !signalled => Verdict::Ran,
        Some(143) if signalled => Verdict::LongRunStopped,
        Some(2) if !signalled && names_a_place(&err, named) => Verdict::Refused,
        _ => Verdict::Failure,
    };
    Outcome {
        verdict,
        detail: format!("exit {code:?}: {}", err.trim()),
    }
}

/// The message names `named` and a place in it: a line right after it (`:12`), a key
/// (`: a.b: …`), or a quoted name the input holds. A `--set` argument (no path) need only
/// be named.
fn names_a_place(err: &str, named: &str) -> bool {
    let Some(at) = err.find(named) else {
        return false;
    };
    if !named.contains('/') {
        return true;
    }
    let rest = &err[at + named.len()..];
    let Some(r) = rest.strip_prefix(':') else {
        return false;
    };
    if r.starts_with(|c: char| c.is_ascii_digit()) {
        return true;
    }
    let r = r.trim_start();
    let key = r.find(": ").map(|end| &r[..end]);
    key.is_some_and(|k| !k.is_empty() && !k.contains(char::is_whitespace))
        || r.contains('"')
        || r.contains('`')
}

/// One random edit of `text`: a value replaced by a hostile one, a line dropped or
/// doubled, the text cut short, or bytes that are not UTF-8.
fn mutate(text: &str, rng: &mut Rng) -> Vec<u8> {
    let lines: Vec<&str> = text.lines().collect();
    let k = rng.below(lines.len());
    let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    match rng.below(8) {
        0..=2 => {
            // Replace the value of a `key = value` line, or a number inside the line.
            let l = &out[k];
            if let Some((key, _)) = l.split_once(" = ") {
                out[k] = format!("{key} = {}", HOSTILE[rng.below(HOSTILE.len())]);
            } else if let Some(p) = l.find(|c: char| c.is_ascii_digit()) {
                let end = l[p..]
                    .find(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-'))
                    .map_or(l.len(), |e| p + e);
                let value = HOSTILE[rng.below(8)].trim_matches('"');
                out[k] = format!("{}{}{}", &l[..p], value, &l[end..]);
            }
        }
        3 => {
            out.remove(k);
        }
        4 => {
            let l = out[k].clone();
            out.insert(k, l);
        }
        5 => {
            let cut = rng.below(text.len().max(1));
            let mut t = text.as_bytes()[..cut].to_vec();
            t.extend_from_slice(b"\n");
            return t;
        }
        6 => {
            // A number of 100,000 digits.
            if let Some((key, _)) = out[k].split_once(" = ") {
                out[k] = format!("{key} = 1{}", "0".repeat(100_000));
            }
        }
        _ => {
            let mut t = out.join("\n").into_bytes();
            let at = rng.below(t.len().max(1));
            t.insert(at, [0xFF, 0xFE, 0xE9, 0x00][rng.below(4)]);
            return t;
        }
    }
    let mut t = out.join("\n");
    t.push('\n');
    t.into_bytes()
}

/// Writes one case's input into a directory and returns the arguments to run and what
/// a refusal must name.
type MakeCase = Box<dyn Fn(&Path, &mut Rng) -> (Vec<String>, String)>;

struct Format {
    name: &'static str,
    make: MakeCase,
}

fn scene_text() -> String {
    let text = std::fs::read_to_string(root().join("scenes/paper-velocity.toml")).unwrap();
    let urdf = root().join("assets/robots/gen3_7dof_instrument.urdf");
    text.replace(
        "\"../assets/robots/gen3_7dof_instrument.urdf\"",
        &format!("{:?}", urdf.display().to_string()),
    )
    .replacen("duration_s = 10.0", "duration_s = 1.2", 1)
    .replacen("plant = \"physics\"", "plant = \"ideal\"", 1)
}

fn formats() -> Vec<Format> {
    let scene = scene_text();
    let urdf = std::fs::read_to_string(root().join("assets/robots/gen3_6dof_rod.urdf")).unwrap();
    let csv = std::fs::read_to_string(root().join("scenes/inputs/haptic-session.csv"))
        .unwrap()
        .lines()
        .take(40)
        .collect::<Vec<_>>()
        .join("\n");
    let solve = concat!(
        "{\"problems\": [\n",
        "{\"id\": \"a\",\n \"n\": 3,\n \"lo\": [-1, -1, -1],\n \"hi\": [1, 1, 1],\n",
        " \"tasks\": [{\"J\": [[1, 0, 0], [0, 1, 1]],\n \"dx\": [0.5, 3]}]}\n]}\n"
    )
    .to_string();
    let write = |dir: &Path, name: &str, bytes: &[u8]| -> String {
        let p = dir.join(name);
        std::fs::write(&p, bytes).unwrap();
        p.display().to_string()
    };
    vec![
        Format {
            name: "scene",
            make: Box::new(move |dir, rng| {
                let f = write(dir, "s.toml", &mutate(&scene, rng));
                (vec!["check".into(), f.clone()], f)
            }),
        },
        Format {
            name: "urdf",
            make: Box::new(move |dir, rng| {
                let f = write(dir, "r.urdf", &mutate(&urdf, rng));
                let args = ["kinematics", "--urdf", &f, "--base", "base_link", "--tip"];
                let mut v: Vec<String> = args.iter().map(|s| s.to_string()).collect();
                v.extend([
                    "tool_tip_link".into(),
                    "--q".into(),
                    "0,0.5,2,0,1.2,0".into(),
                ]);
                (v, f)
            }),
        },
        Format {
            name: "solve",
            make: Box::new(move |dir, rng| {
                let f = write(dir, "p.json", &mutate(&solve, rng));
                (vec!["solve".into(), f.clone()], f)
            }),
        },
        Format {
            name: "csv",
            make: Box::new(move |dir, rng| {
                let c = write(dir, "t.csv", &mutate(&csv, rng));
                let text = scene_text()
                    .replacen("kind = \"figure-eight\"", "kind = \"csv\"", 1)
                    .replacen("radius_m = 0.031\n", "", 1)
                    .replacen("lap_s = 5.72\n", "", 1)
                    .replacen("ramp_s = 0.5\n", &format!("file = {c:?}\n"), 1);
                let f = write(dir, "s.toml", text.as_bytes());
                (vec!["check".into(), f], c)
            }),
        },
        Format {
            name: "flags",
            make: Box::new(move |dir, rng| {
                let f = write(dir, "s.toml", scene_text().as_bytes());
                let keys = [
                    "duration_s",
                    "controller.period_s",
                    "controller.rcm_kp",
                    "limits.joints.joint_1.velocity",
                    "trocar.insertion_depth_m",
                    "input.radius_m",
                    "controller.look_ahead",
                    "robot.initial_q[2]",
                ];
                let key = keys[rng.below(keys.len())];
                let value = HOSTILE[rng.below(HOSTILE.len())];
                let set = format!("{key}={value}");
                (
                    vec!["check".into(), f, "--set".into(), set],
                    key.to_string(),
                )
            }),
        },
    ]
}

fn campaign(count_per_format: usize, seed: u64) {
    let dir = scratch("mutations");
    let mut counts: BTreeMap<(&str, Verdict), usize> = BTreeMap::new();
    let mut failures = Vec::new();
    for (f, format) in formats().iter().enumerate() {
        for i in 0..count_per_format {
            let mut rng = Rng::seeded(seed ^ ((f as u64) << 32) ^ i as u64);
            let case_dir = dir.join(format!("{}-{i}", format.name));
            std::fs::create_dir_all(&case_dir).unwrap();
            let (args, named) = (format.make)(&case_dir, &mut rng);
            let o = classify(&args, &named, Duration::from_secs(20));
            *counts.entry((format.name, o.verdict)).or_default() += 1;
            if o.verdict == Verdict::Failure {
                let kept = std::env::temp_dir().join(format!("pivot-mutation-{}-{i}", format.name));
                let _ = std::fs::remove_dir_all(&kept);
                let _ = std::fs::rename(&case_dir, &kept);
                let detail: String = o.detail.chars().take(400).collect();
                failures.push(format!(
                    "{} case {i} (kept in {}): {detail}",
                    format.name,
                    kept.display()
                ));
            } else {
                let _ = std::fs::remove_dir_all(&case_dir);
            }
        }
    }
    for ((format, verdict), n) in &counts {
        println!("{format:>6} {verdict:?}: {n}");
    }
    let _ = std::fs::remove_dir_all(&dir);
    assert!(
        failures.is_empty(),
        "{} failures:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn malformed_inputs_are_refused_cleanly_or_run() {
    let count = std::env::var("PIVOT_MUTATIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(60);
    campaign(count, 14);
}

#[test]
fn refusals_must_name_a_place() {
    assert!(names_a_place("pivot: /d/a.toml:12: x", "/d/a.toml"));
    assert!(names_a_place(
        "pivot: /d/a.toml: controller.period_s: bad",
        "/d/a.toml"
    ));
    assert!(!names_a_place("pivot: /d/b.toml:3: x", "/d/a.toml"));
    assert!(!names_a_place(
        "pivot: /d/a.toml: cannot read: no such file",
        "/d/a.toml"
    ));
}
