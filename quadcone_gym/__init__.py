"""quadcone-gym: the quad-cone-rotor (Shen, Ma, Tsuchiya) as a Gymnasium environment.

Importing the package registers ``QuadCone-v0`` (the paper's ideal vehicle, frozen), ``QuadCone-v1`` (the
realistic scenario preset, frozen), ``QuadConeTrack-v1`` (v1 following a moving reference) and ``QuadConeLand-v1``
(v1 coming down on a pad)::

    import gymnasium as gym
    import quadcone_gym

    env = gym.make("QuadCone-v0", mode="rotor_loss")
    vec = gym.make_vec("QuadCone-v0", num_envs=64, vectorization_mode="vector_entry_point")
"""

from __future__ import annotations

import warnings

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
from .envs import ENV_PRESETS, MODES, QuadConeEnv, QuadConeVectorEnv, observation_index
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

for _id, _kwargs in ENV_PRESETS.items():
    if _id not in registry:
        register(
            id=_id,
            entry_point="quadcone_gym.envs.quadcone:QuadConeEnv",
            vector_entry_point="quadcone_gym.envs.vector:QuadConeVectorEnv",
            max_episode_steps=_core.EPISODE_STEPS,
            kwargs=_kwargs,
        )

# v0 is frozen, not deprecated: gymnasium.make("QuadCone-v0") would otherwise warn that a v1 exists. Only that
# notice, for this env id, is silenced; every other warning stays as gymnasium and Python set it.
warnings.filterwarnings("ignore", message=r".*The environment QuadCone-v0 is out of date", category=DeprecationWarning)
