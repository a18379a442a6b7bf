#!/usr/bin/env python3
"""Stalled against learning evolutions, generation by generation.

    python3 scripts/studies/stalls.py OUT.png [--title TEXT] RUN_DIR [RUN_DIR ...]

Reads each `gpuevo evolve` folder's results.json (test P of every
evolution's champion) and generations.csv (the best individual of every
generation on that generation's training runs), calls an evolution
stalled when its champion's test P is below 0.3, and prints, for the
stalled and the learning evolutions, the mean of the best individual's
share passed within 6 m, share ended within 6 m, I/H and mean
concentration at a few generations; OUT.png plots the same over every
generation (mean over evolutions, band: 25-75%). Needs numpy, pandas and
matplotlib.
"""
import json
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402


def load(dirs):
    frames = []
    for d in dirs:
        res = json.load(open(f"{d}/results.json"))
        p = {e["evolution"]: e["test_random"]["p_within_6m"] for e in res["evolutions"]}
        g = pd.read_csv(f"{d}/generations.csv")
        g["run"] = d
        g["test_p"] = g.evolution.map(p)
        frames.append(g)
    g = pd.concat(frames)
    g["stalled"] = g.test_p < 0.3
    return g


COLS = [
    ("best_p_passed", "share passed within 6 m"),
    ("best_p_within_6m", "share ended within 6 m"),
    ("best_mi_norm", "I/H"),
    ("best_c_mean", "mean concentration c"),
]


def main():
    out, dirs = sys.argv[1], sys.argv[2:]
    title = None
    if dirs[:1] == ["--title"]:
        title, dirs = dirs[1], dirs[2:]
    g = load(dirs)
    n = g.groupby(["run", "evolution"]).stalled.first()
    print(f"{len(n)} evolutions: {int(n.sum())} stalled (test P < 0.3), {int((~n).sum())} learning\n")
    gens = [0, 10, 25, 50, 100, 200, 300, int(g.generation.max())]
    print("| evolutions | generation | " + " | ".join(c[1] for c in COLS) + " |")
    print("|---|---|" + "---|" * len(COLS))
    for stalled, name in ((True, "stalled"), (False, "learning")):
        s = g[g.stalled == stalled]
        for k in gens:
            row = s[s.generation == k]
            vals = " | ".join(f"{row[c].mean():.3f}" for c, _ in COLS)
            print(f"| {name} | {k} | {vals} |")
    fig, axes = plt.subplots(1, len(COLS), figsize=(4.2 * len(COLS), 3.6))
    for ax, (c, label) in zip(axes, COLS):
        for stalled, name, col in ((True, "stalled (test P < 0.3)", "tab:red"), (False, "learning", "tab:blue")):
            s = g[g.stalled == stalled]
            if s.empty:
                continue
            # smooth over 10 generations: each generation's best is measured on 6 runs
            q = s.groupby("generation")[c]
            m = q.mean().rolling(10, min_periods=1).mean()
            lo = q.quantile(0.25).rolling(10, min_periods=1).mean()
            hi = q.quantile(0.75).rolling(10, min_periods=1).mean()
            ax.plot(m.index, m.values, color=col, label=name)
            ax.fill_between(m.index, lo.values, hi.values, color=col, alpha=0.2)
        ax.set_xlabel("generation")
        ax.set_title(label, fontsize=10)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("best individual of the generation\n(its 6 training runs; 10-generation mean)")
    axes[0].legend(fontsize=8)
    names = ", ".join(sorted(set(d.rstrip("/").split("/")[-1] for d in dirs)))
    fig.suptitle(f"{title or names}: {len(n)} evolutions", fontsize=9)
    fig.tight_layout()
    fig.savefig(out, dpi=90)
    print(f"\nwrote {out}")


if __name__ == "__main__":
    main()
