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
        realtime_rates,
        transport,
        delay_ms,
        jitter_ms,
        stall_every_s,
        stall_ms,
        lease_ms,
        json,
    } = args;
    if realtime_rates.iter().any(|&r| !(r > 0.0 && r <= 100_000.0)) {
        return Err(Failure::input(
            "--realtime-rates: each rate positive, at most 100000 Hz",
        ));
    }
    let relay = Relay {
        delay_ms,
        jitter_ms,
        stall_every_s,
        stall_ms,
    };
    let links = links(&transport, &relay, lease_ms)?;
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
        links,
        realtime_rates,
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

/// The delaying relay `kairos bench ipc` puts on a zenoh link, as asked.
struct Relay {
    delay_ms: Option<f64>,
    jitter_ms: f64,
    stall_every_s: f64,
    stall_ms: f64,
}

/// The transports of `kairos bench ipc`, in order; a delayed zenoh link after zenoh's.
fn links(
    transports: &[super::args::TransportArg],
    relay: &Relay,
    lease_ms: u64,
) -> Result<Vec<kairos_sim::bench::Link>, Failure> {
    use super::args::TransportArg;
    use kairos_sim::bench::Link;
    let &Relay {
        delay_ms,
        jitter_ms,
        stall_every_s,
        stall_ms,
    } = relay;
    let mut links = Vec::new();
    for t in transports {
        match t {
            TransportArg::Iceoryx2 => links.push(Link::SharedMemory),
            #[cfg(feature = "zenoh")]
            TransportArg::Zenoh => {
                let zenoh =
                    |relay| Link::zenoh(relay, lease_ms).map_err(|e| Failure::input(e.to_string()));
                links.push(zenoh(None)?);
                if let Some(d) = delay_ms {
                    let ok = |v: f64| v.is_finite() && (0.0..=1000.0).contains(&v);
                    if !(ok(d) && ok(jitter_ms) && ok(stall_ms) && ok(stall_every_s))
                        || jitter_ms > d
                    {
                        return Err(Failure::input(
                            "--delay-ms, --jitter-ms, --stall-ms, --stall-every-s: 0 to 1000, the jitter at most the delay",
                        ));
                    }
                    let ms = |v: f64| std::time::Duration::from_secs_f64(v * 1e-3);
                    links.push(zenoh(Some(kairos_net::relay::Delay {
                        delay: ms(d),
                        jitter: ms(jitter_ms),
                        stall_every: std::time::Duration::from_secs_f64(stall_every_s),
                        stall: if stall_every_s > 0.0 {
                            ms(stall_ms)
                        } else {
                            ms(0.0)
                        },
                    }))?);
                }
            }
            #[cfg(not(feature = "zenoh"))]
            TransportArg::Zenoh => {
                return Err(Failure::input(
                    "--transport zenoh: this build of kairos has no network transport (built without the cargo feature `zenoh`)",
                ));
            }
        }
    }
    if delay_ms.is_some() && !transports.contains(&TransportArg::Zenoh) {
        return Err(Failure::input(
            "--delay-ms relays zenoh: add --transport zenoh",
        ));
    }
    #[cfg(not(feature = "zenoh"))]
    let _ = (jitter_ms, stall_every_s, stall_ms, lease_ms);
    Ok(links)
}
