#!/usr/bin/env python3
"""The cost of driving kairos from Python: a Python loop of N paper-case runs
(`Scenario.run()`, each scheduled, run in-process, its summary and trajectories kept)
against the same runs from Rust (`cargo run --release --example python_peer_runs`),
measured in one invocation, alternated, best of R each. Dev-only, not part of .ci/run:

    pip install ./python && python3 benches/python/loop.py [--runs 100] [--repeats 3]

(`pip install ./python` builds the wheel in release, as the example is built.)"""

import argparse
import subprocess
import time
from pathlib import Path

import kairos

ROOT = Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--scenario", default="scenarios/paper/case1.toml")
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=3)
    a = ap.parse_args()
    subprocess.run(["cargo", "build", "--release", "--example", "python_peer_runs"],
                   cwd=ROOT, check=True, capture_output=True)
    exe = ROOT / "target/release/examples/python_peer_runs"
    sc = kairos.load(ROOT / a.scenario)
    py, rust = [], []
    for _ in range(a.repeats):
        start = time.perf_counter()
        for _ in range(a.runs):
            run = sc.run()
            for arm in run.arms:
                run.trajectory(arm)
        py.append((time.perf_counter() - start) / a.runs)
        out = subprocess.run([exe, ROOT / a.scenario, str(a.runs)], capture_output=True,
                             text=True, check=True).stdout
        rust.append(float(out.split()[0]))
    p, r = min(py), min(rust)
    print(f"| {a.runs} runs of {a.scenario}, best of {a.repeats} | per run |")
    print("| --- | --- |")
    print(f"| Rust loop (`python_peer_runs`, release) | {r * 1e3:.2f} ms |")
    print(f"| Python loop (`Scenario.run()` + `trajectory()` per arm) | {p * 1e3:.2f} ms |")
    print(f"| ratio Python / Rust (target ≤ 1.1) | **{p / r:.3f}×** |")


if __name__ == "__main__":
    main()
