"""Gymnasium environments of the quad-cone-rotor."""

from .quadcone import MODES, QuadConeEnv
from .vector import QuadConeVectorEnv

__all__ = ["MODES", "QuadConeEnv", "QuadConeVectorEnv"]
