"""Evaluator.trace: the columns and values of `gpuevo trace`'s trace.csv."""

import numpy as np
import pandas as pd
import pytest

from conftest import run_cli, write_genome


@pytest.mark.parametrize("how", ["start_seed", "start"])
def test_trace_equals_trace_csv(ev, genomes, gpuevo_bin, cache_dir, tmp_path, how):
    g = genomes[3]
    path = write_genome(tmp_path / "g.json", g)
    out = tmp_path / "trace"
    if how == "start_seed":
        cli_args, py_args = ["--start-seed", "4"], dict(start_seed=4)
    else:
        cli_args, py_args = ["--start", "70.5,12.25,-1.5"], dict(start=(70.5, 12.25, -1.5))
    run_cli(gpuevo_bin, "trace", "--genome", path, "--backend", "cpu", "--cache", cache_dir,
            "--out", out, *cli_args)
    csv = pd.read_csv(out / "trace.csv")
    df = pd.DataFrame(ev.trace(g, **py_args))
    assert list(df.columns) == list(csv.columns)
    assert len(df) == len(csv) == ev.steps
    for c in csv.columns:
        np.testing.assert_array_equal(df[c].to_numpy(), csv[c].to_numpy(np.float32), err_msg=c)


def test_trace_bad_input(ev, genomes):
    g = genomes[0]
    with pytest.raises(ValueError, match="lies outside the world"):
        ev.trace(g, start=(500.0, 0.0, 0.0))
    with pytest.raises(ValueError, match="scenario-index 1 but the set has 1 scenario"):
        ev.trace(g, scenario_index=1)
    with pytest.raises(ValueError, match="cannot be used with"):
        ev.trace(g, start=(60.0, 10.0, 0.0), start_seed=2)
    with pytest.raises(ValueError, match="one genome"):
        ev.trace(genomes[:2])
