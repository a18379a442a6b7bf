"""Scenarios from arrays (gpuevo.Scenario.from_arrays, gpuevo plume
import): the round trip of a generated scenario's own frames gives the
same results everywhere, and bad movies are refused."""

import json
import subprocess

import numpy as np
import pytest

import gpuevo
from gpuevo.gym import CtrnnPolicy, run_episodes
from conftest import run_cli, write_genome


@pytest.fixture(scope="module")
def original(cache_dir):
    return gpuevo.Scenario.of_preset("low", "test", cache=cache_dir)


@pytest.fixture(scope="module")
def imported(original, tmp_path_factory):
    i = original.info
    s = gpuevo.Scenario.from_arrays(
        original.conc, wind=original.wind, dt=i["dt"], cell=i["cell"], source=i["source"],
        border=i["border"], wind_origin=(i["wx0"], i["wy0"]), wind_cell=i["wdx"],
        seed=i["seed"])
    path = tmp_path_factory.mktemp("imp") / "test.scn"
    s.save(path)
    return s, path


def low_config(tmp_path, files=None, name="low.toml"):
    """configs/low.toml (the built-in low preset), with [plume.scenario_files]."""
    import pathlib
    root = pathlib.Path(__file__).resolve().parents[2]
    text = (root / "configs" / "low.toml").read_text()
    if files:
        train, test = files
        text += "\n[plume.scenario_files]\ntrain = [%s]\ntest = %s\n" % (
            ", ".join(json.dumps(str(t)) for t in train), json.dumps(str(test)))
    p = tmp_path / name
    p.write_text(text)
    return p


def test_round_trip_same_frames_and_header(original, imported):
    s, path = imported
    np.testing.assert_array_equal(s.conc, original.conc)
    np.testing.assert_array_equal(s.wind, original.wind)
    a, b = s.info, original.info
    for k in ("nx", "ny", "cell", "frames", "dt", "wnx", "wny", "wx0", "wy0", "wdx", "area",
              "border", "source", "seed"):
        assert a[k] == b[k], k
    assert a["imported"]["scale"] == 1.0 and a["imported"]["time"] == "as recorded"
    assert "imported" not in b
    back = gpuevo.Scenario.load(path)
    assert back.info == a
    np.testing.assert_array_equal(back.conc, original.conc)


def test_round_trip_evaluates_the_same(imported, genomes, gpuevo_bin, cache_dir, tmp_path):
    _, path = imported
    g = write_genome(tmp_path / "g.json", genomes[3])
    cfg = low_config(tmp_path)
    cfg_files = low_config(tmp_path, files=(["/nonexistent"] * 3, path), name="files.toml")
    args = ["eval", g, "--backend", "cpu", "--cache", cache_dir, "--runs", 9, "--seed", 5,
            "--scenario", "test", "--json"]
    base = json.loads(run_cli(gpuevo_bin, *args, "--config", cfg).stdout)
    imp = json.loads(run_cli(gpuevo_bin, *args, "--config", cfg_files).stdout)
    for k in ("cost_mean", "d_T_mean", "p_within_6m", "mi_norm_mean", "c_mean_mean"):
        assert base[k] == imp[k], k
    # the Python evaluator and the gym env on the file
    ev = gpuevo.Evaluator(config=str(cfg_files), cache=cache_dir)
    assert ev.evaluate(genomes[3], runs=9, seed=5, scenario="test")["cost"][0] == base["cost_mean"]
    env = gpuevo.gym.PlumeNavVectorEnv(9, scenario=str(path), seed=5, cache=cache_dir)
    res = run_episodes(env, CtrnnPolicy(genomes[3], 9), episodes=1)
    assert sum(float(c) for c in res["cost"][0]) / 9 == base["cost_mean"]


def test_cli_import_equals_from_arrays(original, imported, gpuevo_bin, tmp_path):
    s, _ = imported
    i = original.info
    np.save(tmp_path / "conc.npy", original.conc)
    np.save(tmp_path / "wind.npy", original.wind)
    out = tmp_path / "cli.scn"
    run_cli(gpuevo_bin, "plume", "import", "--conc", tmp_path / "conc.npy", "--wind",
            tmp_path / "wind.npy", "--dt", i["dt"], "--cell", i["cell"],
            "--source", "%r,%r" % tuple(i["source"]), "--border", i["border"],
            "--wind-origin=%r,%r" % (i["wx0"], i["wy0"]), "--wind-cell", repr(i["wdx"]),
            "--seed", i["seed"], "--out", out)
    c = gpuevo.Scenario.load(out)
    np.testing.assert_array_equal(c.conc, s.conc)
    np.testing.assert_array_equal(c.wind, s.wind)
    a, b = dict(c.info), dict(s.info)
    a["imported"].pop("origin")
    b["imported"].pop("origin")
    assert a == b


