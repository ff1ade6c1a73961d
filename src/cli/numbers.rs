//! Parsing of numeric command-line values.

use super::{input_error, CliError};

/// "1,2.5,-3" → [1.0, 2.5, -3.0]; every entry must be a finite number.
pub fn parse_list(flag: &str, text: &str) -> Result<Vec<f64>, CliError> {
    text.split(',')
        .enumerate()
        .map(|(i, token)| {
            let token = token.trim();
            match token.parse::<f64>() {
                Ok(v) if v.is_finite() => Ok(v),
                _ => Err(input_error(format!(
                    "{flag}: entry {} is \"{token}\", not a finite number",
                    i + 1
                ))),
            }
        })
        .collect()
}
