//! Reading text inputs with one policy for every format (scenes, twist CSVs, `pivot solve`
//! files, joint-vector files): UTF-8, a leading UTF-8 byte-order mark is skipped, and a
//! file that is not UTF-8 is refused naming the line and byte of the first bad byte.

use std::path::Path;

/// Why a text file cannot be read: the message names the file and, for encoding faults,
/// where the first bad byte is.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}{}: {message}", line.map_or(String::new(), |l| format!(":{l}")))]
pub struct TextError {
    pub file: String,
    pub line: Option<usize>,
    pub message: String,
}

const BOM: &[u8] = b"\xEF\xBB\xBF";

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

/// `bytes` as text, under the policy above.
pub fn decode(file: &str, mut bytes: Vec<u8>) -> Result<String, TextError> {
    if bytes.starts_with(BOM) {
        bytes.drain(..BOM.len());
    }
    String::from_utf8(bytes).map_err(|e| {
        let at = e.utf8_error().valid_up_to();
        let bytes = e.as_bytes();
        let line = 1 + bytes[..at].iter().filter(|&&b| b == b'\n').count();
        let column = at
            - bytes[..at]
                .iter()
                .rposition(|&b| b == b'\n')
                .map_or(0, |p| p + 1);
        let hint = if bytes.starts_with(b"\xFF\xFE") || bytes.starts_with(b"\xFE\xFF") {
            " (this looks like UTF-16: save the file as UTF-8)"
        } else {
            ""
        };
        TextError {
            file: file.to_string(),
            line: Some(line),
            message: format!(
                "not UTF-8 text: byte 0x{:02X} at byte offset {at} (column {}){hint}",
                bytes[at],
                column + 1
            ),
        }
    })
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
    fn a_bom_is_skipped_and_bad_bytes_are_located() {
        assert_eq!(
            decode("f", b"\xEF\xBB\xBFa = 1\n".to_vec()).unwrap(),
            "a = 1\n"
        );
        let e = decode("f.toml", b"a = 1\nb = \"\xE9\"\n".to_vec()).unwrap_err();
        assert_eq!(e.line, Some(2));
        assert!(e.to_string().starts_with("f.toml:2: not UTF-8"), "{e}");
        assert!(
            e.message.contains("0xE9") && e.message.contains("offset 11"),
            "{e}"
        );
        let e = decode("u", b"\xFF\xFEa\x00".to_vec()).unwrap_err();
        assert!(e.message.contains("UTF-16"), "{e}");
    }

    #[test]
    fn long_values_are_cut() {
        let long = "9".repeat(100_000);
        let t = truncated(&long, 40);
        assert!(t.len() < 80 && t.ends_with("(100000 characters)"), "{t}");
        assert_eq!(truncated("short", 40), "short");
    }
}
