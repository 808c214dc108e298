//! `kairos sweep report DIR` (and the report at the end of every sweep): the statistics
//! come from the sweep engine (`kairos_sweep::report`), the figures from `kairos-plot`;
//! this prints them as tables.

use super::Failure;
use kairos_sweep::report::{Data, REPORT_METRICS, Stats, StatusCounts};
use std::path::Path;

/// Reads `dir`, prints its report, writes the JSON and the figures when asked.
pub fn show(dir: &Path, plot: Option<&Path>, json: Option<&Path>) -> Result<(), Failure> {
    let mut plan = kairos_files::Plan::new();
    // the sweep's own files are not to be overwritten by the report's (the directory is
    // only read: it need not be writable)
    plan.keep(
        "DIR",
        dir,
        kairos_sweep::output::FILES.map(str::to_owned).to_vec(),
    );
    if let Some(p) = json {
        plan.file("--json", p);
    }
    if let Some(d) = plot {
        plan.dir("--plot", d, Vec::new());
    }
    let checked = super::paths::check(&plan)?;
    let data = Data::read(dir).map_err(super::sweep::output_failure)?;
    let report = data.report();
    out!("{}", text(&report));
    // both outputs attempted, each failure named
    let mut failed = Vec::new();
    if let (Some(given), Some(path)) = (json, checked.target("--json")) {
        match report.write_json(path) {
            Ok(()) => outln!("report: {}", given.display()),
            Err(e) => failed.push(format!("report: {e}")),
        }
    }
    if let Some(out) = checked.target("--plot") {
        match figures(&data, out) {
            Ok(n) => outln!("{n} figure(s): {}", out.display()),
            Err(f) => failed.push(f.message),
        }
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Failure::run(failed.join("; ")))
    }
}

/// Writes the figures of `data` into `out`; returns how many files.
fn figures(data: &Data, out: &Path) -> Result<usize, Failure> {
    let axes: Vec<kairos_plot::SweepAxis> = data
        .axes
        .iter()
        .map(|a| kairos_plot::SweepAxis {
            name: a.name.clone(),
            labels: a.values.clone(),
            numbers: a.numbers.clone(),
        })
        .collect();
    let metrics: Vec<kairos_plot::SweepMetric> = REPORT_METRICS
        .iter()
        .enumerate()
        .map(|(k, name)| kairos_plot::SweepMetric {
            name: (*name).to_owned(),
            values: data.values(k, None),
            by_axis: (0..data.axes.len())
                .map(|a| {
                    (0..data.axes[a].values.len())
                        .map(|l| data.values(k, Some((a, l))))
                        .collect()
                })
                .collect(),
        })
        .collect();
    kairos_plot::sweep_figures(out, &axes, &metrics)
        .map(|w| w.len())
        .map_err(Failure::run)
}

/// A statistic for the tables: four significant digits, exponent form when small or huge.
fn num(v: Option<f64>) -> String {
    match v {
        None => "-".into(),
        Some(0.0) => "0".into(),
        Some(v) if (1e-3..1e6).contains(&v.abs()) => {
            let s = format!("{v:.4}");
            s.trim_end_matches('0').trim_end_matches('.').to_owned()
        }
        Some(v) => format!("{v:.3e}"),
    }
}

fn status_line(s: &StatusCounts) -> String {
    let parts: Vec<String> = ["ok", "refused", "infeasible", "failed"]
        .iter()
        .map(|k| format!("{k} {}", s.by_status.get(*k).copied().unwrap_or(0)))
        .collect();
    format!(
        "{} row(s): {}; feasible {:.1} %",
        s.rows,
        parts.join(", "),
        100.0 * s.feasible_share
    )
}

fn stats_line(indent: &str, name: &str, s: &Stats) -> String {
    let extra = if s.non_finite > 0 {
        format!(" (+{} not finite)", s.non_finite)
    } else {
        String::new()
    };
    format!(
        "{indent}{name:<18} {:>5} {:>11} {:>11} {:>11} {:>11}{extra}\n",
        s.count,
        num(s.min),
        num(s.median),
        num(s.p95),
        num(s.max)
    )
}

/// The most values of an axis the printed report lists (each with its table).
const MAX_GROUPS: usize = 20;

/// The report as printed.
fn text(r: &kairos_sweep::Report) -> String {
    let mut t = format!(
        "report {} ({} variant(s)): {}\n",
        r.name,
        r.variants,
        status_line(&r.status)
    );
    let header = |indent: &str| {
        format!(
            "{indent}{:<18} {:>5} {:>11} {:>11} {:>11} {:>11}\n",
            "metric", "n", "min", "median", "p95", "max"
        )
    };
    t.push_str(&header("  "));
    for name in REPORT_METRICS {
        if let Some(s) = r.metrics.get(name) {
            t.push_str(&stats_line("  ", name, s));
        }
    }
    for a in &r.axes {
        t.push_str(&format!("by {}:\n", a.axis));
        // A value of one row is that row (results.csv has it): no table of its own; and
        // an axis of more values than a screen holds is left to the JSON report.
        let (listed, single): (Vec<_>, Vec<_>) = a.groups.iter().partition(|g| g.status.rows != 1);
        if listed.len() > MAX_GROUPS {
            t.push_str(&format!(
                "  {} value(s) of several rows each: more than {MAX_GROUPS}, not listed (the --json report has every one)\n",
                listed.len()
            ));
        } else {
            for g in listed {
                t.push_str(&format!("  = {}: {}\n", g.value, status_line(&g.status)));
                t.push_str(&header("    "));
                // a metric no row has (a single arm's clearance) only clutters the groups
                for name in REPORT_METRICS.iter().filter(|n| {
                    r.metrics
                        .get(**n)
                        .is_some_and(|s| s.count + s.non_finite > 0)
                }) {
                    if let Some(s) = g.metrics.get(*name) {
                        t.push_str(&stats_line("    ", name, s));
                    }
                }
            }
        }
        if !single.is_empty() {
            t.push_str(&format!(
                "  {} value(s) of one row each: not listed (each is its row of results.csv)\n",
                single.len()
            ));
        }
    }
    t
}
