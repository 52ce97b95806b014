"""Gymnasium environments of the quad-cone-rotor."""

from .quadcone import MODES, OBSERVATION_KEYWORDS, QuadConeEnv, observation_index, shared_columns
from .vector import QuadConeVectorEnv

__all__ = ["ENV_IDS", "ENV_PRESETS", "MODES", "OBSERVATION_KEYWORDS", "QuadConeEnv", "QuadConeVectorEnv",
           "observation_index", "shared_columns"]

#: The registered env ids and the keyword arguments each is registered with: QuadCone-v0, the paper's ideal
#: vehicle (frozen); QuadCone-v1, the same task with the scenario model on (frozen too); QuadConeTrack-v1,
#: v1's vehicle and scenario following a reference r(t) drawn per episode; QuadConeLand-v1, v1's vehicle and
#: scenario coming down on a pad.
ENV_PRESETS: dict[str, dict[str, str]] = {"QuadCone-v0": {}, "QuadCone-v1": {"preset": "v1"},
                                          "QuadConeTrack-v1": {"preset": "v1", "task": "track"},
                                          "QuadConeLand-v1": {"preset": "v1", "task": "land"}}
ENV_IDS = tuple(ENV_PRESETS)
