//! A solve allocates nothing once the solver has been sized: counted by a global
//! allocator wrapper, on the solving thread only (the test harness's own thread
//! allocates at times of its choosing).

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

use pivot_sns::{Solver, SolverConfig, Task};
use pivot_testkit::Rng;

struct Counting;

static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

thread_local! {
    static COUNTING: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTING.with(Cell::get) {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
    }
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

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
    let mut fallbacks = 0;
    COUNTING.with(|c| c.set(true));
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    for p in &problems {
        let tasks = [
            Task::new(&p.jacobians[0], &p.targets[0]),
            Task::new(&p.jacobians[1], &p.targets[1]),
        ];
        let sol = solver.solve(&tasks, &p.lo, &p.hi).unwrap();
        fallbacks += sol.tasks.iter().filter(|t| t.exact_fallback).count();
    }
    let after = ALLOCATIONS.load(Ordering::SeqCst);
    COUNTING.with(|c| c.set(false));
    assert_eq!(
        after - before,
        0,
        "{} allocations in 2000 solves",
        after - before
    );
    assert!(
        fallbacks > 0,
        "the exact-LP path must be among the solves counted"
    );
    // The counter itself works: a fresh solver's first solve does allocate.
    COUNTING.with(|c| c.set(true));
    let p = &problems[0];
    let _ = Solver::default().solve(&[Task::new(&p.jacobians[0], &p.targets[0])], &p.lo, &p.hi);
    COUNTING.with(|c| c.set(false));
    assert!(
        ALLOCATIONS.load(Ordering::SeqCst) > after,
        "the counting allocator saw nothing"
    );
}
