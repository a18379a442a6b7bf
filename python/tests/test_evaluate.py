"""Evaluator.evaluate: the CLI's numbers, batches, bad input, Ctrl-C."""

import json
import signal
import time

import numpy as np
import pandas as pd
import pytest

import gpuevo
from conftest import run_cli, write_genome


def test_attributes(ev):
    lo, hi = ev.bounds
    assert ev.n_genes == gpuevo.N_GENES == 204
    assert lo.shape == hi.shape == (204,) and np.all(lo < hi)
    assert ev.preset == "low" and ev.backend_used == "cpu"
    assert ev.adapter.startswith("cpu (native")


@pytest.mark.parametrize(
    "opts",
    [
        dict(runs=6, seed=1, scenario="train", start="random"),
        dict(runs=7, seed=3, scenario="test", start="plume"),
    ],
)
def test_equals_cli_eval_json(ev, genomes, gpuevo_bin, cache_dir, tmp_path, opts):
    g = genomes[0]
    path = write_genome(tmp_path / "g.json", g)
    csv = tmp_path / "runs.csv"
    p = run_cli(gpuevo_bin, "eval", path, "--json", "--backend", "cpu", "--cache", cache_dir,
                "--runs", opts["runs"], "--seed", opts["seed"], "--scenario", opts["scenario"],
                "--start", opts["start"], "--save-runs", csv)
    cli = json.loads(p.stdout)
    r = ev.evaluate(g, **opts)
    assert r["cost"].shape == (1,) and r["d_T"].shape == (1, opts["runs"])
    # bit for bit: the mean cost, and every run's components
    assert r["cost"][0] == cli["cost_mean"]
    assert r["ended"].mean() == cli["p_within_6m"]
    assert r["passed"].mean() == cli["p_passed"]
    assert cli["runs"] == opts["runs"]
    runs = pd.read_csv(csv)
    for col, key in [("d_T", "d_T"), ("c_mean", "c_mean"), ("mi_norm", "mi_norm"), ("cost", "run_cost")]:
        np.testing.assert_array_equal(r[key][0], runs[col].to_numpy())
    np.testing.assert_array_equal(r["ended"][0], runs["ended"].to_numpy())
    np.testing.assert_allclose(r["d_T"].mean(), cli["d_T_mean"], rtol=1e-12)
    # float64 input of the same values gives the same numbers
    assert ev.evaluate(g.astype(np.float64), **opts)["cost"][0] == cli["cost_mean"]


def test_cpu_fma_backend_equals_cli(genomes, gpuevo_bin, cache_dir, tmp_path):
    """backend="cpu-fma" (opt-in fused multiply-adds) runs the CLI's
    `--backend cpu-fma` bit for bit, and is not the exact path's."""
    fma = gpuevo.Evaluator(preset="low", backend="cpu-fma", cache=cache_dir)
    assert fma.backend_used == "cpu-fma" and "fused" in fma.adapter
    g = genomes[0]
    path = write_genome(tmp_path / "g.json", g)
    p = run_cli(gpuevo_bin, "eval", path, "--json", "--backend", "cpu-fma", "--cache", cache_dir,
                "--runs", 20, "--seed", 4, "--scenario", "test", "--start", "plume")
    cli = json.loads(p.stdout)
    assert cli["backend_used"] == "cpu-fma"
    r = fma.evaluate(g, runs=20, seed=4, scenario="test", start="plume")
    assert r["cost"][0] == cli["cost_mean"]
    exact = gpuevo.Evaluator(preset="low", backend="cpu", cache=cache_dir)
    e = exact.evaluate(genomes[:8], runs=20, seed=4, start="plume")
    f = fma.evaluate(genomes[:8], runs=20, seed=4, start="plume")
    assert np.any(e["d_T"] != f["d_T"]), "cpu-fma gave the exact path's bits"


def test_batch_of_64_equals_64_single_calls(ev, genomes):
    batch = ev.evaluate(genomes, runs=6, seed=5)
    assert batch["cost"].shape == (64,)
    assert batch["passed"].dtype == bool and batch["mi_norm"].shape == (64, 6)
    singles = [ev.evaluate(g, runs=6, seed=5) for g in genomes]
    for k in ["cost", "d_T", "c_mean", "passed", "ended", "mi_norm", "run_cost"]:
        np.testing.assert_array_equal(batch[k], np.concatenate([s[k] for s in singles]))
    # the costs differ between genomes (a real comparison, not 64 copies)
    assert len(set(batch["cost"].tolist())) > 32


