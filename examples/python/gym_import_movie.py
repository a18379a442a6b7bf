"""An external plume movie made here (a Gaussian puff model: puffs
released every 6 s at the source, carried by a steady wind, growing as
they diffuse), imported as a scenario, saved, and used by the gym env and
by `gpuevo eval` through a preset file's [plume.scenario_files].

    python examples/python/gym_import_movie.py [--out /tmp/puffs] [--frames 600]

The movie is 1000 frames at 0.25 s of a 60 x 80 grid of 1 m cells (float
concentrations): it is resampled to the robot's 0.5 s, looped to the run's
2400 steps, padded to a square 80 x 80 m area and mapped to the sensor's
0-255 range (the movie's maximum reads 255), as the file's header states.
"""

import argparse
import pathlib

import numpy as np

import gpuevo
from gpuevo.gym import CtrnnPolicy, MothPolicy, PlumeNavVectorEnv, run_episodes, save_png


def puff_movie(frames=1000, dt=0.25, h=60, w=80, cell=1.0, src=(10.0, 30.0), u=1.0,
               period=6.0, sigma0=0.5, diff=0.05, seed=0):
    """Concentration (frames, h, w) of Gaussian puffs in a wind u along +x
    with a small cross-wind meander."""
    rng = np.random.default_rng(seed)
    ys, xs = (np.arange(h) + 0.5) * cell, (np.arange(w) + 0.5) * cell
    X, Y = np.meshgrid(xs, ys)
    conc = np.zeros((frames, h, w), np.float32)
    releases = np.arange(0, frames * dt, period)
    lateral = np.cumsum(rng.normal(0, 0.3, len(releases)))  # each puff's drift (m/s) off the axis
    for k in range(frames):
        t = k * dt
        for r, t0 in enumerate(releases):
            age = t - t0
            if age <= 0:
                continue
            cx = src[0] + u * age
            cy = src[1] + 0.1 * lateral[r] * age
            s2 = sigma0 ** 2 + 2 * diff * age * 10
            conc[k] += (100.0 * sigma0 ** 2 / s2) * np.exp(-((X - cx) ** 2 + (Y - cy) ** 2) / (2 * s2))
    return conc


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", default="/tmp/puffs")
    ap.add_argument("--runs", type=int, default=200)
    ap.add_argument("--champion", help="a run folder or genome file to evaluate on the movie")
    a = ap.parse_args()
    out = pathlib.Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    movie = puff_movie()
    s = gpuevo.Scenario.from_arrays(movie, dt=0.25, cell=1.0, source=(10.0, 30.0),
                                    wind_mean=(1.0, 0.0), resample=True, loop=True, pad=True,
                                    origin="Gaussian puff model (examples/python/gym_import_movie.py)")
    path = out / "puffs.scn"
    s.save(path)
    print(s, "\n", s.info["imported"])
    # a frame of the movie as the robots sense it
    save_png(out / "frame200.png", s.render(200, scale=4))
    # a preset file on the movie's geometry: plume area 80 m, cell 1 m, source (10, 30)
    root = pathlib.Path(__file__).resolve().parents[2]
    text = (root / "configs" / "low.toml").read_text()
    text = text.replace("cell = 0.5", "cell = 1.0").replace("source = [12.0, 40.0]", "source = [10.0, 30.0]")
    text += (f'\n[plume.scenario_files]\ntrain = ["{path}", "{path}", "{path}"]\ntest = "{path}"\n')
    cfg = out / "puffs.toml"
    cfg.write_text(text)
    n = a.runs
    env = PlumeNavVectorEnv(n, config=cfg, scenario="test", start="plume", action="motion",
                            senses=True)
    moth = run_episodes(env, MothPolicy(n), episodes=1)
    print(f"moth (paper parameters) on the movie, {n} plume starts: "
          f"P(d_T <= 6 m) = {moth['ended'].mean():.3f}, mean d_T = {moth['d_T'].mean():.1f} m")
    if a.champion:
        env = PlumeNavVectorEnv(n, config=cfg, scenario="test", start="plume")
        c = run_episodes(env, CtrnnPolicy(a.champion, n), episodes=1)
        print(f"champion on the movie: P(d_T <= 6 m) = {c['ended'].mean():.3f}, "
              f"mean d_T = {c['d_T'].mean():.1f} m")
    print(f"\nthe same file through the CLI:\n  gpuevo eval CHAMPION.json --config {cfg} --scenario test")


if __name__ == "__main__":
    main()
