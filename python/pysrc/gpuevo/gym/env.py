"""The Gymnasium environments of the plume world (``gpuevo/PlumeNav-v0``).

``PlumeNavVectorEnv`` is a native :class:`gymnasium.vector.VectorEnv`:
its ``num_envs`` robots are stepped together by one call of the Rust world
(``gpuevo._gpuevo.World``, rayon over envs, no Python loop over robots).
``PlumeNavEnv`` is one robot as a :class:`gymnasium.Env`.

Observation (Box, float32): the paper's CTRNN inputs after the robot
sensed frame k at its position:

* s1 = (c - c_f) / c_f in [-1, 2.55e32] (c the reading 0..255, c_f its
  low-pass filter, floored at 1e-30: after a long odorless stretch a new
  reading gives a huge s1, as the paper's input does; bound: float32 max);
* s2 = 2 c_f / c_max - 1 in [-1, 1];
* s3 = 2 angle(h, upwind) / pi - 1 in [-1, 1] (0 = heading across the wind);
* s4 = 2 angle(h_perp, upwind) / pi - 1 in [-1, 1];

with ``readings=True`` also c in [0, 255], c_f in [0, 255] and the wind
angle (signed angle from the heading to upwind, rad, positive: upwind to
the left) in [-pi, pi].

Action (Box, float32, ``action="outputs"``): the CTRNN outputs o1..o4 in
[-1, 1]; v = (o3 + 1) / 2 v_max, psi_dot = (o2 - o1) / 2 psi_dot_max (the
paper's motor mapping, 0.4 m/s and 0.5 rad/s), and o4 >= 0 is the
identification output that the I/H term scores. Values outside [-1, 1]
are clipped (+-inf included); NaN raises ValueError naming the env.
``action="motion"`` (the moth's and the FSMs'): v in [0, 1] m/s, psi_dot
in [-2 pi / dt, 2 pi / dt] rad/s, o4 in [-1, 1] (>= 0: identification),
turn-first in [0, 1] (>= 0.5: rotate by psi_dot dt on the spot, then move
straight, as the moth does); clipped likewise.

Episodes: the paper's run, T = 1200 s at 2 Hz: truncation after 2400
steps (``terminated`` is never true: the run has no terminal state).
Episode m of env i is run j = i + N m (N = num_envs) of the seed's plan:
start from ``(key(seed), j)`` in the start box (``start="random"``: x in
[56, 80], y in [0, 80]; ``"plume"``: x in [40, 60], y in [25, 55]), toroid
stream j, scenario: the test scenario, or training scenario j mod 3. So
with num_envs = runs, env i's first episode is run i of
``gpuevo eval --runs N --scenario test --seed S``.

Reward (``reward="dense"``, float64; its episode sum is -C_r of Eq. 12 up
to float64 rounding, about 1e-12 relative):
``r_k = w_c c_k / T`` (c_k the reading of step k)
``+ B1`` on the first step whose sensing position is within 6 m (or at
the last step if only the final position is)
``- w_d (d_{k+1} - d_k)`` (d the distance to the source; ``- w_d d_0``
more on the first step), and at the last step
``+ B2 [d_T <= 6 m] + w_s I(Q;O4)/H(Q)``.
``reward="sparse"``: 0, and -C_r at the last step.

info (arrays of num_envs, each with its ``_key`` mask, Gymnasium's vector
convention): every step ``d`` (distance to the source now, m), ``passed``
(within 6 m so far), ``c_sum`` (summed readings: the c term is
w_c c_sum / T), ``counts`` (num_envs, 4: steps with (Q, O4) = (0,0),
(0,1), (1,0), (1,1), whose I/H is the identification term); where an
episode began or ended ``episode`` (m), ``run`` (j), ``scenario`` and
``steps``; on the step that ends an episode (mask true there only) its
result: ``cost`` (C_r), ``d_T``, ``c_mean``, ``mi_norm``, ``ended``
(d_T <= 6 m) and ``passed`` including the final position. With
``senses=True``: ``senses`` (num_envs, 8): t, c, c_left, c_right (the
moth's antennae), upwind x, y, heading x, y.

Autoreset (``metadata["autoreset_mode"]``, Gymnasium 1.x): NEXT_STEP by
default (the step after the one that ended an episode resets that env,
ignores its action and returns reward 0), SAME_STEP (``final_obs`` and
``final_info`` in info) or DISABLED (reset ended envs with
``reset(options={"reset_mask": mask})``).

Seeding: ``reset(seed=S)`` (an int, or a list with one per env) restarts
the episode numbering under S; ``reset()`` goes on to the next episodes.
The same seed and actions give the same trajectories, bit for bit.
"""

import numpy as np

import gymnasium
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from .._gpuevo import World

F32_MAX = float(np.finfo(np.float32).max)

