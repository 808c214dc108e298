"""examples/python/ run as a user runs them (from the repository) and write their figures."""

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def run(script, *args):
    p = subprocess.run([sys.executable, f"examples/python/{script}", *map(str, args)],
                       cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_fig5(tmp_path):
    out = run("fig5.py", tmp_path / "fig5.png")
    assert (tmp_path / "fig5.png").stat().st_size > 0
    # the paper's exact arrival: the end effector at its goal at t_f to ~1e-14 m
    error = float(out.split("arrival error [m]:")[1])
    assert error < 1e-12


def test_gantt(tmp_path):
    out = run("gantt.py", tmp_path / "gantt.png")
    assert (tmp_path / "gantt.png").stat().st_size > 0
    assert out.count("\n") == 1 + 12  # the header and the four arms' three tasks


def test_sweep_table(tmp_path):
    run("sweep_table.py", tmp_path / "sweep")
    assert (tmp_path / "sweep" / "arrival-error.png").stat().st_size > 0
