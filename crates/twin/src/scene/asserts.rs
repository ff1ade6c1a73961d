//! The `[[assert]]` tables: a known metric and a bound that can pass.

use super::checks::readable;
use super::locate::Locator;
use super::schema::SceneFile;
use super::SceneError;
use crate::record::assertions::{Assertion, Metric};

pub(super) fn assertions(file: &SceneFile, at: &Locator) -> Result<Vec<Assertion>, SceneError> {
    let mut assertions = Vec::new();
    for (i, a) in file.assertions.iter().enumerate() {
        let metric = Metric::parse(&a.metric).ok_or_else(|| {
            let names: Vec<String> = Metric::all().iter().map(Metric::name).collect();
            at.error(
                &format!("assert[{i}].metric"),
                format!(
                    "unknown metric \"{}\"; known: {}",
                    a.metric,
                    names.join(", ")
                ),
            )
        })?;
        if a.max.is_none() && a.min.is_none() {
            return Err(at.error(&format!("assert[{i}]"), "give max, min or both"));
        }
        if let (Some(lo), Some(hi)) = (a.min, a.max) {
            if lo > hi {
                return Err(at.error(
                    &format!("assert[{i}].min"),
                    format!(
                        "min {} is above max {}: the assertion could never pass",
                        readable(lo),
                        readable(hi)
                    ),
                ));
            }
        }
        for (k, v) in [("max", a.max), ("min", a.min)] {
            if v.is_some_and(f64::is_nan) {
                return Err(at.error(&format!("assert[{i}].{k}"), "NaN is not a bound"));
            }
        }
        assertions.push(Assertion {
            metric,
            max: a.max,
            min: a.min,
        });
    }
    Ok(assertions)
}
