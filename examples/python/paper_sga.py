"""The paper's protocol with pygmo 2's `sga` on `OdorProblem`: population
30, 6 runs per individual on the three training scenarios (a new seed every
generation), 400 generations; then the final population is post-evaluated
(30 training runs; pygmo keeps no champion of a stochastic problem) and its
best is tested on the test scenario (1000 random starts).

    python examples/python/paper_sga.py [--gen 400] [--seed 1] [--preset low]

See common.paper_sga for how pygmo 2's sga differs from PyGMO 1.x's and
from `gpuevo evolve --ga-variant pygmo`.
"""

import argparse
import time

import pygmo as pg

import gpuevo
from gpuevo.pygmo import OdorProblem
from common import champion_of, paper_sga


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gen", type=int, default=400)
    ap.add_argument("--pop", type=int, default=30)
    ap.add_argument("--runs", type=int, default=6)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--preset", default="low")
    ap.add_argument("--backend", default="cpu")
    a = ap.parse_args()
    t0 = time.time()
    prob = pg.problem(OdorProblem(preset=a.preset, runs=a.runs, backend=a.backend, seed=a.seed))
    pop = pg.population(prob, size=a.pop, seed=a.seed, b=pg.bfe())  # the first population in one batch
    pop = paper_sga(a.gen, a.seed).evolve(pop)
    post, p, ih = champion_of(prob, pop)
    print(f"sga {a.gen} generations, pop {a.pop}, {a.runs} runs, seed {a.seed}: "
          f"{pop.problem.get_fevals()} fitness calls, {time.time() - t0:.0f} s")
    print(f"champion: post-evaluation cost {post:.2f}; test P(d_T <= 6 m) = {p:.3f}, I/H = {ih:.3f}")


if __name__ == "__main__":
    main()
