//! The sweep file: base scenarios, axes (grids and random draws), repeats, the seed;
//! validated like a scenario, every error one located line.

use crate::edit::{self, Seg};
use kairos_random::{Rng, mix};
use kairos_scenario::{Scenario, ScenarioError, Source};
use schemars::JsonSchema;
use serde::Deserialize;
use std::path::{Path, PathBuf};
use toml::{Table, Value};

/// A kairos sweep: variants of base scenarios over axes of field values, each run and
/// tabulated. Times in s, lengths in m (as in scenarios).
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Sweep")]
struct RawSweep {
    /// The sweep's name (default: the file's stem; the output directory defaults to
    /// sweeps/NAME).
    #[schemars(length(min = 1))]
    name: Option<String>,
    /// The base scenario file, relative to the sweep file, or a list of them (then a
    /// `base` column tells them apart).
    #[schemars(schema_with = "base_schema")]
    base: Value,
    /// Seed of the random draws and of every variant's seed.
    #[serde(default)]
    seed: u64,
    /// Runs of each combination (the innermost index).
    #[serde(default = "one")]
    #[schemars(range(min = 1))]
    repeats: u64,
    /// The axes, combined as a product (the last varies fastest).
    #[serde(default)]
    axes: Vec<RawAxis>,
}

/// A sweep of random cells: `[cells]` in place of `base` (a separate shape, so a file with
/// `base` keeps its messages).
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "CellSweep")]
struct RawCellSweep {
    /// The sweep's name (default: the file's stem).
    #[schemars(length(min = 1))]
    name: Option<String>,
    /// Random cells from the seeded generator instead of base files.
    cells: crate::cells::RawCells,
    /// Seed of the cells, the random draws and every variant's seed.
    #[serde(default)]
    seed: u64,
    /// Runs of each combination (the innermost index).
    #[serde(default = "one")]
    #[schemars(range(min = 1))]
    repeats: u64,
    /// The axes, applied on top of every cell.
    #[serde(default)]
    axes: Vec<RawAxis>,
}

fn one() -> u64 {
    1
}

/// Most variants in a sweep, bases × axis values × repeats (100 000: ten times the
/// 10 000-cell soak). Every row is held when the tables are written (about 4.5 KB a row
/// in `results.jsonl`, so 450 MB at the bound), and the draws of a random axis are made
/// at load.
pub const MAX_VARIANTS: u64 = 100_000;

/// The committed sweep schema's file name (under `schemas/`).
pub const SWEEP_SCHEMA_FILE: &str = "sweep.schema.json";

/// A sweep file is one of two shapes (for the schema only: [`Sweep::load`] picks the shape
/// by the `cells` key, so each keeps its own located messages).
#[derive(JsonSchema)]
#[serde(untagged)]
#[allow(dead_code, clippy::large_enum_variant)]
enum SweepFile {
    Bases(RawSweep),
    Cells(RawCellSweep),
}

/// The JSON Schema of sweep files (draft 2020-12), from the types serde reads them into.
/// Like [`Sweep::load`], it tells the two shapes apart by the `cells` key (`if`/`then`/
/// `else`), so a validator reports the errors of the shape the file has.
pub fn schema() -> schemars::Schema {
    let mut s = kairos_scenario::schema::root_schema::<SweepFile>(
        "kairos sweep",
        "A kairos sweep: variants of base scenarios (or of random cells) over axes of scenario field values, each run once per repeat into one results table. kairos check FILE validates a file completely, bases and axis values included.",
    );
    s.remove("anyOf");
    s.insert("if".into(), serde_json::json!({ "required": ["cells"] }));
    s.insert(
        "then".into(),
        serde_json::json!({ "$ref": "#/$defs/CellSweep" }),
    );
    s.insert(
        "else".into(),
        serde_json::json!({ "$ref": "#/$defs/Sweep" }),
    );
    s
}

