//! pivot-kinematics's tests, one module per subject in a single test binary.

mod description;
mod kinematics;
