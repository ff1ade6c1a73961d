//! Helpers shared by the end-to-end tests: running the binary and finding bundled files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs the `pivot` binary built for these tests.
#[allow(dead_code)] // each test binary uses its own subset of these helpers
pub fn pivot(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pivot"))
        .args(args)
        .output()
        .expect("run pivot")
}

/// `pivot` with extra environment variables (and none of the shard-index ones
/// inherited).
#[allow(dead_code)]
pub fn pivot_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_pivot"))
        .args(args)
        .env_remove("SLURM_ARRAY_TASK_ID")
        .env_remove("JOB_COMPLETION_INDEX")
        .envs(env.iter().copied())
        .output()
        .expect("run pivot")
}

/// The repository root.
pub fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// A fresh directory for one test of this process.
#[allow(dead_code)] // each test binary uses its own subset of these helpers
pub fn scratch(test: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("pivot-test-{}-{test}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A bundled scene's path.
#[allow(dead_code)]
pub fn scene(name: &str) -> String {
    root().join("scenes").join(name).display().to_string()
}

#[allow(dead_code)]
pub fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// A CSV file as its header and rows of fields.
#[allow(dead_code)]
pub fn csv(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let text = std::fs::read_to_string(path).unwrap();
    let mut lines = text.lines();
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(String::from).collect())
        .collect();
    (header, rows)
}

/// A bundled scene (its path) run once per test process as `pivot run SCENE --out DIR -q`
/// without figures, for every test that reads the run as the scene gives it: the output
/// directory (`<root>/<stem>`, one root for all) and the run's output. Several tests
/// asking at once wait for the one run.
#[allow(dead_code)]
pub fn bundled_run(scene_path: &Path) -> &'static (PathBuf, Output) {
    static RUNS: pivot_testkit::OncePerKey<PathBuf, (PathBuf, Output)> =
        pivot_testkit::OncePerKey::new();
    static ROOT: std::sync::OnceLock<PathBuf> = std::sync::OnceLock::new();
    let root = ROOT.get_or_init(|| scratch("bundled"));
    RUNS.get_or_init(scene_path.to_path_buf(), || {
        let dir = root.join(scene_path.file_stem().unwrap());
        let out = pivot(&[
            "run",
            scene_path.to_str().unwrap(),
            "--out",
            dir.to_str().unwrap(),
            "-q",
            "--set",
            "outputs.plots=false",
        ]);
        (dir, out)
    })
}

/// `pivot run SCENE --out DIR -q` without figures, with `--set` for each of `sets`.
#[allow(dead_code)]
pub fn run_quietly(scene_name: &str, out_dir: &Path, sets: &[&str]) -> Output {
    let scene_path = scene(scene_name);
    let mut args = vec!["run", &scene_path, "--out", out_dir.to_str().unwrap(), "-q"];
    for set in ["outputs.plots=false"].iter().chain(sets) {
        args.extend(["--set", set]);
    }
    pivot(&args)
}

/// A run's summary.json.
#[allow(dead_code)]
pub fn read_summary(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap()
}

/// MP4 boxes at the top level of a file: (type, size).
#[allow(dead_code)]
pub fn top_level_boxes(bytes: &[u8]) -> Vec<(String, u64)> {
    let mut boxes = Vec::new();
    let mut at = 0usize;
    while at + 8 <= bytes.len() {
        let size = u32::from_be_bytes(bytes[at..at + 4].try_into().unwrap()) as u64;
        let kind = String::from_utf8_lossy(&bytes[at + 4..at + 8]).into_owned();
        assert!(size >= 8, "box {kind} at {at} has size {size}");
        boxes.push((kind, size));
        at += size as usize;
    }
    assert_eq!(at, bytes.len(), "boxes tile the file");
    boxes
}

/// Waits until the file at `path` has grown past `bytes` (a run well under way), for at
/// most `seconds`.
#[allow(dead_code)]
pub fn wait_for_growth(path: &Path, bytes: u64, seconds: u64, what: &str) {
    let start = std::time::Instant::now();
    while std::fs::metadata(path).map_or(0, |m| m.len()) < bytes {
        assert!(
            start.elapsed() < std::time::Duration::from_secs(seconds),
            "{what} never started"
        );
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// Sends `signal` (e.g. "TERM") to a child process.
#[allow(dead_code)]
pub fn send_signal(signal: &str, child: &std::process::Child) {
    let sent = Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(sent.success());
}
