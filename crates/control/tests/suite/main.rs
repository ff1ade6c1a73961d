//! The controllers' tests, one module per subject in a single test binary (one link step instead of
//! one per file); `common` holds what several of them share.

mod acceleration_loop;
mod closed_loop;
mod common;
mod config_rules;
mod lagging_plant;
mod no_allocation;
mod report_meaning;
mod start_and_guards;
mod tip_stop_distance;
