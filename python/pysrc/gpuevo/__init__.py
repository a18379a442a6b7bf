"""gpuevo's batch evaluator from Python.

``gpuevo.Evaluator`` evaluates CTRNN genomes (numpy arrays of shape
(n, 204)) with gpuevo's Rust core, the plan and numbers of
``gpuevo eval``; ``gpuevo.pygmo.OdorProblem`` is a pygmo user-defined
problem over it; ``gpuevo.gym`` is the plume world as Gymnasium
environments (``gpuevo/PlumeNav-v0``, registered on import when
Gymnasium is installed) with the paper's strategies as reference
policies; ``gpuevo.Scenario`` builds scenarios from recorded plume
movies. The package only converts and calls: every number comes from
the Rust library (CPU fast path or wgpu).
"""

from ._gpuevo import CHUNK_RUNS, N_GENES, Evaluator, __version__
from .scenario import Scenario

__all__ = ["Evaluator", "Scenario", "N_GENES", "CHUNK_RUNS", "__version__", "p_within_6m"]


def p_within_6m(result):
    """P(d_T <= 6 m) of one genome's ``evaluate`` result: the fraction of
    its runs that ended within the source radius (``ended``), per genome."""
    return result["ended"].mean(axis=1)


try:
    import gymnasium as _gymnasium  # noqa: F401
except ImportError:  # the gym extra is not installed
    pass
else:
    from .gym import register as _register

    _register()
