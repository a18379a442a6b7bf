#!/usr/bin/env python3
"""The two tables of docs/PERFORMANCE.md, "The opt-in fused path", from
the rows `scripts/fma-study/run.sh GPUEVO_BIN OUT` wrote.

    python3 scripts/fma-study/analyse.py OUT

Rows: `EVOLVED_ON PRESET CHAMPION.json EVALUATED_ON {gpuevo eval --json}`.
Genomes are told apart by their genes (overlapping master seeds share
evolutions). Table 1, the same controllers under both arithmetics: the
paired difference over distinct genomes (paired t test). Table 2,
evolutions under each arithmetic, their champions on their own backend:
low's unit is the evolution (they are independent), high's the
archipelago (its run folder: the mean of its islands' champions); Welch's
t test. Needs numpy and scipy.
"""
import hashlib
import json
import os
import sys

import numpy as np
from scipy import stats


def load(path):
    rows = {}
    with open(path) as f:
        for line in f:
            parts = line.split(" ", 4)
            if len(parts) < 5:
                continue
            evolved, preset, genome, backend, js = parts
            with open(genome) as g:
                genes = json.load(g)["genes"]
            h = hashlib.sha1(json.dumps(genes).encode()).hexdigest()
            key = (evolved, preset, h)
            rows.setdefault(key, {"group": os.path.dirname(genome)})[backend] = json.loads(js)
    return rows


def mean_se(x):
    return x.mean(), x.std(ddof=1) / np.sqrt(len(x))


def paired(rows):
    print("| champions | genomes | P: cpu / cpu-fma | paired difference | d_T (m): cpu / cpu-fma | paired difference | paired t p (P, d_T) |")
    print("|---|---|---|---|---|---|---|")
    for preset in ["low", "high"]:
        for evolved in ["cpu", "cpu-fma"]:
            ks = [k for k, v in rows.items() if k[:2] == (evolved, preset) and "cpu" in v and "cpu-fma" in v]
            if len(ks) < 2:
                continue
            cells = []
            ps = []
            for q in ["p_within_6m", "d_T_mean"]:
                a = np.array([rows[k]["cpu"][q] for k in ks])
                c = np.array([rows[k]["cpu-fma"][q] for k in ks])
                d, se = mean_se(c - a)
                cells += [f"{a.mean():.4f} / {c.mean():.4f}", f"{d:+.4f} +- {se:.4f}"]
                ps.append(stats.ttest_rel(c, a).pvalue if np.any(c != a) else 1.0)
            print(f"| {preset}, evolved on {evolved} | {len(ks)} | " + " | ".join(cells) + f" | {ps[0]:.2f}, {ps[1]:.2f} |")


def units(rows, preset, backend, q):
    own = [(v["group"], v[backend][q]) for k, v in rows.items() if k[:2] == (backend, preset) and backend in v]
    if preset == "low":
        return np.array([x for _, x in own])
    groups = {}
    for g, x in own:
        groups.setdefault(g, []).append(x)
    return np.array([np.mean(v) for v in groups.values()])


def evolutions(rows):
    print()
    print("| preset | unit, n per backend | quantity | cpu | cpu-fma | difference | Welch p |")
    print("|---|---|---|---|---|---|---|")
    for preset, unit in [("low", "evolution"), ("high", "archipelago")]:
        for q in ["p_within_6m", "d_T_mean", "cost_mean"]:
            a, c = units(rows, preset, "cpu", q), units(rows, preset, "cpu-fma", q)
            if len(a) < 2 or len(c) < 2:
                continue
            se = np.sqrt(a.var(ddof=1) / len(a) + c.var(ddof=1) / len(c))
            p = stats.ttest_ind(a, c, equal_var=False).pvalue
            print(f"| {preset} | {unit}, {len(a)}/{len(c)} | {q} | {a.mean():.3f} | {c.mean():.3f} | {c.mean() - a.mean():+.3f} +- {se:.3f} | {p:.2f} |")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    rows = load(os.path.join(sys.argv[1], "rows.txt"))
    paired(rows)
    evolutions(rows)


if __name__ == "__main__":
    main()
