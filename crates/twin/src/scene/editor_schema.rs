//! The scene format as a JSON Schema (`pivot schema`), generated from the types that read
//! scene files, so that an editor (taplo, Even Better TOML) checks a scene as it is typed.
//! Each key's description ends with its default and range, which editors show on hover.

use std::borrow::Cow;

use schemars::{JsonSchema, Schema, SchemaGenerator};
use serde_json::{Map, Value};

use super::schema::{ControllerSection, SceneFile, WatchKeys};

/// The JSON Schema (draft 2020-12) of a scene file.
///
/// ```
/// let schema = pivot_twin::scene::scene_json_schema();
/// let duration = &schema["properties"]["duration_s"];
/// assert_eq!(duration["type"], "number");
/// assert!(duration["description"].as_str().unwrap().contains("(s)"));
/// ```
pub fn scene_json_schema() -> Value {
    let mut schema = schemars::schema_for!(SceneFile).to_value();
    if let Some(top) = schema.as_object_mut() {
        top.insert("title".into(), "pivot scene".into());
    }
    describe_bounds(&mut schema);
    schema
}

/// `[controller]` is the controller library's settings and the run's watch keys in one
/// table: one object with both sets of keys, unknown keys refused as the reader does.
impl JsonSchema for ControllerSection {
    fn schema_name() -> Cow<'static, str> {
        "ControllerSection".into()
    }

    fn json_schema(generator: &mut SchemaGenerator) -> Schema {
        let mut schema = pivot_control::ControllerConfig::json_schema(generator);
        let watch = WatchKeys::json_schema(generator);
        let theirs = watch.get("properties").and_then(Value::as_object).cloned();
        if let (Some(ours), Some(theirs)) = (
            schema.get_mut("properties").and_then(Value::as_object_mut),
            theirs,
        ) {
            ours.extend(theirs);
        }
        schema.insert(
            "description".into(),
            "The controller's settings (pivot_control::ControllerConfig by its field names) \
             and the run's watch of the RCM."
                .into(),
        );
        schema
    }
}

/// Appends each property's default and bounds to its description.
fn describe_bounds(node: &mut Value) {
    match node {
        Value::Object(map) => {
            if let Some(Value::Object(properties)) = map.get_mut("properties") {
                for property in properties.values_mut() {
                    if let Value::Object(p) = property {
                        append_bounds(p);
                    }
                }
            }
            for child in map.values_mut() {
                describe_bounds(child);
            }
        }
        Value::Array(items) => items.iter_mut().for_each(describe_bounds),
        _ => {}
    }
}

fn append_bounds(property: &mut Map<String, Value>) {
    let mut notes = Vec::new();
    if let Some(d) = property.get("default").filter(|d| !d.is_null()) {
        notes.push(format!("Default: {d}."));
    }
    let bounds = [
        ("minimum", "≥"),
        ("exclusiveMinimum", ">"),
        ("maximum", "≤"),
        ("exclusiveMaximum", "<"),
    ];
    let range: Vec<String> = bounds
        .iter()
        .filter_map(|(k, sign)| property.get(*k).map(|v| format!("{sign} {v}")))
        .collect();
    if !range.is_empty() {
        notes.push(format!("Range: {}.", range.join(", ")));
    }
    if notes.is_empty() {
        return;
    }
    let text = property
        .get("description")
        .and_then(Value::as_str)
        .map_or(String::new(), |d| format!("{d} "));
    property.insert("description".into(), (text + &notes.join(" ")).into());
}
