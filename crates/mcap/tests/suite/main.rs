//! pivot-mcap's tests, one module per subject in a single test binary.

mod no_allocation;
