"""kairos from Python: scenarios, schedules, runs, sweeps and logs.

Every value is the ``kairos`` command's, bit for bit — the same library calls behind a thin
extension module (``kairos._kairos``): a run's trajectories equal its ``--csv`` files, its
summary the ``--summary`` JSON, a schedule ``kairos schedule --json``.

>>> import kairos
>>> sc = kairos.load("scenarios/cell/handover.toml")
>>> sch = sc.schedule()
>>> run = sc.run()
>>> run.trajectory("left")["x"][-1]          # doctest: +SKIP

Runs, sweeps and scheduling release the interpreter; Ctrl-C stops a run at the next tick
(its log finished as interrupted) and raises ``KeyboardInterrupt``.
"""

from __future__ import annotations

import json
import os
import sys
from typing import Any, Dict, List, Optional, Union

import numpy as np

from . import _kairos
from ._kairos import (
    ArrivalError,
    KairosError,
    LogError,
    RunError,
    ScenarioError,
    ScheduleError,
    SweepError,
)

__all__ = [
    "ArrivalError",
    "KairosError",
    "Log",
    "LogError",
    "Run",
    "RunError",
    "Scenario",
    "ScenarioError",
    "Schedule",
    "ScheduleError",
    "SweepError",
    "load",
    "read_log",
    "sweep",
    "__version__",
]

__version__: str = _kairos.version()

PathLike = Union[str, "os.PathLike[str]"]

PLANTS = ("exact", "rapier")
COUPLINGS = ("sampled", "continuous")


def _pandas():
    try:
        import pandas
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "this needs pandas: pip install pandas (or pip install './python[pandas]')"
        ) from e
    return pandas


class Schedule:
    """A cell's schedule, as ``kairos schedule --json`` writes it.

    ``tasks`` holds one dict per task: ``arm``, ``task`` (from 1), ``goal``, ``start``,
    ``t_f``, ``arrival``, ``min_t_f``, ``predicted_clearance`` [s, m].
    """

    def __init__(self, text: str):
        self.json: str = text
        """The JSON text, exactly as ``kairos schedule --json`` writes it (less its final newline)."""
        self.record: Dict[str, Any] = json.loads(text)
        """The JSON, parsed."""

    @property
    def makespan(self) -> float:
        """When the last arm arrives [s]."""
        return self.record["makespan"]

    @property
    def lower_bound(self) -> float:
        """A proven lower bound of any schedule's makespan [s]."""
        return self.record["lower_bound"]

    @property
    def sequential_makespan(self) -> float:
        """The makespan of the same tasks one at a time [s]."""
        return self.record["sequential_makespan"]

    @property
    def predicted_min_clearance(self) -> float:
        """The smallest clearance the certification predicts [m]."""
        return self.record["predicted_min_clearance"]

    @property
    def tasks(self) -> List[Dict[str, Any]]:
        """Every task's timing, arm by arm."""
        return self.record["tasks"]

    def to_pandas(self):
        """The tasks as a pandas DataFrame (one row per task; ``goal`` as ``goal_x, goal_y``)."""
        pd = _pandas()
        rows = []
        for t in self.tasks:
            row = {k: v for k, v in t.items() if k != "goal"}
            row["goal_x"], row["goal_y"] = t["goal"]
            rows.append(row)
        return pd.DataFrame(rows)

    def __repr__(self) -> str:
        return (
            f"Schedule(makespan={self.makespan}, lower_bound={self.lower_bound}, "
            f"tasks={len(self.tasks)})"
        )


