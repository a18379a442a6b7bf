"""gpuevo.gym: the env checker, the vector API (shapes, dtypes, autoreset,
seeding), bad actions, rewards, the reference policies against the CLI's
and the evaluator's numbers, render."""

import json
import math

import gymnasium
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env
from gymnasium.vector import AutoresetMode

import gpuevo
from gpuevo.gym import (ENV_ID, CtrnnPolicy, FsmPolicy, MothPolicy, PlumeNavVectorEnv,
                        run_episodes)
from conftest import run_cli, write_genome

T = 2400


def venv(cache_dir, n, **kw):
    return gymnasium.make_vec(ENV_ID, num_envs=n, vectorization_mode="vector_entry_point",
                              cache=cache_dir, **kw)


def test_registered_and_env_checker(cache_dir):
    env = gymnasium.make(ENV_ID, preset="low", cache=cache_dir)
    check_env(env.unwrapped)
    env = gymnasium.make(ENV_ID, preset="low", cache=cache_dir, render_mode="rgb_array",
                         readings=True)
    check_env(env.unwrapped)
    obs, info = env.reset(seed=5)
    assert obs.shape == (7,) and obs.dtype == np.float32
    assert set(info) >= {"d", "passed", "c_sum", "counts", "episode", "run"}


def test_vector_env_spaces_shapes_dtypes(cache_dir):
    env = venv(cache_dir, 6, readings=True)
    assert isinstance(env, gymnasium.vector.VectorEnv) and isinstance(env, PlumeNavVectorEnv)
    assert env.num_envs == 6
    assert env.metadata["autoreset_mode"] == AutoresetMode.NEXT_STEP
    assert env.single_observation_space.shape == (7,)
    assert env.observation_space.shape == (6, 7) and env.action_space.shape == (6, 4)
    assert env.single_action_space.dtype == np.float32
    obs, info = env.reset(seed=2)
    assert obs.dtype == np.float32 and obs.shape == (6, 7)
    assert obs in env.observation_space
    for k in ("d", "passed", "c_sum", "counts"):
        assert info[k].shape[0] == 6 and info["_" + k].all()
    assert info["passed"].dtype == bool and info["d"].dtype == np.float64
    env.action_space.seed(3)
    for _ in range(50):
        obs, rew, term, trunc, info = env.step(env.action_space.sample())
        assert obs in env.observation_space
    assert rew.dtype == np.float64 and rew.shape == (6,)
    assert term.dtype == bool and trunc.dtype == bool and not term.any() and not trunc.any()
    assert "cost" not in info and "episode" not in info
    # the readings: c in 0..255 and c_f as s1, s2 say
    c, cf = obs[:, 4], obs[:, 5]
    np.testing.assert_allclose(obs[:, 1], 2 * cf / 255 - 1, rtol=1e-5, atol=1e-6)
    assert np.all((c >= 0) & (c <= 255))


def test_seeding_is_deterministic(cache_dir):
    rng = np.random.default_rng(0)
    acts = rng.uniform(-1.2, 1.2, (300, 5, 4)).astype(np.float32)

    def roll(seed):
        env = venv(cache_dir, 5)
        obs, _ = env.reset(seed=seed)
        out = [obs]
        rews = []
        for a in acts:
            obs, r, *_ = env.step(a)
            out.append(obs)
            rews.append(r)
        return np.array(out), np.array(rews), env.poses()

    a, b = roll(7), roll(7)
    for x, y in zip(a, b):
        np.testing.assert_array_equal(x, y)
    c = roll(8)
    assert not np.array_equal(a[0][0], c[0][0])
    # a list of seeds: env i under seed s_i is env 0 of a world seeded s_i... on run i
    env = venv(cache_dir, 3)
    obs, info = env.reset(seed=[4, 4, 4])
    obs2, _ = venv(cache_dir, 3).reset(seed=4)
    np.testing.assert_array_equal(obs, obs2)
    np.testing.assert_array_equal(info["run"], [0, 1, 2])
    with pytest.raises(ValueError, match="list of 3"):
        env.reset(seed=[1, 2])


