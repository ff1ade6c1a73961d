//! Every bundled scene gives the log.csv and summary.json it gave when its reference was
//! written (`tests/reference/`): the log by length and FNV-1a hash, the summary field by
//! field apart from the wall-clock ones. A refactor must leave them as they are; a change
//! of behaviour made on purpose rewrites them with `PIVOT_BLESS=1 cargo test --test suite
//! reference` and says why in its commit.

use std::path::{Path, PathBuf};

use crate::common::{bundled_run, root, stderr};
use serde_json::Value;

/// Summary fields that differ between any two runs (wall-clock), or echo the command line.
const UNSTABLE: [&str; 4] = ["wall_s", "realtime_factor", "solver_us", "scene_file"];

/// 64-bit FNV-1a: enough to tell two logs apart (a reference, not a defence).
fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0000_0100_0000_01b3)
    })
}

fn bundled_scenes() -> Vec<PathBuf> {
    let mut scenes = Vec::new();
    for dir in ["scenes", "scenes/faults"] {
        for e in std::fs::read_dir(root().join(dir)).unwrap() {
            let p = e.unwrap().path();
            if p.extension().is_some_and(|x| x == "toml") {
                scenes.push(p);
            }
        }
    }
    scenes.sort();
    scenes
}

/// Every directory under `dir` (itself included) that holds a summary.json.
fn runs(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    if dir.join("summary.json").exists() {
        out.push(dir.to_path_buf());
    }
    let mut subs: Vec<PathBuf> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_dir())
        .collect();
    subs.sort();
    for s in subs {
        out.extend(runs(&s));
    }
    out
}

/// What is compared of one run: its summary without the unstable fields, and its log.
fn fingerprint(run: &Path) -> Value {
    let mut summary: Value =
        serde_json::from_str(&std::fs::read_to_string(run.join("summary.json")).unwrap()).unwrap();
    for k in UNSTABLE {
        summary.as_object_mut().unwrap().remove(k);
    }
    let log = std::fs::read(run.join("log.csv")).unwrap();
    serde_json::json!({
        "log_bytes": log.len(),
        "log_fnv1a": format!("{:016x}", fnv1a(&log)),
        "summary": summary,
    })
}

#[test]
fn every_bundled_scene_gives_its_reference_log_and_summary() {
    let bless = std::env::var_os("PIVOT_BLESS").is_some();
    let reference = root().join("tests/reference");
    let mut differ = Vec::new();
    for scene in bundled_scenes() {
        let name = scene.file_stem().unwrap().to_str().unwrap().to_string();
        // Each scene runs once for every test that reads it as it is.
        let (dir, r) = bundled_run(&scene);
        let out = dir.parent().unwrap();
        // Exit 1 is a scene's own failing assertion (a fault scene shows one on purpose).
        assert!(
            matches!(r.status.code(), Some(0 | 1)),
            "{name}: {}",
            stderr(r)
        );
        let found = runs(dir);
        assert!(!found.is_empty(), "{name}: no summary.json");
        for run in found {
            let rel = run.strip_prefix(out).unwrap();
            let file = reference.join(rel).join("fingerprint.json");
            let got = fingerprint(&run);
            if bless {
                std::fs::create_dir_all(file.parent().unwrap()).unwrap();
                let text = serde_json::to_string_pretty(&got).unwrap() + "\n";
                std::fs::write(&file, text).unwrap();
                continue;
            }
            let want: Value = match std::fs::read_to_string(&file) {
                Ok(t) => serde_json::from_str(&t).unwrap(),
                Err(_) => {
                    differ.push(format!(
                        "{}: no reference ({})",
                        rel.display(),
                        file.display()
                    ));
                    continue;
                }
            };
            if got != want {
                differ.push(format!(
                    "{}:\n  now       {}\n  reference {}",
                    rel.display(),
                    got,
                    want
                ));
            }
        }
    }
    assert!(
        differ.is_empty(),
        "{} run(s) differ from tests/reference (PIVOT_BLESS=1 rewrites them on purpose):\n{}",
        differ.len(),
        differ.join("\n")
    );
}

#[test]
fn the_hash_tells_logs_apart() {
    // Published FNV-1a 64 test vectors.
    assert_eq!(fnv1a(b""), 0xcbf2_9ce4_8422_2325);
    assert_eq!(fnv1a(b"a"), 0xaf63_dc4c_8601_ec8c);
    assert_eq!(fnv1a(b"foobar"), 0x8594_4171_f739_67e8);
}
