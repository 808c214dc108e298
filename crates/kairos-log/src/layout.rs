//! A Foxglove layout for a run log: the file Foxglove's *Layouts → Import from file…*
//! reads, laid out for one cell's arms.
//!
//! Foxglove has no topic wildcards (each plot series names one topic), and the plots
//! need the cell's numbers as well — joint counts, torque limits, the margin, the pairs of
//! bodies — so the layout is generated per cell from a [`LayoutSpec`]. Its panels:
//!
//! - `3D!scene`: `/scene` from above (orthographic, frame `world`), centred on the cell;
//! - `Plot!clearance-arms` / `Plot!clearance-obstacles`: every pair's clearance from
//!   `/clearance` (`pairs[:]{pair=="a-b"}.clearance`, by name, so the plot does not
//!   depend on the pairs' order) against the margin as a reference line;
//! - `RosOut!events`: Foxglove's Log panel on `/log` (the run's events);
//! - `Tab!arms`: one tab per arm, each with the end-effector error (`state.error`), `ξ`
//!   (`tbg.xi`) and `a` (`tbg.a`), one plot per joint of its torque (`command.tau[j]`)
//!   against `±tau_max[j]` (reference lines), and the joint speeds (`state.qd[j]`).
//!
//! Every series is plotted against log time (`receiveTime`), which kairos sets to the
//! simulated time. Panel ids are `Type!name` (Foxglove reads the panel type before the
//! `!`); the Log panel's type is `RosOut` (its legacy name); a plot series whose value is a
//! number is a horizontal reference line.

use crate::topics;
use serde_json::{Value, json};

/// One arm, as the layout needs it.
#[derive(Debug, Clone, PartialEq)]
pub struct LayoutArm {
    /// Its name (the topics are `/arm/<name>/…`).
    pub name: String,
    /// Its joint count.
    pub dof: usize,
    /// Per-joint torque limits [N·m], if the scenario gives them.
    pub tau_max: Option<Vec<f64>>,
}

/// What a layout is generated from: one cell's arms and pairs.
#[derive(Debug, Clone, PartialEq)]
pub struct LayoutSpec {
    /// The scenario's name (the layout's title in the 3D panel).
    pub scenario: String,
    /// The arms, scenario order.
    pub arms: Vec<LayoutArm>,
    /// The clearance margin \[m\].
    pub margin: f64,
    /// Names of the arm–arm pairs on `/clearance` (`"left-right"`).
    pub arm_pairs: Vec<String>,
    /// Names of the arm–obstacle pairs on `/clearance` (`"left-obstacle 0"`).
    pub obstacle_pairs: Vec<String>,
    /// Centre of the cell in the world plane \[m\] (the 3D view's target).
    pub centre: [f64; 2],
    /// Extent of the cell \[m\] (the 3D view's distance).
    pub extent: f64,
}

/// Colour of reference lines (limits, the margin).
const LIMIT_COLOUR: &str = "#d62728";

