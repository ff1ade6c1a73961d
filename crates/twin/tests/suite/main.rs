//! The twin's tests, one module per subject in a single test binary (one link step
//! instead of one per file); the random families are a binary of their own
//! (`random_scenes`). `common` is shared with them and with the repository's tests.

mod arm_models;
mod bundled_scenes;
#[path = "../common/mod.rs"]
mod common;
mod controller_keys;
mod run_loop;
mod safety;
mod video_settings;