def test_bad_actions(cache_dir):
    env = venv(cache_dir, 4)
    env.reset(seed=1)
    a = np.zeros((4, 4), np.float32)
    a[2, 1] = np.nan
    with pytest.raises(ValueError, match="env 2 is NaN"):
        env.step(a)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros((3, 4)))
    # out-of-range actions are clipped: 7 moves as 1, -inf as -1
    big = np.tile(np.array([7.0, -np.inf, 3.0, 9.0], np.float32), (4, 1))
    clipped = np.tile(np.array([1.0, -1.0, 1.0, 1.0], np.float32), (4, 1))
    e1, e2 = venv(cache_dir, 4), venv(cache_dir, 4)
    e1.reset(seed=1)
    e2.reset(seed=1)
    for _ in range(20):
        o1, r1, *_ = e1.step(big)
        o2, r2, *_ = e2.step(clipped)
    np.testing.assert_array_equal(o1, o2)
    np.testing.assert_array_equal(r1, r2)
    single = gymnasium.make(ENV_ID, cache=cache_dir)
    single.reset(seed=1)
    with pytest.raises(ValueError, match="NaN"):
        single.unwrapped.step(np.array([0, np.nan, 0, 0], np.float32))


def test_autoreset_modes_and_episode_numbering(cache_dir):
    n = 3
    a = np.tile(np.array([0.2, -0.1, 0.5, 0.3], np.float32), (n, 1))
    env = venv(cache_dir, n)
    obs, info = env.reset(seed=9)
    for k in range(T):
        obs, rew, term, trunc, info = env.step(a)
        assert trunc.all() == (k == T - 1)
    assert info["_cost"].all() and np.all(info["episode"] == 0)
    np.testing.assert_array_equal(info["steps"], [T] * n)
    # NEXT_STEP: the next step resets, ignores the action (even NaN), pays 0
    nan = np.full((n, 4), np.nan, np.float32)
    obs_next, rew, term, trunc, info = env.step(nan)
    assert not trunc.any() and np.all(rew == 0) and np.all(info["episode"] == 1)
    np.testing.assert_array_equal(info["run"], np.arange(n) + n)
    # episode 1 of env i is run i + n: the first episode of env i + n in a
    # world of 2n envs
    big, _ = venv(cache_dir, 2 * n).reset(seed=9)
    np.testing.assert_array_equal(obs_next, big[n:])
    # SAME_STEP: the step that ends returns the next episode's first obs
    env2 = venv(cache_dir, n, autoreset_mode=AutoresetMode.SAME_STEP)
    assert env2.metadata["autoreset_mode"] == AutoresetMode.SAME_STEP
    env2.reset(seed=9)
    for k in range(T):
        o2, r2, t2, tr2, i2 = env2.step(a)
    assert tr2.all() and i2["_final_obs"].all()
    np.testing.assert_array_equal(o2, obs_next)
    np.testing.assert_array_equal(i2["final_obs"], obs)
    np.testing.assert_array_equal(i2["final_info"]["cost"], info_cost := i2["cost"])
    assert np.isfinite(info_cost).all()
    # DISABLED: an ended env must be reset (with a mask)
    env3 = venv(cache_dir, n, autoreset_mode="disabled")
    env3.reset(seed=9)
    for k in range(T):
        env3.step(a)
    with pytest.raises(ValueError, match="reset it"):
        env3.step(a)
    o3, i3 = env3.reset(options={"reset_mask": np.ones(n, bool)})
    np.testing.assert_array_equal(o3, obs_next)


@pytest.mark.parametrize("reward", ["dense", "sparse"])
def test_episode_reward_is_minus_cost(cache_dir, reward):
    env = venv(cache_dir, 8, reward=reward, start="plume")
    rng = np.random.default_rng(1)
    obs, _ = env.reset(seed=3)
    total = np.zeros(8)
    for k in range(T):
        a = np.clip(rng.normal(0.3, 0.6, (8, 4)), -1, 1).astype(np.float32)
        obs, rew, term, trunc, info = env.step(a)
        total += rew
        if reward == "sparse" and k < T - 1:
            assert np.all(rew == 0)
    # dense: the sum telescopes to -C_r up to float64 rounding (2400 terms)
    tol = 0.0 if reward == "sparse" else 1e-9
    np.testing.assert_allclose(total, -info["cost"], rtol=0, atol=tol * np.abs(info["cost"]).max())


