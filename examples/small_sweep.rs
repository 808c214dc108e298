//! Run a small sweep from code — the paper's case 1 over three motion durations `t_f` —
//! on a rayon pool, then read its deterministic result table back.
//!
//! `cargo run --example small_sweep [OUT_DIR]` (default: a fresh directory under the
//! system's temporary directory).

use kairos::prelude::*;
use kairos::sweep::{Options, output};
use std::path::PathBuf;
use std::sync::atomic::AtomicUsize;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let out = std::env::args().nth(1).map_or_else(
        || std::env::temp_dir().join(format!("kairos-small-sweep-{}", std::process::id())),
        PathBuf::from,
    );
    std::fs::create_dir_all(&out)?;
    let base = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/paper/case1.toml");
    let file = out.join("sweep.toml");
    std::fs::write(
        &file,
        format!(
            "name = \"case1-tf\"\nbase = {:?}\n\n[[axes]]\npath = \"duration\"\nvalues = [6.0]\n\n\
             [[axes]]\npath = \"arms[0].tasks[0].t_f\"\nvalues = [2.0, 3.0, 4.0]\n",
            base.display().to_string()
        ),
    )?;
    let sweep = Sweep::load(&file)?;
    let results = out.join("results");
    let stop = AtomicUsize::new(0);
    let finished = run_sweep(
        &sweep,
        &results,
        Options {
            threads: 2,
            shard: None,
            resume: false,
            logs: false,
        },
        &stop,
        &|row: &Row| eprintln!("variant {} done: {:?}", row.index, row.status),
    )?;
    println!(
        "{} of {} variants done in {}",
        finished.done,
        finished.total,
        results.display()
    );
    // The table, sorted by variant index: the same bytes on any machine, any thread count.
    let table = std::fs::read_to_string(results.join(output::TABLE))?;
    let mut lines = table.lines();
    let header: Vec<&str> = lines.next().unwrap_or_default().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name);
    let (tf, error) = (
        column("arms[0].tasks[0].t_f").ok_or("no t_f column")?,
        column("arrival_error").ok_or("no arrival_error column")?,
    );
    for line in lines {
        let cells: Vec<&str> = line.split(',').collect();
        println!(
            "t_f = {} s: largest arrival error {} m",
            cells[tf], cells[error]
        );
    }
    Ok(())
}