class Run:
    """A finished run: its summary, its verdict and every arm's trajectory."""

    def __init__(self, inner: _kairos.Run):
        self._inner = inner
        self.summary: Dict[str, Any] = json.loads(inner.summary_json)
        """The summary, equal to ``kairos run --summary`` of the same run."""

    @property
    def summary_json(self) -> str:
        """The summary as ``kairos run --summary`` writes it (less its final newline)."""
        return self._inner.summary_json

    @property
    def code(self) -> int:
        """The command's exit code for this run: 0 done, 4 an arrival missed, 5 a limit broken, 3 a fault."""
        return self._inner.code

    @property
    def ok(self) -> bool:
        """Whether the run is done without a failure (exit code 0)."""
        return self._inner.code == 0

    @property
    def verdict(self) -> str:
        """``done``, or what failed, in the command's words."""
        return self._inner.verdict

    @property
    def log_path(self) -> Optional[str]:
        """The MCAP log written, if ``log=`` was given."""
        return self._inner.log_path

    @property
    def arms(self) -> List[str]:
        """The arms' names, scenario order."""
        return self._inner.arms

    def trajectory(self, arm: str) -> Dict[str, np.ndarray]:
        """One arm's trajectory, one row per tick, as its ``--csv`` file holds it.

        Keys: ``t``, ``x``, ``y``, ``vx``, ``vy``, ``xi``, ``s`` (1-D) and ``q``, ``qd``,
        ``tau`` (ticks × joints) [s, m, m/s, rad, rad/s, N m].
        """
        columns, table = self._table(arm)
        out: Dict[str, np.ndarray] = {}
        for name in ("t", "x", "y", "vx", "vy", "xi", "s"):
            out[name] = table[:, columns.index(name)].copy()
        for prefix in ("q", "qd", "tau"):
            idx = [i for i, c in enumerate(columns) if c.rstrip("0123456789") == prefix]
            out[prefix] = table[:, idx].copy()
        return out

    def to_pandas(self, arm: str):
        """One arm's trajectory as a pandas DataFrame, its columns named as the ``--csv``
        file's header (``t, x, y, vx, vy, q1…, qd1…, tau1…, xi, s``)."""
        pd = _pandas()
        columns, table = self._table(arm)
        return pd.DataFrame(table.copy(), columns=columns)

    def _table(self, arm: str):
        """The ``--csv`` header and the rows (a read-only view of the run's buffer)."""
        columns, data = self._inner.trajectory_raw(arm)
        return columns, np.frombuffer(data, dtype="<f8").reshape(-1, len(columns))

    def __repr__(self) -> str:
        return f"Run(arms={self.arms}, verdict={self.verdict!r})"


class Scenario:
    """A scenario file, loaded and validated as ``kairos check`` does it."""

    def __init__(self, inner: _kairos.Scenario):
        self._inner = inner

    @classmethod
    def load(cls, path: PathLike) -> "Scenario":
        """Loads a scenario file; ``ScenarioError`` (with ``.line``, ``.column``, ``.field``) if it does not validate."""
        return cls(_kairos.Scenario.load(os.fspath(path)))

    @classmethod
    def from_toml(cls, text: str, name: str = "<string>") -> "Scenario":
        """Validates scenario text; ``name`` labels its errors as a file name would."""
        return cls(_kairos.Scenario.from_toml(text, name))

    @property
    def name(self) -> str:
        """The scenario's name."""
        return self._inner.name

    @property
    def path(self) -> str:
        """The file it came from (or the name it was given)."""
        return self._inner.path

    @property
    def arms(self) -> List[str]:
        """The arms' names, in the file's order."""
        return self._inner.arms

    @property
    def text(self) -> str:
        """The scenario's TOML text."""
        return self._inner.text

    @property
    def dt(self) -> float:
        """The control period [s]."""
        return self._inner.dt

    def schedule(self) -> Schedule:
        """Schedules the cell as ``kairos schedule`` does; ``ScheduleError`` if it cannot be."""
        return Schedule(self._inner.schedule_json())

    def run(
        self,
        plant: Optional[str] = None,
        coupling: Optional[str] = None,
        in_process: bool = True,
        log: Optional[PathLike] = None,
        *,
        force: bool = False,
        check: bool = True,
    ) -> Run:
        """Schedules and runs the cell as ``kairos run`` does.

        ``plant`` (``"exact"``, ``"rapier"``) and ``coupling`` (``"sampled"``,
        ``"continuous"``) override the file's; ``in_process=False`` runs each arm in its
        own process over iceoryx2 shared memory, lock-step (the arms are this interpreter
        running ``kairos._arm``); ``log`` writes the MCAP log there (a finished log is not
        replaced unless ``force``).

        With ``check`` (the default) a run that ends in a failure raises it, as the
        command exits non-zero: ``ArrivalError`` for a missed arrival (exit 4), ``RunError``
        otherwise (``.code`` the exit code); either has the run as ``.run``. With
        ``check=False`` the run is returned and ``run.code`` / ``run.verdict`` say it.
        """
        if plant is not None and plant not in PLANTS:
            raise ValueError(f"plant={plant!r}: must be one of {', '.join(map(repr, PLANTS))}")
        if coupling is not None and coupling not in COUPLINGS:
            raise ValueError(
                f"coupling={coupling!r}: must be one of {', '.join(map(repr, COUPLINGS))}"
            )
        command = [sys.executable, "-m", "kairos._arm"]
        inner = self._inner.run(
            plant=plant,
            coupling=coupling,
            in_process=bool(in_process),
            log=None if log is None else os.fspath(log),
            force=bool(force),
            arm_command=command,
        )
        run = Run(inner)
        if check and run.code != 0:
            kind = ArrivalError if run.code == 4 else RunError
            err = kind(run.verdict)
            err.code = run.code
            err.run = run
            raise err
        return run

    def __repr__(self) -> str:
        return f"Scenario({self.name!r}, arms={self.arms}, path={self.path!r})"


