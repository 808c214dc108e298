//! The schema records stored in each log.
//!
//! **ros2msg** (for the `cdr` channels `/arm/<name>/state`, `/command`, `/tbg`): ROS 2
//! `.msg` texts written by hand to match the CDR layout in `src/cdr.rs` field for field.
//! The schema names are ROS 2 style, `kairos/msg/ArmState`: decoders resolve a ros2msg
//! schema by `package/msg/Type` (`mcap-ros2-support` refuses `kairos.ArmState`, a package
//! name must match `[a-z][a-z0-9_]*`), and field names must be lower case, hence
//! `q_subtask` where the JSON form of [`crate::TbgState`] says `Q`.
//!
//! **JSON Schema** (draft 2020-12, for every other channel, message encoding `json`): the
//! `kairos.*` schemas are written by hand to match the records exactly (types, required
//! fields, fixed-length pairs, `additionalProperties: false`); `Option` fields are optional
//! properties (absent when `None`). The Foxglove schemas are the official ones, vendored
//! unchanged (`schemas/README.md`). Every JSON schema keeps to what Foxglove's JSON Schema
//! parser accepts: each property has a single `type` (no `["number", "null"]`), arrays have
//! typed `items`, and enumerations are strings with `enum` or the official schemas' numeric
//! `oneOf` constants.

/// Schema encoding of the JSON channels' schema records.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// Message encoding of the JSON channels.
pub const MESSAGE_ENCODING: &str = "json";
/// Schema encoding of the CDR channels' schema records.
pub const CDR_SCHEMA_ENCODING: &str = "ros2msg";
/// Message encoding of the per-arm state, command and TBG channels.
pub const CDR_MESSAGE_ENCODING: &str = "cdr";

/// Name of the [`ArmState`](crate::ArmState) schema (ros2msg).
pub const ARM_STATE_NAME: &str = "kairos/msg/ArmState";
/// Name of the [`ArmCommand`](crate::ArmCommand) schema (ros2msg).
pub const ARM_COMMAND_NAME: &str = "kairos/msg/ArmCommand";
/// Name of the [`TbgState`](crate::TbgState) schema (ros2msg).
pub const TBG_STATE_NAME: &str = "kairos/msg/TbgState";
/// Name of the [`ScheduleRecord`](crate::ScheduleRecord) schema.
pub const SCHEDULE_NAME: &str = "kairos.Schedule";
/// Name of the [`ClearanceRecord`](crate::ClearanceRecord) schema.
pub const CLEARANCE_NAME: &str = "kairos.Clearance";
/// Name of the [`EventRecord`](crate::EventRecord) schema.
pub const EVENT_NAME: &str = "kairos.Event";
/// Name of the official Foxglove scene schema.
pub const SCENE_UPDATE_NAME: &str = "foxglove.SceneUpdate";
/// Name of the official Foxglove log schema.
pub const LOG_NAME: &str = "foxglove.Log";

/// `kairos/msg/ArmState` (ros2msg). Absent values are NaN (see the crate docs).
pub const ARM_STATE: &str = "\
# State of one arm at one control tick (kairos).
float64 t         # simulated time, s
uint64 tick       # control tick, from 0
float64[] q       # joint angles, rad
float64[] qd      # joint velocities, rad/s (as many as q)
float64[2] x      # end-effector position (x, y), world frame, m
float64[2] xd     # end-effector velocity, m/s
float64[2] goal   # goal (x, y) of the active task, m; NaN, NaN when there is none
float64 error     # |x - goal|, m; NaN when there is no goal
";

/// `kairos/msg/ArmCommand` (ros2msg).
pub const ARM_COMMAND: &str = "\
# Torque command of one arm at one control tick (kairos).
float64 t         # simulated time, s
uint64 tick       # control tick, from 0
float64[] tau     # joint torques, N m
";

