use pivot_sns::{Solver, Task};
use pivot_testkit::Rng;
fn main() {
    let mut rng = Rng::seeded(11);
    let set: Vec<_> = (0..1000)
        .map(|_| {
            let speed = 10f64.powf(rng.uniform(-1.5, 1.0));
            rng.stack_problem(9, &[2, 6], speed)
        })
        .collect();
    let mut solver = Solver::default();
    let reps: usize = std::env::args().nth(1).map_or(5, |s| s.parse().unwrap());
    let t = std::time::Instant::now();
    let mut acc = 0.0;
    for _ in 0..reps {
        for p in &set {
            let tasks = [
                Task::new(&p.jacobians[0], &p.targets[0]),
                Task::new(&p.jacobians[1], &p.targets[1]),
            ];
            acc += solver.solve(&tasks, &p.lo, &p.hi).unwrap().dq[0];
        }
    }
    println!(
        "{acc} {:.3} us/solve",
        t.elapsed().as_secs_f64() * 1e6 / (reps * 1000) as f64
    );
}
