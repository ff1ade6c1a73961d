//! `pivot campaign` end to end: shards merged give exactly what one process gives, and so
//! does any worker count; a case reruns on its own to the same record; a failing
//! campaign assertion exits 1 naming the worst cases with their rerun commands; bad specs
//! are refused at file, line and key; a bundled campaign passes.

use std::path::{Path, PathBuf};

use crate::common::{pivot, root, scratch, stderr};
use serde_json::Value;

/// A small campaign over paper-velocity (30 cases of 0.5 s on the ideal plant).
fn spec(dir: &Path, extra: &str) -> PathBuf {
    std::fs::create_dir_all(dir).unwrap();
    let scene = root().join("scenes/paper-velocity.toml");
    let text = format!(
        r#"name = "small"
scene = {scene:?}
cases = 30
seed = 7
set = ["duration_s=0.5", "plant=\"ideal\"", "assert=[]", "input.ramp_s=0.1"]
metrics = ["violations.position", "rcm.model_max_m", "scaling.min_scale.tip", "insertion.min_m"]

[[vary]]
key = "trocar.insertion_depth_m"
uniform = [0.08, 0.16]

[[vary]]
joint_limits = {{ joints = [0, 2], width_rad = [0.1, 0.5], velocity_rad_s = [0.02, 0.3], acceleration_rad_s2 = [0.5, 10.0], start = "mixed" }}

[[vary]]
key = "controller.level"
choice = ["velocity", "acceleration"]

[[assert]]
metric = "violations.position"
stat = "max"
max = 0
{extra}"#,
        scene = scene.display().to_string()
    );
    let path = dir.join("small.toml");
    std::fs::write(&path, text).unwrap();
    path
}

fn campaign(args: &[&str]) -> std::process::Output {
    let mut all = vec!["campaign"];
    all.extend_from_slice(args);
    all.push("-q");
    pivot(&all)
}

/// campaign.json without the fields that say how it was run (wall time, shard).
fn aggregate(dir: &Path) -> Value {
    let text = std::fs::read_to_string(dir.join("campaign.json")).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    let o = v.as_object_mut().unwrap();
    o.remove("wall_s");
    o.remove("shard");
    v
}

/// The worst case of each metric that varies, as the aggregate lists them.
fn agg_kept(agg: &Value) -> Vec<u64> {
    let stats = &agg["metrics"];
    let mut kept: Vec<u64> = agg["worst"]
        .as_object()
        .unwrap()
        .iter()
        .filter(|(m, _)| stats[m.as_str()]["min"] != stats[m.as_str()]["max"])
        .filter_map(|(_, w)| w[0]["case"].as_u64())
        .collect();
    kept.sort_unstable();
    kept.dedup();
    kept
}

