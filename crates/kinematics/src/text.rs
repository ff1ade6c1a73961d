//! The one policy for reading text inputs, shared by every format pivot reads (URDFs,
//! scenes, twist CSVs, `pivot solve` and joint-vector files): UTF-8, a leading UTF-8
//! byte-order mark is skipped, and bytes that are not UTF-8 are refused naming the line
//! and byte offset of the first bad one.

/// Why bytes are not text: the file, the line of the first bad byte, the message.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{file}{}: {message}", line.map_or(String::new(), |l| format!(":{l}")))]
pub struct TextError {
    pub file: String,
    pub line: Option<usize>,
    pub message: String,
}

const BOM: &[u8] = b"\xEF\xBB\xBF";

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
}
