"""Helpers shared by the examples: the paper's sga settings in pygmo 2 and
the champion's test."""

import gpuevo


def paper_sga(gen, seed):
    """pygmo 2's `sga` set as close to the paper's GA (PyGMO 1.x `sga`,
    gpuevo's `--ga-variant pygmo`) as its options allow: exponential
    crossover with cr = 0.1, Gaussian mutation of each gene with P_m = 0.03
    and sigma = 0.1 x range, and `truncated` selection of the best
    mu/5 = 6 (each fills 5 of the 30 slots: gpuevo's `--selection best20`).

    How pygmo 2's `sga` differs from PyGMO 1.x's (and from `gpuevo evolve
    --ga-variant pygmo`, which follows 1.x):
    * survival: pygmo 2 keeps the best 30 of parents + children (mu + lambda,
      every generation); PyGMO 1.x replaces the population by the children
      and puts the best individual ever in place of the worst child;
    * re-seeding: pygmo 2 draws the new seed at the start of a generation
      and re-evaluates the parents on it, then evaluates the children on the
      same seed (60 fitness calls per generation); PyGMO 1.x evaluates the
      children, compares them with the best ever, then re-seeds and
      re-evaluates population and best ever (61 per generation);
    * selection: pygmo 2 has tournament and truncated, not roulette;
      PyGMO 1.x had roulette and best20 (truncated with 6 is best20);
    * mutation: out-of-bounds genes stick to the bound in both; pygmo 2
      draws the number of mutated genes from a binomial(204, P_m), 1.x
      tested each gene: the same distribution;
    * evaluation: pygmo 2's sga calls `fitness` once per individual (no
      bfe), so a generation is 60 gpuevo calls of `runs` runs; `gpuevo
      evolve` runs a generation (of every evolution) as one batch.
    """
    import pygmo as pg

    return pg.algorithm(pg.sga(gen=gen, cr=0.1, m=0.03, param_m=0.1, param_s=6,
                               crossover="exponential", mutation="gaussian",
                               selection="truncated", seed=seed))


def test_champion(ev, x, runs=1000, seed=1):
    """The champion on the test scenario from `runs` random starts, as
    `gpuevo eval champion.json --runs 1000` does: (P(d_T <= 6 m), mean I/H)."""
    r = ev.evaluate(x, runs=runs, seed=seed, scenario="test", start="random")
    return float(r["ended"].mean()), float(r["mi_norm"].mean())


def post_evaluate(ev, candidates, runs=30, seed=1):
    """The candidate with the lowest mean cost over `runs` training runs
    (`gpuevo evolve`'s post-evaluation: 10 per training scenario, common
    random numbers)."""
    import numpy as np

    c = ev.evaluate(np.asarray(candidates), runs=runs, seed=seed, scenario="train")["cost"]
    i = int(np.argmin(c))
    return candidates[i], float(c[i])


__all__ = ["paper_sga", "test_champion", "post_evaluate", "gpuevo"]


def champion_of(prob, pop, seed=1):
    """The final population's champion as the examples report it: every
    member post-evaluated on 30 training runs (pygmo keeps no champion of a
    stochastic problem), the best tested from 1000 random starts.
    Returns (post-evaluation cost, test P(d_T <= 6 m), test I/H)."""
    from gpuevo.pygmo import OdorProblem

    ev = prob.extract(OdorProblem)._evaluator()
    champ, post = post_evaluate(ev, list(pop.get_x()), seed=seed)
    p, ih = test_champion(ev, champ, seed=seed)
    return post, p, ih
