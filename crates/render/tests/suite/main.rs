//! pivot-render's tests, one module per subject in a single test binary.

mod pixels;
mod video;
