"""A bfe-capable algorithm: pygmo's generational PSO (`pso_gen`) on the
stochastic `OdorProblem`, with a batch fitness evaluator: every generation
the whole swarm (and its memory, re-evaluated on the new seed) goes to
gpuevo as one batched call (`pygmo.member_bfe` -> `OdorProblem.batch_fitness`).
`cmaes` takes a bfe the same way (`uda.set_bfe(pg.bfe())`). Prints the
champion's test P(d_T <= 6 m).

    python examples/python/bfe_pso_gen.py [--gen 200] [--pop 30]
"""

import argparse
import time

import pygmo as pg

from gpuevo.pygmo import OdorProblem
from common import champion_of


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--gen", type=int, default=200)
    ap.add_argument("--pop", type=int, default=30)
    ap.add_argument("--runs", type=int, default=6)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--preset", default="low")
    ap.add_argument("--algo", choices=["pso_gen", "cmaes"], default="pso_gen")
    a = ap.parse_args()
    t0 = time.time()
    udp = OdorProblem(preset=a.preset, runs=a.runs, seed=a.seed)
    prob = pg.problem(udp)
    b = pg.bfe(pg.member_bfe())
    pop = pg.population(prob, size=a.pop, seed=a.seed, b=b)
    uda = pg.pso_gen(gen=a.gen, seed=a.seed) if a.algo == "pso_gen" else \
        pg.cmaes(gen=a.gen, seed=a.seed, force_bounds=True)
    uda.set_bfe(b)
    pop = pg.algorithm(uda).evolve(pop)
    post, p, ih = champion_of(prob, pop)
    print(f"{a.algo} with member_bfe, {a.gen} generations, pop {a.pop}: "
          f"{pop.problem.get_fevals()} evaluations, {time.time() - t0:.0f} s")
    print(f"champion: post-evaluation cost {post:.2f}; test P(d_T <= 6 m) = {p:.3f}, I/H = {ih:.3f}")


if __name__ == "__main__":
    main()
