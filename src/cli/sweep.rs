//! `kairos sweep`: load the sweep file, pick the shard, run it on the sweep engine
//! (`kairos-sweep`), print what was done; `kairos sweep merge`.

use super::Failure;
use super::args::{SweepArgs, SweepWhat};
use kairos_sweep::{Options, OutputError, Shard, Sweep};
use std::path::{Path, PathBuf};

/// `kairos sweep …`.
pub fn command(args: &SweepArgs) -> Result<(), Failure> {
    match (&args.what, &args.sweep) {
        (Some(SweepWhat::Merge { dirs, out }), _) => merge(dirs, out),
        (Some(SweepWhat::Show { dir, index }), _) => show(dir, *index),
        (Some(SweepWhat::Report { dir, plot, json }), _) => {
            super::report::show(dir, plot.as_deref(), json.as_deref())
        }
        (None, Some(file)) => run(args, file),
        (None, None) => Err(Failure::input("sweep: give a sweep file")),
    }
}

pub(super) fn output_failure(e: OutputError) -> Failure {
    match e {
        OutputError::Refused(m) => Failure::input(m),
        e => Failure::run(e),
    }
}

/// The shard from `--shard I/N`, else a Slurm array job, else a Kubernetes Indexed Job;
/// an error names the flag or the environment variable (not a place in the sweep file).
fn shard(args: &SweepArgs) -> Result<Option<Shard>, Failure> {
    let bad = |field: &str, reason: String| Failure::input(format!("{field}: {reason}"));
    let env = |k: &str| std::env::var(k).ok().filter(|v| !v.is_empty());
    let num = |field: &str, v: &str| {
        v.trim()
            .parse::<u64>()
            .map_err(|_| bad(field, format!("{v:?} is not a non-negative integer")))
    };
    let (field, index, count) = if let Some(s) = &args.shard {
        let (i, n) = s
            .split_once('/')
            .ok_or_else(|| bad("--shard", format!("{s:?}: expected I/N")))?;
        ("--shard", num("--shard", i)?, num("--shard", n)?)
    } else if let Some(id) = env("SLURM_ARRAY_TASK_ID") {
        let min = env("SLURM_ARRAY_TASK_MIN").map_or(Ok(0), |m| num("SLURM_ARRAY_TASK_MIN", &m))?;
        let count = env("SLURM_ARRAY_TASK_COUNT").ok_or_else(|| {
            bad(
                "SLURM_ARRAY_TASK_COUNT",
                "unset while SLURM_ARRAY_TASK_ID is set".into(),
            )
        })?;
        let id = num("SLURM_ARRAY_TASK_ID", &id)?;
        let index = id.checked_sub(min).ok_or_else(|| {
            bad(
                "SLURM_ARRAY_TASK_ID",
                format!("{id} is below SLURM_ARRAY_TASK_MIN = {min}"),
            )
        })?;
        (
            "SLURM_ARRAY_TASK_ID",
            index,
            num("SLURM_ARRAY_TASK_COUNT", &count)?,
        )
    } else if let Some(i) = env("JOB_COMPLETION_INDEX") {
        let count = args.shard_count.ok_or_else(|| {
            bad(
                "--shard-count",
                "JOB_COMPLETION_INDEX is set: give the number of shards".into(),
            )
        })?;
        (
            "JOB_COMPLETION_INDEX",
            num("JOB_COMPLETION_INDEX", &i)?,
            count,
        )
    } else {
        return Ok(None);
    };
    if count == 0 {
        return Err(bad(field, "the shard count must be at least 1".into()));
    }
    if index >= count {
        return Err(bad(
            field,
            format!(
                "shard {index} out of range: the shards are 0 to {}",
                count - 1
            ),
        ));
    }
    Ok(Some(Shard { index, count }))
}

