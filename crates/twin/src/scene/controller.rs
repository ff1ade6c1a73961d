//! The `[controller]` section: read into the library's config by the library's own names
//! (the run's watch keys split off first), completed from the other sections (frames,
//! insertion range), checked by the library's rules (`ControllerConfig::validate`), and a
//! broken rule located at the scene key that sets it.

use pivot_control::DEFAULT_RCM_ERROR_FILTER_S;
use pivot_control::{ConfigError, ControllerConfig, InsertionRange, Level};
use pivot_sns::numbers::readable;
use serde::de::Error as _;
use serde::{Deserialize, Deserializer};

use super::locate::Locator;
use super::schema::{ControllerSection, RobotSection, WatchKeys};
use super::SceneError;

impl<'de> Deserialize<'de> for ControllerSection {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let mut table = toml::Table::deserialize(d)?;
        let mut watch = toml::Table::new();
        for key in WatchKeys::KEYS {
            if let Some(v) = table.remove(key) {
                watch.insert(key.into(), v);
            }
        }
        let read = |t: toml::Table| toml::Value::Table(t);
        let watch = read(watch)
            .try_into()
            .map_err(|e: toml::de::Error| D::Error::custom(e.message()))?;
        let config = read(table)
            .try_into()
            .map_err(|e: toml::de::Error| D::Error::custom(e.message()))?;
        Ok(Self { config, watch })
    }
}

/// The key of `section` (the `[controller]` table as written) whose value alone the
/// section refuses: a refusal of the whole section carries only the section's place.
pub(super) fn culprit(section: &toml::Table) -> Option<&str> {
    section.iter().find_map(|(key, value)| {
        let alone = toml::Table::from_iter([(key.clone(), value.clone())]);
        let refused = ControllerSection::deserialize(toml::Value::Table(alone)).is_err();
        refused.then_some(key.as_str())
    })
}

/// The scene key of a library setting: `[controller]`'s own, or (for the insertion range,
/// set from `[trocar]`) the trocar key that sets it.
fn scene_key(setting: &str) -> String {
    match setting {
        "insertion.max_m" => "trocar.insertion_range_m".into(),
        "insertion.deceleration_m_s2" => "trocar.insertion_deceleration_m_s2".into(),
        _ => format!("controller.{setting}"),
    }
}

/// A library rule broken, at the scene key that sets the value.
pub(super) fn located(e: &ConfigError, at: &Locator) -> SceneError {
    at.error(&scene_key(e.setting), e.message())
}

/// The controller's config: the section's settings with the frames of `[robot]` and the
/// insertion range of `[trocar]`, checked. A default the load adjusted to fit a value
/// the scene set is said in `notes`.
pub(super) fn controller_config(
    c: &ControllerSection,
    r: &RobotSection,
    insertion: InsertionRange,
    at: &Locator,
    notes: &mut Vec<String>,
) -> Result<ControllerConfig, SceneError> {
    let config = ControllerConfig {
        insertion: Some(insertion),
        shaft_start: r.shaft_start.clone(),
        shaft_end: r.shaft_end.clone(),
        tip: r.tip.clone(),
        ..c.config.clone()
    };
    let filter_s = config.rcm_error_filter_in_force_s();
    let shortened = config.rcm_error_filter_s.is_none() && filter_s < DEFAULT_RCM_ERROR_FILTER_S;
    if config.level == Level::Velocity && shortened {
        notes.push(format!(
            "controller.rcm_error_filter_s: the default {DEFAULT_RCM_ERROR_FILTER_S} s is \
             shortened to 1/(4 rcm_kp) = {} s so that the filtered RCM loop stays overdamped \
             at rcm_kp = {} 1/s",
            readable(filter_s),
            readable(config.rcm_kp)
        ));
    }
    config.validate().map_err(|e| located(&e, at))?;
    Ok(config)
}