/// `base`: a path or a non-empty list of paths.
fn base_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({
        "oneOf": [
            { "type": "string", "minLength": 1 },
            { "type": "array", "items": { "type": "string", "minLength": 1 }, "minItems": 1 }
        ]
    })
}

/// `values`: any TOML values (each must fit the field at the axis's path).
fn values_schema(_: &mut schemars::SchemaGenerator) -> schemars::Schema {
    schemars::json_schema!({ "type": "array", "minItems": 1 })
}

/// One axis: a scenario field path and its values (a grid, or `count` random draws).
#[derive(Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Axis")]
struct RawAxis {
    /// A scenario field by its path, e.g. "arms[0].tasks[0].t_f"; `[*]` sets every element.
    #[schemars(length(min = 1))]
    path: String,
    /// The grid: values set at the path, in order.
    #[schemars(schema_with = "values_schema")]
    values: Option<Vec<Value>>,
    /// `count` draws uniform in [lo, hi] (lo < hi).
    uniform: Option<[f64; 2]>,
    /// `count` draws log-uniform in [lo, hi] (0 < lo < hi).
    log_uniform: Option<[f64; 2]>,
    /// Number of random draws (uniform, log_uniform).
    #[schemars(range(min = 1))]
    count: Option<u64>,
}

/// One base scenario of a sweep.
#[derive(Debug, Clone)]
pub struct Base {
    /// The path as the sweep file gives it (the `base` column when there are several).
    pub label: String,
    /// The file, relative to the working directory.
    pub path: PathBuf,
    /// Its text.
    pub text: String,
    /// Its document, which variants edit.
    pub doc: Table,
}

/// One axis: a field path and its values.
#[derive(Debug, Clone)]
pub struct Axis {
    /// The path as written (`arms[*].controller.beta`), the axis's column name.
    pub path: String,
    /// Its steps.
    pub segs: Vec<Seg>,
    /// The grid, or the draws made from the sweep's seed.
    pub values: Vec<Value>,
}

/// A loaded, checked sweep.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The sweep's name (default: the file's stem).
    pub name: String,
    /// The file, for errors.
    pub file: String,
    /// The base scenarios.
    pub bases: Vec<Base>,
    /// The axes, in file order (the last varies fastest).
    pub axes: Vec<Axis>,
    /// Runs of each combination.
    pub repeats: u64,
    /// The seed of the draws and of every variant's seed.
    pub seed: u64,
    /// FNV-1a of the sweep file and the base files: shards of one sweep share it.
    pub hash: String,
    /// What it was loaded from (kept in its directory: `kairos sweep show`).
    pub inputs: Inputs,
}

/// The texts a sweep was loaded from: the sweep file and each file base (a `[cells]`
/// sweep's cells are drawn again from the file). Enough to load the same sweep anywhere.
#[derive(Debug, Clone, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub struct Inputs {
    /// The sweep file's path as given.
    pub path: PathBuf,
    /// Its text.
    pub text: String,
    /// Each base file's path (relative to the sweep file's directory, joined) and text.
    pub bases: Vec<(PathBuf, String)>,
}

/// One point of a sweep.
#[derive(Debug, Clone)]
pub struct Variant<'a> {
    /// Its index (the row order of the results).
    pub index: u64,
    /// The base scenario.
    pub base: &'a Base,
    /// One value per axis.
    pub values: Vec<&'a Value>,
    /// Which repeat (from 0).
    pub repeat: u64,
    /// Its seed, from the sweep's seed and the index.
    pub seed: u64,
}

/// A variant's scenario document could not be written back as TOML.
#[derive(Debug, Clone, thiserror::Error)]
#[error("cannot write the variant's scenario: {0}")]
pub struct WriteError(String);

impl Sweep {
    /// Reads and checks a sweep file; base paths are relative to its directory.
    ///
    /// # Errors
    /// A [`ScenarioError`] located in the sweep file (unreadable, a bad field, an axis the
    /// bases do not take, too many variants) or in a base that is no valid scenario.
    pub fn load(path: &Path) -> Result<Self, ScenarioError> {
        Self::load_with(Source::read(path)?, path, &|p| {
            kairos_scenario::read_text(p)
        })
    }

