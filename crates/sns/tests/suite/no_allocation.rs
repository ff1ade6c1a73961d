//! A solve allocates nothing once the solver has been sized (counted on the solving
//! thread by the test kit's allocator wrapper).

use pivot_sns::{Solver, SolverConfig, Task};
use pivot_testkit::{CountingAllocator, Rng};

#[global_allocator]
static GLOBAL: CountingAllocator = CountingAllocator;

#[test]
fn solves_allocate_nothing_after_set_up() {
    let mut rng = Rng::seeded(3);
    // Free, saturating, scaling, conflicting and infeasible problems, built beforehand.
    let problems: Vec<_> = (0..2000)
        .map(|k| {
            let speed = [0.05, 0.5, 3.0, 12.0][k % 4];
            let rows: &[usize] = if k % 5 == 0 { &[2, 7] } else { &[2, 6] };
            rng.stack_problem(9, rows, speed)
        })
        .collect();
    let mut solver = Solver::with_capacity(SolverConfig::default(), 9, 2, 7);
    let (lp_runs, allocations) = CountingAllocator::count(|| {
        let mut lp_runs = 0;
        for p in &problems {
            let tasks = [
                Task::new(&p.jacobians[0], &p.targets[0]),
                Task::new(&p.jacobians[1], &p.targets[1]),
            ];
            let sol = solver.solve(&tasks, &p.lo, &p.hi).unwrap();
            lp_runs += sol.tasks.iter().filter(|t| t.lp_solved).count();
        }
        lp_runs
    });
    assert_eq!(allocations, 0, "{allocations} allocations in 2000 solves");
    assert!(
        lp_runs > 0,
        "the exact-LP path must be among the solves counted"
    );
    // The counter itself works: a fresh solver's first solve does allocate.
    let p = &problems[0];
    let (_, first) = CountingAllocator::count(|| {
        let _ = Solver::default().solve(&[Task::new(&p.jacobians[0], &p.targets[0])], &p.lo, &p.hi);
    });
    assert!(first > 0, "the counting allocator saw nothing");
}
