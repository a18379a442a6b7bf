"""Vector-env step throughput from Python with a numpy policy, beside
`gpuevo bench --backend cpu` at the same batch, in the same run.

    python examples/python/gym_bench.py [--envs 4096] [--steps 2400] [--bin target/release/gpuevo]

The policy is a linear map of the observation through tanh (numpy, one
matrix product per step); the env is `gpuevo/PlumeNav-v0` made with
make_vec(..., vectorization_mode="vector_entry_point"). Prints one Markdown
table: env steps/s, robot-steps/s, and gpuevo bench's robot-steps/s (the
CPU fast path with the CTRNN, 2400 steps) for the same number of robots.
"""

import argparse
import json
import os
import subprocess
import time

import gymnasium
import numpy as np

import gpuevo  # noqa: F401


def env_rate(n, steps, threads):
    env = gymnasium.make_vec("gpuevo/PlumeNav-v0", num_envs=n,
                             vectorization_mode="vector_entry_point", threads=threads)
    w = np.random.default_rng(0).standard_normal((4, 4)).astype(np.float32)
    obs, _ = env.reset(seed=1)
    t = time.perf_counter()
    for _ in range(steps):
        obs, r, term, trunc, info = env.step(np.tanh(np.clip(obs, -10, 10) @ w))
    return n * steps / (time.perf_counter() - t)


def bench_rate(bin_, n):
    p = subprocess.run([bin_, "bench", "--backend", "cpu", "--batches", f"{n},{n}", "--json", "-q"],
                       capture_output=True, text=True, check=True)
    rows = [r for r in json.loads(p.stdout) if r["backend"] == "cpu"]
    return max(r["robot_steps_per_s"] for r in rows)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--envs", type=int, default=4096)
    ap.add_argument("--steps", type=int, default=2400)
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument("--bin", default=os.environ.get("GPUEVO_BIN", "target/release/gpuevo"))
    a = ap.parse_args()
    env = env_rate(a.envs, a.steps, a.threads)
    cli = bench_rate(a.bin, a.envs)
    env2 = env_rate(a.envs, a.steps, a.threads)
    best = max(env, env2)
    print("| num_envs | env steps/s | vector env (M robot-steps/s) | gpuevo bench --backend cpu (M robot-steps/s) | ratio |")
    print("|---|---|---|---|---|")
    print(f"| {a.envs} | {best / a.envs:.0f} | {best / 1e6:.1f} (runs: {env / 1e6:.1f}, {env2 / 1e6:.1f}) "
          f"| {cli / 1e6:.1f} | {best / cli:.0%} |")


if __name__ == "__main__":
    main()
