//! pivot-physics's tests, one module per subject in a single test binary.

mod arm_dynamics;
mod plant;
