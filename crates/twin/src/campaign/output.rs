//! A campaign's files: `cases.jsonl` (one record a line, in case order), `campaign.json`
//! (the aggregate, plus the wall-clock time and the shard that wrote it) and
//! `report.html`; and reading shards' `cases.jsonl` back to merge them.

use std::io::{BufRead, Write};
use std::path::Path;

use std::sync::atomic::{AtomicBool, Ordering};

use super::aggregate::Aggregate;
use super::kept::{case_dir_name, KeptCase};
use super::{report, run_case_into, CampaignSpec, CaseRecord, Selection};

/// Reruns the cases the aggregate keeps ([`Aggregate::kept_cases`]) with their full
/// outputs into `dir/cases/case-<i>/`, each with its RCM figure for the report. The reruns
/// give the records' numbers again (runs are deterministic).
pub fn keep_cases(
    spec: &CampaignSpec,
    aggregate: &Aggregate,
    dir: &Path,
    stop: Option<&AtomicBool>,
) -> Vec<KeptCase> {
    let mut kept = Vec::new();
    for case in aggregate.kept_cases() {
        if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
            break;
        }
        let case_dir = dir.join(case_dir_name(case));
        run_case_into(spec, case, stop, Some(case_dir.clone()));
        kept.push(KeptCase {
            case,
            figure: std::fs::read_to_string(case_dir.join(REPORT_FIGURE)).ok(),
            replay: false,
        });
    }
    kept
}

/// The figure of a kept case shown in the report: RCM error and tip deviation over time.
pub const REPORT_FIGURE: &str = "fig3_rcm_deviation.svg";

/// Writes the three files into `dir` (created), the report linking the `kept` cases.
pub fn write(
    dir: &Path,
    aggregate: &Aggregate,
    records: &[CaseRecord],
    selection: Selection,
    wall_s: f64,
    kept: &[KeptCase],
) -> std::io::Result<()> {
    std::fs::create_dir_all(dir)?;
    let mut cases = std::io::BufWriter::new(std::fs::File::create(dir.join("cases.jsonl"))?);
    for r in records {
        serde_json::to_writer(&mut cases, r)?;
        cases.write_all(b"\n")?;
    }
    cases.flush()?;
    let shard = match selection {
        Selection::Shard { index, count } => serde_json::json!({ "index": index, "count": count }),
        _ => serde_json::Value::Null,
    };
    let mut json = serde_json::to_value(aggregate)?;
    if let Some(o) = json.as_object_mut() {
        o.insert("shard".into(), shard);
        o.insert("wall_s".into(), wall_s.into());
        o.insert("passed_assertions".into(), aggregate.passed().into());
    }
    std::fs::write(
        dir.join("campaign.json"),
        serde_json::to_string_pretty(&json)? + "\n",
    )?;
    std::fs::write(
        dir.join("report.html"),
        report::html(aggregate, records, kept),
    )
}

/// The records of every `cases.jsonl` in `dirs`, in case order; a case found twice (two
/// shards overlapping) or a line that does not read is an error naming file and line.
pub fn read_records(dirs: &[impl AsRef<Path>]) -> Result<Vec<CaseRecord>, String> {
    let mut records: Vec<CaseRecord> = Vec::new();
    for dir in dirs {
        let path = dir.as_ref().join("cases.jsonl");
        let file = std::fs::File::open(&path).map_err(|e| format!("{}: {e}", path.display()))?;
        for (n, line) in std::io::BufReader::new(file).lines().enumerate() {
            let line = line.map_err(|e| format!("{}:{}: {e}", path.display(), n + 1))?;
            if line.trim().is_empty() {
                continue;
            }
            let r: CaseRecord = serde_json::from_str(&line)
                .map_err(|e| format!("{}:{}: not a case record: {e}", path.display(), n + 1))?;
            records.push(r);
        }
    }
    records.sort_by_key(|r| r.case);
    if let Some(w) = records.windows(2).find(|w| w[0].case == w[1].case) {
        return Err(format!("case {} is in more than one shard", w[0].case));
    }
    Ok(records)
}