/// `kairos/msg/TbgState` (ros2msg). The phase comes last: no padding after the string.
pub const TBG_STATE: &str = "\
# Time-base generator and subtask internals of one arm at one control tick (kairos).
float64 t         # simulated time, s
uint64 tick       # control tick, from 0
int64 task        # index of the active task, from 0; -1 when idle
float64 xi        # TBG xi(t)
float64 s         # virtual time s
float64 a         # a(t)
float64 zeta      # zeta
float64 q_subtask # subtask objective Q
string phase      # sequencer phase (e.g. move, hold)
";

/// `kairos.Schedule`.
pub const SCHEDULE: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "kairos.Schedule",
  "description": "The cell's schedule",
  "type": "object",
  "properties": {
    "scenario": { "type": "string", "description": "Scenario name or path" },
    "margin": { "type": "number", "description": "Clearance margin kept by the schedule, m" },
    "makespan": { "type": "number", "description": "Makespan, s" },
    "lower_bound": { "type": "number", "description": "Lower bound on the makespan, s" },
    "sequential_makespan": { "type": "number", "description": "Makespan of the one-task-at-a-time schedule, s" },
    "predicted_min_clearance": { "type": "number", "description": "Smallest predicted clearance, m" },
    "tasks": {
      "type": "array",
      "description": "Scheduled tasks",
      "items": {
        "type": "object",
        "properties": {
          "arm": { "type": "string", "description": "Arm name" },
          "task": { "type": "integer", "minimum": 1, "description": "Task number on its arm, from 1" },
          "goal": {
            "type": "array", "items": { "type": "number" }, "minItems": 2, "maxItems": 2,
            "description": "Goal (x, y), m"
          },
          "start": { "type": "number", "description": "Start time, s" },
          "t_f": { "type": "number", "description": "Prescribed motion time, s" },
          "arrival": { "type": "number", "description": "Arrival time, s" },
          "min_t_f": { "type": "number", "description": "Torque-limited minimal t_f, s" },
          "predicted_clearance": { "type": "number", "description": "Smallest predicted clearance during the task, m" }
        },
        "required": ["arm", "task", "goal", "start", "t_f", "arrival", "min_t_f", "predicted_clearance"],
        "additionalProperties": false
      }
    },
    "optimize": {
      "type": "object",
      "description": "What the optimiser found and proved (absent for the greedy's schedule)",
      "properties": {
        "makespan": { "type": "number", "description": "Best certified makespan, s" },
        "lower_bound": { "type": "number", "description": "Proven lower bound on the makespan (collisions included), s" },
        "gap": { "type": "number", "description": "(makespan - lower_bound) / makespan" },
        "proven": { "type": "boolean", "description": "Whether the makespan is proven optimal" },
        "greedy_makespan": { "type": "number", "description": "The greedy's makespan, s" },
        "nodes": { "type": "integer", "minimum": 0, "description": "Branch-and-bound nodes solved" },
        "seconds": { "type": "number", "description": "Wall-clock time spent, s" },
        "stopped": { "type": "boolean", "description": "Whether the time limit or Ctrl-C ended the search" },
        "zones": { "type": "integer", "minimum": 0, "description": "Conflict zones in the safe model" }
      },
      "required": ["makespan", "lower_bound", "gap", "proven", "greedy_makespan", "nodes", "seconds", "stopped", "zones"],
      "additionalProperties": false
    }
  },
  "required": ["scenario", "margin", "makespan", "lower_bound", "sequential_makespan", "predicted_min_clearance", "tasks"],
  "additionalProperties": false
}
"#;

/// `kairos.Clearance`.
pub const CLEARANCE: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "kairos.Clearance",
  "description": "Signed clearances of the monitored pairs",
  "type": "object",
  "properties": {
    "t": { "type": "number", "minimum": 0, "description": "Simulated time, s" },
    "tick": { "type": "integer", "minimum": 0, "description": "Control tick, from 0" },
    "pairs": {
      "type": "array",
      "items": {
        "type": "object",
        "properties": {
          "pair": { "type": "string", "description": "Pair label" },
          "clearance": { "type": "number", "description": "Signed clearance, m (negative = overlap)" }
        },
        "required": ["pair", "clearance"],
        "additionalProperties": false
      }
    }
  },
  "required": ["t", "tick", "pairs"],
  "additionalProperties": false
}
"#;

