//! pivot-physics's tests, one module per subject in a single test binary.

mod arm_dynamics;
mod fitted_capsules;
mod gen3_description;
mod plant;