_AUTORESET = {
    AutoresetMode.NEXT_STEP: "next-step",
    AutoresetMode.SAME_STEP: "same-step",
    AutoresetMode.DISABLED: "disabled",
}

# info keys present at every step, and those of an episode's end
_ALWAYS = ("d", "passed", "c_sum", "counts")
_EPISODE = ("episode", "run", "scenario", "steps")
_FINAL = ("cost", "d_T", "c_mean", "mi_norm", "ended")


def observation_space(readings=False):
    """The single env's observation space (see the module docs)."""
    lo = [-1.0, -1.0, -1.0, -1.0]
    hi = [F32_MAX, 1.0, 1.0, 1.0]
    if readings:
        lo += [0.0, 0.0, -np.pi]
        hi += [255.0, 255.0, np.pi]
    return spaces.Box(np.array(lo, np.float32), np.array(hi, np.float32), dtype=np.float32)


def action_space(action="outputs", dt=0.5):
    """The single env's action space (see the module docs)."""
    if action == "outputs":
        return spaces.Box(-1.0, 1.0, (4,), dtype=np.float32)
    if action == "motion":
        w = float(np.float32(2 * np.pi / dt))
        return spaces.Box(np.array([0.0, -w, -1.0, 0.0], np.float32),
                          np.array([1.0, w, 1.0, 1.0], np.float32), dtype=np.float32)
    raise ValueError(f"action must be 'outputs' or 'motion', not {action!r}")


def _autoreset_mode(m):
    if isinstance(m, str):
        names = {"next_step": AutoresetMode.NEXT_STEP, "same_step": AutoresetMode.SAME_STEP,
                 "disabled": AutoresetMode.DISABLED}
        key = m.lower().replace("-", "_")
        for mode in AutoresetMode:
            names[mode.value.lower()] = mode
        if key.replace("_", "") in names:
            key = key.replace("_", "")
        if key not in names:
            raise ValueError(
                f"autoreset_mode must be one of next_step, same_step, disabled, not {m!r}")
        m = names[key]
    if m not in _AUTORESET:
        raise ValueError(f"unknown autoreset_mode {m!r}")
    return m


def _seed_arg(seed, n):
    if seed is None:
        return None
    if isinstance(seed, (list, tuple, np.ndarray)):
        s = [int(v) for v in seed]
        if len(s) != n:
            raise ValueError(f"seed must be an int or a list of {n} ints, got {len(s)}")
    else:
        s = [int(seed)]
    if any(v < 0 for v in s):
        raise ValueError("seeds must be non-negative")
    return s


