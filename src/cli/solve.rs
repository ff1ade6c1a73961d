//! `pivot solve`: a batch of SNS problems from JSON, one JSON line per problem.
//!
//! Input: `{"problems": [{"id": ..., "n": 9, "lo": [n], "hi": [n],
//! "tasks": [{"J": [[n] x m], "dx": (m)}, ...]}, ...]}`; lo/hi is the joint-velocity box,
//! tasks highest priority first, other fields ignored. The whole file is checked before
//! anything is solved, so a bad file prints nothing but the message naming the problem
//! and the field.

use std::io::{BufWriter, Write};

/// The most joints a `pivot solve` problem may have.
const MAX_JOINTS: usize = 1024;
use std::path::PathBuf;

use clap::Args;
use nalgebra::{DMatrix, DVector};
use pivot_sns::{Solver, Task};
use serde::Serialize;
use serde_json::Value;

use super::{input_error, read_input, CliError};

#[derive(Args, Debug)]
pub struct SolveArgs {
    /// The JSON file of problems.
    file: PathBuf,
}

struct Problem {
    id: Value,
    lo: Vec<f64>,
    hi: Vec<f64>,
    jacobians: Vec<DMatrix<f64>>,
    targets: Vec<DVector<f64>>,
}

#[derive(Serialize)]
struct Output<'a> {
    id: &'a Value,
    dq: Vec<f64>,
    scales: Vec<f64>,
    status: Vec<&'static str>,
    residual: Vec<f64>,
    saturated: &'a [usize],
}

pub fn run(args: SolveArgs) -> Result<(), CliError> {
    let text = read_input(&args.file)?;
    let file = args.file.display().to_string();
    let root: Value = serde_json::from_str(&text).map_err(|e| {
        input_error(format!(
            "{file}:{}:{}: not valid JSON: {e}",
            e.line(),
            e.column()
        ))
    })?;
    let list = root
        .get("problems")
        .and_then(Value::as_array)
        .ok_or_else(|| input_error(format!("{file}: needs a top-level \"problems\" array")))?;
    let problems = list
        .iter()
        .enumerate()
        .map(|(i, p)| parse_problem(p, i).map_err(|m| input_error(format!("{file}: {m}"))))
        .collect::<Result<Vec<_>, _>>()?;

    let mut solver = Solver::default();
    let stdout = std::io::stdout();
    let mut out = BufWriter::new(stdout.lock());
    for p in &problems {
        let tasks: Vec<Task> = p
            .jacobians
            .iter()
            .zip(&p.targets)
            .map(|(j, dx)| Task::new(j, dx))
            .collect();
        let sol = solver
            .solve(&tasks, &p.lo, &p.hi)
            .map_err(|e| input_error(format!("{file}: problem {}: {e}", p.id)))?;
        let line = Output {
            id: &p.id,
            dq: sol.dq.iter().copied().collect(),
            scales: sol.tasks.iter().map(|t| t.scale).collect(),
            status: sol.tasks.iter().map(|t| t.status.name()).collect(),
            residual: sol.tasks.iter().map(|t| t.residual).collect(),
            saturated: &sol.saturated,
        };
        // A write failure is not bad input: exit 3.
        let write_failed =
            |e: &dyn std::fmt::Display| CliError::Run(format!("cannot write output: {e}"));
        serde_json::to_writer(&mut out, &line).map_err(|e| write_failed(&e))?;
        writeln!(out).map_err(|e| write_failed(&e))?;
    }
    out.flush()
        .map_err(|e| CliError::Run(format!("cannot write output: {e}")))
}

fn parse_problem(p: &Value, index: usize) -> Result<Problem, String> {
    let id = p.get("id").cloned().unwrap_or(Value::from(index));
    let at =
        |field: &str, what: String| format!("problem {id} (problems[{index}]): {field}: {what}");
    // A whole number written as 3.0 is still a whole number; sizes are capped so a
    // typo cannot ask for gigabytes.
    let whole = |v: &Value| {
        v.as_u64().or_else(|| {
            v.as_f64()
                .filter(|x| x.fract() == 0.0 && *x >= 0.0)
                .map(|x| x as u64)
        })
    };
    let n = match p.get("n").and_then(whole) {
        Some(n) if n > 0 && n <= MAX_JOINTS as u64 => n as usize,
        _ => {
            return Err(at(
                "n",
                format!("needs a whole number of joints from 1 to {MAX_JOINTS}"),
            ))
        }
    };
    let lo = numbers(p.get("lo"), Some(n)).map_err(|e| at("lo", e))?;
    let hi = numbers(p.get("hi"), Some(n)).map_err(|e| at("hi", e))?;
    if let Some(i) = (0..n).find(|&i| lo[i] > hi[i]) {
        return Err(at(
            &format!("lo[{i}]"),
            format!("{} is above hi[{i}] = {}", lo[i], hi[i]),
        ));
    }
    let tasks = p
        .get("tasks")
        .and_then(Value::as_array)
        .ok_or_else(|| at("tasks", "needs an array of {\"J\", \"dx\"} objects".into()))?;
    let mut jacobians = Vec::new();
    let mut targets = Vec::new();
    for (k, task) in tasks.iter().enumerate() {
        let rows = task
            .get("J")
            .and_then(Value::as_array)
            .filter(|r| !r.is_empty())
            .ok_or_else(|| {
                at(
                    &format!("tasks[{k}].J"),
                    "needs a non-empty array of rows".into(),
                )
            })?;
        let mut j = DMatrix::zeros(rows.len(), n);
        for (r, row) in rows.iter().enumerate() {
            let values =
                numbers(Some(row), Some(n)).map_err(|e| at(&format!("tasks[{k}].J[{r}]"), e))?;
            for (c, v) in values.into_iter().enumerate() {
                j[(r, c)] = v;
            }
        }
        let dx = numbers(task.get("dx"), Some(rows.len()))
            .map_err(|e| at(&format!("tasks[{k}].dx"), e))?;
        jacobians.push(j);
        targets.push(DVector::from_vec(dx));
    }
    Ok(Problem {
        id,
        lo,
        hi,
        jacobians,
        targets,
    })
}

/// An array of numbers, of the expected length when given.
fn numbers(v: Option<&Value>, len: Option<usize>) -> Result<Vec<f64>, String> {
    let items = v
        .and_then(Value::as_array)
        .ok_or("missing, or not an array of numbers")?;
    if let Some(len) = len {
        if items.len() != len {
            return Err(format!("has {} entries, expected {len}", items.len()));
        }
    }
    items
        .iter()
        .enumerate()
        .map(|(i, x)| {
            x.as_f64()
                .filter(|f| f.is_finite())
                .ok_or(format!("entry {i} is {x}, not a number"))
        })
        .collect()
}
