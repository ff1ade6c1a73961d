//! `pivot schema`: the scene format's JSON Schema, checked by the `jsonschema` package
//! (`tests/python/check_schema.py`) against pivot's own reader: every bundled scene is
//! valid, and on seeded mutations of them every value pivot's reader refuses for its type
//! (a string for a number, a table for a list, a list of the wrong length, an unknown
//! name) the schema refuses too, while every scene pivot loads the schema accepts.

use std::path::{Path, PathBuf};
use std::process::Command;

use crate::common::{pivot, root, scratch};
use crate::mutations::HOSTILE;
use pivot_testkit::Rng;
use pivot_twin::scene::schema::SceneFile;

/// Every bundled scene: `scenes/`, its faults and the regression scenes.
fn bundled_scenes() -> Vec<PathBuf> {
    let mut all = Vec::new();
    for dir in ["scenes", "scenes/faults", "tests/regressions"] {
        for entry in std::fs::read_dir(root().join(dir)).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_some_and(|e| e == "toml") {
                all.push(path);
            }
        }
    }
    all.sort();
    all
}

/// `check_schema.py`'s verdict per file: valid, and the errors.
fn validate(schema: &Path, files: &[PathBuf]) -> Vec<(bool, String)> {
    let out = Command::new("python3")
        .arg(root().join("tests/python/check_schema.py"))
        .arg(schema)
        .args(files)
        .output()
        .expect("python3 runs (pip install -r tests/python/requirements.txt)");
    assert!(
        out.status.success(),
        "check_schema.py: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8_lossy(&out.stdout);
    text.lines()
        .map(|line| {
            let v: serde_json::Value = serde_json::from_str(line).unwrap();
            (v["valid"] == true, line.to_string())
        })
        .collect()
}

fn write_schema(dir: &Path) -> PathBuf {
    let schema = dir.join("scene.schema.json");
    let out = pivot(&["schema", "--out", schema.to_str().unwrap()]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    schema
}

#[test]
fn every_bundled_scene_validates_against_the_schema() {
    let dir = scratch("schema-bundled");
    let scenes = bundled_scenes();
    assert!(scenes.len() >= 12, "{scenes:?}");
    let verdicts = validate(&write_schema(&dir), &scenes);
    assert_eq!(verdicts.len(), scenes.len());
    let invalid: Vec<&String> = verdicts.iter().filter(|v| !v.0).map(|v| &v.1).collect();
    assert!(invalid.is_empty(), "{invalid:#?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// `text` with its relative file paths (the URDF, a CSV input) made absolute from
/// `base`, so that the scene loads from another folder.
fn anchored(text: &str, base: &Path) -> String {
    let mut out = String::new();
    for line in text.lines() {
        let fixed = ["urdf = \"", "file = \""].iter().find_map(|prefix| {
            let rest = line.strip_prefix(prefix)?;
            let path = rest.strip_suffix('"')?;
            Some(format!("{prefix}{}\"", base.join(path).display()))
        });
        out.push_str(fixed.as_deref().unwrap_or(line));
        out.push('\n');
    }
    out
}

/// One `key = value` line of `text` given a hostile value; `None` if none was picked.
fn retyped(text: &str, rng: &mut Rng) -> Option<String> {
    let lines: Vec<&str> = text.lines().collect();
    let k = rng.below(lines.len());
    let (key, _) = lines[k].split_once(" = ")?;
    let mut out: Vec<String> = lines.iter().map(|l| l.to_string()).collect();
    out[k] = format!("{key} = {}", HOSTILE[rng.below(HOSTILE.len())]);
    Some(out.join("\n") + "\n")
}

#[test]
fn the_schema_refuses_what_the_reader_refuses_for_its_type_and_accepts_what_loads() {
    let dir = scratch("schema-mutations");
    let schema = write_schema(&dir);
    let scenes = bundled_scenes();
    let (mut refused, mut loaded) = (Vec::new(), Vec::new());
    let mut rng = Rng::seeded(30);
    for i in 0..400 {
        let path = &scenes[i % scenes.len()];
        let text = anchored(
            &std::fs::read_to_string(path).unwrap(),
            path.parent().unwrap(),
        );
        let Some(mutated) = retyped(&text, &mut rng) else {
            continue;
        };
        let Ok(table) = mutated.parse::<toml::Table>() else {
            continue; // not TOML any more: no type to speak of
        };
        let file = dir.join(format!("m{i}.toml"));
        std::fs::write(&file, &mutated).unwrap();
        match toml::Value::Table(table).try_into::<SceneFile>() {
            Err(_) => refused.push(file),
            Ok(_) if pivot_twin::Scene::load(&file, &[]).is_ok() => loaded.push(file),
            Ok(_) => {} // a value refused for its range or meaning: the schema may pass it
        }
    }
    println!(
        "{} refused for their type, {} loaded",
        refused.len(),
        loaded.len()
    );
    assert!(
        refused.len() >= 100 && loaded.len() >= 20,
        "{} {}",
        refused.len(),
        loaded.len()
    );
    let passed: Vec<String> = validate(&schema, &refused)
        .into_iter()
        .filter(|v| v.0)
        .map(|v| v.1)
        .collect();
    assert!(
        passed.is_empty(),
        "the schema passes what pivot refuses: {passed:#?}"
    );
    let failed: Vec<String> = validate(&schema, &loaded)
        .into_iter()
        .filter(|v| !v.0)
        .map(|v| v.1)
        .collect();
    assert!(
        failed.is_empty(),
        "the schema refuses what pivot loads: {failed:#?}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Editors read `scenes/scene.schema.json` (`.taplo.toml`): it must be what the reader
/// of this version says.
#[test]
fn the_committed_schema_is_what_pivot_schema_prints() {
    let out = pivot(&["schema"]);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let committed = std::fs::read_to_string(root().join("scenes/scene.schema.json")).unwrap();
    assert!(
        String::from_utf8_lossy(&out.stdout) == committed,
        "scenes/scene.schema.json is stale: run `pivot schema --out scenes/scene.schema.json`"
    );
}
