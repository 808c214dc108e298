"""Bad input is a Python exception naming what is wrong — never a crash of the interpreter;
Ctrl-C stops a run with its outputs finished."""

import json
import os
import signal
import threading
from pathlib import Path

import pytest

import kairos

ROOT = Path(__file__).resolve().parents[2]


def test_a_broken_scenario_names_its_line_and_column(tmp_path):
    text = (ROOT / "scenarios/paper/case1.toml").read_text()
    assert "beta = 0.5" in text
    broken = tmp_path / "broken.toml"
    broken.write_text(text.replace("beta = 0.5", "beta = 1.2"))
    with pytest.raises(kairos.ScenarioError) as e:
        kairos.load(broken)
    err = e.value
    line = next(i + 1 for i, l in enumerate(broken.read_text().splitlines()) if "beta = 1.2" in l)
    assert (err.path, err.line) == (str(broken), line)
    assert err.column >= 1 and "beta" in err.field and err.reason
    # the command's one-line message is the exception's text
    assert str(err).startswith(f"{broken}:{line}:{err.column}: ")
    assert isinstance(err, kairos.KairosError)


def test_from_toml_names_the_label_it_was_given():
    with pytest.raises(kairos.ScenarioError) as e:
        kairos.Scenario.from_toml("name = 3\n", name="mine.toml")
    assert e.value.path == "mine.toml" and e.value.line == 1


def test_a_missing_file_is_a_scenario_error(tmp_path):
    with pytest.raises(kairos.ScenarioError) as e:
        kairos.load(tmp_path / "nope.toml")
    assert str(tmp_path / "nope.toml") in str(e.value)


def test_bad_keywords_name_the_choices():
    sc = kairos.load(ROOT / "scenarios/paper/case1.toml")
    with pytest.raises(ValueError, match=r"plant='x': must be one of 'exact', 'rapier'"):
        sc.run(plant="x")
    with pytest.raises(ValueError, match=r"coupling='y': must be one of 'sampled', 'continuous'"):
        sc.run(coupling="y")
    with pytest.raises(ValueError, match="continuous coupling"):
        sc.run(plant="rapier", coupling="continuous")


def test_an_infeasible_cell_is_a_schedule_error():
    sc = kairos.load(ROOT / "scenarios/cell/infeasible.toml")
    with pytest.raises(kairos.ScheduleError) as e:
        sc.schedule()
    assert "infeasible.toml" in str(e.value)
    with pytest.raises(kairos.ScheduleError):
        sc.run()


def test_a_truncated_log_is_a_log_error(tmp_path):
    path = tmp_path / "run.mcap"
    kairos.load(ROOT / "scenarios/paper/case1.toml").run(log=path)
    data = path.read_bytes()
    cut = tmp_path / "cut.mcap"
    cut.write_bytes(data[: len(data) // 2])
    with pytest.raises(kairos.LogError) as e:
        kairos.read_log(cut)
    assert e.value.path == str(cut)
    with pytest.raises(kairos.LogError):
        kairos.read_log(tmp_path / "missing.mcap")


def fuzz_inputs():
    for d in ("fuzz/regressions", "fuzz/seeds"):
        for p in sorted((ROOT / d).rglob("*")):
            if p.is_file():
                yield p


@pytest.mark.parametrize("path", list(fuzz_inputs()), ids=lambda p: str(p.relative_to(ROOT)))
def test_fuzz_inputs_are_errors_not_crashes(path):
    try:
        kairos.read_log(path)
    except kairos.LogError:
        pass
    text = path.read_bytes().decode("utf-8", errors="replace")
    try:
        kairos.Scenario.from_toml(text, name=path.name)
    except kairos.ScenarioError:
        pass


def test_ctrl_c_stops_a_run_with_its_log_finished(tmp_path):
    text = (ROOT / "scenarios/paper/case1.toml").read_text()
    # long enough that the signal lands mid-run on any machine
    long = "\n".join(
        "duration = 600.0" if l.startswith("duration") else l for l in text.splitlines()
    )
    if "duration = 600.0" not in long:
        long = "duration = 600.0\n" + text
    sc = kairos.Scenario.from_toml(long, name="long.toml")
    path = tmp_path / "long.mcap"
    timer = threading.Timer(0.5, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt, match="interrupted at tick"):
            sc.run(log=path)
    finally:
        timer.cancel()
    # finished as interrupted, under its final name
    log = kairos.read_log(path)
    assert log.metadata["results"]["status"] == "interrupted"
    ticks = int(log.metadata["results"]["ticks"])
    assert 0 < ticks < 600_000
    assert json.loads(log.metadata["results"]["summary"])["ticks"] == ticks


def test_a_missed_arrival_is_an_arrival_error_as_the_command_exits_4(cli, tmp_path):
    text = (ROOT / "scenarios/paper/case1.toml").read_text()
    # a tolerance far below the ~1e-14 m the run reaches: the arrival counts as missed
    strict = text.replace("goal = [0.0, 1.5]", "goal = [0.0, 1.5]\narrival_tolerance = 1e-300", 1)
    assert strict != text
    path = tmp_path / "strict.toml"
    path.write_text(strict)
    p = cli("run", path, "--in-process", "--no-log", "--summary", tmp_path / "s.json", check=False)
    assert p.returncode == 4, p.stderr
    sc = kairos.load(path)
    with pytest.raises(kairos.ArrivalError) as e:
        sc.run()
    assert isinstance(e.value, kairos.RunError) and e.value.code == 4
    assert e.value.run.summary == json.loads((tmp_path / "s.json").read_text())
    assert str(e.value) == e.value.run.verdict and str(path) in str(e.value)
    run = sc.run(check=False)
    assert (run.code, run.ok) == (4, False)


def test_ctrl_c_stops_a_sweep_and_resume_finishes_it_as_the_command_would(cli, tmp_path):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(
        f'name = "many"\nbase = "{ROOT / "scenarios/paper/case1.toml"}"\nrepeats = 1500\n\n'
        '[[axes]]\npath = "arms[0].tasks[0].t_f"\nvalues = [2.0]\n'
    )
    out = tmp_path / "py"
    timer = threading.Timer(0.3, lambda: os.kill(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt, match="resume=True runs the rest"):
            kairos.sweep(sweep, out=out, threads=2)
    finally:
        timer.cancel()
    table = kairos.sweep(sweep, out=out, threads=2, resume=True)
    assert len(table) == 1500
    cli("sweep", sweep, "--out", tmp_path / "cli", "--threads", "2")
    assert (out / "results.csv").read_bytes() == (tmp_path / "cli" / "results.csv").read_bytes()
