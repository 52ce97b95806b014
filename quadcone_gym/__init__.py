"""quadcone-gym: the quad-cone-rotor (Shen, Ma, Tsuchiya) as a Gymnasium environment.

Importing the package registers ``QuadCone-v0`` (the paper's ideal vehicle, frozen) and ``QuadCone-v1``
(the realistic scenario preset)::

    import gymnasium as gym
    import quadcone_gym

    env = gym.make("QuadCone-v0", mode="rotor_loss")
    vec = gym.make_vec("QuadCone-v0", num_envs=64, vectorization_mode="vector_entry_point")
"""

from __future__ import annotations

from gymnasium.envs.registration import register, registry

from . import _core
from ._core import (
    centripetal_force,
    clip_admissible,
    cone_range,
    default_params,
    fault_hover_cone_rate,
    fault_hover_oscillation_amplitude,
    hover_inputs,
    hover_rotor_rates,
    is_admissible,
    trade_off_cost,
    trade_off_minimizer,
)
from .envs import MODES, QuadConeEnv, QuadConeVectorEnv, observation_index
from .sim import STATE_FIELDS, QuadConeBatchSim, QuadConeSim

__version__ = _core.__version__

__all__ = [
    "MODES",
    "STATE_FIELDS",
    "QuadConeBatchSim",
    "QuadConeEnv",
    "QuadConeSim",
    "QuadConeVectorEnv",
    "centripetal_force",
    "clip_admissible",
    "cone_range",
    "default_params",
    "fault_hover_cone_rate",
    "fault_hover_oscillation_amplitude",
    "hover_inputs",
    "hover_rotor_rates",
    "is_admissible",
    "observation_index",
    "trade_off_cost",
    "trade_off_minimizer",
]

if "QuadCone-v0" not in registry:
    register(
        id="QuadCone-v0",
        entry_point="quadcone_gym.envs.quadcone:QuadConeEnv",
        vector_entry_point="quadcone_gym.envs.vector:QuadConeVectorEnv",
        max_episode_steps=_core.EPISODE_STEPS,
    )
if "QuadCone-v1" not in registry:
    register(
        id="QuadCone-v1",
        entry_point="quadcone_gym.envs.quadcone:QuadConeEnv",
        vector_entry_point="quadcone_gym.envs.vector:QuadConeVectorEnv",
        max_episode_steps=_core.EPISODE_STEPS,
        kwargs={"preset": "v1"},
    )