@pytest.mark.parametrize("start,seed,n", [("random", 3, 7), ("plume", 11, 5)])
def test_ctrnn_policy_equals_evaluator(ev, genomes, cache_dir, start, seed, n):
    g = genomes[5]
    env = venv(cache_dir, n, start=start, seed=seed)
    res = run_episodes(env, CtrnnPolicy(g, n), episodes=1)
    want = ev.evaluate(g, runs=n, seed=seed, scenario="test", start=start)
    # bit for bit
    np.testing.assert_array_equal(res["d_T"][0], want["d_T"][0])
    np.testing.assert_array_equal(res["cost"][0], want["run_cost"][0])
    np.testing.assert_array_equal(res["mi_norm"][0], want["mi_norm"][0])
    np.testing.assert_array_equal(res["ended"][0], want["ended"][0])
    np.testing.assert_array_equal(res["passed"][0], want["passed"][0])


def test_ctrnn_policy_equals_cli_eval(genomes, gpuevo_bin, cache_dir, tmp_path):
    lo, hi = gpuevo.Evaluator(cache=cache_dir).bounds
    # a genome that moves: o3 bias at its upper bound
    g = genomes[9].copy()
    path = write_genome(tmp_path / "g.json", g)
    csv = tmp_path / "runs.csv"
    run_cli(gpuevo_bin, "eval", path, "--backend", "cpu", "--cache", cache_dir, "--runs", 6,
            "--seed", 21, "--scenario", "test", "--save-runs", csv, "-q")
    import pandas as pd
    cli = pd.read_csv(csv)
    env = venv(cache_dir, 6, seed=21)
    res = run_episodes(env, CtrnnPolicy(path, 6), episodes=1)
    np.testing.assert_array_equal(res["d_T"][0], cli["d_T"].to_numpy())
    np.testing.assert_array_equal(res["cost"][0], cli["cost"].to_numpy())
    # the second episode of env i is run i + 6
    env = venv(cache_dir, 3, seed=21)
    two = run_episodes(env, CtrnnPolicy(path, 3), episodes=2)
    np.testing.assert_array_equal(two["d_T"].ravel(), cli["d_T"].to_numpy())
    assert np.all(lo <= g) and np.all(g <= hi)


def test_moth_and_fsm_policies_equal_cli(gpuevo_bin, cache_dir):
    n = 12
    for kind, cmd, start in [("moth", ["moth", "eval", "--t-m", 5.01, "--v", 0.07, "--c-m", 8.66,
                                       "--turn", 10.94], "plume"),
                             ("fsm-low", ["fsm", "eval"], "random")]:
        p = run_cli(gpuevo_bin, *cmd, "--preset", "low", "--runs", n, "--start", start,
                    "--scenario", "test", "--seed", 4, "--cache", cache_dir, "--json")
        cli = json.loads(p.stdout)
        env = venv(cache_dir, n, start=start, seed=4, action="motion", senses=True)
        pol = MothPolicy(n, params=[5.01, 0.07, 8.66, 10.94]) if kind == "moth" else FsmPolicy(n)
        res = run_episodes(env, pol, episodes=1)
        d = [float(v) for v in res["d_T"][0]]
        # the CLI's mean: a sequential sum, as Python's sum()
        assert sum(d) / n == cli["d_T_mean"], kind
        assert res["ended"].mean() == cli["p_within_6m"], kind
    # the paper's moth of the preset by default
    assert MothPolicy(2).strategy[0] == "moth"
    np.testing.assert_allclose(MothPolicy(2).strategy[1], [5.01, 0.07, 8.66, 10.94], rtol=1e-6)
    with pytest.raises(ValueError, match="senses"):
        MothPolicy(2)(np.zeros((2, 4), np.float32), {})


def test_render_shows_plume_and_robots(cache_dir):
    env = venv(cache_dir, 16, render_mode="rgb_array", start="plume")
    env.reset(seed=1)
    for _ in range(30):
        env.step(np.zeros((16, 4), np.float32))
    img = env.render()
    assert img.dtype == np.uint8 and img.ndim == 3 and img.shape[2] == 3
    red = (img[..., 0] == 220) & (img[..., 1] == 30) & (img[..., 2] == 30)
    # robots (red discs) beyond the 6 m circle's red outline
    circle_only = gpuevo.Scenario.of_preset("low", "test", cache=cache_dir).render(30)
    red0 = (circle_only[..., 0] == 220) & (circle_only[..., 1] == 30)
    assert red.sum() > red0.sum() + 16 * 5
    assert len(np.unique(img[..., 0])) > 10   # the plume's grey levels
