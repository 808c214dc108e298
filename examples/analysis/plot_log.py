#!/usr/bin/env python3
"""Fig. 5 (b, c) of every arm, from a kairos run log, with pandas and matplotlib.

    python3 examples/analysis/plot_log.py LOG.mcap [--out speed.png]

Reads the per-tick topics `/arm/<name>/state` (CDR, ROS 2 `.msg` schema) with the
reference readers (`mcap`, `mcap-ros2-support`) into one pandas DataFrame, plots every
arm's end-effector speed |v| and its sum of squared joint speeds over simulated time, and
checks the figure against the run's own summary (the log's `results` metadata): each
arm's fastest end-effector speed must equal the largest `peak_speed` of its tasks.

Needs `pip install mcap mcap-ros2-support pandas matplotlib` (see .ci/run).
"""

import argparse
import json
import math
import sys

import matplotlib

matplotlib.use("Agg")  # files only, no display
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402
from mcap.reader import make_reader  # noqa: E402
from mcap_ros2.decoder import DecoderFactory  # noqa: E402


def load_states(path):
    """Every `/arm/<name>/state` message as one row (arm, t, |v|, sum of qd^2), and the
    run's summary."""
    rows = []
    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        topics = [
            c.topic
            for c in reader.get_summary().channels.values()
            if c.topic.startswith("/arm/") and c.topic.endswith("/state")
        ]
        for _schema, channel, _message, state in reader.iter_decoded_messages(topics=topics):
            rows.append(
                {
                    "arm": channel.topic.split("/")[2],
                    "t": state.t,
                    "speed": math.hypot(state.xd[0], state.xd[1]),
                    "qd2": sum(v * v for v in state.qd),
                }
            )
        summary = json.loads(_metadata(reader)["summary"])
    return pd.DataFrame(rows), summary


def _metadata(reader):
    for record in reader.iter_metadata():
        if record.name == "results":
            return record.metadata
    raise SystemExit("plot_log: the log has no `results` metadata (an unfinished run?)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("log")
    parser.add_argument("--out", default="speed.png")
    args = parser.parse_args()

    states, summary = load_states(args.log)
    if states.empty:
        raise SystemExit(f"plot_log: {args.log}: no /arm/<name>/state messages")

    fig, (top, bottom) = plt.subplots(2, 1, figsize=(10, 7), sharex=True)
    for arm, rows in states.groupby("arm", sort=False):
        top.plot(rows["t"], rows["speed"], label=arm)
        bottom.plot(rows["t"], rows["qd2"], label=arm)
    top.set_title(f"{summary['scenario']}: end-effector speed")
    top.set_ylabel("|v| [m/s]")
    bottom.set_title("sum of squared joint velocities")
    bottom.set_ylabel("Σ (dq/dt)² [rad²/s²]")
    bottom.set_xlabel("t [s]")
    for ax in (top, bottom):
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right")
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)

    # The figure's data against the run's own summary.
    peaks = states.groupby("arm")["speed"].max()
    failed = False
    for arm in summary["arms"]:
        expected = max((t["peak_speed"] for t in arm["tasks"]), default=0.0)
        got = peaks[arm["name"]]
        ok = math.isclose(got, expected, rel_tol=1e-12, abs_tol=1e-12)
        failed |= not ok
        print(f"{arm['name']}: peak speed {got:.6f} m/s (summary {expected:.6f}){'' if ok else '  MISMATCH'}")
    print(f"figure: {args.out}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
