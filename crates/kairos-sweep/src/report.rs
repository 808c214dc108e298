//! A sweep's report, read back from its finished files (so it works on a one-machine run,
//! one shard, or merged shards alike): the rows by status, and per metric — the ten of the
//! table and the wall time per run from `wall.csv` — its min / median / p95 / max over
//! the whole sweep and grouped by each axis value.
//!
//! Statistics are over the finite values a metric has (a variant that did not run has
//! none; an unsettled sync group's infinite spread is counted in `non_finite`). The
//! median of an even count is the mean of the two middle values; p95 is the nearest rank,
//! the value at position ⌈0.95·n⌉ of the sorted values.

use crate::output::{MANIFEST, Manifest, OutputError, RESULTS, WALL, lines_by_index};
use crate::row::{METRICS, Row, Status};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::Path;

/// The report's metrics: the table's, then the wall time per run \[s\].
pub const REPORT_METRICS: [&str; METRICS.len() + 1] = {
    let mut out = ["wall_s"; METRICS.len() + 1];
    let mut k = 0;
    while k < METRICS.len() {
        out[k] = METRICS[k];
        k += 1;
    }
    out
};

/// The statuses, in report order.
const STATUSES: [Status; 4] = [
    Status::Ok,
    Status::Refused,
    Status::Infeasible,
    Status::Failed,
];

/// One axis of the sweep, with the values its rows take.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Its path (`base` for the base scenario of a sweep with several).
    pub name: String,
    /// Its distinct values as the table writes them: numerically sorted when every one is
    /// a number, else in order of first appearance.
    pub values: Vec<String>,
    /// The values as numbers, when every one is.
    pub numbers: Option<Vec<f64>>,
}

/// One result row, reduced to what the report needs.
#[derive(Debug, Clone, PartialEq)]
pub struct Entry {
    /// The variant's index.
    pub index: u64,
    /// How it ended.
    pub status: Status,
    /// For each axis, the position of this row's value in [`Axis::values`].
    pub levels: Vec<usize>,
    /// The values of [`REPORT_METRICS`].
    pub metrics: [Option<f64>; REPORT_METRICS.len()],
}

/// A sweep directory's rows, read from `sweep.json`, `results.jsonl` and `wall.csv`.
#[derive(Debug, Clone, PartialEq)]
pub struct Data {
    /// The directory's manifest.
    pub manifest: Manifest,
    /// The axes (with `base` first when the sweep has several bases).
    pub axes: Vec<Axis>,
    /// The rows, by index.
    pub rows: Vec<Entry>,
}

/// min / median / p95 / max of a metric's finite values.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Stats {
    /// Finite values.
    pub count: usize,
    /// Values that were not finite (left out of the figures below).
    pub non_finite: usize,
    /// Smallest (`None` without finite values, as the other figures).
    pub min: Option<f64>,
    /// Median.
    pub median: Option<f64>,
    /// 95th percentile (nearest rank).
    pub p95: Option<f64>,
    /// Largest.
    pub max: Option<f64>,
}

impl Stats {
    /// The statistics of `values` (any order; non-finite ones are counted apart).
    pub fn of(values: &[f64]) -> Self {
        let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
        v.sort_by(f64::total_cmp);
        let n = v.len();
        let at = |i: usize| v.get(i).copied();
        let median = match n {
            0 => None,
            n if n % 2 == 1 => at(n / 2),
            n => Some((v[n / 2 - 1] + v[n / 2]) / 2.0),
        };
        Self {
            count: n,
            non_finite: values.len() - n,
            min: at(0),
            median,
            p95: (n > 0).then(|| v[(0.95 * n as f64).ceil() as usize - 1]),
            max: n.checked_sub(1).and_then(at),
        }
    }
}

/// How many rows ended with each status.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StatusCounts {
    /// Rows.
    pub rows: usize,
    /// Rows by status name (`ok`, `refused`, `infeasible`, `failed`; every one present).
    pub by_status: BTreeMap<String, usize>,
    /// The share of rows that ran (`ok`), in [0, 1] (0 without rows).
    pub feasible_share: f64,
}

