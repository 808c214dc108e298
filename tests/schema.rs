//! The scenario and sweep JSON Schemas (`schemas/`) and `kairos check`.
//!
//! The schemas are generated from the types serde reads the files into, so the committed
//! files must be exactly what the code generates (`kairos schema --write schemas`
//! regenerates both). Every shipped file names its schema on its first line (taplo's
//! `#:schema` directive, which editors follow) and validates against it with the Python
//! `jsonschema` package (TOML → JSON with `tomllib`); each bad file under `tests/schema/bad/`
//! fails it for its own reason, and `kairos check` refuses it with a located one-line error.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::root;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

/// Every `.toml` under `dir` (relative to the repository root), sorted.
fn tomls(dir: &str) -> Vec<PathBuf> {
    fn walk(d: &Path, out: &mut Vec<PathBuf>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                walk(&p, out);
            } else if p.extension().is_some_and(|x| x == "toml") {
                out.push(p);
            }
        }
    }
    let mut out = Vec::new();
    walk(&root().join(dir), &mut out);
    out.sort();
    out.into_iter()
        .map(|p| p.strip_prefix(root()).unwrap().to_path_buf())
        .collect()
}

fn shipped() -> Vec<PathBuf> {
    let files = tomls("scenarios");
    assert!(files.len() >= 12, "shipped files: {files:?}");
    files
}

/// A sweep file has `base` or `[cells]` at its top level (as `kairos check` decides).
fn is_sweep(rel: &Path) -> bool {
    let text = std::fs::read_to_string(root().join(rel)).unwrap();
    let t: toml::Table = toml::from_str(&text).unwrap();
    t.contains_key("base") || t.contains_key("cells")
}

fn schema_for(rel: &Path) -> &'static str {
    if is_sweep(rel) {
        "schemas/sweep.schema.json"
    } else {
        "schemas/scenario.schema.json"
    }
}

#[test]
fn committed_schemas_equal_the_generated_ones() {
    use kairos_scenario::schema::{SCENARIO_SCHEMA_FILE, scenario, to_text};
    use kairos_sweep::file::{SWEEP_SCHEMA_FILE, schema as sweep};
    for (file, generated) in [
        (SCENARIO_SCHEMA_FILE, to_text(&scenario())),
        (SWEEP_SCHEMA_FILE, to_text(&sweep())),
    ] {
        let committed = std::fs::read_to_string(root().join("schemas").join(file)).unwrap();
        assert!(
            committed == generated,
            "schemas/{file} is not what the code generates: run `cargo run -- schema --write schemas`"
        );
    }
}

#[test]
fn the_schemas_describe_every_key() {
    // Every property of every object has a description (with its unit where it has one).
    fn walk(v: &Value, at: &str, missing: &mut Vec<String>) {
        match v {
            Value::Object(o) => {
                if let Some(Value::Object(props)) = o.get("properties") {
                    for (k, p) in props {
                        if p.get("description")
                            .and_then(Value::as_str)
                            .is_none_or(str::is_empty)
                        {
                            missing.push(format!("{at}.{k}"));
                        }
                    }
                }
                for (k, x) in o {
                    walk(x, &format!("{at}/{k}"), missing);
                }
            }
            Value::Array(a) => a.iter().for_each(|x| walk(x, at, missing)),
            _ => {}
        }
    }
    for file in ["scenario", "sweep"] {
        let text =
            std::fs::read_to_string(root().join(format!("schemas/{file}.schema.json"))).unwrap();
        let v: Value = serde_json::from_str(&text).unwrap();
        let mut missing = Vec::new();
        walk(&v, file, &mut missing);
        assert!(
            missing.is_empty(),
            "keys without a description: {missing:?}"
        );
        // A few keys and their units, as a user reads them in the editor.
        let defs = &v["$defs"];
        if file == "scenario" {
            assert!(
                v["properties"]["dt"]["description"]
                    .as_str()
                    .unwrap()
                    .contains("[s]")
            );
            assert!(
                defs["Link"]["properties"]["mass"]["description"]
                    .as_str()
                    .unwrap()
                    .contains("[kg]")
            );
            assert_eq!(defs["Controller"]["properties"]["beta"]["default"], 0.5);
            assert_eq!(v["properties"]["arms"]["minItems"], 1);
        } else {
            assert!(
                defs["Cells"]["properties"]["spacing"]["description"]
                    .as_str()
                    .unwrap()
                    .contains("[m]")
            );
        }
    }
}

