"""gpuevo.pygmo.OdorProblem as a pygmo user-defined problem."""

import pickle

import numpy as np
import pygmo as pg
import pytest

from gpuevo.pygmo import OdorProblem


@pytest.fixture(scope="module")
def udp(cache_dir):
    return OdorProblem(preset="low", runs=3, cache=cache_dir)


def test_problem_construction(udp):
    prob = pg.problem(udp)
    assert prob.get_nx() == 204 and prob.get_nobj() == 1
    assert prob.has_batch_fitness() and prob.has_set_seed() and prob.is_stochastic()
    lo, hi = prob.get_bounds()
    assert np.all(lo < hi)
    assert "gpuevo OdorProblem (low, 3 runs" in prob.get_name()
    assert "common random numbers: True" in prob.get_extra_info()
    assert not pg.problem(OdorProblem(runs=3, cache=udp.cache, stochastic=False)).has_set_seed()


def test_fitness_batch_and_seed(udp, genomes):
    prob = pg.problem(udp)
    x = genomes[:5].astype(np.float64)
    f = [prob.fitness(xi)[0] for xi in x]
    b = prob.batch_fitness(x.ravel())
    np.testing.assert_array_equal(b, f)
    # a bfe gives one batched call with the same numbers
    np.testing.assert_array_equal(pg.bfe(pg.member_bfe())(prob, x.ravel()), f)
    # set_seed changes the plan; the same seed gives the same fitness
    prob.set_seed(2)
    f2 = prob.fitness(x[0])[0]
    assert f2 != f[0]
    prob.set_seed(udp.seed)
    assert prob.fitness(x[0])[0] == f[0]
    prob.set_seed(2)
    assert prob.fitness(x[0])[0] == f2
    # copies (pygmo's islands) carry the seed, not the evaluator
    q = pickle.loads(pickle.dumps(udp))
    assert q._ev is None and q.fitness(x[0])[0] == f[0]


def test_sga_three_generations(udp):
    prob = pg.problem(udp)
    pop = pg.population(prob, size=10, seed=3)
    f0 = pop.get_f().copy()
    algo = pg.algorithm(pg.sga(gen=3, seed=4))
    pop = algo.evolve(pop)
    # sga re-seeds a stochastic problem every generation and re-evaluates
    # the population: 10 initial + 3 x (10 re-evaluations + 10 children)
    assert pop.problem.get_fevals() == 10 + 3 * 20
    assert pop.problem.extract(OdorProblem).seed != udp.seed
    # (pygmo keeps no champion of a stochastic problem: the population's best)
    assert np.all(np.isfinite(pop.get_f())) and not np.array_equal(pop.get_f(), f0)
    assert pop.get_f()[pop.best_idx()][0] <= np.median(f0)


def test_bfe_algorithm_three_generations(udp):
    prob = pg.problem(udp)
    b = pg.bfe(pg.member_bfe())
    pop = pg.population(prob, size=10, seed=5, b=b)
    uda = pg.pso_gen(gen=3, seed=6)
    uda.set_bfe(b)
    algo = pg.algorithm(uda)
    pop = algo.evolve(pop)
    assert pop.problem.get_fevals() >= 10 + 3 * 10
    assert np.all(np.isfinite(pop.get_f()))
    lo, hi = prob.get_bounds()
    assert np.all((pop.get_x() >= lo) & (pop.get_x() <= hi))