impl StatusCounts {
    fn of<'a>(rows: impl Iterator<Item = &'a Entry>) -> Self {
        let mut by_status: BTreeMap<String, usize> =
            STATUSES.iter().map(|s| (s.name().to_owned(), 0)).collect();
        let mut n = 0;
        for r in rows {
            n += 1;
            *by_status.entry(r.status.name().to_owned()).or_default() += 1;
        }
        let ok = by_status.get(Status::Ok.name()).copied().unwrap_or(0);
        Self {
            rows: n,
            feasible_share: if n == 0 { 0.0 } else { ok as f64 / n as f64 },
            by_status,
        }
    }
}

/// The rows that share one value of an axis.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Group {
    /// The axis value, as the table writes it.
    pub value: String,
    /// Its rows by status.
    pub status: StatusCounts,
    /// Each metric's statistics over these rows, by name.
    pub metrics: BTreeMap<String, Stats>,
}

/// One axis's groups.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AxisReport {
    /// The axis.
    pub axis: String,
    /// One group per value, in the axis's order.
    pub groups: Vec<Group>,
}

/// A sweep's report.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Report {
    /// The sweep's name.
    pub name: String,
    /// Its fingerprint.
    pub hash: String,
    /// Variants in the whole sweep.
    pub variants: u64,
    /// The rows by status.
    pub status: StatusCounts,
    /// Each metric over every row, by name.
    pub metrics: BTreeMap<String, Stats>,
    /// Grouped by each axis value.
    pub axes: Vec<AxisReport>,
}

fn metric_stats<'a>(rows: impl Iterator<Item = &'a Entry> + Clone) -> BTreeMap<String, Stats> {
    REPORT_METRICS
        .iter()
        .enumerate()
        .map(|(k, name)| {
            let v: Vec<f64> = rows.clone().filter_map(|r| r.metrics[k]).collect();
            ((*name).to_owned(), Stats::of(&v))
        })
        .collect()
}

/// An axis value as `results.csv` writes it.
fn cell(v: Option<&serde_json::Value>) -> String {
    match v {
        Some(serde_json::Value::String(s)) => s.clone(),
        Some(v) => v.to_string(),
        None => String::new(),
    }
}

impl Data {
    /// Reads a finished sweep directory (a whole sweep, a shard, or a merge).
    ///
    /// # Errors
    /// [`OutputError::Refused`] for no such directory, no manifest, an unfinished sweep or a
    /// row that is not a result; [`OutputError::Io`] for a file that cannot be read.
    pub fn read(dir: &Path) -> Result<Self, OutputError> {
        let refuse = |m: String| Err(OutputError::Refused(m));
        if !dir.is_dir() {
            return refuse(format!("{}: no such directory", dir.display()));
        }
        let Some(manifest) = Manifest::read(dir)? else {
            return refuse(format!(
                "{}: no {MANIFEST}: not a sweep's output",
                dir.display()
            ));
        };
        if !dir.join(RESULTS).exists() {
            return refuse(format!(
                "{}: no {RESULTS}: the sweep has not finished (run it again with --resume)",
                dir.display()
            ));
        }
        let (mut lines, mut wall) = (BTreeMap::new(), BTreeMap::new());
        lines_by_index(&dir.join(RESULTS), true, &mut lines)?;
        lines_by_index(&dir.join(WALL), false, &mut wall)?;
        let wall: BTreeMap<u64, f64> = wall
            .into_iter()
            .filter_map(|(i, l)| Some((i, l.trim_end().split(',').nth(1)?.parse().ok()?)))
            .collect();
        let rows = lines
            .values()
            .map(|l| {
                serde_json::from_str::<Row>(l).map_err(|e| {
                    OutputError::Refused(format!(
                        "{}: a row is not a result: {e}",
                        dir.join(RESULTS).display()
                    ))
                })
            })
            .collect::<Result<Vec<Row>, _>>()?;
        let mut names: Vec<String> = Vec::new();
        if manifest.bases > 1 {
            names.push("base".to_owned());
        }
        names.extend(manifest.axes.iter().cloned());
        let value_of = |r: &Row, k: usize| -> String {
            if manifest.bases > 1 && k == 0 {
                r.base.clone().unwrap_or_default()
            } else {
                cell(r.params.get(&names[k]))
            }
        };
        let axes: Vec<Axis> = (0..names.len())
            .map(|k| {
                let mut values: Vec<String> = Vec::new();
                for r in &rows {
                    let v = value_of(r, k);
                    if !values.contains(&v) {
                        values.push(v);
                    }
                }
                let numbers: Option<Vec<f64>> =
                    values.iter().map(|v| v.parse::<f64>().ok()).collect();
                let (values, numbers) = match numbers {
                    Some(n) => {
                        let mut pairs: Vec<(f64, String)> = n.into_iter().zip(values).collect();
                        pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
                        let (n, v) = pairs.into_iter().unzip();
                        (v, Some(n))
                    }
                    None => (values, None),
                };
                Axis {
                    name: names[k].clone(),
                    values,
                    numbers,
                }
            })
            .collect();
        let rows = rows
            .iter()
            .map(|r| {
                let mut metrics = [None; REPORT_METRICS.len()];
                metrics[..METRICS.len()].copy_from_slice(&r.metrics.values());
                metrics[METRICS.len()] = wall.get(&r.index).copied();
                Entry {
                    index: r.index,
                    status: r.status,
                    levels: axes
                        .iter()
                        .enumerate()
                        .map(|(k, a)| {
                            let v = value_of(r, k);
                            a.values.iter().position(|x| *x == v).unwrap_or(0)
                        })
                        .collect(),
                    metrics,
                }
            })
            .collect();
        Ok(Self {
            manifest,
            axes,
            rows,
        })
    }

