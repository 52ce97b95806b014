"""Gymnasium environments of the quad-cone-rotor."""

from .quadcone import MODES, QuadConeEnv, observation_index
from .vector import QuadConeVectorEnv

__all__ = ["MODES", "QuadConeEnv", "QuadConeVectorEnv", "observation_index"]
