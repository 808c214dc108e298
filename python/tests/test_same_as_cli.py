"""The module gives the command's values, bit for bit: trajectories (the `--csv` files),
summaries (`--summary`), schedules (`schedule --json`), sweep tables and logs."""

import csv
import json
import os

import numpy as np
import pytest

import kairos

PAPER = ["scenarios/paper/case1.toml", "scenarios/paper/case2.toml", "scenarios/paper/case3.toml"]
CELLS = [
    "scenarios/cell/handover.toml",
    "scenarios/cell/handover-late.toml",
    "scenarios/cell/crossing.toml",
    "scenarios/cell/four-arms.toml",
    "scenarios/cell/four-arms-pause.toml",
    "scenarios/cell/four-arms-pause-hold.toml",
]


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    header, body = rows[0], rows[1:]
    # the command writes each f64 in its shortest round-trip form: float() gives it back exactly
    return header, np.array([[float(v) for v in r] for r in body], dtype=np.float64)


def as_table(traj, header):
    cols = []
    for name in header:
        base = name.rstrip("0123456789")
        if base in ("q", "qd", "tau"):
            cols.append(traj[base][:, int(name[len(base):]) - 1])
        else:
            cols.append(traj[name])
    return np.column_stack(cols)


@pytest.mark.parametrize("scenario", PAPER + CELLS)
def test_a_run_is_the_commands_run(scenario, cli, root, tmp_path):
    cli("run", scenario, "--in-process", "--no-log", "--csv", tmp_path / "csv",
        "--summary", tmp_path / "summary.json")
    sc = kairos.load(root / scenario)
    run = sc.run(check=False)
    with open(tmp_path / "summary.json") as f:
        assert run.summary == json.load(f)
    assert (run.summary_json + "\n") == (tmp_path / "summary.json").read_text()
    assert run.code == 0 and run.ok and run.verdict == "done"
    for arm in sc.arms:
        header, expected = read_csv(tmp_path / "csv" / f"{arm}.csv")
        got = as_table(run.trajectory(arm), header)
        assert got.shape == expected.shape
        # exact: the same bits (NaN nowhere: the command writes none)
        assert np.array_equal(got.view(np.uint64), expected.view(np.uint64)), arm


def test_to_pandas_is_the_csv_file(cli, root, tmp_path):
    cli("run", "scenarios/paper/case3.toml", "--in-process", "--no-log", "--csv", tmp_path)
    run = kairos.load(root / "scenarios/paper/case3.toml").run()
    arm = run.arms[0]
    frame = run.to_pandas(arm)
    header, expected = read_csv(tmp_path / f"{arm}.csv")
    assert list(frame.columns) == header
    assert np.array_equal(frame.to_numpy(), expected)


@pytest.mark.parametrize("scenario", PAPER + CELLS)
def test_a_schedule_is_the_commands_schedule(scenario, cli, root, tmp_path):
    out = tmp_path / "schedule.json"
    cli("schedule", scenario, "--json", out)
    sch = kairos.load(root / scenario).schedule()
    assert sch.json + "\n" == out.read_text()
    expected = json.loads(out.read_text())
    assert sch.tasks == expected["tasks"]
    assert (sch.makespan, sch.lower_bound, sch.sequential_makespan) == (
        expected["makespan"], expected["lower_bound"], expected["sequential_makespan"])
    for t in sch.tasks:
        assert set(t) >= {"arm", "task", "start", "t_f", "arrival", "min_t_f", "predicted_clearance"}
        assert t["task"] >= 1


def test_the_plant_and_coupling_keywords_are_the_flags(cli, root, tmp_path):
    cli("run", "scenarios/paper/case1.toml", "--in-process", "--no-log", "--plant", "rapier",
        "--summary", tmp_path / "s.json", "--csv", tmp_path / "csv")
    run = kairos.load(root / "scenarios/paper/case1.toml").run(plant="rapier", check=False)
    assert run.summary == json.loads((tmp_path / "s.json").read_text())
    header, expected = read_csv(tmp_path / "csv" / f"{run.arms[0]}.csv")
    assert np.array_equal(as_table(run.trajectory(run.arms[0]), header), expected)
    cont = kairos.load(root / "scenarios/paper/case1.toml").run(coupling="continuous")
    assert cont.summary["coupling"] == "continuous"


def test_arm_processes_give_the_in_process_trajectories(cli, root, tmp_path):
    scenario = "scenarios/cell/handover.toml"
    cli("run", scenario, "--no-log", "--summary", tmp_path / "s.json")
    sc = kairos.load(root / scenario)
    multi = sc.run(in_process=False)
    local = sc.run()
    for arm in sc.arms:
        a, b = multi.trajectory(arm), local.trajectory(arm)
        for k in a:
            assert np.array_equal(a[k], b[k]), (arm, k)
    expected = json.loads((tmp_path / "s.json").read_text())
    # the runtime object holds this run's own measurements (latencies, pids)
    assert "runtime" in multi.summary
    drop = lambda s: {k: v for k, v in s.items() if k != "runtime"}
    assert drop(multi.summary) == drop(expected)


def test_the_log_holds_the_run(root, tmp_path):
    path = tmp_path / "run.mcap"
    sc = kairos.load(root / "scenarios/cell/handover.toml")
    run = sc.run(log=path)
    assert run.log_path == str(path)
    log = kairos.read_log(path)
    assert json.loads(log.metadata["results"]["summary"]) == run.summary
    for arm in sc.arms:
        state = log[f"/arm/{arm}/state"]
        traj = run.trajectory(arm)
        assert np.array_equal(state["q"], traj["q"])
        assert np.array_equal(state["t"], traj["t"])
        assert state["log_time"].dtype == np.uint64
        cmd = log[f"/arm/{arm}/command"]
        assert np.array_equal(cmd["tau"], traj["tau"])
        tbg = log[f"/arm/{arm}/tbg"]
        assert np.array_equal(tbg["xi"], traj["xi"])
    # a finished log is not replaced without force
    with pytest.raises(kairos.LogError):
        sc.run(log=path)
    sc.run(log=path, force=True)


def test_a_sweep_is_the_commands_sweep(cli, root, tmp_path):
    sweep = tmp_path / "sweep.toml"
    sweep.write_text(
        f'name = "tf"\nbase = "{root / "scenarios/paper/case1.toml"}"\n\n'
        '[[axes]]\npath = "arms[0].tasks[0].t_f"\nvalues = [2.0, 3.0, 4.0]\n'
    )
    cli("sweep", sweep, "--out", tmp_path / "cli", "--threads", "2")
    table = kairos.sweep(sweep, out=tmp_path / "py", threads=2)
    assert (tmp_path / "py" / "results.csv").read_bytes() == (
        tmp_path / "cli" / "results.csv").read_bytes()
    assert len(table) == 3
    assert list(table["arms[0].tasks[0].t_f"]) == [2.0, 3.0, 4.0]


def test_the_version_is_the_commands(cli):
    assert kairos.__version__ in cli("--version").stdout
