//! The SNS solver's tests, one module per subject in a single test binary (one link step instead of
//! one per file); `common` holds what several of them share.

mod acceleration_box;
mod closest_when_infeasible;
mod common;
mod no_allocation;
mod optimal_scale;
mod properties;
mod rest_level;
mod robustness;
mod synchronized_stop;
mod velocity_box;
