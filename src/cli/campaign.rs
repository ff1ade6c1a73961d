//! `pivot campaign`: many seeded random variations of a scene, in parallel, with an
//! aggregate, assertions over it, shards for clusters and their merge.

use std::path::{Path, PathBuf};
use std::sync::atomic::Ordering;
use std::time::Instant;

use indicatif::{ProgressBar, ProgressStyle};
use pivot_twin::campaign::aggregate::AssertionResult;
use pivot_twin::campaign::{self, output, Aggregate, CampaignSpec, CaseRecord, Selection};

use super::scene::{install_interrupt, interrupted, STOP};
use super::{input_error, junit, CliError};

#[derive(clap::Args, Debug)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct CampaignArgs {
    #[command(subcommand)]
    command: Option<CampaignCommand>,
    /// The campaign spec (TOML): base scene, variations, metrics, assertions.
    #[arg(required = true)]
    spec: Option<PathBuf>,
    /// Output directory (default out/NAME; a shard: out/NAME/shard-I-of-N).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Cases run at once (default: every core).
    #[arg(long)]
    workers: Option<usize>,
    /// Run only the cases with index ≡ I (mod N); `auto/N` takes I from
    /// SLURM_ARRAY_TASK_ID or JOB_COMPLETION_INDEX.
    #[arg(long, value_name = "I/N")]
    shard: Option<String>,
    /// Rerun one case with its full outputs (log.csv, summary.json, figures) and print its
    /// record.
    #[arg(long, value_name = "I")]
    case: Option<u64>,
    /// No progress bar.
    #[arg(short, long)]
    quiet: bool,
    /// With --case: also record the case as MCAP (from its log, as `pivot export` does).
    #[arg(long, value_name = "FILE.mcap", requires = "case")]
    mcap: Option<PathBuf>,
    /// Also write the campaign's assertions as JUnit XML: one test case each.
    #[arg(long, value_name = "FILE.xml")]
    junit: Option<PathBuf>,
}

#[derive(clap::Subcommand, Debug)]
enum CampaignCommand {
    /// Combine shards' outputs into the aggregate and report one process would write.
    Merge(MergeArgs),
}

#[derive(clap::Args, Debug)]
struct MergeArgs {
    /// The shards' output directories.
    #[arg(required = true)]
    dirs: Vec<PathBuf>,
    #[arg(long, required = true)]
    out: PathBuf,
    /// The spec (default: the one the shards name in campaign.json).
    #[arg(long)]
    spec: Option<PathBuf>,
    /// Accepted for symmetry with a campaign run (merging shows no progress bar).
    #[arg(short, long)]
    quiet: bool,
}

