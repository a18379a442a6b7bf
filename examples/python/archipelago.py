"""An island archipelago of pygmo 2's `sga` on `OdorProblem`: N islands
(processes: pygmo's mp_island, since a Python problem is not thread-safe)
on a ring, migrating the best individual every `--migrate-every`
generations (pygmo's default migration policies: best out, replace worst
if better). Each island's problem has its own seed stream (sga re-seeds it
every generation). Prints each island's champion's test P(d_T <= 6 m).

    python examples/python/archipelago.py [--islands 4] [--gen 100] [--migrate-every 10]
"""

import argparse
import time

import numpy as np
import pygmo as pg

import gpuevo
from gpuevo.pygmo import OdorProblem
from common import paper_sga, post_evaluate, test_champion


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--islands", type=int, default=4)
    ap.add_argument("--gen", type=int, default=100)
    ap.add_argument("--migrate-every", type=int, default=10)
    ap.add_argument("--pop", type=int, default=30)
    ap.add_argument("--runs", type=int, default=6)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--preset", default="low")
    a = ap.parse_args()
    t0 = time.time()
    # one CPU thread per island process: the islands are the parallelism
    threads = 1
    archi = pg.archipelago(t=pg.topology(pg.ring()))
    for i in range(a.islands):
        prob = OdorProblem(preset=a.preset, runs=a.runs, seed=a.seed + i, threads=threads)
        pop = pg.population(prob, size=a.pop, seed=a.seed + i)
        archi.push_back(udi=pg.mp_island(), algo=paper_sga(a.migrate_every, a.seed + i), pop=pop)
    for _ in range(a.gen // a.migrate_every):
        archi.evolve()
        archi.wait_check()
    ev = gpuevo.Evaluator(preset=a.preset)
    print(f"{a.islands} islands x {a.gen} generations (ring, migration every "
          f"{a.migrate_every}): {time.time() - t0:.0f} s")
    # pygmo keeps no champion of a stochastic problem: each island's final
    # population is post-evaluated (30 training runs) and its best tested
    for i, isl in enumerate(archi):
        x, post = post_evaluate(ev, list(isl.get_population().get_x()))
        p, ih = test_champion(ev, x)
        print(f"island {i}: post-evaluation cost {post:.2f}; test P(d_T <= 6 m) = {p:.3f}, I/H = {ih:.3f}")
    pg.mp_island.shutdown_pool()


if __name__ == "__main__":
    main()