/// `kairos.Event`.
pub const EVENT: &str = r#"{
  "$schema": "https://json-schema.org/draft/2020-12/schema",
  "title": "kairos.Event",
  "description": "A discrete event of the run",
  "type": "object",
  "properties": {
    "t": { "type": "number", "minimum": 0, "description": "Simulated time, s" },
    "kind": { "type": "string", "description": "Event kind: task_start, arrival, deadline_miss, fault, contact, stop, ..." },
    "arm": { "type": "string", "description": "Arm concerned; absent when none" },
    "task": { "type": "integer", "minimum": 0, "description": "Task concerned (index from 0); absent when none" },
    "level": { "type": "string", "enum": ["debug", "info", "warning", "error", "fatal"], "description": "Severity" },
    "message": { "type": "string", "description": "Human-readable text" }
  },
  "required": ["t", "kind", "level", "message"],
  "additionalProperties": false
}
"#;

/// `foxglove.SceneUpdate`, official (`schemas/SceneUpdate.json`).
pub const SCENE_UPDATE: &str = include_str!("../schemas/SceneUpdate.json");

/// `foxglove.Log`, official (`schemas/Log.json`).
pub const LOG: &str = include_str!("../schemas/Log.json");

/// Every JSON schema as (name, JSON text).
pub const ALL: [(&str, &str); 5] = [
    (SCHEDULE_NAME, SCHEDULE),
    (CLEARANCE_NAME, CLEARANCE),
    (EVENT_NAME, EVENT),
    (SCENE_UPDATE_NAME, SCENE_UPDATE),
    (LOG_NAME, LOG),
];

/// Every ros2msg schema as (name, `.msg` text).
pub const ROS2MSG: [(&str, &str); 3] = [
    (ARM_STATE_NAME, ARM_STATE),
    (ARM_COMMAND_NAME, ARM_COMMAND),
    (TBG_STATE_NAME, TBG_STATE),
];

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    /// Every property has one string `type` or numeric `oneOf` constants, and arrays have
    /// typed items: what Foxglove's JSON Schema parser accepts.
    fn foxglove_parsable(schema: &Value, path: &str) {
        assert_eq!(schema["type"], "object", "{path}: not an object");
        let Some(props) = schema["properties"].as_object() else {
            panic!("{path}: no properties");
        };
        for (name, p) in props {
            let here = format!("{path}.{name}");
            if let Some(alts) = p["oneOf"].as_array() {
                assert!(alts.iter().all(|a| a["const"].is_number()), "{here}");
                continue;
            }
            if p.get("$ref").is_some() {
                panic!("{here}: external $ref");
            }
            match p["type"].as_str() {
                Some("object") => foxglove_parsable(p, &here),
                Some("array") => match p["items"]["type"].as_str() {
                    Some("object") => foxglove_parsable(&p["items"], &here),
                    Some("number" | "integer" | "string" | "boolean") => {}
                    other => panic!("{here}: array items {other:?}"),
                },
                Some("number" | "integer" | "string" | "boolean") => {}
                other => panic!("{here}: type {other:?}"),
            }
        }
    }

    #[test]
    fn schemas_are_json_titled_by_their_name_and_foxglove_parsable() {
        for (name, text) in ALL {
            let v: Value = serde_json::from_str(text).unwrap_or_else(|e| panic!("{name}: {e}"));
            assert_eq!(v["title"], name);
            foxglove_parsable(&v, name);
        }
    }

    #[test]
    fn required_lists_name_existing_properties() {
        fn check(schema: &Value, path: &str) {
            if let (Some(req), Some(props)) = (
                schema["required"].as_array(),
                schema["properties"].as_object(),
            ) {
                for r in req {
                    let r = r.as_str().unwrap();
                    assert!(props.contains_key(r), "{path}: required {r} not a property");
                }
                for (k, p) in props {
                    check(p, &format!("{path}.{k}"));
                    check(&p["items"], &format!("{path}.{k}[]"));
                }
            }
        }
        for (name, text) in ALL {
            check(&serde_json::from_str(text).unwrap(), name);
        }
    }
}
