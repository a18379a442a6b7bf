"""A short PPO training (stable-baselines3) on the gpuevo vector env, then
the trained policy beside the moth, FSM-low and an evolved champion on the
same test starts.

    pip install torch stable-baselines3            # not needed by gpuevo itself, nor in CI
    python examples/python/gym_ppo.py [--steps 500000] [--envs 64] [--champion RUN_DIR] [--runs 1000]

The env is `gpuevo/PlumeNav-v0` (training scenarios, random starts, dense
reward, SAME_STEP autoreset, the readings in the observation), adapted to
SB3's VecEnv API by `Sb3Vec` below. What the policy sees is a fixed
transform of the observation (asinh(s1) / 10, s2, s3, s4, c / 255,
c_f / 255, wind angle / pi): s1 is the paper's input, up to 2.5e32 after a
long odorless stretch, which no network can take raw. Rewards are scaled
by 0.01 for the value function (the table reports C_r unscaled). The
action is the paper's o1..o4.

The evaluation runs the deterministic policy on the test scenario from the
starts of `gpuevo eval --runs RUNS --scenario test --seed 1` (env i = run
i), like examples/python/gym_policies.py.
"""

import argparse
import time

import gymnasium
import numpy as np
from gymnasium.vector import AutoresetMode
from stable_baselines3 import PPO
from stable_baselines3.common.vec_env import VecEnv

import gpuevo  # noqa: F401
from gpuevo.gym import CtrnnPolicy, FsmPolicy, MothPolicy, run_episodes

OBS = gymnasium.spaces.Box(-np.inf, np.inf, (7,), np.float32)


def features(obs):
    f = np.array(obs, np.float32, copy=True)
    f[:, 0] = np.arcsinh(f[:, 0]) / 10
    f[:, 4:6] /= 255.0
    f[:, 6] /= np.pi
    return f


class Sb3Vec(VecEnv):
    """gpuevo's vector env (SAME_STEP autoreset) as an SB3 VecEnv."""

    def __init__(self, n, seed=1, **kw):
        self.env = gymnasium.make_vec("gpuevo/PlumeNav-v0", num_envs=n,
                                      vectorization_mode="vector_entry_point",
                                      autoreset_mode=AutoresetMode.SAME_STEP, readings=True,
                                      seed=seed, **kw)
        super().__init__(n, OBS, self.env.single_action_space)
        self._seed, self._actions = seed, None

    def reset(self):
        obs, _ = self.env.reset(seed=self._seed)
        self._seed = None
        return features(obs)

    def step_async(self, actions):
        self._actions = actions

    def step_wait(self):
        obs, rew, term, trunc, info = self.env.step(self._actions)
        done = term | trunc
        infos = [{} for _ in range(self.num_envs)]
        if done.any():
            fin = features(info["final_obs"])
            for i in np.flatnonzero(done):
                infos[i] = {"terminal_observation": fin[i], "TimeLimit.truncated": bool(trunc[i]),
                            "episode": {"r": float(-info["cost"][i]), "l": 2400, "t": 0.0}}
        return features(obs), (0.01 * rew).astype(np.float32), done, infos

    def close(self):
        self.env.close()

    def get_attr(self, name, indices=None):
        return [getattr(self, name, None)] * self.num_envs

    def set_attr(self, name, value, indices=None):
        setattr(self, name, value)

    def env_method(self, name, *args, indices=None, **kw):
        return [None] * self.num_envs

    def env_is_wrapped(self, wrapper_class, indices=None):
        return [False] * self.num_envs


class Sb3Policy:
    """A trained SB3 model as a gpuevo.gym policy (deterministic)."""

    def __init__(self, model):
        self.model = model

    def __call__(self, obs, info=None):
        a, _ = self.model.predict(features(obs), deterministic=True)
        return np.asarray(a, np.float32)

    def reset(self, mask=None):
        pass


def summary(name, res, extra=""):
    c, d, e = res["cost"][0], res["d_T"][0], res["ended"][0]
    return f"| {name} | {e.mean():.3f} | {d.mean():.2f} | {c.mean():.1f} | {extra} |"


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=500_000)
    ap.add_argument("--envs", type=int, default=64)
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--champion")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--threads", type=int, default=1, help="the env's threads (torch takes the rest)")
    a = ap.parse_args()
    venv = Sb3Vec(a.envs, seed=1000 + a.seed, scenario="train", threads=a.threads)
    model = PPO("MlpPolicy", venv, n_steps=512, batch_size=4096, n_epochs=4, gamma=0.995,
                gae_lambda=0.95, learning_rate=3e-4, ent_coef=0.0, seed=a.seed, verbose=0,
                policy_kwargs=dict(net_arch=[64, 64]), device="cpu")
    t = time.perf_counter()
    done, chunk = 0, max(a.envs * 512, a.steps // 10)
    while done < a.steps:
        model.learn(total_timesteps=chunk, reset_num_timesteps=False)
        done = model.num_timesteps
        eps = [e["r"] for e in model.ep_info_buffer] if model.ep_info_buffer else [np.nan]
        print(f"{done:>9} steps, {time.perf_counter() - t:6.0f} s: mean -C_r of the last "
              f"{len(eps)} training episodes {np.mean(eps):.1f}", flush=True)
    secs = time.perf_counter() - t
    n = a.runs
    test = lambda **kw: gymnasium.make_vec("gpuevo/PlumeNav-v0", num_envs=n,  # noqa: E731
                                           vectorization_mode="vector_entry_point", seed=1,
                                           scenario="test", start="random", **kw)
    rows = [summary(f"PPO, {done} steps ({secs:.0f} s)",
                    run_episodes(test(readings=True), Sb3Policy(model)), "SB3 MLP 64x64")]
    if a.champion:
        rows.append(summary("evolved CTRNN", run_episodes(test(), CtrnnPolicy(a.champion, n)),
                            a.champion))
    motion = dict(action="motion", senses=True)
    rows.append(summary("moth (paper parameters)", run_episodes(test(**motion), MothPolicy(n)), ""))
    rows.append(summary("FSM-low", run_episodes(test(**motion), FsmPolicy(n)), "built-in parameters"))
    print(f"\ntest scenario, {n} random starts of seed 1\n")
    print("| policy | P(d_T <= 6 m) | mean d_T (m) | mean C_r | note |")
    print("|---|---|---|---|---|")
    print("\n".join(rows))


if __name__ == "__main__":
    main()
