#!/usr/bin/env python3
"""The optimiser's anytime curve: the gap (makespan - proven bound) / makespan against time,
one line per cell, from the CSV of `cargo run --profile bench --example optimiser_suite --
anytime 20` (docs/optimiser.md).

    python3 examples/analysis/plot_anytime.py docs/figures/anytime.csv --out docs/figures/anytime.png
"""
import argparse

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import pandas as pd  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("csv")
    ap.add_argument("--out", required=True)
    ap.add_argument("--limit", type=float, default=10.0, help="the budget [s]")
    args = ap.parse_args()
    df = pd.read_csv(args.csv)
    fig, ax = plt.subplots(figsize=(7, 4))
    for cell, g in df.groupby("cell"):
        g = g.sort_values("seconds")
        # a step curve held to the end of the budget
        t = list(g["seconds"]) + [args.limit]
        gap = list(100 * g["gap"]) + [100 * g["gap"].iloc[-1]]
        ax.step(t, gap, where="post", lw=1, alpha=0.8)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("gap (makespan - proven bound) / makespan [%]")
    ax.set_title(f"Optimiser, 8 arms x 3 tasks: {df['cell'].nunique()} seeded cells")
    ax.set_xlim(0, args.limit)
    ax.set_ylim(bottom=0)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.out, dpi=120)


if __name__ == "__main__":
    main()
