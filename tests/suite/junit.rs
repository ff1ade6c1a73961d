//! `--junit`: the reports of `pivot check` and `pivot campaign` read by `junitparser`
//! (from PyPI; `.ci/run` installs it, `tests/python/check_junit.py`): one case per scene
//! run or campaign assertion, and a failing assertion a failure carrying its metric,
//! value, bound and time — the value equal to the reference run's.

use std::path::Path;
use std::process::Command;

use serde_json::Value;

use crate::common::{pivot, root, scratch};

fn read_junit(path: &Path) -> Value {
    let out = Command::new("python3")
        .arg(root().join("tests/python/check_junit.py"))
        .arg(path)
        .output()
        .expect("python3 runs (pip install junitparser)");
    assert!(
        out.status.success(),
        "junitparser refused {} (pip install junitparser?): {}",
        path.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

/// The run exited 1 and its report holds two cases, one failed: the cases.
fn one_of_two_failed(out: &std::process::Output, report: &Path) -> Vec<Value> {
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let junit = read_junit(report);
    assert_eq!(
        (junit["tests"].as_u64(), junit["failures"].as_u64()),
        (Some(2), Some(1))
    );
    junit["cases"].as_array().unwrap().clone()
}

#[test]
fn check_reports_each_scene_and_each_broken_assertion_with_its_numbers() {
    let dir = scratch("junit-check");
    let report = dir.join("check.xml");
    let fault = root().join("scenes/faults/trocar-registered-off.toml");
    let good = root().join("scenes/gen3-6dof-translation.toml");
    let out = pivot(&[
        "check",
        fault.to_str().unwrap(),
        good.to_str().unwrap(),
        "--junit",
        report.to_str().unwrap(),
    ]);
    let cases = one_of_two_failed(&out, &report);
    assert_eq!(cases[1]["name"], "gen3-6dof-translation");
    assert_eq!(cases[1]["result"], "passed");
    let failed = &cases[0];
    assert_eq!(failed["result"], "failure");
    let text = failed["text"].as_str().unwrap();
    // The reference run's value of the broken bound, to the 7 digits the report prints.
    let reference: Value = serde_json::from_str(
        &std::fs::read_to_string(
            root().join("tests/reference/trocar-registered-off/fingerprint.json"),
        )
        .unwrap(),
    )
    .unwrap();
    let want = reference["summary"]["assertions"]
        .as_array()
        .unwrap()
        .iter()
        .find(|a| a["name"] == "rcm.measured_max_m")
        .unwrap()["value"]
        .as_f64()
        .unwrap();
    let line = text
        .lines()
        .find(|l| l.contains("rcm.measured_max_m = "))
        .unwrap();
    let shown: f64 = line
        .split("= ")
        .nth(1)
        .unwrap()
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!(
        (shown - want).abs() <= 1e-6 * want,
        "{line}: reference {want}"
    );
    assert!(
        line.contains("bound <= 0.0003") && line.contains("at t = "),
        "{line}"
    );
    assert!(text.contains("trocar.max_force_n"), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_campaign_reports_each_assertion_and_the_broken_one_with_its_worst_cases() {
    let dir = scratch("junit-campaign");
    let spec = dir.join("tiny.toml");
    let scene = root().join("scenes/paper-velocity.toml");
    std::fs::write(
        &spec,
        format!(
            "name = \"tiny\"\nscene = \"{}\"\ncases = 3\nseed = 1\n\
             set = [\"duration_s=1\", \"plant=\\\"ideal\\\"\", \"assert=[]\", \"input.ramp_s=0.3\"]\n\
             [[vary]]\nkey = \"trocar.insertion_depth_m\"\nuniform = [0.08, 0.16]\n\
             [[assert]]\nmetric = \"violations.position\"\nstat = \"max\"\nmax = 0\n\
             [[assert]]\nmetric = \"rcm.model_max_m\"\nstat = \"max\"\nmax = 1e-12\n",
            scene.display()
        ),
    )
    .unwrap();
    let report = dir.join("campaign.xml");
    let out_dir = dir.join("out");
    let out = pivot(&[
        "campaign",
        spec.to_str().unwrap(),
        "--out",
        out_dir.to_str().unwrap(),
        "--workers",
        "1",
        "-q",
        "--junit",
        report.to_str().unwrap(),
    ]);
    let cases = one_of_two_failed(&out, &report);
    assert_eq!(cases[0]["result"], "passed");
    let text = cases[1]["text"].as_str().unwrap();
    assert!(text.starts_with("rcm.model_max_m max = "), "{text}");
    assert!(
        text.contains("bound <= 0.000000000001") || text.contains("bound <= 1e-12"),
        "{text}"
    );
    assert!(text.contains("worst case "), "{text}");
    let _ = std::fs::remove_dir_all(&dir);
}