    /// The sweep of recorded inputs (as [`Sweep::load`] read them): the same variants.
    ///
    /// # Errors
    /// Those of [`Sweep::load`] on the recorded texts; a base missing from `inputs` is a
    /// file not found, located at its `base` field.
    pub fn from_inputs(inputs: &Inputs) -> Result<Self, ScenarioError> {
        let source = Source::new(&inputs.path, inputs.text.clone())?;
        Self::load_with(source, &inputs.path, &|p| {
            inputs
                .bases
                .iter()
                .find(|(b, _)| b == p)
                .map(|(_, t)| t.clone())
                .ok_or_else(|| ScenarioError::io(p, &std::io::ErrorKind::NotFound.into()))
        })
    }

    fn load_with(
        source: Source,
        path: &Path,
        read_base: &dyn Fn(&Path) -> Result<String, ScenarioError>,
    ) -> Result<Self, ScenarioError> {
        let top: Table = toml::from_str(source.text()).unwrap_or_default();
        if top.contains_key("cells") {
            if top.contains_key("base") {
                return Err(source.error("cells", "give base or [cells], not both"));
            }
            let raw: RawCellSweep = source.deserialize()?;
            let bases = crate::cells::bases(&source, path, raw.seed, raw.cells)?;
            let common = (raw.name, raw.seed, raw.repeats, raw.axes);
            return Self::finish(source, path, common, bases, false);
        }
        let raw: RawSweep = source.deserialize()?;
        let dir = path.parent().unwrap_or(Path::new(""));
        let base = raw.base;
        let base_list: Vec<(String, String)> = match &base {
            Value::String(s) => vec![("base".into(), s.clone())],
            Value::Array(a) if !a.is_empty() => a
                .iter()
                .enumerate()
                .map(|(i, v)| match v {
                    Value::String(s) => Ok((format!("base[{i}]"), s.clone())),
                    other => Err(source.error(
                        &format!("base[{i}]"),
                        format!("expected a path, found {}", other.type_str()),
                    )),
                })
                .collect::<Result<_, _>>()?,
            Value::Array(_) => return Err(source.error("base", "give at least one scenario")),
            other => {
                return Err(source.error(
                    "base",
                    format!(
                        "expected a path or a list of paths, found {}",
                        other.type_str()
                    ),
                ));
            }
        };
        let mut bases = Vec::new();
        for (field, rel) in base_list {
            let bpath = dir.join(&rel);
            let text = read_base(&bpath)
                .map_err(|e| source.error(&field, format!("{}: {}", bpath.display(), e.reason)))?;
            // The base must be a valid scenario itself; its errors point into its own file.
            Scenario::parse(&bpath, text.clone())?;
            let doc: Table = toml::from_str(&text)
                .map_err(|e| source.error(&field, format!("{}: {e}", bpath.display())))?;
            bases.push(Base {
                label: rel,
                path: bpath,
                text,
                doc,
            });
        }
        let common = (raw.name, raw.seed, raw.repeats, raw.axes);
        Self::finish(source, path, common, bases, true)
    }

