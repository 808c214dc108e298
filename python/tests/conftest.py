"""Shared fixtures: the repository, and the `kairos` command the module is compared with."""

import os
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _kairos_bin() -> str:
    given = os.environ.get("KAIROS_BIN")
    if given:
        return given
    for profile in ("debug", "release"):
        p = ROOT / "target" / profile / "kairos"
        if p.exists():
            return str(p)
    found = shutil.which("kairos")
    if found:
        return found
    pytest.exit("no kairos binary: build it (cargo build) or set KAIROS_BIN", returncode=2)


@pytest.fixture(scope="session")
def root() -> Path:
    return ROOT


@pytest.fixture(scope="session")
def cli():
    """Runs the `kairos` command in the repository; returns the finished process."""
    exe = _kairos_bin()

    def run(*args, check=True):
        p = subprocess.run(
            [exe, *map(str, args)], cwd=ROOT, capture_output=True, text=True, timeout=600
        )
        if check and p.returncode != 0:
            raise AssertionError(f"kairos {' '.join(map(str, args))}: exit {p.returncode}\n{p.stderr}")
        return p

    return run
