"""Reference policies for the plume world: batched (one per env) and
stateful, each ``policy(obs, info=None) -> actions`` (num_envs, 4) float32
with ``policy.reset(mask=None)``.

* ``CtrnnPolicy(genes, num_envs)``: an evolved CTRNN (a genome array of
  shape (204,) or (num_envs, 204), a genome file, or a run folder whose
  ``champion.json`` it loads) on s1..s4, with the robot step's own
  arithmetic (Rust), so driving it through the env computes what
  ``gpuevo eval`` computes, bit for bit. For ``action="outputs"`` envs.
* ``MothPolicy(num_envs, params=None, file=None, preset="low")``: the
  silkworm moth (paper 2.5; default: the paper's parameters of the
  preset, or a ``gpuevo moth optimize`` file), on ``info["senses"]``.
* ``FsmPolicy(num_envs, kind="fsm-low", params=None, file=None)``: FSM-low
  or FSM-high (built-in or a ``gpuevo fsm optimize`` file), likewise.

The moth and the FSMs need an env made with ``action="motion"`` and
``senses=True``; there they move exactly as ``gpuevo compare`` moves them.

With NEXT_STEP autoreset (the default) a policy's state must start afresh
on the observation that a reset returned: call ``policy.reset(mask=m)``
after a step with ``m`` the envs that ended in the step before
(``run_episodes`` does it).
"""

import pathlib

import numpy as np

from .._gpuevo import ControllerPolicy as _Controller
from .._gpuevo import CtrnnPolicy as _Ctrnn
from .._gpuevo import load_genome


def genome(genes):
    """A genome as a float32 array: an array, a genome file or a run folder."""
    if isinstance(genes, (str, pathlib.Path)):
        p = pathlib.Path(genes)
        if p.is_dir():
            p = p / "champion.json"
        return load_genome(str(p))
    return np.asarray(genes)


def _mask(mask):
    return None if mask is None else np.ascontiguousarray(mask, dtype=bool)


class CtrnnPolicy:
    """An evolved CTRNN per env (see the module docs)."""

    def __init__(self, genes, num_envs, dt=0.5):
        self._p = _Ctrnn(genome(genes), int(num_envs), dt)
        self.num_envs = int(num_envs)

    def __call__(self, obs, info=None):
        return self._p.act(np.ascontiguousarray(obs, dtype=np.float32))

    def reset(self, mask=None):
        self._p.reset(_mask(mask))


class _SensesPolicy:
    def __call__(self, obs, info=None):
        if info is None or "senses" not in info:
            raise ValueError(
                f"{type(self).__name__} reads info['senses']: make the env with senses=True "
                "and action='motion', and pass the step's info")
        return self._p.act(np.ascontiguousarray(info["senses"], dtype=np.float32))

    def reset(self, mask=None):
        self._p.reset(_mask(mask))

    @property
    def strategy(self):
        """(kind, parameter values)."""
        return self._p.strategy


class MothPolicy(_SensesPolicy):
    """The silkworm moth per env (see the module docs)."""

    def __init__(self, num_envs, params=None, file=None, preset="low", dt=0.5):
        self._p = _Controller("moth", int(num_envs),
                              None if params is None else [float(v) for v in params],
                              None if file is None else str(file), preset, dt)
        self.num_envs = int(num_envs)


class FsmPolicy(_SensesPolicy):
    """FSM-low or FSM-high per env (see the module docs)."""

    def __init__(self, num_envs, kind="fsm-low", params=None, file=None, dt=0.5):
        if kind not in ("fsm-low", "fsm-high"):
            raise ValueError(f"kind must be 'fsm-low' or 'fsm-high', not {kind!r}")
        self._p = _Controller(kind, int(num_envs),
                              None if params is None else [float(v) for v in params],
                              None if file is None else str(file), "low", dt)
        self.num_envs = int(num_envs)


def run_episodes(env, policy, episodes=1, seed=None):
    """Runs ``episodes`` episodes of every env of a vector env (NEXT_STEP
    autoreset) with ``policy``; returns a dict of arrays (episodes,
    num_envs): cost, d_T, c_mean, mi_norm, ended, passed, and the summed
    reward ``return``."""
    obs, info = env.reset(seed=seed)
    policy.reset()
    n = env.num_envs
    keys = ("cost", "d_T", "c_mean", "mi_norm", "ended", "passed")
    out = {k: [] for k in keys + ("return",)}
    ret = np.zeros(n)
    prev_done = np.zeros(n, bool)
    while len(out["cost"]) < episodes:
        actions = policy(obs, info)
        obs, rew, term, trunc, info = env.step(actions)
        ret += np.where(prev_done, 0.0, rew)
        policy.reset(prev_done)
        done = term | trunc
        if done.any():
            if not done.all():
                raise RuntimeError("envs ended at different steps; run_episodes steps them in lockstep")
            for k in keys:
                out[k].append(np.asarray(info[k]).copy())
            out["return"].append(ret.copy())
            ret[:] = 0.0
        prev_done = done
    return {k: np.array(v) for k, v in out.items()}