def load(path: PathLike) -> Scenario:
    """Loads and validates a scenario file (``Scenario.load``)."""
    return Scenario.load(path)


def sweep(
    path: PathLike,
    out: Optional[PathLike] = None,
    threads: Optional[int] = None,
    resume: bool = False,
):
    """Runs a sweep file as ``kairos sweep FILE --out OUT --threads N`` does and returns its
    ``results.csv`` as a pandas DataFrame (one row per variant, by index).

    ``out`` defaults to ``sweeps/<name>``, ``threads`` to every core; ``resume`` keeps the
    rows the directory holds and runs the rest.
    """
    pd = _pandas()
    directory = _kairos.sweep(
        os.fspath(path),
        None if out is None else os.fspath(out),
        threads,
        bool(resume),
    )
    return pd.read_csv(os.path.join(directory, "results.csv"))


class Log(dict):
    """A run log read back: per topic, a dict of numpy arrays — ``log_time`` [ns] and every
    field of its messages (lists as columns: ``q`` is ticks × joints; absent values NaN;
    text and nested values as object arrays). ``metadata`` holds the log's ``run`` and
    ``results`` metadata (``results["summary"]`` is the run's summary JSON)."""

    metadata: Dict[str, Dict[str, str]]


def _column(values: List[Any]) -> np.ndarray:
    if all(isinstance(v, bool) for v in values):
        return np.array(values, dtype=bool)
    if all(isinstance(v, int) and not isinstance(v, bool) for v in values):
        return np.array(values, dtype=np.int64)
    if all(v is None or isinstance(v, (int, float)) for v in values):
        return np.array([np.nan if v is None else v for v in values], dtype=np.float64)
    lists = [v for v in values if v is not None]
    if lists and all(isinstance(v, list) for v in lists):
        width = len(lists[0])
        flat = all(
            len(v) == width and all(isinstance(x, (int, float)) for x in v) for v in lists
        )
        if flat:
            rows = [[np.nan] * width if v is None else v for v in values]
            return np.array(rows, dtype=np.float64).reshape(len(values), width)
    column = np.empty(len(values), dtype=object)
    column[:] = values
    return column


def read_log(path: PathLike) -> Log:
    """Reads an MCAP run log with kairos's own reader; ``LogError`` for a file that is not
    a complete, undamaged kairos log (a truncated or running one: ``kairos log recover``
    first)."""
    topics, metadata = _kairos.read_log(os.fspath(path))
    log = Log()
    for topic, times, records in topics:
        messages = json.loads(records)
        columns: Dict[str, np.ndarray] = {"log_time": np.array(times, dtype=np.uint64)}
        if messages and all(isinstance(m, dict) for m in messages):
            keys: List[str] = []
            for m in messages:
                keys.extend(k for k in m if k not in keys)
            for k in keys:
                columns[k] = _column([m.get(k) for m in messages])
        else:
            columns["value"] = _column(messages)
        log[topic] = columns
    log.metadata = {name: dict(pairs) for name, pairs in metadata}
    return log