    /// The checks and draws common to file bases and cells; `common` is the file's name,
    /// seed, repeats and axes; `file_bases`: the bases were read from files (not drawn).
    fn finish(
        source: Source,
        path: &Path,
        (name, seed, repeats, raw_axes): (Option<String>, u64, u64, Vec<RawAxis>),
        bases: Vec<Base>,
        file_bases: bool,
    ) -> Result<Self, ScenarioError> {
        // The bases' texts too (a cell's is the generator's: a changed generator is
        // another sweep).
        let mut hash = Fnv::new();
        hash.add(source.text().as_bytes());
        for b in &bases {
            hash.add(&[0]);
            hash.add(b.text.as_bytes());
        }
        if repeats == 0 {
            return Err(source.error("repeats", "must be at least 1"));
        }
        let too_many = |field: &str, n: u64| {
            source.error(
                field,
                format!(
                    "makes {n} variants or more, over the limit of {MAX_VARIANTS} per sweep (split it into several sweeps)"
                ),
            )
        };
        let mut variants = (bases.len() as u64).saturating_mul(repeats);
        if variants > MAX_VARIANTS {
            return Err(too_many("repeats", variants));
        }
        let mut axes = Vec::new();
        for (i, a) in raw_axes.into_iter().enumerate() {
            let at = |k: &str| format!("axes[{i}].{k}");
            let segs = edit::parse(&a.path).map_err(|e| source.error(&at("path"), e.0))?;
            let values = match (a.values, a.uniform, a.log_uniform) {
                (Some(v), None, None) => {
                    if a.count.is_some() {
                        return Err(source
                            .error(&at("count"), "count is for uniform and log_uniform draws"));
                    }
                    if v.is_empty() {
                        return Err(
                            source.error(&at("values"), "empty axis: give at least one value")
                        );
                    }
                    v
                }
                (None, Some(r), None) | (None, None, Some(r)) => {
                    let log = a.uniform.is_none();
                    let key = if log { "log_uniform" } else { "uniform" };
                    if !(r[0].is_finite() && r[1].is_finite() && r[0] < r[1])
                        || (log && !(r[0] > 0.0))
                    {
                        let need = if log {
                            "0 < lo < hi"
                        } else {
                            "lo < hi, both finite"
                        };
                        return Err(source.error(
                            &at(key),
                            format!("expected [lo, hi] with {need}, got [{}, {}]", r[0], r[1]),
                        ));
                    }
                    let count = match a.count {
                        Some(0) => {
                            return Err(
                                source.error(&at("count"), "empty axis: count must be at least 1")
                            );
                        }
                        Some(c) if c.saturating_mul(variants) > MAX_VARIANTS => {
                            return Err(too_many(&at("count"), c.saturating_mul(variants)));
                        }
                        Some(c) => c,
                        None => return Err(source.error(&at(key), "a random axis needs a count")),
                    };
                    let mut rng = Rng(mix(seed, i as u64));
                    (0..count)
                        .map(|_| {
                            let u = rng.uniform();
                            Value::Float(if log {
                                (r[0].ln() + (r[1].ln() - r[0].ln()) * u).exp()
                            } else {
                                r[0] + (r[1] - r[0]) * u
                            })
                        })
                        .collect()
                }
                (None, None, None) => {
                    return Err(source.error(
                        &format!("axes[{i}]"),
                        "missing values (a grid), uniform or log_uniform",
                    ));
                }
                _ => {
                    return Err(source.error(
                        &format!("axes[{i}]"),
                        "give one of values, uniform and log_uniform",
                    ));
                }
            };
            variants = variants.saturating_mul(values.len() as u64);
            if variants > MAX_VARIANTS {
                let field = if a.uniform.is_some() || a.log_uniform.is_some() {
                    at("count")
                } else {
                    at("values")
                };
                return Err(too_many(&field, variants));
            }
            let axis = Axis {
                path: a.path,
                segs,
                values,
            };
            check_axis(&source, i, &axis, &bases)?;
            axes.push(axis);
        }
        if let Some(ch) = name
            .as_deref()
            .and_then(|n| n.chars().find(|c| c.is_control()))
        {
            return Err(source.error(
                "name",
                format!(
                    "holds the control character {ch:?}: a name is one line of printable text (it names the sweep's directory)"
                ),
            ));
        }
        let name = name.unwrap_or_else(|| {
            path.file_stem()
                .map_or_else(|| "sweep".into(), |s| s.to_string_lossy().into_owned())
        });
        let inputs = Inputs {
            path: path.to_owned(),
            text: source.text().to_owned(),
            bases: if file_bases {
                bases
                    .iter()
                    .map(|b| (b.path.clone(), b.text.clone()))
                    .collect()
            } else {
                Vec::new()
            },
        };
        Ok(Self {
            inputs,
            name,
            file: source.path().to_owned(),
            bases,
            axes,
            repeats,
            seed,
            hash: hash.hex(),
        })
    }