fn run(args: &SweepArgs, file: &Path) -> Result<(), Failure> {
    let sweep = Sweep::load(file).map_err(Failure::input)?;
    let shard = shard(args)?.filter(|s| s.count > 1);
    let threads = match args.threads {
        Some(0) => return Err(Failure::input("--threads must be at least 1")),
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, usize::from),
    };
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from("sweeps").join(kairos_scenario::file_safe(&sweep.name)));
    let dir = match shard {
        Some(s) => out.join(format!("shard-{}", s.index)),
        None => out,
    };
    // A directory another sweep is working in is refused for that, before its files are.
    kairos_sweep::output::refuse_in_use(&dir).map_err(output_failure)?;
    let mut plan = kairos_files::Plan::new();
    plan.dir(
        "--out",
        &dir,
        kairos_sweep::output::FILES.map(str::to_owned).to_vec(),
    );
    if args.logs {
        plan.dir("--logs", &dir.join("logs"), Vec::new());
    }
    if let Some(p) = &args.json {
        plan.file("--json", p);
    }
    if let Some(d) = &args.plot {
        plan.dir("--plot", d, Vec::new());
    }
    let checked = super::paths::check(&plan)?;
    let json = checked.target("--json").map(Path::to_path_buf);
    let flag = super::run::stop_flag()?;
    let opts = Options {
        threads,
        shard,
        resume: args.resume,
        logs: args.logs,
    };
    let bar = progress(&sweep, shard);
    if args.resume && !bar.is_hidden() {
        bar.set_position(kairos_sweep::output::rows_done(&dir, shard).unwrap_or(0));
        bar.reset_eta();
    }
    let ended = kairos_sweep::execute(&sweep, &dir, opts, &flag, &|_| bar.inc(1))
        .map_err(output_failure)?;
    bar.finish_and_clear();
    if let Some(owner) = &ended.took_over {
        errln!(
            "kairos: {}: took over the lock of {owner}, which had stopped",
            dir.display()
        );
    }
    let part = shard.map_or_else(String::new, |s| format!(", shard {}/{}", s.index, s.count));
    outln!(
        "sweep {}: {}/{} variant(s){part} ({} resumed), {} thread(s): {}",
        sweep.name,
        ended.done,
        ended.total,
        ended.resumed,
        threads,
        dir.display()
    );
    if ended.done > 0 {
        let shown = super::report::show(&dir, args.plot.as_deref(), json.as_deref());
        // a signal's exit code outranks a report that could not be written
        if let (Err(f), None) = (shown, ended.stopped) {
            return Err(f);
        }
    }
    match ended.stopped {
        None => Ok(()),
        Some(sig) => Err(Failure {
            code: (128 + sig).clamp(1, 255) as u8,
            message: format!(
                "{}: interrupted by signal {sig}: {} of {} variant(s) written; --resume runs the rest",
                file.display(),
                ended.done,
                ended.total
            ),
        }),
    }
}

/// The progress bar: rate and ETA on stderr, drawn only when stderr is a terminal (so
/// tests, CI logs and redirected output see nothing of it); a resumed sweep's bar starts
/// at the rows already done.
fn progress(sweep: &Sweep, shard: Option<Shard>) -> indicatif::ProgressBar {
    let n = sweep.variants();
    let total = shard.map_or(n, |s| (s.index..n).step_by(s.count as usize).count() as u64);
    let bar = indicatif::ProgressBar::new(total);
    if let Ok(style) = indicatif::ProgressStyle::with_template(
        "{spinner} [{elapsed_precise}] {wide_bar} {pos}/{len} {per_sec} ETA {eta}",
    ) {
        bar.set_style(style);
    }
    bar
}

fn merge(dirs: &[PathBuf], out: &Path) -> Result<(), Failure> {
    let shards = kairos_sweep::output::shard_dirs(dirs).map_err(output_failure)?;
    let mut plan = kairos_files::Plan::new();
    plan.dir(
        "--out",
        out,
        kairos_sweep::output::FILES.map(str::to_owned).to_vec(),
    );
    super::paths::check(&plan)?;
    let n = kairos_sweep::merge(&shards, out).map_err(output_failure)?;
    outln!(
        "merged {} shard(s), {n} variant(s): {}",
        shards.len(),
        out.display()
    );
    Ok(())
}

/// `kairos sweep show DIR INDEX`: prints the scenario variant INDEX ran (`kairos run` of
/// it gives the row's figures).
fn show(dir: &Path, index: u64) -> Result<(), Failure> {
    let text = kairos_sweep::output::show(dir, index).map_err(output_failure)?;
    out!("{text}");
    Ok(())
}
