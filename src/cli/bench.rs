//! `kairos bench ipc` / `kairos bench log`: the options checked, the library's benches
//! ([`kairos_sim::bench`]) run, their tables printed.

use super::args::{BenchWhat, IpcArgs};
use super::paths::write_file;
use super::{Failure, kairos_exe};
use kairos_runtime::WaitStrategy;
use kairos_sim::bench::{IpcBenchOptions, LogBenchOptions, ipc, load_note, log, log_table};

/// `kairos bench …`.
pub fn command(what: BenchWhat) -> Result<(), Failure> {
    match what {
        BenchWhat::Ipc(args) => bench_ipc(args),
        BenchWhat::Log {
            arms,
            ticks,
            repeats,
            realtime_arms,
            realtime_secs,
            dir,
            compression,
        } => {
            if arms == 0 || arms > 16 || realtime_arms == 0 || realtime_arms > 16 || ticks < 1000 {
                return Err(Failure::input("--arms 1 to 16, --ticks at least 1000"));
            }
            if compression.is_empty() {
                return Err(Failure::input("--compression: give at least one"));
            }
            let opts = LogBenchOptions {
                arms,
                ticks,
                repeats,
                realtime_arms,
                realtime_secs,
                compressions: compression.into_iter().map(Into::into).collect(),
                exe: kairos_exe()?,
                dir,
            };
            let rows = log(&opts, &mut |l| outln!("{l}"))
                .map_err(|e| Failure::run(format!("bench log: {e}")))?;
            outln!(
                "\n(best of {repeats} lock-step runs of {ticks} ticks each; {})\n",
                load_note()
            );
            print!("{}", log_table(&rows, &opts));
            Ok(())
        }
    }
}

fn bench_ipc(args: IpcArgs) -> Result<(), Failure> {
    let IpcArgs {
        arms,
        wait,
        ticks,
        realtime_arms,
        realtime_secs,
        realtime_wait,
        json,
    } = args;
    let waits: Vec<WaitStrategy> = wait.into_iter().map(Into::into).collect();
    if arms.iter().chain(&realtime_arms).any(|&n| n == 0 || n > 16) {
        return Err(Failure::input("--arms, --realtime-arms: 1 to 16 arms"));
    }
    if ticks == 0 || !(realtime_secs >= 0.0 && realtime_secs.is_finite()) {
        return Err(Failure::input(
            "--ticks must be positive, --realtime-secs finite and not negative",
        ));
    }
    let exe = kairos_exe()?;
    let opts = IpcBenchOptions {
        arms,
        waits,
        ticks,
        realtime_arms,
        realtime_secs,
        realtime_waits: realtime_wait.into_iter().map(Into::into).collect(),
        exe,
    };
    let result = ipc(&opts, &mut |line| outln!("{line}"))
        .map_err(|e| Failure::run(format!("bench ipc: {e}")))?;
    print!("\n{}", result.markdown());
    if let Some(p) = json {
        let text = serde_json::to_string_pretty(&result)
            .map_err(|e| Failure::run(format!("bench: {e}")))?;
        write_file("bench", &p, &(text + "\n"))?;
    }
    Ok(())
}
