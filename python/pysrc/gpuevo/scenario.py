"""``gpuevo.Scenario``: a scenario (plume frames and wind) in memory: a
preset's, a file's, or one imported from numpy arrays of a recorded or
external plume (``Scenario.from_arrays``, the Python side of ``gpuevo
plume import``). The mapping, stated in the file's header (``info
["imported"]``):

* sensor: u8 = min(255, round(value * scale)); ``scale`` defaults to 1
  for uint8 movies and to 255 / max for float movies. NaN, infinite or
  negative values raise ValueError.
* space: cell (i, j) of a frame (row i, column j) covers x in [j cell,
  (j + 1) cell), y in [i cell, (i + 1) cell) (row 0 at y = 0). The plume
  area is square: a movie with H != W needs ``pad=True`` (zeros at high
  y or x).
* wind: (frames, H', W', 2) float (u, v in m/s per node; frames equal to
  the movie's, or 1 for a steady field); node (i, j) at (x0 + j s,
  y0 + i s), by default x0 = y0 = 0 and s = W cell / (W' - 1) (the grid
  spans the movie), else ``wind_origin`` and ``wind_cell``; outside the
  grid the nearest edge. No wind: a constant ``wind_mean`` (u, v)
  (default: the preset's mean wind along +x).
* time: scenario frame k is movie frame k when ``dt`` is the robot's
  0.5 s; another interval needs ``resample=True`` (frame round(k 0.5 /
  dt)); a movie shorter than the run (2400 steps) needs ``loop=True``
  (frame index modulo the movie's frames). Otherwise ValueError.
* size: the memory it needs is checked first (ValueError when it does
  not fit).

To use a saved file everywhere a generated scenario is used (evolve,
eval, compare, the gym env), name it in a preset file whose [plume] area,
cell, border and source are the file's::

    [plume.scenario_files]
    train = ["movie.scn", "movie.scn", "movie.scn"]
    test = "movie.scn"

and pass ``--config`` (``config=`` in Python); the gym env also takes
``scenario="movie.scn"`` directly.
"""

import numpy as np

from ._gpuevo import Scenario as _Scenario


class Scenario:
    """A scenario in memory (see the module docs)."""

    def __init__(self, inner):
        self._s = inner

    @classmethod
    def from_arrays(cls, conc, wind=None, dt=0.5, cell=0.5, source=(12.0, 40.0), *,
                    wind_mean=None, scale=None, loop=False, resample=False, pad=False,
                    border=None, wind_origin=None, wind_cell=None, seed=0, preset="low",
                    config=None, origin="numpy arrays"):
        """A scenario from a concentration movie ``conc`` (frames, H, W)
        (uint8 or float) and optionally its ``wind`` (see the module docs)."""
        c = np.asarray(conc)
        if c.dtype not in (np.uint8, np.float32, np.float64):
            if np.issubdtype(c.dtype, np.integer) or np.issubdtype(c.dtype, np.floating):
                c = c.astype(np.float64)
            else:
                raise ValueError(f"conc must be a uint8 or float array, not {c.dtype}")
        if c.ndim != 3:
            raise ValueError(f"conc must have shape (frames, H, W), got {c.shape}")
        w = None
        if wind is not None:
            w = np.asarray(wind)
            if not (np.issubdtype(w.dtype, np.floating) or np.issubdtype(w.dtype, np.integer)):
                raise ValueError(f"wind must be a float array, not {w.dtype}")
            if w.ndim != 4 or w.shape[-1] != 2:
                raise ValueError(f"wind must have shape (frames, H', W', 2), got {w.shape}")
            w = np.ascontiguousarray(w, dtype=np.float32)
        pair = (lambda v, name: None if v is None else _pair(v, name))
        inner = _Scenario.from_arrays(
            np.ascontiguousarray(c), w, pair(wind_mean, "wind_mean"), float(dt), float(cell),
            _pair(source, "source"), None if scale is None else float(scale), bool(loop),
            bool(resample), bool(pad), None if border is None else float(border),
            pair(wind_origin, "wind_origin"), None if wind_cell is None else float(wind_cell),
            int(seed), preset, None if config is None else str(config), str(origin))
        return cls(inner)

    @classmethod
    def load(cls, path):
        """A scenario file (checked: version, sizes, CRC-32)."""
        return cls(_Scenario.load(str(path)))

    @classmethod
    def of_preset(cls, preset="low", scenario="test", index=0, cache=None, config=None):
        """Scenario ``index`` of a preset's "test" or "train" set, from the
        scenario cache (generated there when missing)."""
        return cls(_Scenario.of_preset(preset, scenario, int(index),
                                       None if cache is None else str(cache),
                                       None if config is None else str(config)))

    def save(self, path):
        """Writes the scenario file (version, CRC-32, atomic write)."""
        self._s.save(str(path))

    @property
    def info(self):
        """The file header (geometry, provenance, ``imported``) as a dict."""
        return self._s.info

    @property
    def conc(self):
        """The u8 frames (frames, ny, nx), row 0 at y = 0 (a copy)."""
        return self._s.conc

    @property
    def wind(self):
        """The wind (frames, wny, wnx, 2) float32, m/s (a copy)."""
        return self._s.wind

    def render(self, k=0, scale=2):
        """An RGB frame (H, W, 3) uint8 of frame k."""
        return self._s.render(int(k), int(scale))

    def __repr__(self):
        return repr(self._s)


def _pair(v, name):
    t = tuple(float(x) for x in v)
    if len(t) != 2:
        raise ValueError(f"{name} must be two numbers, got {v!r}")
    return t