#[test]
fn every_shipped_file_names_its_schema_on_its_first_line() {
    let mut files = shipped();
    files.extend(tomls("tests/schema/bad"));
    for rel in files {
        let text = std::fs::read_to_string(root().join(&rel)).unwrap();
        let first = text.lines().next().unwrap_or("");
        let target = first.strip_prefix("#:schema ").unwrap_or_else(|| {
            panic!(
                "{}: first line {first:?} is not `#:schema PATH`",
                rel.display()
            )
        });
        // The directive's path is relative to the file (taplo's rule).
        let resolved = root().join(&rel).parent().unwrap().join(target);
        assert_eq!(
            resolved.canonicalize().unwrap(),
            root().join(schema_for(&rel)).canonicalize().unwrap(),
            "{}: #:schema {target}",
            rel.display()
        );
    }
}

/// `tests/python/validate_toml.py SCHEMA FILES…`: one verdict per file, by path.
fn python_validate(schema: &str, files: &[PathBuf]) -> Vec<Value> {
    let out = Command::new("python3")
        .current_dir(root())
        .arg("tests/python/validate_toml.py")
        .arg(schema)
        .args(files)
        .output()
        .expect("python3 (with `pip install jsonschema`, see .ci/run)");
    assert!(
        out.status.success(),
        "validate_toml.py: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    let verdicts: Vec<Value> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(verdicts.len(), files.len());
    verdicts
}

#[test]
fn every_shipped_file_validates_against_its_schema() {
    // The shipped files and the generator's random cells (the golden inputs).
    let mut files = shipped();
    files.extend(tomls("tests/golden/inputs"));
    for schema in ["schemas/scenario.schema.json", "schemas/sweep.schema.json"] {
        let mine: Vec<PathBuf> = files
            .iter()
            .filter(|f| schema_for(f) == schema)
            .cloned()
            .collect();
        assert!(!mine.is_empty());
        for v in python_validate(schema, &mine) {
            assert_eq!(v["valid"], true, "{v}");
        }
    }
}

/// Each bad file: the key path and JSON Schema keyword it fails, and `kairos check`'s
/// located error (after `kairos: tests/schema/bad/`).
const BAD: &[(&str, &str, &str, &str)] = &[
    (
        "unknown-key.toml",
        "arms[0].controller",
        "additionalProperties",
        "unknown-key.toml:15:39: arms[0].controller.betta: unknown key; expected one of: kind, p, beta, alpha, k1, k2, k3, zeta_rate, a_max",
    ),
    (
        "wrong-type.toml",
        "dt",
        "type",
        "wrong-type.toml:4:6: dt: expected a float, found string \"fast\"",
    ),
    (
        "out-of-range.toml",
        "arms[0].controller.beta",
        "exclusiveMaximum",
        "out-of-range.toml:15:46: arms[0].controller.beta: must lie in (0, 1), got 1.2",
    ),
    (
        "bad-enum.toml",
        "arms[0].controller.kind",
        "oneOf",
        "bad-enum.toml:15:23: arms[0].controller.kind: unknown variant \"pid\"; expected one of: tbg, apf",
    ),
    (
        "negative-mass.toml",
        "arms[0].links[1].mass",
        "exclusiveMinimum",
        "negative-mass.toml:12:26: arms[0].links[1].mass: must be positive, got -1.2",
    ),
    (
        "short-goal.toml",
        "arms[0].tasks[0].goal",
        "minItems",
        "short-goal.toml:19:8: arms[0].tasks[0].goal: needs 2 values (x, y), got 1",
    ),
    (
        "bad-plant.toml",
        "plant",
        "oneOf",
        "bad-plant.toml:6:39: plant.substeps: must be a whole number from 1 to 1000, got 0",
    ),
    (
        "sweep-unknown-key.toml",
        "",
        "additionalProperties",
        "sweep-unknown-key.toml:4:1: repeat: unknown key; expected one of: name, base, seed, repeats, axes",
    ),
    (
        "sweep-wrong-type.toml",
        "seed",
        "type",
        "sweep-wrong-type.toml:4:8: seed: expected a non-negative integer, found string \"zero\"",
    ),
    (
        "sweep-out-of-range.toml",
        "repeats",
        "minimum",
        "sweep-out-of-range.toml:4:11: repeats: must be at least 1",
    ),
    (
        "sweep-cells-range.toml",
        "cells.sync",
        "maximum",
        "sweep-cells-range.toml:7:8: cells.sync: expected a probability in [0, 1], got 1.5",
    ),
];

fn bad(name: &str) -> PathBuf {
    PathBuf::from("tests/schema/bad").join(name)
}

#[test]
fn bad_files_fail_the_schema_for_their_reason() {
    assert_eq!(
        tomls("tests/schema/bad").len(),
        BAD.len(),
        "a bad file without its case"
    );
    for &(name, path, keyword, _) in BAD {
        let file = bad(name);
        let v = &python_validate(schema_for(&file), std::slice::from_ref(&file))[0];
        assert_eq!(v["valid"], false, "{v}");
        let errors = v["errors"].as_array().unwrap();
        assert!(
            errors
                .iter()
                .any(|e| e["path"] == path && e["validator"] == keyword),
            "{name}: expected {keyword} at {path:?}, got {errors:?}"
        );
    }
}

/// `kairos check ARGS` run from the repository root: (exit code, stdout, stderr).
fn check(args: &[&Path]) -> (i32, String, String) {
    let out = common::cli()
        .command()
        .current_dir(root())
        .arg("check")
        .args(args)
        .output()
        .unwrap();
    kairos_test_support::cli::texts(&out)
}

#[test]
fn kairos_check_accepts_every_shipped_file() {
    let infeasible = Path::new("scenarios/cell/infeasible.toml");
    let files: Vec<PathBuf> = shipped().into_iter().filter(|f| f != infeasible).collect();
    let args: Vec<&Path> = files.iter().map(PathBuf::as_path).collect();
    let (code, stdout, stderr) = check(&args);
    assert_eq!(code, 0, "{stdout}{stderr}");
    assert_eq!(stderr, "");
    let lines: Vec<&str> = stdout.lines().collect();
    assert_eq!(lines.len(), files.len(), "{stdout}");
    for (line, f) in lines.iter().zip(&files) {
        assert!(
            line.starts_with(&format!("{}: ok: ", f.display())),
            "{line}"
        );
    }
    let four = lines
        .iter()
        .find(|l| l.starts_with("scenarios/cell/four-arms.toml"))
        .unwrap();
    assert!(
        four.contains("4 arm(s), 12 task(s)")
            && four.contains("feasible: makespan 5.160 s (lower bound 5.160 s"),
        "{four}"
    );
    let sweep = lines
        .iter()
        .find(|l| l.starts_with("scenarios/sweeps/paper-tf-beta.toml"))
        .unwrap();
    assert!(sweep.contains("120 variant(s)"), "{sweep}");
}

#[test]
fn kairos_check_refuses_the_infeasible_cell_with_its_located_cause() {
    let (code, stdout, stderr) = check(&[Path::new("scenarios/cell/infeasible.toml")]);
    assert_eq!(code, 2);
    assert_eq!(stdout, "scenarios/cell/infeasible.toml: error\n");
    assert!(
        stderr.starts_with("kairos: scenarios/cell/infeasible.toml:40:8: arms[1].tasks[0].goal: infeasible: the final postures"),
        "{stderr}"
    );
}

#[test]
fn kairos_check_locates_every_bad_file() {
    for &(name, _, _, expected) in BAD {
        let file = bad(name);
        let (code, stdout, stderr) = check(&[&file]);
        assert_eq!(code, 2, "{name}: {stdout}{stderr}");
        let first = stderr.lines().next().unwrap_or("");
        assert_eq!(first, format!("kairos: tests/schema/bad/{expected}"));
        assert_eq!(
            stderr.lines().nth(1),
            Some(format!("kairos: {} has an error", file.display()).as_str())
        );
    }
    // Several files at once: every error, one summary, exit 2; the good file still passes.
    let good = Path::new("scenarios/paper/case1.toml");
    let (a, b) = (bad(BAD[0].0), bad(BAD[1].0));
    let (code, stdout, stderr) = check(&[&a, good, &b]);
    assert_eq!(code, 2);
    assert!(
        stdout.contains("scenarios/paper/case1.toml: ok: "),
        "{stdout}"
    );
    assert_eq!(stderr.lines().count(), 3, "{stderr}");
    assert!(stderr.ends_with(&format!(
        "kairos: 2 of 3 file(s) have errors: {}, {}\n",
        a.display(),
        b.display()
    )));
}
