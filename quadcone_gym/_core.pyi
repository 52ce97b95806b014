"""Type stubs of the compiled module `quadcone_gym._core` (src/python/)."""

from collections.abc import Sequence
from typing import Any, Literal, TypedDict, final, type_check_only

import numpy as np
from numpy.typing import NDArray
from typing_extensions import Unpack

# BEGIN GENERATED: written by `python -m quadcone_gym._stubs` from `_core`; do not edit.
__all__ = [
    "Simulator",
    "EnvCoreHandle",
    "hover_rotor_rates",
    "hover_inputs",
    "fault_hover_cone_rate",
    "fault_hover_oscillation_amplitude",
    "cone_range",
    "centripetal_force",
    "trade_off_cost",
    "trade_off_minimizer",
    "ground_effect_ratio",
    "is_admissible",
    "clip_admissible",
    "default_params",
    "STATE_LEN",
    "OBS_LEN",
    "ACT_LEN",
    "MODES",
    "EPISODE_STEPS",
    "HOVER_CONE_ANGLES",
    "REWARD_TERMS",
    "TOUCHDOWN_FIGURES",
    "OUTCOMES",
    "PARAMETER_NAMES",
    "KEYWORDS",
    "STATE_FIELDS",
    "FAULT_PATTERNS",
    "SENSOR_GROUPS",
    "SENSOR_UNITS",
    "__version__",
]

@type_check_only
class _PhysicsKeywords(TypedDict, total=False):
    phi: float | None
    motor_tau: float | None
    cone_motor_tau: float | None
    rotor_motor_tau: float | None
    arm_length: float | None
    link_length: float | None
    gravity: float | None
    mass: float | None
    body_inertia: Sequence[float] | None
    cone_inertia_transverse: float | None
    cone_inertia_axial: float | None
    rotor_inertia_transverse: float | None
    rotor_inertia_axial: float | None
    k_f: float | None
    k_m: float | None
    dt: float | None
    cone_rate_max: float | None
    rotor_rate_max: float | None

@type_check_only
class _EnvKeywords(_PhysicsKeywords, total=False):
    preset: Literal["v0", "v1"] | None
    mode: Literal["healthy", "rotor_loss", "fault_injection"] | None
    target: Sequence[float] | None
    fault_window: Sequence[float] | None
    fault_at_start_probability: float | None
    failed_rotors: Literal["all", "none", "random"] | int | Sequence[int] | None
    fault_pattern_weights: Sequence[float] | None
    rotor_effectiveness: Sequence[float] | None
    stuck_cones: int | Sequence[int] | None
    motor_tau_range: Sequence[float] | None
    action_delay: int | None
    action_delay_range: Sequence[float] | None
    observation_delay: int | None
    observation_delay_range: Sequence[float] | None
    noise_position: float | None
    noise_velocity: float | None
    noise_attitude: float | None
    noise_body_rates: float | None
    noise_cone_angles: float | None
    noise_motor_rates: float | None
    bias_position: float | None
    bias_velocity: float | None
    bias_attitude: float | None
    bias_body_rates: float | None
    bias_cone_angles: float | None
    bias_motor_rates: float | None
    randomize_mass: float | None
    randomize_inertia: float | None
    randomize_k_f: float | None
    randomize_k_m: float | None
    randomize_arm_length: float | None
    wind_max: float | None
    gust_max: float | None
    gust_moment_max: float | None
    gusts: int | None
    gust_duration: Sequence[float] | None
    disturbance_horizon: float | None
    terminate_distance: float | None
    allow_reverse_cone: bool | None
    substeps: int | None
    observation: Literal["v0", "v1"] | None
    action_history: int | None
    observe_loop: bool | None
    task: Literal["hover", "track", "land"] | None
    reference: Literal["mixed", "figure_eight", "smooth", "constant"] | None
    reference_speed_max: float | None
    reference_accel_max: float | None
    reference_half_width: Sequence[float] | None
    reference_period: Sequence[float] | None
    reference_extent: float | None
    reference_preview: Sequence[float] | None
    start_height: Sequence[float] | None
    landing_gear: float | None
    descent_speed: Sequence[float] | None
    ground_effect_radius: float | None
    touchdown_miss_bonus: float | None
    reward_position: float | None
    reward_velocity: float | None
    reward_body_rate: float | None
    reward_tilt: float | None
# END GENERATED

STATE_LEN: int
OBS_LEN: int
ACT_LEN: int
REWARD_TERMS: list[str]
TOUCHDOWN_FIGURES: list[str]
OUTCOMES: list[str]
PARAMETER_NAMES: list[str]
MODES: list[str]
EPISODE_STEPS: int
HOVER_CONE_ANGLES: list[float]
KEYWORDS: list[dict[str, Any]]
STATE_FIELDS: dict[str, tuple[int, int]]
FAULT_PATTERNS: list[str]
SENSOR_GROUPS: list[str]
SENSOR_UNITS: list[str]
__version__: str

