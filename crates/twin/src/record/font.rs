//! The typeface of the figures and of the video's status line, built in so that no
//! system font library is needed.

/// DejaVu Sans (its licence beside it in `crates/twin/fonts`).
pub static FONT: &[u8] = include_bytes!("../../fonts/DejaVuSans.ttf");
