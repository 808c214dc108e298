//! The shipped sweep files load with the variants they promise; `[cells]` draws the
//! generator's cells from the sweep's seed, and refuses bad parameters as located lines.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use kairos_random::{CellParams, cells};
use kairos_sweep::Sweep;
use kairos_sweep::cells::cell_seed;
use std::path::{Path, PathBuf};

fn sweeps_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../scenarios/sweeps")
}

#[test]
fn every_shipped_sweep_loads_with_its_variants() {
    let expected = [
        ("paper-tf-beta.toml", 120),
        ("coupling-dt.toml", 10),
        ("case3-zeta-alpha.toml", 20),
        ("cells-1000.toml", 1000),
        ("cells-plant.toml", 200),
        ("soak-10000.toml", 10_000),
    ];
    let mut shipped: Vec<String> = std::fs::read_dir(sweeps_dir())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    shipped.sort();
    let mut named: Vec<String> = expected.iter().map(|(n, _)| (*n).to_owned()).collect();
    named.sort();
    assert_eq!(shipped, named, "a shipped sweep without an expected count");
    for (name, variants) in expected {
        let sweep = Sweep::load(&sweeps_dir().join(name)).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(sweep.variants(), variants, "{name}");
    }
}

#[test]
fn cells_are_the_generators_from_the_sweep_seed() {
    let sweep = Sweep::load(&sweeps_dir().join("cells-plant.toml")).unwrap();
    assert_eq!(sweep.bases.len(), 100);
    let params = CellParams {
        arms: [2, 6],
        ..CellParams::default()
    };
    let mut arms = std::collections::BTreeSet::new();
    for (i, b) in sweep.bases.iter().enumerate() {
        assert_eq!(b.label, format!("cell-{i}"));
        assert_eq!(b.text, cells::cell(cell_seed(1, i as u64), &params));
        arms.insert(b.text.matches("[[arms]]").count());
    }
    assert_eq!(arms.into_iter().collect::<Vec<_>>(), vec![2, 3, 4, 5, 6]);
    // the plant axis on top: the cell outermost, the plant fastest
    let v = sweep.variant(3);
    assert_eq!(v.base.label, "cell-1");
    assert_eq!(v.values[0].as_str(), Some("rapier"));
    assert!(sweep.text(&v).unwrap().contains("plant = \"rapier\""));
}

/// The error `Sweep::load` gives for `text` written to a file `name` (under cargo's
/// per-target temporary directory, removed after).
fn load(name: &str, text: &str) -> String {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("kairos-sweep-files-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join(name);
    std::fs::write(&path, text).unwrap();
    let loaded = Sweep::load(&path);
    let _ = std::fs::remove_dir_all(&dir);
    match loaded {
        Ok(_) => panic!("{name}: loaded"),
        Err(e) => e.to_string(),
    }
}

#[test]
fn bad_cells_are_located_one_line_errors() {
    let cases = [
        (
            "count0",
            "[cells]\ncount = 0\n",
            "2:9",
            "cells.count: expected 1 to",
        ),
        (
            "arms",
            "[cells]\ncount = 5\narms = [4, 2]\n",
            "3:8",
            "cells.arms: expected [lo, hi] with 1 <= lo <= hi <= 64, got [4, 2]",
        ),
        (
            "tau",
            "[cells]\ncount = 5\ntau_max = [25.0, -1.0, 1.5]\n",
            "3:11",
            "cells.tau_max: expected finite limits > 0, got -1",
        ),
        (
            "chance",
            "[cells]\ncount = 5\nsync = 1.5\n",
            "3:8",
            "cells.sync: expected a probability in [0, 1], got 1.5",
        ),
        (
            "unknown",
            "[cells]\ncount = 5\narm = [2, 3]\n",
            "",
            "unknown",
        ),
        (
            "type",
            "[cells]\ncount = 5\nreach = 1.0\n",
            "",
            "cells.reach",
        ),
        (
            "both",
            "base = \"x.toml\"\n[cells]\ncount = 5\n",
            "",
            "give base or [cells], not both",
        ),
        ("neither", "seed = 1\n", "", "base: missing required key"),
        (
            "axis",
            "[cells]\ncount = 2\n[[axes]]\npath = \"arms[0].nope\"\nvalues = [1.0]\n",
            "",
            "unknown field path in cell-0",
        ),
    ];
    for (name, text, at, reason) in cases {
        let e = load(&format!("{name}.toml"), text);
        assert_eq!(e.lines().count(), 1, "{name}: {e}");
        assert!(e.contains(&format!("{name}.toml:{at}")), "{name}: {e}");
        assert!(e.contains(reason), "{name}: {e}");
    }
}