@final
class Simulator:
    """N vehicles sharing one set of parameters, stepped together (the low-level simulator)."""

    def __new__(
        cls, num_vehicles: int = 1, num_threads: int = 1, **kwargs: Unpack[_PhysicsKeywords]
    ) -> Simulator: ...
    @property
    def num_vehicles(self) -> int: ...
    @property
    def num_threads(self) -> int: ...
    @property
    def time(self) -> float: ...
    @time.setter
    def time(self, t: float) -> None: ...
    def params(self) -> dict[str, Any]: ...
    def states(self) -> NDArray[np.float64]: ...
    def set_states(self, states: NDArray[np.float64]) -> None: ...
    def step(self, inputs: NDArray[np.float64], n: int = 1) -> None: ...
    def inputs(self) -> NDArray[np.float64]: ...
    def acceleration(self) -> NDArray[np.float64]: ...
    def angular_acceleration(self) -> NDArray[np.float64]: ...
    def euler(self) -> NDArray[np.float64]: ...
    def angular_momentum(self) -> NDArray[np.float64]: ...

@final
class EnvCoreHandle:
    """N environments of QuadCone-v0/v1 stepped in one call."""

    def __new__(
        cls, num_envs: int = 1, num_threads: int = 1, max_steps: int = 0, **kwargs: Unpack[_EnvKeywords]
    ) -> EnvCoreHandle: ...
    @property
    def num_envs(self) -> int: ...
    @property
    def control_dt(self) -> float: ...
    @property
    def mode(self) -> str: ...
    @property
    def target(self) -> tuple[float, float, float]: ...
    @property
    def max_steps(self) -> int: ...
    @property
    def observation(self) -> str: ...
    @property
    def task(self) -> str: ...
    def params(self) -> dict[str, Any]: ...
    def config(self) -> dict[str, Any]: ...
    def check_episode_steps(self, max_steps: int) -> None: ...
    def observation_layout(self) -> list[tuple[str, int, int, str, str]]: ...
    def scenario(self, i: int) -> dict[str, Any]: ...
    def scenarios(self, mask: NDArray[np.bool_]) -> dict[str, NDArray[Any]]: ...
    def failed_mask(self, i: int) -> list[bool]: ...
    def observation_bounds(self) -> tuple[NDArray[np.float32], NDArray[np.float32]]: ...
    def snapshot(self) -> bytes: ...
    def restore(self, data: bytes) -> None: ...
    def seed(self, i: int, seed: int) -> None: ...
    def reset(self, i: int, perturb: bool = True) -> None: ...
    def step(
        self, actions: NDArray[np.float32], autoreset: str
    ) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]: ...
    def advance(self, actions: NDArray[np.float32], steps: int, autoreset: str) -> None: ...
    def outputs(
        self,
    ) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_], NDArray[np.bool_]]: ...
    def details(self) -> dict[str, NDArray[Any]]: ...
    def rotor_failed(self, i: int) -> bool: ...
    def step_one(
        self, action: object
    ) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]: ...
    def reset_one(self, perturb: bool = True) -> tuple[NDArray[np.float32], dict[str, Any]]: ...
    def states(self) -> NDArray[np.float64]: ...
    def final_states(self) -> NDArray[np.float64]: ...
    def state(self, i: int) -> NDArray[np.float64]: ...
    def set_state(self, i: int, state: NDArray[np.float64]) -> None: ...
    def geometry(self, i: int) -> dict[str, NDArray[np.float64]]: ...
    def map_action(
        self, action: NDArray[np.float64], rotor_failed: bool | Sequence[bool]
    ) -> NDArray[np.float64]: ...

def hover_rotor_rates(**kwargs: Any) -> tuple[float, float]: ...
def hover_inputs(**kwargs: Any) -> NDArray[np.float64]: ...
def fault_hover_cone_rate(**kwargs: Any) -> float: ...
def fault_hover_oscillation_amplitude(**kwargs: Any) -> float: ...
def cone_range(phi: float, **kwargs: Any) -> float: ...
def centripetal_force(phi: float, **kwargs: Any) -> float: ...
def trade_off_cost(phi: float, mu: float, **kwargs: Any) -> float: ...
def trade_off_minimizer(mu: float, **kwargs: Any) -> float: ...
def ground_effect_ratio(radius: float, z: float) -> float: ...
def is_admissible(
    cone_rate: float, rotor_rate: float, rotor_failed: bool = False, allow_reverse: bool = False
) -> bool: ...
def clip_admissible(
    cone_rate: float, rotor_rate: float, rotor_failed: bool = False, allow_reverse: bool = False
) -> tuple[float, float]: ...
def default_params() -> dict[str, Any]: ...
