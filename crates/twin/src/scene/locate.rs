//! Locating a scene's faults: a key path turned into an error at its file, line and key
//! (or at the `--set` that wrote it), and the value checks every section shares.

use nalgebra::Vector3;
use pivot_sns::numbers::readable;

use super::source::{KeyPath, SourceMap};
use super::SceneError;

/// Turns key paths into located errors.
pub(super) struct Locator<'a> {
    file: &'a str,
    map: &'a SourceMap<'a>,
    overridden: &'a [(KeyPath, String)],
}

impl<'a> Locator<'a> {
    /// Errors in `file`, whose keys `map` places on lines; keys an override set are
    /// named with it instead.
    pub(super) fn new(
        file: &'a str,
        map: &'a SourceMap<'a>,
        overridden: &'a [(KeyPath, String)],
    ) -> Self {
        Self {
            file,
            map,
            overridden,
        }
    }

    pub(super) fn error(&self, key: &str, message: impl Into<String>) -> SceneError {
        let path = KeyPath::parse(key).unwrap_or_default();
        let err = SceneError::new(self.file, message);
        if let Some((_, arg)) = self
            .overridden
            .iter()
            .find(|(k, _)| path.starts_with(k) || k.starts_with(&path))
        {
            return err.key(format!("{key} (from --set {arg})"));
        }
        err.at_line(self.map.line_of(&path)).key(key)
    }

    /// Whether the user wrote `key` (in the file or with `--set`), not a default.
    pub(super) fn written(&self, key: &str) -> bool {
        let Some(path) = KeyPath::parse(key) else {
            return false;
        };
        self.map.span_of(&path).is_some()
            || self
                .overridden
                .iter()
                .any(|(k, _)| path.starts_with(k) || k.starts_with(&path))
    }

    /// Each value must be finite and > 0.
    pub(super) fn positive(&self, values: &[(&str, f64)]) -> Result<(), SceneError> {
        match values.iter().find(|(_, v)| !(v.is_finite() && *v > 0.0)) {
            Some((key, v)) => {
                Err(self.error(key, format!("{} must be a positive number", readable(*v))))
            }
            None => Ok(()),
        }
    }

    /// Each value must be finite and ≥ 0.
    pub(super) fn non_negative(&self, values: &[(&str, f64)]) -> Result<(), SceneError> {
        match values.iter().find(|(_, v)| !(v.is_finite() && *v >= 0.0)) {
            Some((key, v)) => {
                Err(self.error(key, format!("{} must be a finite number ≥ 0", readable(*v))))
            }
            None => Ok(()),
        }
    }
}

pub(super) fn finite3(key: &str, v: [f64; 3], at: &Locator) -> Result<Vector3<f64>, SceneError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(Vector3::from(v))
    } else {
        Err(at.error(key, format!("{v:?} is not a finite vector")))
    }
}
