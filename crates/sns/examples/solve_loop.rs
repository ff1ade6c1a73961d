use pivot_sns::{Solver, SolverConfig, Task};
use pivot_testkit::Rng;
fn main() {
    let exact = std::env::args()
        .nth(1)
        .map(|a| a != "greedy")
        .unwrap_or(true);
    let mut rng = Rng::seeded(11);
    let set: Vec<_> = (0..1000)
        .map(|_| {
            let s = 10f64.powf(rng.uniform(-1.5, 1.0));
            rng.stack_problem(9, &[2, 6], s)
        })
        .collect();
    let mut solver = Solver::new(SolverConfig {
        exact_scale: exact,
        ..Default::default()
    });
    let t = std::time::Instant::now();
    let mut acc = 0.0;
    for _ in 0..100 {
        for p in &set {
            let tasks = [
                Task::new(&p.jacobians[0], &p.targets[0]),
                Task::new(&p.jacobians[1], &p.targets[1]),
            ];
            acc += solver.solve(&tasks, &p.lo, &p.hi).unwrap().dq[0];
        }
    }
    println!(
        "{:.2} us per solve ({acc})",
        t.elapsed().as_secs_f64() * 1e6 / 100_000.0
    );
}