def test_float_movie_mapping_loop_resample_pad():
    f, h, w = 10, 30, 40
    x = np.linspace(0, 1, w)[None, None, :] * np.ones((f, h, 1))
    conc = (x * 3.7).astype(np.float32)
    with pytest.raises(ValueError, match="pad it explicitly"):
        gpuevo.Scenario.from_arrays(conc, dt=0.5, cell=0.5, source=(1, 1), loop=True)
    s = gpuevo.Scenario.from_arrays(conc, dt=0.5, cell=0.5, source=(1, 1), loop=True, pad=True)
    info = s.info
    assert info["frames"] == 2400 and info["nx"] == 40 and info["area"] == 20.0
    assert info["imported"]["scale"] == pytest.approx(255 / 3.7)
    c = s.conc
    assert c[0, 0, -1] == 255 and c[0, 0, 0] == 0 and np.all(c[:, 30:, :] == 0)
    np.testing.assert_array_equal(c[0], c[10])          # looped
    # a movie at 0.25 s, resampled to the robot's 0.5 s (frame 2k)
    m = np.arange(4800 * 2 * 2, dtype=np.float64).reshape(4800, 2, 2) % 251
    r = gpuevo.Scenario.from_arrays(m, dt=0.25, cell=1.0, source=(1, 1), resample=True,
                                    scale=1.0)
    np.testing.assert_array_equal(r.conc[7], np.round(m[14]).astype(np.uint8))
    assert r.info["imported"]["time"] == "resampled (nearest frame)"


def test_refused_movies(gpuevo_bin, tmp_path):
    ok = np.zeros((2400, 8, 8), np.uint8)
    cases = [
        (np.zeros((8, 8), np.uint8), {}, "shape"),
        (np.full((2400, 8, 8), np.nan, np.float32), {}, "NaN"),
        (-np.ones((2400, 8, 8)), {}, "negative"),
        (ok[:100], {}, "loop it explicitly"),
        (ok, {"dt": 0.1}, "resample it explicitly"),
        (ok, {"wind": np.zeros((3, 2, 2, 2), np.float32)}, "wind movie has 3 frames"),
        (ok, {"source": (100.0, 1.0)}, "outside the plume area"),
        (np.zeros((1, 1, 6000), np.uint8), {"pad": True, "loop": True}, "memory"),
        (np.zeros((2400, 8, 8), np.int8).astype(object), {}, "uint8 or float"),
    ]
    for conc, kw, msg in cases:
        kw = {"dt": 0.5, "cell": 0.5, "source": (1.0, 1.0), **kw}
        with pytest.raises(ValueError, match=msg):
            gpuevo.Scenario.from_arrays(conc, **kw)
    # the CLI: exit code 2 and the message
    bad = np.full((2400, 8, 8), np.nan, np.float32)
    np.save(tmp_path / "bad.npy", bad)
    p = subprocess.run([gpuevo_bin, "plume", "import", "--conc", str(tmp_path / "bad.npy"),
                        "--dt", "0.5", "--cell", "0.5", "--source", "1,1", "--out",
                        str(tmp_path / "x.scn")], capture_output=True, text=True)
    assert p.returncode == 2 and "NaN" in p.stderr and "panicked" not in p.stderr
    np.save(tmp_path / "short.npy", ok[:10])
    p = subprocess.run([gpuevo_bin, "plume", "import", "--conc", str(tmp_path / "short.npy"),
                        "--dt", "0.5", "--cell", "0.5", "--source", "1,1", "--out",
                        str(tmp_path / "x.scn")], capture_output=True, text=True)
    assert p.returncode == 2 and "--loop" in p.stderr
    assert not (tmp_path / "x.scn").exists()
    # a scenario file whose geometry is not the preset's
    s = gpuevo.Scenario.from_arrays(ok, dt=0.5, cell=0.5, source=(1.0, 1.0))
    s.save(tmp_path / "small.scn")
    with pytest.raises(ValueError, match="area is 4 but preset low"):
        gpuevo.gym.PlumeNavVectorEnv(2, scenario=str(tmp_path / "small.scn"))
