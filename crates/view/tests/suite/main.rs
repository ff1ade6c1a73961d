//! pivot-view's integration tests, one binary.

mod live;
mod no_allocation;