pub fn run(args: CampaignArgs) -> Result<(), CliError> {
    install_interrupt();
    if let Some(CampaignCommand::Merge(m)) = args.command {
        return merge(m);
    }
    let path = args.spec.expect("clap requires the spec");
    let spec = load(&path)?;
    if let Some(case) = args.case {
        return one_case(&spec, case, args.out, args.mcap.as_deref());
    }
    let selection = match &args.shard {
        Some(text) => parse_shard(text)?,
        None => Selection::All,
    };
    let dir = args.out.unwrap_or_else(|| {
        let base = PathBuf::from("out").join(&spec.name);
        match selection {
            Selection::Shard { index, count } => base.join(format!("shard-{index}-of-{count}")),
            _ => base,
        }
    });
    let workers = match args.workers {
        Some(0) => return Err(input_error("--workers: at least 1")),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let cases = selection.cases(spec.cases);
    let bar = (!args.quiet).then(|| {
        let bar = ProgressBar::new(cases.len() as u64);
        bar.set_style(
            ProgressStyle::with_template(
                "{prefix} [{bar:36}] {pos}/{len} cases  {elapsed_precise} (eta {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_prefix(spec.name.clone());
        bar
    });
    let start = Instant::now();
    let done = |n: usize| {
        if let Some(b) = &bar {
            b.set_position(n as u64);
        }
    };
    let records = campaign::run_cases(&spec, &cases, workers, Some(&STOP), &done);
    if let Some(b) = &bar {
        b.finish_and_clear();
    }
    let wall_s = start.elapsed().as_secs_f64();
    let aggregate = Aggregate::new(&spec, &records);
    // A shard keeps none: its worst cases are not the campaign's.
    let mut kept = match selection {
        Selection::Shard { .. } => Vec::new(),
        _ => output::keep_cases(&spec, &aggregate, &dir, Some(&STOP)),
    };
    super::replay::case_pages(&spec, &mut kept, &dir);
    output::write(&dir, &aggregate, &records, selection, wall_s, &kept)
        .map_err(|e| CliError::Run(format!("{}: {e}", dir.display())))?;
    print_summary(&aggregate, &dir, wall_s, workers);
    if let Some(path) = &args.junit {
        junit::write(
            path,
            &format!("pivot campaign {}", aggregate.name),
            &junit_cases(&aggregate, wall_s),
        )?;
    }
    if STOP.load(Ordering::Relaxed) {
        return Err(interrupted());
    }
    judge(&aggregate, selection)
}

fn load(path: &Path) -> Result<CampaignSpec, CliError> {
    CampaignSpec::load(path).map_err(|e| input_error(e.to_string()))
}

/// `I/N` or `auto/N`.
fn parse_shard(text: &str) -> Result<Selection, CliError> {
    let bad = |why: &str| input_error(format!("--shard {text}: {why}"));
    let (i, n) = text
        .split_once('/')
        .ok_or_else(|| bad("expected I/N or auto/N"))?;
    let count: u64 = n.trim().parse().map_err(|_| bad("N is not a count"))?;
    if count == 0 {
        return Err(bad("N must be at least 1"));
    }
    let index: u64 = if i.trim() == "auto" {
        let from = ["SLURM_ARRAY_TASK_ID", "JOB_COMPLETION_INDEX"]
            .iter()
            .find_map(|v| std::env::var(v).ok().map(|x| (*v, x)));
        let (var, value) = from.ok_or_else(|| {
            bad("auto: neither SLURM_ARRAY_TASK_ID nor JOB_COMPLETION_INDEX is set")
        })?;
        value
            .trim()
            .parse()
            .map_err(|_| bad(&format!("{var}={value} is not an index")))?
    } else {
        i.trim().parse().map_err(|_| bad("I is not an index"))?
    };
    if index >= count {
        return Err(bad(&format!("index {index} is not below {count}")));
    }
    Ok(Selection::Shard { index, count })
}

fn one_case(
    spec: &CampaignSpec,
    case: u64,
    out: Option<PathBuf>,
    mcap: Option<&Path>,
) -> Result<(), CliError> {
    if case >= spec.cases {
        return Err(input_error(format!(
            "--case {case}: the campaign has cases 0 to {}",
            spec.cases - 1
        )));
    }
    let dir =
        out.unwrap_or_else(|| PathBuf::from("out").join(format!("{}-case-{case}", spec.name)));
    let record = campaign::run_case_into(spec, case, Some(&STOP), Some(dir.clone()));
    super::replay::case_page(spec, case, &dir);
    let line = serde_json::to_string(&record).map_err(|e| CliError::Run(e.to_string()))?;
    println!("{line}");
    eprintln!(
        "case {case}: {} (outputs in {}); pivot run {} {}",
        if record.passed { "passed" } else { "FAILED" },
        dir.display(),
        spec.scene.display(),
        record
            .overrides
            .iter()
            .map(|o| format!("--set '{o}'"))
            .collect::<Vec<_>>()
            .join(" ")
    );
    if let Some(path) = mcap {
        let scene = pivot_twin::Scene::load(&spec.scene, &record.overrides)
            .map_err(|e| input_error(e.to_string()))?;
        pivot_mcap::export(&dir, &scene, path).map_err(|e| CliError::Run(e.to_string()))?;
        eprintln!("case {case}: recorded in {}", path.display());
    }
    if STOP.load(Ordering::Relaxed) {
        return Err(interrupted());
    }
    Ok(())
}

fn merge(m: MergeArgs) -> Result<(), CliError> {
    let specs = m
        .dirs
        .iter()
        .map(|d| {
            let path = d.join("campaign.json");
            let read = std::fs::read_to_string(&path).map_err(|e| e.to_string());
            let json: serde_json::Value = read
                .and_then(|t| serde_json::from_str(&t).map_err(|e| e.to_string()))
                .map_err(|e| input_error(format!("{}: {e}", path.display())))?;
            Ok(json["spec"].as_str().unwrap_or_default().to_string())
        })
        .collect::<Result<Vec<String>, CliError>>()?;
    let spec_path = match m.spec {
        Some(p) => p,
        None => {
            if specs.windows(2).any(|w| w[0] != w[1]) {
                return Err(input_error(format!(
                    "the shards name different specs: {}",
                    specs.join(", ")
                )));
            }
            PathBuf::from(&specs[0])
        }
    };
    let spec = load(&spec_path)?;
    let records: Vec<CaseRecord> = output::read_records(&m.dirs).map_err(input_error)?;
    if let Some(r) = records
        .iter()
        .find(|r| r.seed != spec.seed || r.case >= spec.cases)
    {
        return Err(input_error(format!(
            "case {} (seed {}) is not a case of {} (seed {}, {} cases)",
            r.case,
            r.seed,
            spec_path.display(),
            spec.seed,
            spec.cases
        )));
    }
    let aggregate = Aggregate::new(&spec, &records);
    let mut kept = output::keep_cases(&spec, &aggregate, &m.out, Some(&STOP));
    super::replay::case_pages(&spec, &mut kept, &m.out);
    output::write(&m.out, &aggregate, &records, Selection::All, 0.0, &kept)
        .map_err(|e| CliError::Run(format!("{}: {e}", m.out.display())))?;
    print_summary(&aggregate, &m.out, 0.0, 0);
    if aggregate.cases as u64 != spec.cases {
        eprintln!(
            "pivot: merged {} of {} cases: a shard is missing",
            aggregate.cases, spec.cases
        );
    }
    judge(&aggregate, Selection::All)
}

fn print_summary(a: &Aggregate, dir: &Path, wall_s: f64, workers: usize) {
    let rate = if wall_s > 0.0 {
        format!(
            " in {wall_s:.1} s on {workers} worker(s), {:.0} periods/s",
            a.periods as f64 / wall_s
        )
    } else {
        String::new()
    };
    println!(
        "{}: {} cases{rate}: {} passed, {} failed ({} refused at load); {} periods",
        a.name, a.cases, a.passed, a.failed, a.refused, a.periods
    );
    for r in &a.assertions {
        println!(
            "  {} {} = {}  {}",
            r.metric,
            r.stat,
            r.value.map_or("—".into(), pivot_twin::scene::readable),
            if r.passed { "ok" } else { "FAILED" }
        );
    }
    println!("  outputs in {}", dir.display());
}

/// The campaign's assertions as JUnit test cases, a failed one with its value, bound and
/// worst cases.
fn junit_cases(a: &Aggregate, wall_s: f64) -> Vec<junit::Case> {
    let share = wall_s / a.assertions.len().max(1) as f64;
    a.assertions
        .iter()
        .map(|r| junit::Case {
            name: format!("{} {}", r.metric, r.stat),
            time_s: share,
            failures: (!r.passed)
                .then(|| assertion_line(a, r))
                .into_iter()
                .collect(),
            error: None,
        })
        .collect()
}

/// Exit 1 when a campaign assertion fails, naming it and its worst cases.
fn judge(a: &Aggregate, selection: Selection) -> Result<(), CliError> {
    let lines: Vec<String> = a
        .assertions
        .iter()
        .filter(|r| !r.passed)
        .map(|r| assertion_line(a, r))
        .collect();
    if let Selection::Shard { .. } = selection {
        // A shard's statistics are partial: its assertions are reported, not judged.
        if !lines.is_empty() {
            eprintln!("pivot: (a shard's assertions are judged after merge)");
        }
        return Ok(());
    }
    if lines.is_empty() {
        Ok(())
    } else {
        Err(CliError::Failed(lines))
    }
}

/// "metric stat = value, bound B" and the worst cases with the commands that rerun them.
fn assertion_line(a: &Aggregate, r: &AssertionResult) -> String {
    {
        let bound = match (r.min, r.max) {
            (Some(lo), Some(hi)) => format!("within [{lo}, {hi}]"),
            (Some(lo), None) => format!(">= {lo}"),
            (None, Some(hi)) => format!("<= {hi}"),
            (None, None) => String::new(),
        };
        let value = r
            .value
            .map_or("none measured".into(), pivot_twin::scene::readable);
        let mut line = format!("{} {} = {value}, bound {bound}", r.metric, r.stat);
        let worst = if r.stat == "fraction" {
            a.failed_cases
                .iter()
                .take(3)
                .map(|f| format!("case {}: {}", f.case, f.command))
                .collect::<Vec<_>>()
        } else {
            a.worst
                .get(&r.metric)
                .into_iter()
                .flatten()
                .take(3)
                .map(|w| {
                    format!(
                        "case {} ({}): {}",
                        w.case,
                        pivot_twin::scene::readable(w.value),
                        w.command
                    )
                })
                .collect()
        };
        for w in worst {
            line.push_str(&format!("\n    worst {w}"));
        }
        line
    }
}