#[test]
fn shards_merged_and_any_worker_count_give_what_one_process_gives() {
    let dir = scratch("campaign-shards");
    let spec = spec(&dir, "");
    let s = spec.to_str().unwrap();
    let out = |name: &str| dir.join(name).display().to_string();
    let one = campaign(&[s, "--workers", "2", "--out", &out("one")]);
    assert!(one.status.success(), "{}", stderr(&one));
    let serial = campaign(&[s, "--workers", "1", "--out", &out("serial")]);
    assert!(serial.status.success(), "{}", stderr(&serial));
    let mut shards = Vec::new();
    for i in 0..3 {
        let d = out(&format!("shard{i}"));
        let r = campaign(&[s, "--shard", &format!("{i}/3"), "--out", &d]);
        assert!(r.status.success(), "{}", stderr(&r));
        shards.push(d);
    }
    let mut args = vec!["merge"];
    args.extend(shards.iter().map(String::as_str));
    let merged_dir = out("merged");
    args.extend(["--out", &merged_dir]);
    let merged = campaign(&args);
    assert!(merged.status.success(), "{}", stderr(&merged));
    let reference = aggregate(&dir.join("one"));
    assert_eq!(reference["cases"], 30);
    assert_eq!(aggregate(&dir.join("serial")), reference);
    assert_eq!(aggregate(&dir.join("merged")), reference);
    let cases = |d: &str| std::fs::read_to_string(dir.join(d).join("cases.jsonl")).unwrap();
    assert_eq!(cases("serial"), cases("one"));
    assert_eq!(cases("merged"), cases("one"));
    // The shards split the cases: index ≡ I (mod 3).
    let lines = cases("shard1");
    let indices: Vec<u64> = lines
        .lines()
        .map(|l| {
            serde_json::from_str::<Value>(l).unwrap()["case"]
                .as_u64()
                .unwrap()
        })
        .collect();
    assert_eq!(indices, (1..30).step_by(3).collect::<Vec<u64>>());
    // The report too, with the kept cases rerun with their outputs.
    let report = |d: &str| std::fs::read_to_string(dir.join(d).join("report.html")).unwrap();
    assert_eq!(report("merged"), report("one"));
    assert!(report("one").contains("<h2>Kept cases</h2>"));
    let kept = agg_kept(&reference);
    assert!(!kept.is_empty());
    for case in kept {
        assert!(dir.join(format!("one/cases/case-{case}/log.csv")).exists());
        // Each kept case has its replay page, and the report links it.
        assert!(dir
            .join(format!("one/cases/case-{case}/replay.html"))
            .exists());
        let link = format!("<a href=\"cases/case-{case}/replay.html\">");
        assert!(report("one").contains(&link), "no {link} in the report");
    }
    // `auto` takes the index from the scheduler's variable.
    let auto = crate::common::pivot_env(
        &[
            "campaign",
            s,
            "--shard",
            "auto/3",
            "--out",
            &out("auto"),
            "-q",
        ],
        &[("SLURM_ARRAY_TASK_ID", "1")],
    );
    assert!(auto.status.success(), "{}", stderr(&auto));
    assert_eq!(cases("auto"), lines);
    // Merging the same shard twice is refused.
    let twice = campaign(&["merge", &shards[0], &shards[0], "--out", &out("twice")]);
    assert_eq!(twice.status.code(), Some(2), "{}", stderr(&twice));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_case_reruns_on_its_own_to_the_same_record() {
    let dir = scratch("campaign-case");
    let spec = spec(&dir, "");
    let s = spec.to_str().unwrap();
    let all = dir.join("all").display().to_string();
    let run = campaign(&[s, "--out", &all]);
    assert!(run.status.success(), "{}", stderr(&run));
    let agg = aggregate(&dir.join("all"));
    // The case with the worst RCM error, as the worst-case table names it.
    let worst = agg["worst"]["rcm.model_max_m"][0]["case"].as_u64().unwrap();
    let lines = std::fs::read_to_string(dir.join("all/cases.jsonl")).unwrap();
    let line = lines.lines().nth(worst as usize).unwrap();
    let case_dir = dir.join("case").display().to_string();
    let again = campaign(&[s, "--case", &worst.to_string(), "--out", &case_dir]);
    assert!(again.status.success(), "{}", stderr(&again));
    let printed = String::from_utf8_lossy(&again.stdout);
    assert_eq!(printed.trim(), line);
    assert!(dir.join("case/log.csv").exists() && dir.join("case/summary.json").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_failing_campaign_assertion_exits_1_and_names_the_worst_cases() {
    let dir = scratch("campaign-fail");
    let spec = spec(
        &dir,
        "\n[[assert]]\nmetric = \"rcm.model_max_m\"\nstat = \"p95\"\nmax = 1e-12\n",
    );
    let out = dir.join("out").display().to_string();
    let r = campaign(&[spec.to_str().unwrap(), "--out", &out]);
    let err = stderr(&r);
    assert_eq!(r.status.code(), Some(1), "{err}");
    assert!(err.contains("rcm.model_max_m p95"), "{err}");
    assert_eq!(err.matches("--case").count(), 3, "{err}");
    // Outputs are written all the same.
    let agg = aggregate(&dir.join("out"));
    assert_eq!(agg["assertions"][1]["passed"], false);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_specs_are_refused_at_file_line_and_key() {
    let dir = scratch("campaign-bad");
    for (extra, needle) in [
        (
            "\n[[assert]]\nmetric = \"rcm.model_max_m\"\nstat = \"p50\"\nmax = 1\n",
            ":26: assert[1].stat",
        ),
        (
            "\n[[assert]]\nmetric = \"rcm.nothing\"\nstat = \"max\"\nmax = 1\n",
            ":25: assert[1].metric",
        ),
        (
            "\n[[vary]]\nkey = \"controller.rcm_kp\"\nuniform = [5.0, 1.0]\n",
            ":26: vary[3].uniform",
        ),
        ("\n[[vary]]\nkey = \"x\"\nnormal = [0, 1]\n", ":26:"),
    ] {
        let spec = spec(&dir, extra);
        let r = campaign(&[spec.to_str().unwrap(), "--out", "/nonexistent/never"]);
        let err = stderr(&r);
        assert_eq!(r.status.code(), Some(2), "{extra}: {err}");
        assert!(
            err.contains("small.toml") && err.contains(needle),
            "{extra}: {err}"
        );
    }
    let spec = spec(&dir, "");
    for shard in ["3/3", "x/2", "1/0", "auto/2"] {
        let r = crate::common::pivot_env(
            &["campaign", spec.to_str().unwrap(), "--shard", shard, "-q"],
            &[],
        );
        assert_eq!(r.status.code(), Some(2), "{shard}: {}", stderr(&r));
        assert!(stderr(&r).contains("--shard"), "{shard}: {}", stderr(&r));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The bundled harsh-limits campaign (500 cases) holds every limit.
#[test]
fn the_bundled_harsh_limits_campaign_passes() {
    let dir = scratch("campaign-harsh");
    let spec = root().join("scenes/campaigns/harsh-limits.toml");
    let out = dir.display().to_string();
    let r = campaign(&[spec.to_str().unwrap(), "--out", &out]);
    assert!(r.status.success(), "{}", stderr(&r));
    let agg = aggregate(&dir);
    assert_eq!(agg["cases"], 500);
    assert_eq!(agg["metrics"]["violations.position"]["max"], 0.0);
    let _ = std::fs::remove_dir_all(&dir);
}

/// Every bundled campaign loads and its first case runs (the large ones are run by hand;
/// their numbers are in BENCHMARKS.md and scenes/README.md).
#[test]
fn every_bundled_campaign_loads_and_its_first_case_runs() {
    let dir = scratch("campaign-bundled");
    let mut specs: Vec<PathBuf> = std::fs::read_dir(root().join("scenes/campaigns"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    specs.sort();
    assert!(specs.len() >= 3, "{specs:?}");
    for spec in &specs {
        let out = dir.join(spec.file_stem().unwrap()).display().to_string();
        let r = campaign(&[spec.to_str().unwrap(), "--case", "0", "--out", &out]);
        assert!(r.status.success(), "{}: {}", spec.display(), stderr(&r));
        let record: Value = serde_json::from_slice(&r.stdout).unwrap();
        assert_eq!(record["case"], 0, "{}", spec.display());
    }
    let _ = std::fs::remove_dir_all(&dir);
}
