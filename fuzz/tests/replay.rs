//! Replays every committed seed and regression, and any local corpus, through the fuzz
//! bodies on stable, without libFuzzer: `cargo test --manifest-path fuzz/Cargo.toml --test replay`.

use std::path::Path;

fn replay(target: &str, body: fn(&[u8])) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut n = 0;
    for kind in ["seeds", "regressions", "corpus"] {
        let Ok(dir) = std::fs::read_dir(root.join(kind).join(target)) else {
            continue;
        };
        let mut files: Vec<_> = dir.filter_map(Result::ok).map(|e| e.path()).collect();
        files.sort();
        for f in files {
            let bytes = std::fs::read(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
            eprintln!("{}", f.display());
            body(&bytes);
            n += 1;
        }
    }
    assert!(n > 0, "no inputs for {target}");
}

#[test]
fn scenario_parse() {
    replay("scenario_parse", kairos_fuzz::scenario_parse);
}

#[test]
fn sweep_parse() {
    replay("sweep_parse", kairos_fuzz::sweep_parse);
}

#[test]
fn mcap_open() {
    replay("mcap_open", kairos_fuzz::mcap_open);
}

#[test]
fn mcap_recover() {
    replay("mcap_recover", kairos_fuzz::mcap_recover);
}
