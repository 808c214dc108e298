//! A sweep's report as text: the tables `kairos sweep report` prints.

use crate::report::{REPORT_METRICS, Report, Stats, StatusCounts};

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

impl Report {
    /// The report as `kairos sweep report` prints it: the status counts and every metric's
    /// statistics, then per axis value (up to `MAX_GROUPS`, 20, of them) the same table.
    pub fn text(&self) -> String {
        let r = self;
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
            let (listed, single): (Vec<_>, Vec<_>) =
                a.groups.iter().partition(|g| g.status.rows != 1);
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
}
