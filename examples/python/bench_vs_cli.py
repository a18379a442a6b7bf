"""Throughput of `Evaluator.evaluate` at 4096 genomes x 1 run against
`gpuevo bench --backend cpu` at batch 4096, in the same run (alternating,
3 measurements each, the median reported), as a Markdown row.

    python examples/python/bench_vs_cli.py [--bin target/release/gpuevo] [--cache DIR] [--reps 3]
"""

import argparse
import json
import os
import pathlib
import statistics
import subprocess
import time

import numpy as np

import gpuevo

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bin", default=str(ROOT / "target" / "release" / "gpuevo"))
    ap.add_argument("--cache", default=None)
    ap.add_argument("--batch", type=int, default=4096)
    ap.add_argument("--reps", type=int, default=3)
    a = ap.parse_args()
    ev = gpuevo.Evaluator(preset="low", backend="cpu", cache=a.cache)
    lo, hi = ev.bounds
    g = lo + (hi - lo) * np.random.default_rng(99).random((a.batch, ev.n_genes))
    ev.evaluate(g, runs=1)  # scenarios loaded, memory warm
    cli_args = [a.bin, "bench", "--backend", "cpu", "--json", "--batches", str(a.batch)]
    if a.cache:
        cli_args += ["--cache", a.cache]
    py, cli = [], []
    adapter = ev.adapter
    for _ in range(a.reps):
        out = subprocess.run(cli_args, capture_output=True, text=True, check=True).stdout
        row = next(r for r in json.loads(out) if r.get("backend") == "cpu" and r.get("bench") == "robot_steps")
        cli.append(row["robot_steps_per_s"])
        cli_adapter = row["adapter"]
        t0 = time.perf_counter()
        ev.evaluate(g, runs=1, scenario="train")
        secs = time.perf_counter() - t0
        py.append(a.batch * ev.steps / secs)
    p, c = statistics.median(py), statistics.median(cli)
    print(f"| batch | Python `Evaluator.evaluate` (M robot-steps/s) | `gpuevo bench --backend cpu` (M robot-steps/s) | Python / CLI | adapter |")
    print(f"|---|---|---|---|---|")
    print(f"| {a.batch} genomes x 1 run | {p / 1e6:.1f} | {c / 1e6:.1f} | {p / c:.3f} | {adapter}; CLI: {cli_adapter}; {os.cpu_count()} cores |")
    print(f"(all measurements: Python {[round(x / 1e6, 1) for x in py]}, CLI {[round(x / 1e6, 1) for x in cli]})")


if __name__ == "__main__":
    main()