def test_crn_and_seed(ev, genomes):
    a = ev.evaluate(genomes[:4], runs=6, seed=2, crn=True)
    b = ev.evaluate(genomes[:4], runs=6, seed=2, crn=False)
    # genome 0 has the same runs either way; others get their own without CRN
    np.testing.assert_array_equal(a["d_T"][0], b["d_T"][0])
    assert not np.array_equal(a["d_T"][1:], b["d_T"][1:])
    # under CRN identical genomes get identical results
    twins = ev.evaluate(np.stack([genomes[1], genomes[1]]), runs=6, seed=2)
    np.testing.assert_array_equal(twins["d_T"][0], twins["d_T"][1])
    c = ev.evaluate(genomes[:4], runs=6, seed=3)
    assert not np.array_equal(a["d_T"], c["d_T"])


def test_threads_change_nothing(cache_dir, genomes, ev):
    one = gpuevo.Evaluator(preset="low", backend="cpu", cache=cache_dir, threads=1)
    assert one.adapter == "cpu (native, 1 threads)"
    np.testing.assert_array_equal(one.evaluate(genomes[:8], runs=4)["cost"],
                                  ev.evaluate(genomes[:8], runs=4)["cost"])


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda g: g[:203], "shape"),
        (lambda g: np.stack([g, g])[:, None, :], "shape"),
        (lambda g: np.zeros((0, 204), np.float32), "shape"),
        (lambda g: g.astype(np.int64), "dtype int64"),
        (lambda g: [1.0] * 204, "not a list"),
        (lambda g: np.where(np.arange(204) == 7, np.nan, g), "gene 7 (") ,
        (lambda g: np.where(np.arange(204) == 0, 1e6, g), "outside its bounds"),
    ],
)
def test_bad_genomes_raise_value_error(ev, genomes, make, message):
    bad = make(genomes[0].astype(np.float64))
    with pytest.raises(ValueError) as e:
        ev.evaluate(bad)
    text = str(e.value)
    if message == "not a list":
        assert "not a list" in text
    else:
        assert message in text, text


def test_bad_genome_in_a_batch_is_named(ev, genomes):
    g = genomes[:3].copy()
    g[2, 5] = np.nan
    with pytest.raises(ValueError, match=r"genome 2: gene 5 \(.*\) is not a finite number"):
        ev.evaluate(g)


def test_bad_options_raise_value_error(ev, genomes, cache_dir):
    with pytest.raises(ValueError, match=r"invalid value 'medium' for '--preset <PRESET>' \[possible values: low, high\]"):
        gpuevo.Evaluator(preset="medium", cache=cache_dir)
    with pytest.raises(ValueError, match="invalid value 'tpu' for '--backend"):
        gpuevo.Evaluator(backend="tpu", cache=cache_dir)
    with pytest.raises(ValueError, match="invalid value 'val' for '--scenario"):
        ev.evaluate(genomes[0], scenario="val")
    with pytest.raises(ValueError, match="invalid value 'box' for '--start"):
        ev.evaluate(genomes[0], start="box")
    with pytest.raises(ValueError, match="runs must be at least 1"):
        ev.evaluate(genomes[0], runs=0)
    with pytest.raises(ValueError):
        gpuevo.Evaluator(config="/nonexistent/preset.toml", cache=cache_dir)


def test_ctrl_c_stops_between_chunks(ev, genomes):
    # 8 chunks of CHUNK_RUNS runs; Ctrl-C (SIGINT's flag) arrives half-way
    # through the first, timed on a warm chunk (the first call of a process
    # may include one-time costs), so it lands well before the last check
    chunks = 8
    n = chunks * gpuevo.CHUNK_RUNS // 2
    big = np.repeat(genomes[:1], n, axis=0)
    one = big[: gpuevo.CHUNK_RUNS // 2]
    ev.evaluate(one, runs=2)
    # (the shortest of three: a stall of the shared machine in one of them
    # would put the interrupt after the whole evaluation)
    one_chunk = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        ev.evaluate(one, runs=2)
        one_chunk = min(one_chunk, time.perf_counter() - t0)
    # a real signal half-way through the first chunk: the kernel sets
    # Python's flag from whichever thread it lands on (a timer thread would
    # first need the GIL and a free core, which the evaluation's own threads
    # hold; in CI it once ran only after the whole evaluation), and the
    # handler runs when the evaluator checks for signals between chunks, as
    # Ctrl-C's does
    def interrupt(signum, frame):
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGALRM, interrupt)
    try:
        t0 = time.perf_counter()
        signal.setitimer(signal.ITIMER_REAL, one_chunk / 2)
        with pytest.raises(KeyboardInterrupt):
            ev.evaluate(big, runs=2)
        took = time.perf_counter() - t0
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
    # stopped after one or two chunks, not after all eight
    assert took < 0.5 * chunks * one_chunk, (took, one_chunk)
    # the evaluator is still usable afterwards
    assert ev.evaluate(genomes[0], runs=2)["cost"].shape == (1,)