class PlumeNavVectorEnv(VectorEnv):
    """N robots in the plume world, stepped together (see the module docs).

    Options: ``num_envs``, ``preset`` ("low"/"high"), ``config`` (a preset
    file instead), ``scenario`` ("test", "train" or a scenario file),
    ``seed`` (of the first reset when it gives none; default 1, the CLI's),
    ``start`` ("random"/"plume"), ``threads`` (default: all cores),
    ``reward`` ("dense"/"sparse"), ``readings`` (c, c_f, wind angle in the
    observation), ``senses`` (info["senses"] for the moth and FSM
    policies), ``action`` ("outputs"/"motion"), ``autoreset_mode``,
    ``render_mode`` ("rgb_array"), ``cache`` (the scenario cache folder).
    """

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": ["rgb_array"],
                "render_fps": 10}

    def __init__(self, num_envs=1, preset="low", scenario="test", config=None, seed=1,
                 start="random", threads=None, reward="dense", readings=False, senses=False,
                 action="outputs", autoreset_mode=AutoresetMode.NEXT_STEP, render_mode=None,
                 cache=None):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', not {render_mode!r}")
        mode = _autoreset_mode(autoreset_mode)
        self._world = World(int(num_envs), preset=preset, config=None if config is None else str(config),
                            scenario=str(scenario), seed=int(seed), start=start, threads=threads,
                            reward=reward, action=action, readings=bool(readings),
                            senses=bool(senses), autoreset=_AUTORESET[mode],
                            cache=None if cache is None else str(cache))
        self.num_envs = int(num_envs)
        self.metadata = dict(self.metadata, autoreset_mode=mode)
        self.render_mode = render_mode
        self.single_observation_space = observation_space(readings)
        self.single_action_space = action_space(action, self._world.dt)
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self.senses = bool(senses)
        self.steps = self._world.steps
        self.params = self._world.params
        self._true = np.ones(self.num_envs, bool)
        self._true.flags.writeable = False
        self._mode = mode

    def _info(self, raw):
        info = {}
        t = self._true
        for k in _ALWAYS:
            info[k] = raw[k]
            info["_" + k] = t
        fin = raw["final"]
        if "episode" in raw:
            m = fin | raw["reset"]
            for k in _EPISODE:
                info[k] = raw[k]
                info["_" + k] = m
        if fin.any():
            for k in _FINAL:
                info[k] = raw[k]
                info["_" + k] = fin
            # at an episode's end `passed` includes the final position
            info["passed"] = np.where(fin, raw["final_passed"], raw["passed"])
        if self.senses:
            info["senses"] = self._world.senses()
            info["_senses"] = t
        return info, fin

    def reset(self, *, seed=None, options=None):
        """reset(seed=None, options=None) -> (obs, info); options:
        {"reset_mask": bool array} resets only those envs."""
        super().reset(seed=seed if isinstance(seed, (int, np.integer)) else None)
        mask = None
        if options and options.get("reset_mask") is not None:
            mask = np.ascontiguousarray(options["reset_mask"], dtype=bool)
            if mask.shape != (self.num_envs,):
                raise ValueError(f"reset_mask must have shape ({self.num_envs},), got {mask.shape}")
        obs, raw = self._world.reset(seed=_seed_arg(seed, self.num_envs), mask=mask)
        info, _ = self._info(raw)
        return obs, info

    def step(self, actions):
        """step(actions (num_envs, 4)) -> (obs, reward, terminated, truncated, info)."""
        a = np.asarray(actions)
        if a.shape != (self.num_envs, 4):
            raise ValueError(f"actions must have shape ({self.num_envs}, 4), got {a.shape}")
        a = np.ascontiguousarray(a, dtype=np.float32)
        obs, rew, term, trunc, raw = self._world.step(a)
        info, fin = self._info(raw)
        if self._mode == AutoresetMode.SAME_STEP and fin.any():
            info["final_obs"] = self._world.final_obs()
            info["_final_obs"] = fin
            info["final_info"] = {k: info[k] for k in _FINAL + ("passed",)}
            info["final_info"].update({"_" + k: fin for k in _FINAL + ("passed",)})
            info["_final_info"] = fin
        return obs, rew, term, trunc, info

    def render(self):
        """An RGB frame (H, W, 3) uint8: the plume env 0 senses now, the
        6 m circle, the start box and the robots on env 0's scenario."""
        if self.render_mode != "rgb_array":
            return None
        return self._world.render()

    def poses(self):
        """(num_envs, 3) float32: x, y (m), heading (rad) of every robot."""
        return self._world.poses()

    def close(self, **kwargs):
        pass


class PlumeNavEnv(gymnasium.Env):
    """One robot in the plume world: the vector env's world with one env
    and autoreset disabled (see the module docs for the spaces, reward and
    info, here scalars). Options as ``PlumeNavVectorEnv`` without
    ``num_envs`` and ``autoreset_mode``."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, preset="low", scenario="test", config=None, seed=1, start="random",
                 threads=1, reward="dense", readings=False, senses=False, action="outputs",
                 render_mode=None, cache=None):
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode must be None or 'rgb_array', not {render_mode!r}")
        self._world = World(1, preset=preset, config=None if config is None else str(config),
                            scenario=str(scenario), seed=int(seed), start=start, threads=threads,
                            reward=reward, action=action, readings=bool(readings),
                            senses=bool(senses), autoreset="disabled",
                            cache=None if cache is None else str(cache))
        self.render_mode = render_mode
        self.observation_space = observation_space(readings)
        self.action_space = action_space(action, self._world.dt)
        self.senses = bool(senses)
        self.steps = self._world.steps
        self.params = self._world.params

    def _info(self, raw):
        info = {"d": float(raw["d"][0]), "passed": bool(raw["passed"][0]),
                "c_sum": int(raw["c_sum"][0])}
        if "episode" in raw:
            info.update({k: int(raw[k][0]) for k in ("episode", "run", "scenario", "steps")})
        info["counts"] = raw["counts"][0]
        if raw["final"][0]:
            for k in ("cost", "d_T", "c_mean", "mi_norm"):
                info[k] = float(raw[k][0])
            info["ended"] = bool(raw["ended"][0])
            info["passed"] = bool(raw["final_passed"][0])
        if self.senses:
            info["senses"] = self._world.senses()[0]
        return info

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        obs, raw = self._world.reset(seed=None if seed is None else [int(seed)])
        return obs[0], self._info(raw)

    def step(self, action):
        a = np.asarray(action, dtype=np.float32)
        if a.shape != (4,):
            raise ValueError(f"action must have shape (4,), got {a.shape}")
        obs, rew, term, trunc, raw = self._world.step(np.ascontiguousarray(a.reshape(1, 4)))
        return obs[0], float(rew[0]), bool(term[0]), bool(trunc[0]), self._info(raw)

    def render(self):
        if self.render_mode != "rgb_array":
            return None
        return self._world.render()
