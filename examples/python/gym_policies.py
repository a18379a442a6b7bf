"""The plume world as a Gymnasium vector env: a random policy and the
reference policies (an evolved CTRNN, the moth, the FSM) on the same test
starts, one table of P(d_T <= 6 m), mean d_T and mean cost C_r.

    python examples/python/gym_policies.py [--champion RUN_DIR] [--runs 1000] [--seed 1]

(a champion: `gpuevo evolve --pop 30 --runs 6 --preset low --out /tmp/champ`,
then --champion /tmp/champ). The moth and the FSM run in an env made with
action="motion" and senses=True (their own speeds and on-the-spot turns, as
`gpuevo compare` runs them); the random policy and the CTRNN in the
paper's action space (the CTRNN outputs o1..o4).
"""

import argparse
import time

import gymnasium
import numpy as np

import gpuevo  # noqa: F401  (registers gpuevo/PlumeNav-v0)
from gpuevo.gym import CtrnnPolicy, FsmPolicy, MothPolicy, run_episodes


class RandomPolicy:
    """Uniform actions in [-1, 1] (seeded), stateless."""

    def __init__(self, n, seed=0):
        self.n, self.rng = n, np.random.default_rng(seed)

    def __call__(self, obs, info=None):
        return self.rng.uniform(-1, 1, (self.n, 4)).astype(np.float32)

    def reset(self, mask=None):
        pass


def row(name, res, secs, n):
    c, d, e = res["cost"][0], res["d_T"][0], res["ended"][0]
    return (f"| {name} | {e.mean():.3f} | {d.mean():.2f} | {c.mean():.1f} | "
            f"{np.mean(res['return'][0]):.1f} | {n * 2400 / secs / 1e6:.1f} |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--champion", help="a run folder (its champion.json) or a genome file")
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--start", default="random")
    a = ap.parse_args()
    n = a.runs
    mk = lambda **kw: gymnasium.make_vec("gpuevo/PlumeNav-v0", num_envs=n,  # noqa: E731
                                         vectorization_mode="vector_entry_point",
                                         seed=a.seed, start=a.start, **kw)
    rows = []
    pols = [("random", lambda: RandomPolicy(n), {})]
    if a.champion:
        pols.append(("evolved CTRNN", lambda: CtrnnPolicy(a.champion, n), {}))
    pols += [("moth (paper parameters)", lambda: MothPolicy(n), dict(action="motion", senses=True)),
             ("FSM-low", lambda: FsmPolicy(n), dict(action="motion", senses=True))]
    for name, make, kw in pols:
        env = mk(**kw)
        t = time.perf_counter()
        res = run_episodes(env, make(), episodes=1)
        rows.append(row(name, res, time.perf_counter() - t, n))
    print(f"test scenario, {n} {a.start} starts, seed {a.seed} (env i = run i of "
          f"`gpuevo eval --runs {n} --scenario test --seed {a.seed}`)\n")
    print("| policy | P(d_T <= 6 m) | mean d_T (m) | mean C_r | mean return | M robot-steps/s |")
    print("|---|---|---|---|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
