"""``gpuevo.gym``: the plume world for reinforcement learning.

``import gpuevo`` registers ``gpuevo/PlumeNav-v0`` with Gymnasium (when it
is installed: ``pip install "./python[gym]"``):

>>> import gymnasium, gpuevo
>>> env = gymnasium.make("gpuevo/PlumeNav-v0", preset="low")           # one robot
>>> envs = gymnasium.make_vec("gpuevo/PlumeNav-v0", num_envs=4096,
...                           vectorization_mode="vector_entry_point")  # N robots, one Rust call a step

The spaces, episodes, reward, info, autoreset and seeding are documented
in ``gpuevo.gym.env``; the reference policies (an evolved CTRNN, the moth,
the FSMs) in ``gpuevo.gym.policies``.
"""

from .env import PlumeNavEnv, PlumeNavVectorEnv, action_space, observation_space
from .policies import CtrnnPolicy, FsmPolicy, MothPolicy, genome, run_episodes
from .png import save_png

ENV_ID = "gpuevo/PlumeNav-v0"

__all__ = ["PlumeNavEnv", "PlumeNavVectorEnv", "CtrnnPolicy", "MothPolicy", "FsmPolicy",
           "run_episodes", "genome", "save_png", "observation_space", "action_space", "ENV_ID", "register"]


def register():
    """Registers ``gpuevo/PlumeNav-v0`` (``import gpuevo`` does it)."""
    import gymnasium
    if ENV_ID not in gymnasium.registry:
        gymnasium.register(id=ENV_ID, entry_point="gpuevo.gym.env:PlumeNavEnv",
                           vector_entry_point="gpuevo.gym.env:PlumeNavVectorEnv",
                           disable_env_checker=False)
