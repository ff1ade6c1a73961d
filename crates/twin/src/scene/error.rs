//! Scene errors, located.

use std::fmt;

use super::source::SourceMap;

/// A scene that cannot run, located as precisely as the fault allows: the file, the line
/// and the key (or the `--set` argument that caused it).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct SceneError {
    pub file: String,
    pub line: Option<usize>,
    pub column: Option<usize>,
    /// The key path (`controller.rcm_kp`), a CSV column, or a `--set` argument.
    pub key: Option<String>,
    pub message: String,
}

impl SceneError {
    /// A TOML or schema error of `file` located at its line, column and key; a missing
    /// key is named with its table, not at the span where the table starts.
    pub fn from_toml(file_name: &str, map: &SourceMap, e: &toml::de::Error) -> SceneError {
        let message = e.message().trim_end();
        let mut err = SceneError::new(file_name, message);
        // "missing field `x`": name the key and its table, not what the span starts at.
        let missing = message
            .strip_prefix("missing field `")
            .and_then(|m| m.split('`').next());
        match (e.span(), missing) {
            (Some(span), Some(field)) => {
                let table = map.key_at(span.start).filter(|_| span.start > 0);
                err = match &table {
                    Some(t) => err
                        .at_line(Some(map.line_col(span.start).0))
                        .key(format!("{t}.{field}")),
                    None => err.key(field.to_string()),
                };
                err.message = match table {
                    Some(t) => format!("missing key `{field}` in [{t}]"),
                    None => format!("missing key `{field}` (or its table [{field}])"),
                };
            }
            (Some(span), None) => {
                let (line, col) = map.line_col(span.start);
                err = err.at_line(Some(line)).at_column(Some(col));
                if let Some(key) = map.key_at(span.start) {
                    err = err.key(key.to_string());
                }
            }
            _ => {}
        }
        err
    }

    /// Messages longer than a few lines are cut: they may echo what the user wrote.
    pub fn new(file: impl Into<String>, message: impl Into<String>) -> Self {
        Self {
            file: file.into(),
            line: None,
            column: None,
            key: None,
            message: crate::text::truncated(&message.into(), 400),
        }
    }

    pub fn at_line(mut self, line: Option<usize>) -> Self {
        self.line = line;
        self
    }

    pub fn at_column(mut self, column: Option<usize>) -> Self {
        self.column = column;
        self
    }

    pub fn key(mut self, key: impl Into<String>) -> Self {
        self.key = Some(key.into());
        self
    }
}

impl fmt::Display for SceneError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file)?;
        if let Some(line) = self.line {
            write!(f, ":{line}")?;
            if let Some(col) = self.column {
                write!(f, ":{col}")?;
            }
        }
        if let Some(key) = &self.key {
            write!(f, ": {key}")?;
        }
        write!(f, ": {}", self.message)
    }
}

impl std::error::Error for SceneError {}
