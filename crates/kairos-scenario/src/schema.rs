//! The JSON Schema of scenario files, generated from the very types serde reads them into
//! (`crate::raw`), so the schema cannot drift from the parser: every key, its type, its
//! description and unit (the fields' doc comments), its default and the bounds that need
//! no other key. Editors that speak JSON Schema for TOML (taplo, Even Better TOML) use it
//! through the file's first line, `#:schema <path relative to the file>`.
//!
//! [`scenario`] is the schema as a value, [`to_text`] its committed text
//! (`schemas/scenario.schema.json`; `kairos schema --write schemas` regenerates it).

use crate::raw;
use crate::{Coupling, PlantKind};
use schemars::generate::SchemaSettings;
use schemars::transform::{RecursiveTransform, Transform};
use schemars::{JsonSchema, Schema, SchemaGenerator, json_schema};
use std::borrow::Cow;

/// The committed scenario schema's file name (under `schemas/`).
pub const SCENARIO_SCHEMA_FILE: &str = "scenario.schema.json";

/// The schema of scenario files (JSON Schema draft 2020-12).
pub fn scenario() -> Schema {
    root_schema::<raw::Scenario>(
        "kairos scenario",
        "A kairos scenario: a cell of planar arms, their controllers, subtasks and tasks. Lengths in m, angles in rad, times in s, masses in kg, torques in N m. kairos check FILE validates a file completely (this schema cannot state the bounds that depend on other keys).",
    )
}

/// The root schema of `T`, draft 2020-12, with a title and description. TOML has no
/// null, so the `null` that schemars allows for optional keys is taken out again
/// (`tidy`): an absent key is what "optional" means here.
pub fn root_schema<T: JsonSchema>(title: &str, description: &str) -> Schema {
    let mut schema = SchemaSettings::draft2020_12()
        .into_generator()
        .into_root_schema_for::<T>();
    schema.insert("title".into(), title.into());
    schema.insert("description".into(), description.into());
    RecursiveTransform(tidy).transform(&mut schema);
    schema
}

/// A schema as committed: pretty JSON, one trailing newline.
pub fn to_text(schema: &Schema) -> String {
    // A `Schema` is a JSON value with string keys: serialising it cannot fail.
    let mut text = serde_json::to_string_pretty(schema.as_value()).unwrap_or_default();
    text.push('\n');
    text
}

/// Removes `null` from `type` lists, drops `default: null`, and joins the lines of a
/// description (doc comments wrap at 100 columns; an editor's tooltip wraps itself).
fn tidy(schema: &mut Schema) {
    let Some(obj) = schema.as_object_mut() else {
        return;
    };
    if let Some(serde_json::Value::String(d)) = obj.get_mut("description") {
        *d = d.split('\n').map(str::trim).collect::<Vec<_>>().join(" ");
    }
    if let Some(serde_json::Value::Array(types)) = obj.get_mut("type") {
        types.retain(|t| t != "null");
        if types.len() == 1 {
            let only = types.remove(0);
            obj.insert("type".into(), only);
        }
    }
    if obj.get("default").is_some_and(serde_json::Value::is_null) {
        obj.remove("default");
    }
    // `Option<T>` of a referenced type comes as `anyOf: [T, {type: null}]`.
    if let Some(serde_json::Value::Array(any)) = obj.get_mut("anyOf") {
        any.retain(|s| s.get("type").is_none_or(|t| t != "null"));
        if any.len() == 1 {
            let only = any.remove(0);
            obj.remove("anyOf");
            if let serde_json::Value::Object(inner) = only {
                for (k, v) in inner {
                    obj.entry(k).or_insert(v);
                }
            }
        }
    }
}

/// `coupling`: one of the coupling names.
pub(crate) fn coupling(_: &mut SchemaGenerator) -> Schema {
    let names = [Coupling::Sampled, Coupling::Continuous].map(Coupling::name);
    json_schema!({
        "type": "string",
        "enum": names,
        "default": Coupling::default().name(),
    })
}

fn plant_kinds() -> [&'static str; 2] {
    [PlantKind::Exact, PlantKind::Rapier].map(PlantKind::name)
}

impl JsonSchema for raw::Plant {
    fn schema_name() -> Cow<'static, str> {
        "Plant".into()
    }

    fn json_schema(_: &mut SchemaGenerator) -> Schema {
        let max = crate::limits::MAX_SUBSTEPS;
        json_schema!({
            "description": "The physics plant: a name, or a table with its options.",
            "oneOf": [
                {
                    "type": "string",
                    "enum": plant_kinds(),
                    "description": "\"exact\": the controllers' own model (RK4, no contacts); \"rapier\": rapier2d multibodies with contacts."
                },
                {
                    "type": "object",
                    "additionalProperties": false,
                    "properties": {
                        "kind": {
                            "type": "string",
                            "enum": plant_kinds(),
                            "default": PlantKind::default().name(),
                            "description": "\"exact\" or \"rapier\"."
                        },
                        "substeps": {
                            "type": "integer",
                            "minimum": 1,
                            "maximum": max,
                            "description": "Integrator substeps per control tick [1]: rapier's solver substeps (default 4), or RK4 steps of dt/substeps on the exact plant (default 1)."
                        },
                        "contacts": {
                            "type": "boolean",
                            "default": true,
                            "description": "rapier only: arm-arm and arm-obstacle contacts."
                        }
                    }
                }
            ]
        })
    }
}
