"""Shared fixtures: the CLI binary (built if absent), a scenario cache, an
evaluator on it and random genomes within the bounds."""

import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import gpuevo

ROOT = pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def gpuevo_bin():
    """The CLI binary: $GPUEVO_BIN, else target/release/gpuevo (built here if absent)."""
    env = os.environ.get("GPUEVO_BIN")
    if env:
        return env
    target = pathlib.Path(os.environ.get("CARGO_TARGET_DIR", ROOT / "target"))
    path = target / "release" / "gpuevo"
    if not path.exists():
        subprocess.run(["cargo", "build", "--release", "--bin", "gpuevo"], cwd=ROOT, check=True)
    return str(path)


@pytest.fixture(scope="session")
def cache_dir(tmp_path_factory):
    """$GPUEVO_CACHE when set (scenarios reused between runs), else a fresh folder."""
    env = os.environ.get("GPUEVO_CACHE")
    if env:
        return env
    return str(tmp_path_factory.mktemp("cache"))


@pytest.fixture(scope="session")
def ev(cache_dir):
    return gpuevo.Evaluator(preset="low", backend="cpu", cache=cache_dir)


@pytest.fixture(scope="session")
def genomes(ev):
    """64 random genomes, uniform within the bounds, float32."""
    lo, hi = ev.bounds
    rng = np.random.default_rng(20)
    return (lo + (hi - lo) * rng.random((64, ev.n_genes))).astype(np.float32)


def write_genome(path, genes):
    """A genome file as `gpuevo eval` reads it (hand-written files may omit the checksum)."""
    doc = {"format": "gpuevo-genome", "version": 1, "genes": [float(v) for v in genes]}
    pathlib.Path(path).write_text(json.dumps(doc))
    return str(path)


def run_cli(bin_, *args):
    p = subprocess.run([bin_, *map(str, args)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    return p
