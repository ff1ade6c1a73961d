//! SNS solve time on seeded random stacks like the tests' (goal: median ≤ 4 µs on
//! the 9-joint two-task set). The mix of free, saturating and scaling problems is printed.

use std::hint::black_box;

use criterion::{criterion_group, criterion_main, Criterion};
use pivot_sns::{Solver, SolverConfig, Task, TaskStatus};
use pivot_testkit::{Rng, StackProblem};

/// Target speeds spread over free (small) to heavily scaled (large) problems.
fn problems(n: usize, rows: &[usize], seed: u64) -> Vec<StackProblem> {
    let mut rng = Rng::seeded(seed);
    (0..1000)
        .map(|_| {
            let speed = 10f64.powf(rng.uniform(-1.5, 1.0));
            rng.stack_problem(n, rows, speed)
        })
        .collect()
}

/// One solve of `p`'s stack (outside the timed loops).
fn solve_once<'a>(solver: &'a mut Solver, p: &StackProblem) -> &'a pivot_sns::Solution {
    let tasks: Vec<Task> = p
        .jacobians
        .iter()
        .zip(&p.targets)
        .map(|(j, dx)| Task::new(j, dx))
        .collect();
    solver.solve(&tasks, &p.lo, &p.hi).unwrap()
}

fn describe(name: &str, set: &[StackProblem]) {
    let mut solver = Solver::default();
    let (mut free, mut saturated, mut scaled, mut fallback) = (0, 0, 0, 0);
    for p in set {
        let sol = solve_once(&mut solver, p);
        if matches!(sol.tasks[0].status, TaskStatus::Scaled(_))
            || sol.tasks.iter().any(|t| t.status == TaskStatus::Infeasible)
        {
            scaled += 1;
        } else if sol.saturated.is_empty() {
            free += 1;
        } else {
            saturated += 1;
        }
        fallback += usize::from(sol.tasks.iter().any(|t| t.exact_fallback));
    }
    println!("{name}: {} problems: {free} free, {saturated} saturating, {scaled} scaled or dropping a task; exact LP used in {fallback}", set.len());
}

fn bench_set(c: &mut Criterion, name: &str, set: &[StackProblem], config: SolverConfig) {
    let mut solver = Solver::new(config);
    let mut k = 0;
    c.bench_function(name, |b| {
        b.iter(|| {
            let p = &set[k % set.len()];
            k += 1;
            let tasks: [Task; 2] = match p.jacobians.len() {
                2 => [
                    Task::new(&p.jacobians[0], &p.targets[0]),
                    Task::new(&p.jacobians[1], &p.targets[1]),
                ],
                _ => [
                    Task::new(&p.jacobians[0], &p.targets[0]),
                    Task::new(&p.jacobians[0], &p.targets[0]),
                ],
            };
            let used = &tasks[..p.jacobians.len()];
            black_box(solver.solve(black_box(used), &p.lo, &p.hi).unwrap().dq[0]);
        })
    });
}

/// What a solve of `p` gives: every task met, a task scaled (none dropped), or a task
/// dropped (infeasible, answered with its closest command).
fn kind(solver: &mut Solver, p: &StackProblem) -> &'static str {
    let sol = solve_once(solver, p);
    if sol.tasks.iter().any(|t| t.status == TaskStatus::Infeasible) {
        "dropped"
    } else if sol
        .tasks
        .iter()
        .any(|t| matches!(t.status, TaskStatus::Scaled(_)))
    {
        "scaled"
    } else {
        "met"
    }
}

/// The 9-joint set split by what the solve gives, each kind timed on its own.
fn bench_kinds(c: &mut Criterion, set: &[StackProblem]) {
    let mut solver = Solver::default();
    for name in ["met", "scaled", "dropped"] {
        let of_kind: Vec<StackProblem> = set
            .iter()
            .filter(|p| kind(&mut solver, p) == name)
            .cloned()
            .collect();
        println!("9 joints 2+6 rows, {name}: {} problems", of_kind.len());
        bench_set(
            c,
            &format!("sns/9 joints 2+6 rows, {name}"),
            &of_kind,
            SolverConfig::default(),
        );
        if name == "dropped" {
            let no_lp = SolverConfig {
                exact_scale: false,
                ..Default::default()
            };
            bench_set(c, "sns/9 joints 2+6 rows, dropped, no LP", &of_kind, no_lp);
            let no_closest = SolverConfig {
                closest_when_infeasible: false,
                ..Default::default()
            };
            bench_set(
                c,
                "sns/9 joints 2+6 rows, dropped, no closest",
                &of_kind,
                no_closest,
            );
        }
    }
}

fn bench(c: &mut Criterion) {
    c.bench_function("calibration/200 dependent multiply-adds", |b| {
        b.iter(|| pivot_testkit::dependent_chain(200, black_box(1.0)))
    });
    let nine = problems(9, &[2, 6], 11);
    let seven = problems(7, &[6], 12);
    describe("9 joints, tasks of 2 + 6 rows", &nine);
    describe("7 joints, one task of 6 rows", &seven);
    bench_set(c, "sns/9 joints 2+6 rows", &nine, SolverConfig::default());
    bench_set(
        c,
        "sns/9 joints 2+6 rows, greedy only",
        &nine,
        SolverConfig {
            exact_scale: false,
            ..Default::default()
        },
    );
    bench_set(c, "sns/7 joints 6 rows", &seven, SolverConfig::default());
    bench_kinds(c, &nine);
}

criterion_group!(benches, bench);
criterion_main!(benches);