    /// How many variants: bases × every axis × repeats.
    pub fn variants(&self) -> u64 {
        self.axes
            .iter()
            .fold(self.bases.len() as u64 * self.repeats, |n, a| {
                n.saturating_mul(a.values.len() as u64)
            })
    }

    /// Variant `index` (below [`Sweep::variants`]): the base outermost, then the axes in
    /// file order, the repeat innermost.
    pub fn variant(&self, index: u64) -> Variant<'_> {
        let mut rest = index;
        let repeat = rest % self.repeats;
        rest /= self.repeats;
        let mut values = Vec::with_capacity(self.axes.len());
        for a in self.axes.iter().rev() {
            let n = a.values.len() as u64;
            values.push(&a.values[(rest % n) as usize]);
            rest /= n;
        }
        values.reverse();
        Variant {
            index,
            base: &self.bases[(rest as usize).min(self.bases.len() - 1)],
            values,
            repeat,
            seed: mix(self.seed, index),
        }
    }

    /// The scenario text of a variant: its base with every axis's value set.
    ///
    /// # Errors
    /// A [`WriteError`] when an axis's value cannot be set in the base (only for a variant
    /// of another sweep: loading checks every base) or the document does not serialise.
    pub fn text(&self, v: &Variant<'_>) -> Result<String, WriteError> {
        let mut doc = v.base.doc.clone();
        for (a, value) in self.axes.iter().zip(&v.values) {
            // Checked at load on every base.
            edit::set(&mut doc, &a.segs, value).map_err(|e| WriteError(e.0))?;
        }
        toml::to_string(&doc).map_err(|e| WriteError(e.to_string()))
    }
}

/// Sets each of the axis's values alone in each base and parses the result: a path the
/// scenario does not know, or a value of the wrong type, is the sweep file's error (a
/// value the validation refuses is a result row).
fn check_axis(source: &Source, i: usize, axis: &Axis, bases: &[Base]) -> Result<(), ScenarioError> {
    let path_field = format!("axes[{i}].path");
    let concrete = edit::first(&axis.segs);
    for base in bases {
        for (j, value) in axis.values.iter().enumerate() {
            let mut doc = base.doc.clone();
            edit::set(&mut doc, &axis.segs, value)
                .map_err(|e| source.error(&path_field, format!("{}: {}", base.label, e.0)))?;
            let text = toml::to_string(&doc)
                .map_err(|e| source.error(&format!("axes[{i}].values[{j}]"), e.to_string()))?;
            let Err(err) = Scenario::parse(&base.path, text) else {
                continue;
            };
            let f = &err.field;
            let at_path = f == &concrete
                || f.starts_with(&format!("{concrete}."))
                || f.starts_with(&format!("{concrete}["));
            if !at_path {
                continue;
            }
            if err.reason.starts_with("unknown key") {
                return Err(source.error(
                    &path_field,
                    format!("unknown field path in {}: {f}: {}", base.label, err.reason),
                ));
            }
            if err.reason.starts_with("expected ") || err.reason.starts_with("unknown variant") {
                let field = format!("axes[{i}].values[{j}]");
                return Err(source.error(&field, format!("{f}: {}", err.reason)));
            }
        }
    }
    Ok(())
}

/// FNV-1a, 64 bits: a stable fingerprint (not a defence against forgery).
struct Fnv(u64);

impl Fnv {
    fn new() -> Self {
        Self(0xcbf2_9ce4_8422_2325)
    }
    fn add(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0 ^ u64::from(*b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
    fn hex(&self) -> String {
        format!("{:016x}", self.0)
    }
}
