//! Reading text inputs under the one policy of `pivot_kinematics::text` (UTF-8, a BOM
//! skipped, bad bytes located), and cutting long values out of messages.

use std::path::Path;

pub use pivot_kinematics::text::{decode, TextError};

/// The file's text.
pub fn read_text(path: &Path) -> Result<String, TextError> {
    let file = path.display().to_string();
    let bytes = std::fs::read(path).map_err(|e| TextError {
        file: file.clone(),
        line: None,
        message: format!("cannot read: {e}"),
    })?;
    decode(&file, bytes)
}

/// At most `max` characters of `text`, with an ellipsis and the full length when cut, so
/// an error never echoes a 100,000-digit value whole.
pub fn truncated(text: &str, max: usize) -> String {
    match text.char_indices().nth(max) {
        None => text.to_string(),
        Some((cut, _)) => format!("{}… ({} characters)", &text[..cut], text.chars().count()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn long_values_are_cut() {
        let long = "9".repeat(100_000);
        let t = truncated(&long, 40);
        assert!(t.len() < 80 && t.ends_with("(100000 characters)"), "{t}");
        assert_eq!(truncated("short", 40), "short");
    }
}