    /// The values of metric `k` (of [`REPORT_METRICS`]) over the rows where axis `axis`
    /// takes its value number `level` (every row when `axis` is `None`).
    pub fn values(&self, k: usize, at: Option<(usize, usize)>) -> Vec<f64> {
        self.rows
            .iter()
            .filter(|r| at.is_none_or(|(a, l)| r.levels.get(a) == Some(&l)))
            .filter_map(|r| r.metrics.get(k).copied().flatten())
            .collect()
    }

    /// The report.
    pub fn report(&self) -> Report {
        let m = &self.manifest;
        Report {
            name: m.name.clone(),
            hash: m.hash.clone(),
            variants: m.variants,
            status: StatusCounts::of(self.rows.iter()),
            metrics: metric_stats(self.rows.iter()),
            axes: self
                .axes
                .iter()
                .enumerate()
                .map(|(a, axis)| AxisReport {
                    axis: axis.name.clone(),
                    groups: axis
                        .values
                        .iter()
                        .enumerate()
                        .map(|(l, value)| {
                            let rows = self.rows.iter().filter(move |r| r.levels[a] == l);
                            Group {
                                value: value.clone(),
                                status: StatusCounts::of(rows.clone()),
                                metrics: metric_stats(rows),
                            }
                        })
                        .collect(),
                })
                .collect(),
        }
    }
}

/// Reads `dir` and reports on it.
///
/// # Errors
/// Those of [`Data::read`].
pub fn report(dir: &Path) -> Result<Report, OutputError> {
    Data::read(dir).map(|d| d.report())
}

impl Report {
    /// Writes the report as pretty JSON to `path`.
    ///
    /// # Errors
    /// [`OutputError::Refused`] when the report does not encode as JSON,
    /// [`OutputError::Write`] when the file cannot be written.
    pub fn write_json(&self, path: &Path) -> Result<(), OutputError> {
        let text = serde_json::to_string_pretty(self)
            .map_err(|e| OutputError::Refused(format!("report: {e}")))?
            + "\n";
        crate::output::write_atomic(path, text.as_bytes())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stats_use_the_mean_of_the_middle_pair_and_the_nearest_rank() {
        let s = Stats::of(&[4.0, 1.0, 3.0, 2.0, f64::INFINITY]);
        assert_eq!((s.count, s.non_finite), (4, 1));
        assert_eq!(s.min, Some(1.0));
        assert_eq!(s.median, Some(2.5));
        assert_eq!(s.p95, Some(4.0));
        assert_eq!(s.max, Some(4.0));
        let s = Stats::of(&(1..=100).map(f64::from).collect::<Vec<_>>());
        assert_eq!(s.p95, Some(95.0));
        assert_eq!(s.median, Some(50.5));
        assert_eq!(Stats::of(&[]).median, None);
    }
}
