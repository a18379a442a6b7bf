"""``OdorProblem``: gpuevo's evaluator as a pygmo user-defined problem (UDP).

The problem is to minimise a genome's mean cost over ``runs`` runs on the
preset's three training scenarios (the paper's fitness, section 2.4). By
default it is stochastic (``has_set_seed()`` true): the runs' starts and
toroid draws come from the problem's seed, and the pygmo 2.20 algorithms
that accept a stochastic problem change it with ``set_seed`` every
generation and re-evaluate, as PyGMO 1.x re-seeded the paper's runs:
``sga``, ``sea``, ``cmaes``, ``xnes`` and ``pso_gen``. The others (``de``,
``sade``, ``de1220``, ``pso``, ``gaco``, ``bee_colony``, ``gwo``, ``ihs``,
``simulated_annealing``, ``compass_search``, the multi-objective ones) refuse
stochastic problems: give them ``OdorProblem(stochastic=False)`` (a fixed
seed, never changed). Under one seed every genome runs on the same starts
(common random numbers, ``crn=True``), so ``fitness`` of a genome equals its
entry of a ``batch_fitness`` call.

``has_batch_fitness()`` is true: ``pygmo.bfe(pygmo.member_bfe())`` (and
``pygmo.bfe()``, whose default picks member_bfe for this problem) hands a
whole population to one ``batch_fitness`` call, evaluated by gpuevo in one
batch. Algorithms with ``set_bfe`` in pygmo 2.20: ``cmaes``, ``pso_gen``
(both re-seed a stochastic problem), ``gaco`` (single objective, fixed seed
only) and ``nsga2``, ``nsga3``, ``moead_gen``, ``nspso``, ``maco``
(multi-objective). ``sga``, ``sea``, ``xnes``, ``de``, ``sade`` and ``pso``
call ``fitness`` once per individual. ``pygmo.population(prob, size,
b=pygmo.bfe())`` evaluates the initial population in one batch too.

The UDP pickles without its evaluator (pygmo copies problems and sends them
to ``mp_island`` processes); each process opens one evaluator per
configuration on first use and loads the scenarios from the cache.
"""

import numpy as np

from ._gpuevo import N_GENES, Evaluator

_EVALUATORS = {}


def evaluator(preset="low", backend="cpu", cache=None, threads=None, config=None):
    """The process's shared ``Evaluator`` of this configuration."""
    key = (preset, backend, None if cache is None else str(cache), threads,
           None if config is None else str(config))
    ev = _EVALUATORS.get(key)
    if ev is None:
        ev = Evaluator(preset=preset, backend=backend, cache=cache, threads=threads, config=config)
        _EVALUATORS[key] = ev
    return ev


class OdorProblem:
    """OdorProblem(preset="low", runs=6, start="random", backend="cpu", seed=1,
    stochastic=True, crn=True, scenario="train", cache=None, threads=None, config=None)

    A genome's fitness is ``Evaluator.evaluate(x, runs, seed, scenario,
    start, crn)["cost"]``. ``stochastic=False`` fixes the seed
    (``has_set_seed()`` false: pygmo never changes it)."""

    def __init__(self, preset="low", runs=6, start="random", backend="cpu", seed=1,
                 stochastic=True, crn=True, scenario="train", cache=None, threads=None,
                 config=None):
        self.preset = preset
        self.runs = int(runs)
        self.start = start
        self.backend = backend
        self.seed = int(seed)
        self.stochastic = bool(stochastic)
        self.crn = bool(crn)
        self.scenario = scenario
        self.cache = None if cache is None else str(cache)
        self.threads = threads
        self.config = None if config is None else str(config)
        self._ev = None
        if self.runs < 1:
            raise ValueError("runs must be at least 1")
        self._evaluator()  # bad presets, backends, files: fail here, not in pygmo

    def _evaluator(self):
        if self._ev is None:
            self._ev = evaluator(self.preset, self.backend, self.cache, self.threads, self.config)
        return self._ev

    def __getstate__(self):
        d = dict(self.__dict__)
        d["_ev"] = None
        return d

    def __setstate__(self, d):
        self.__dict__.update(d)

    def _costs(self, x):
        return self._evaluator().evaluate(
            x, runs=self.runs, seed=self.seed, scenario=self.scenario,
            start=self.start, crn=self.crn)["cost"]

    def fitness(self, x):
        return self._costs(np.asarray(x, dtype=np.float64))

    def batch_fitness(self, dvs):
        x = np.asarray(dvs, dtype=np.float64)
        if x.size % N_GENES:
            raise ValueError(f"batch_fitness: {x.size} numbers are not a whole number of {N_GENES}-gene genomes")
        if x.size == 0:
            return np.zeros(0)
        return self._costs(x.reshape(-1, N_GENES))

    def has_batch_fitness(self):
        return True

    def get_bounds(self):
        return self._evaluator().bounds

    def get_name(self):
        return f"gpuevo OdorProblem ({self.preset}, {self.runs} runs, {self.start} starts)"

    def get_extra_info(self):
        ev = self._evaluator()
        return (f"\tpreset: {ev.preset}\n\tscenarios: {self.scenario}\n\truns per genome: {self.runs}"
                f"\n\tstarts: {self.start}\n\tcommon random numbers: {self.crn}"
                f"\n\tseed: {self.seed} ({'changed by the algorithm' if self.stochastic else 'fixed'})"
                f"\n\tbackend: {ev.backend_used} ({ev.adapter})")

    def set_seed(self, s):
        self.seed = int(s)

    def has_set_seed(self):
        return self.stochastic