/// The layout for `spec`, as Foxglove exports it.
pub fn foxglove_layout(spec: &LayoutSpec) -> Value {
    let mut panels = serde_json::Map::new();
    panels.insert(
        "3D!scene".into(),
        json!({
            "foxglovePanelTitle": format!("cell “{}”", spec.scenario),
            "followTf": "world",
            "topics": { topics::SCENE: { "visible": true } },
            "cameraState": {
                "perspective": false,
                "phi": 0,
                "thetaOffset": 0,
                "distance": (1.3 * spec.extent).max(1.0),
                "targetOffset": [spec.centre[0], spec.centre[1], 0],
            },
        }),
    );
    let mut left = vec![Value::from("3D!scene")];
    for (id, title, pairs) in [
        (
            "Plot!clearance-arms",
            "clearance between arms [m]",
            &spec.arm_pairs,
        ),
        (
            "Plot!clearance-obstacles",
            "clearance to obstacles [m]",
            &spec.obstacle_pairs,
        ),
    ] {
        if pairs.is_empty() {
            continue;
        }
        let mut series: Vec<Value> = pairs
            .iter()
            .map(|p| {
                let path = format!(
                    "{}.pairs[:]{{pair=={}}}.clearance",
                    topics::CLEARANCE,
                    quoted(p)
                );
                series(&path, p)
            })
            .collect();
        series.push(reference(spec.margin, &format!("margin {} m", spec.margin)));
        panels.insert(id.into(), plot(title, series));
        left.push(id.into());
    }
    panels.insert(
        "RosOut!events".into(),
        json!({
            "foxglovePanelTitle": "events",
            "topicToRender": topics::LOG,
            "searchTerms": [],
            "minLogLevel": 1,
        }),
    );
    left.push("RosOut!events".into());

    let mut tabs = Vec::new();
    for (i, arm) in spec.arms.iter().enumerate() {
        let id = |what: &str| format!("Plot!arm{}-{what}", i + 1);
        let state = topics::arm_state(&arm.name);
        let tbg = topics::arm_tbg(&arm.name);
        let command = topics::arm_command(&arm.name);
        let n = arm.name.as_str();
        panels.insert(
            id("error"),
            plot(
                &format!("{n}: end-effector error |x − goal| [m]"),
                vec![series(&format!("{state}.error"), "error [m]")],
            ),
        );
        let mut xi = plot(&format!("{n}: ξ"), vec![series(&format!("{tbg}.xi"), "ξ")]);
        xi["minYValue"] = json!(-0.05);
        xi["maxYValue"] = json!(1.05);
        panels.insert(id("xi"), xi);
        panels.insert(
            id("a"),
            plot(
                &format!("{n}: a(t) [1/s]"),
                vec![series(&format!("{tbg}.a"), "a [1/s]")],
            ),
        );
        let mut torques = Vec::new();
        match &arm.tau_max {
            Some(limits) => {
                for (j, limit) in limits.iter().enumerate().take(arm.dof) {
                    let pid = id(&format!("tau{}", j + 1));
                    let label = format!("limit ±{limit} N m");
                    panels.insert(
                        pid.clone(),
                        plot(
                            &format!("{n}: joint {} torque [N m]", j + 1),
                            vec![
                                series(
                                    &format!("{command}.tau[{j}]"),
                                    &format!("τ{} [N m]", j + 1),
                                ),
                                reference(*limit, &label),
                                reference(-*limit, &label),
                            ],
                        ),
                    );
                    torques.push(Value::from(pid));
                }
            }
            None => {
                let pid = id("tau");
                panels.insert(
                    pid.clone(),
                    plot(
                        &format!("{n}: joint torques [N m] (no limits given)"),
                        (0..arm.dof)
                            .map(|j| {
                                series(&format!("{command}.tau[{j}]"), &format!("τ{} [N m]", j + 1))
                            })
                            .collect(),
                    ),
                );
                torques.push(Value::from(pid));
            }
        }
        panels.insert(
            id("qd"),
            plot(
                &format!("{n}: joint speeds [rad/s]"),
                (0..arm.dof)
                    .map(|j| {
                        series(
                            &format!("{state}.qd[{j}]"),
                            &format!("dq{}/dt [rad/s]", j + 1),
                        )
                    })
                    .collect(),
            ),
        );
        let top = mosaic(
            vec![id("error").into(), id("xi").into(), id("a").into()],
            "row",
        );
        let layout = mosaic(vec![top, mosaic(torques, "row"), id("qd").into()], "column");
        tabs.push(json!({ "title": arm.name, "layout": layout }));
    }
    panels.insert(
        "Tab!arms".into(),
        json!({ "activeTabIdx": 0, "tabs": tabs }),
    );

    json!({
        "configById": panels,
        "globalVariables": {},
        "userNodes": {},
        "playbackConfig": { "speed": 1 },
        "layout": {
            "direction": "row",
            "splitPercentage": 42,
            "first": mosaic(left, "column"),
            "second": "Tab!arms",
        },
    })
}

/// A FoxQL string literal: the text in double quotes, quotes and backslashes escaped.
fn quoted(text: &str) -> String {
    format!("\"{}\"", text.replace('\\', "\\\\").replace('"', "\\\""))
}

/// A plot of `series` against log time.
fn plot(title: &str, series: Vec<Value>) -> Value {
    json!({
        "foxglovePanelTitle": title,
        "paths": series,
        "xAxisVal": "timestamp",
        "isSynced": true,
        "showLegend": true,
        "legendDisplay": "floating",
        "showPlotValuesInLegend": false,
        "showXAxisLabels": true,
        "showYAxisLabels": true,
        "sidebarDimension": 240,
    })
}

/// One series: a message path, plotted at its message's log time.
fn series(path: &str, label: &str) -> Value {
    json!({ "value": path, "enabled": true, "timestampMethod": "receiveTime", "label": label })
}

/// A horizontal line at `value` (Foxglove reads a numeric path as a reference line).
fn reference(value: f64, label: &str) -> Value {
    json!({
        "value": format!("{value}"),
        "enabled": true,
        "timestampMethod": "receiveTime",
        "label": label,
        "color": LIMIT_COLOUR,
    })
}

/// The panels `ids` side by side (`row`) or stacked (`column`), in equal shares.
fn mosaic(mut ids: Vec<Value>, direction: &str) -> Value {
    match ids.len() {
        0 => Value::Null,
        1 => ids.remove(0),
        n => {
            let first = ids.remove(0);
            json!({
                "direction": direction,
                "splitPercentage": 100.0 / n as f64,
                "first": first,
                "second": mosaic(ids, direction),
            })
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec() -> LayoutSpec {
        LayoutSpec {
            scenario: "two".into(),
            arms: vec![
                LayoutArm {
                    name: "left".into(),
                    dof: 3,
                    tau_max: Some(vec![25.0, 8.0, 1.5]),
                },
                LayoutArm {
                    name: "right".into(),
                    dof: 2,
                    tau_max: None,
                },
            ],
            margin: 0.05,
            arm_pairs: vec!["left-right".into()],
            obstacle_pairs: Vec::new(),
            centre: [0.0, 1.0],
            extent: 3.0,
        }
    }

    /// Every panel id a mosaic names.
    fn leaves(node: &Value, out: &mut Vec<String>) {
        match node {
            Value::String(s) => out.push(s.clone()),
            Value::Object(o) => {
                for k in ["first", "second"] {
                    if let Some(n) = o.get(k) {
                        leaves(n, out);
                    }
                }
            }
            _ => {}
        }
    }

    #[test]
    fn every_mosaic_leaf_has_a_config_and_every_config_is_shown() {
        let l = foxglove_layout(&spec());
        let configs = l["configById"].as_object().map(|m| m.len()).unwrap_or(0);
        let mut shown = Vec::new();
        leaves(&l["layout"], &mut shown);
        for tab in l["configById"]["Tab!arms"]["tabs"]
            .as_array()
            .into_iter()
            .flatten()
        {
            leaves(&tab["layout"], &mut shown);
        }
        for id in &shown {
            assert!(l["configById"].get(id).is_some(), "{id} has no config");
        }
        assert_eq!(shown.len(), configs);
        // 3 torque plots (limits) for the left arm, one for the right.
        assert!(shown.iter().any(|s| s == "Plot!arm1-tau3"));
        assert!(shown.iter().any(|s| s == "Plot!arm2-tau"));
        assert!(!shown.iter().any(|s| s == "Plot!clearance-obstacles"));
    }

    #[test]
    fn limits_and_margin_are_reference_lines() {
        let l = foxglove_layout(&spec());
        let values = |id: &str| -> Vec<String> {
            l["configById"][id]["paths"]
                .as_array()
                .into_iter()
                .flatten()
                .filter_map(|p| p["value"].as_str().map(String::from))
                .collect()
        };
        assert_eq!(
            values("Plot!arm1-tau3"),
            ["/arm/left/command.tau[2]", "1.5", "-1.5"]
        );
        assert_eq!(
            values("Plot!clearance-arms"),
            [
                "/clearance.pairs[:]{pair==\"left-right\"}.clearance",
                "0.05"
            ]
        );
        assert_eq!(quoted("a\"b"), "\"a\\\"b\"");
    }
}
