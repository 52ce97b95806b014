"""The single-vehicle environment ``QuadCone-v0``."""

from __future__ import annotations

import math
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from numpy.typing import NDArray

from .. import _core
from .._validate import as_real_array, check_choice, check_real

__all__ = ["MODES", "QuadConeEnv", "make_core", "RESET_OPTIONS"]

MODES = ("healthy", "rotor_loss", "fault_injection")
RESET_OPTIONS = ("perturb",)

#: Keyword arguments of the environment (besides physics parameter overrides).
ENV_KWARGS = (
    "mode", "phi", "target", "fault_window", "motor_tau", "cone_motor_tau", "rotor_motor_tau",
    "terminate_distance", "allow_reverse_cone", "substeps", "render_mode", "render_size",
)

OBSERVATION_LAYOUT = (
    ("position_error", 3), ("velocity", 3), ("rotation", 9), ("body_rates", 3),
    ("sin_cone_angles", 4), ("cos_cone_angles", 4), ("cone_rates", 4), ("rotor_rates", 4),
    ("rotor_failed", 1),
)


def make_core(num_envs: int, num_threads: int, max_steps: int, *, mode: str = "healthy",
              phi: float = math.pi / 10, target: Any = (0.0, 0.0, 1.0), fault_window: Any = (1.0, 5.0),
              motor_tau: float = 0.0, cone_motor_tau: float | None = None,
              rotor_motor_tau: float | None = None, terminate_distance: float = 2.0,
              allow_reverse_cone: bool = False, substeps: int = 10, **params: Any) -> Any:
    """Checks the environment's keyword arguments and builds its Rust core (`_core.EnvCoreHandle`)."""
    check_choice("mode", mode, MODES)
    unknown = [k for k in params if k not in _core.PARAMETER_NAMES and k != "body_inertia"]
    if unknown:
        raise TypeError(
            f"unknown keyword argument {unknown[0]!r}; allowed: {', '.join(ENV_KWARGS)}, or a physics "
            f"parameter: {', '.join(_core.PARAMETER_NAMES)}, body_inertia"
        )
    if "mode" in params:  # pragma: no cover - caught by Python's own signature
        raise TypeError("mode given twice")
    phi = check_real("phi", phi)  # its range [0, pi/4) is checked with the other parameters, in Rust
    tgt = as_real_array("target", target, (3,))
    window = as_real_array("fault_window", fault_window, (2,))
    motor_tau = check_real("motor_tau", motor_tau, 0.0)
    cone_tau = motor_tau if cone_motor_tau is None else check_real("cone_motor_tau", cone_motor_tau, 0.0)
    rotor_tau = motor_tau if rotor_motor_tau is None else check_real("rotor_motor_tau", rotor_motor_tau, 0.0)
    terminate_distance = check_real("terminate_distance", terminate_distance)
    if not isinstance(allow_reverse_cone, (bool, np.bool_)):
        raise TypeError(f"allow_reverse_cone must be a bool, got {allow_reverse_cone!r}")
    if isinstance(substeps, bool) or not isinstance(substeps, (int, np.integer)) or substeps < 1:
        raise ValueError(f"substeps = {substeps!r} is invalid: must be an int >= 1")
    return _core.EnvCoreHandle(
        mode, num_envs, num_threads, int(substeps), (float(tgt[0]), float(tgt[1]), float(tgt[2])),
        (float(window[0]), float(window[1])), int(max_steps), terminate_distance,
        bool(allow_reverse_cone), phi=phi, cone_motor_tau=cone_tau, rotor_motor_tau=rotor_tau, **params,
    )


class CoreOwner:
    """Owns a Rust core built by `make_core`; pickling and deep copies rebuild it from its arguments and
    restore its snapshot (state, generator position, counters), so a copy continues exactly."""

    _core: Any
    _core_args: tuple[int, int, int, dict[str, Any]]

    def _build_core(self, num_envs: int, num_threads: int, max_steps: int, kwargs: dict[str, Any]) -> None:
        self._core_args = (num_envs, num_threads, max_steps, dict(kwargs))
        self._core = make_core(num_envs, num_threads, max_steps, **kwargs)

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        state["_core"] = self._core.snapshot()
        state.pop("_renderer", None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        snapshot = state.pop("_core")
        self.__dict__.update(state)
        self._renderer = None
        n, threads, max_steps, kwargs = self._core_args
        self._core = make_core(n, threads, max_steps, **kwargs)
        self._core.restore(snapshot)


def observation_space(core: Any) -> spaces.Box:
    low, high = core.observation_bounds()
    return spaces.Box(low=low, high=high, dtype=np.float32)


def action_space() -> spaces.Box:
    return spaces.Box(low=-1.0, high=1.0, shape=(8,), dtype=np.float32)


def check_reset_options(options: dict[str, Any] | None, extra: tuple[str, ...] = ()) -> bool:
    """The ``perturb`` flag of the reset options (default True); unknown options are errors."""
    if options is None:
        return True
    if not isinstance(options, dict):
        raise TypeError(f"options must be a dict or None, got {options!r}")
    for key in options:
        if key not in RESET_OPTIONS + extra:
            raise ValueError(f"unknown reset option {key!r}; allowed: {', '.join(RESET_OPTIONS + extra)}")
    perturb = options.get("perturb", True)
    if not isinstance(perturb, (bool, np.bool_)):
        raise TypeError(f"options['perturb'] must be a bool, got {perturb!r}")
    return bool(perturb)


def open_loop_action(core: Any, rotor_failed: bool) -> NDArray[np.float32]:
    """The action that commands the paper's open-loop inputs: the symmetric hover of eq. 28-29
    (healthy rotors) or the fault hover θ̇_i = θ̇_c of eq. 30-33 (failed rotors)."""
    p = core.params()
    if rotor_failed:
        rate = _core.fault_hover_cone_rate(phi=p["phi"], mass=p["mass"], gravity=p["gravity"], k_f=p["k_f"])
        a_cone = 2.0 * rate / p["cone_rate_max"] - 1.0
        return np.array([a_cone] * 4 + [-1.0] * 4, dtype=np.float32)
    w13, w24 = _core.hover_rotor_rates(phi=p["phi"], mass=p["mass"], gravity=p["gravity"], k_f=p["k_f"])
    a = [2.0 * w / p["rotor_rate_max"] - 1.0 for w in (w13, w24, w13, w24)]
    return np.array([0.0] * 4 + a, dtype=np.float32)


def open_loop_actions(core: Any) -> NDArray[np.float32]:
    """Per environment of a core, `open_loop_action` for its current rotor state, shape (N, 8)."""
    return np.stack([open_loop_action(core, core.rotor_failed(i)) for i in range(core.num_envs)])


class QuadConeEnv(CoreOwner, gym.Env[NDArray[np.float32], NDArray[np.float32]]):
    r"""Hover the quad-cone-rotor at a target, with healthy rotors, after losing all four rotor motors,
    or through that loss mid-flight.

    ## Description
    The quad-cone-rotor (Shen, Ma, Tsuchiya) is a tilt quadrotor: each of its four propellers sits on a
    cone motor that swings the thrust axis around a cone of half-angle φ. Its eight inputs are the
    cone-motor rates θ̇_1..4 and the rotor-motor rates ϖ_1..4. Because a spinning cone motor also spins
    its propeller (Ω_i = θ̇_i cos φ + ϖ_i, eq. 26), the vehicle can still make lift when every rotor
    motor has failed. The dynamics are the paper's 8-input Newton-Euler model (eq. 6-27), integrated by
    RK4 at 1 ms in Rust; the policy acts at 100 Hz.

    Modes (`mode`):
    - `"healthy"`: all motors work; the start is the symmetric hover of Section IV (θ = (0, π, 0, π)).
    - `"rotor_loss"`: the rotor motors are dead from the first step (ϖ ≡ 0); the start has the cone
      motors at the open-loop fault-hover rate θ̇_c (eq. 30-33), so the task is to stay up.
    - `"fault_injection"`: healthy hover until an instant drawn uniformly among the control steps
      inside `fault_window`, then all four rotor motors die (stuck at ϖ = 0, Prop. 6).

    ## Action Space
    `Box(-1, 1, (8,), float32)`: cone-motor commands for arms 1..4, then rotor-motor commands. Finite
    values outside [-1, 1] are clipped; NaN or infinity raise `ValueError` and leave the state unchanged.
    The mapping to motor rates is linear, then clipped into the admissible region of eq. 37:

    | rotors  | cone rate θ̇_i                        | rotor rate ϖ_i              | eq. 37 clipping        |
    |---------|---------------------------------------|-----------------------------|------------------------|
    | healthy | a_i · ϖ_max / 10                      | (a_{4+i} + 1)/2 · ϖ_max     | θ̇_i ∈ [−ϖ_i/10, ϖ_i/10] |
    | failed  | (a_i + 1)/2 · θ̇_max (speed motors)    | 0                           | θ̇_i ≥ 0 (Fig. 15)      |

    With `allow_reverse_cone=True` the failed-mode cone rate is a_i · θ̇_max (eq. 37 leaves it
    unrestricted). By default ϖ_max = 2·ϖ_2 of eq. 29 and θ̇_max = 2·θ̇_c of eq. 32-33 (≈ 804 and
    799 rad/s at φ = π/10), so the zero action commands the fault hover exactly and is within 10 % of
    the healthy hover. `info["applied_rates"]` holds the eight rates actually applied (rad/s).

    ## Observation Space
    `Box(35,)`, float32; every entry is clipped into the bounds below.

    | index | observation                                   | unit  | bounds                   |
    |-------|-----------------------------------------------|-------|--------------------------|
    | 0-2   | position − target (world, Z up)               | m     | ±2·terminate_distance    |
    | 3-5   | velocity (world)                              | m/s   | ±20                      |
    | 6-14  | rotation matrix body→world, row-major         | -     | [-1, 1]                  |
    | 15-17 | body rates p, q, r                            | rad/s | ±50                      |
    | 18-21 | sin θ_1..4 (cone angles)                      | -     | [-1, 1]                  |
    | 22-25 | cos θ_1..4                                    | -     | [-1, 1]                  |
    | 26-29 | applied cone rates / θ̇_max                    | -     | [-1, 1]                  |
    | 30-33 | applied rotor rates / ϖ_max                   | -     | [0, 1]                   |
    | 34    | rotor motors failed (1) or healthy (0)        | -     | [0, 1]                   |

    ## Rewards
    Per step: `r = 1 − ‖p − p_target‖ − 0.1‖v‖ − 0.02‖ω_B‖ − 0.5(1 − cos tilt)`, tilt being the angle
    between body Z and world Z. `info["reward_terms"]` gives the five terms (`alive`, `position`,
    `velocity`, `body_rate`, `tilt`); their sum is the reward. A diverged step gets reward 0.

    ## Starting State
    Drawn from the seed of `reset(seed=...)` by a per-environment Rust generator: position target ±0.1 m
    per axis, velocity ±0.1 m/s per axis, roll and pitch ±5°, yaw ±10°, body rates ±0.1 rad/s, cone
    angles nominal ±0.05 rad (nominal (0, π, 0, π) with healthy rotors; in `rotor_loss`, a common
    phase uniform in [0, 2π)), all uniform. Motor rates start at the nominal hover (eq. 28-29, or
    θ̇_c with failed rotors). `reset(options={"perturb": False})` gives the nominal start exactly
    (at the target, level, at rest, phase 0).

    ## Episode End
    Termination: the distance to the target exceeds `terminate_distance` (default 2 m), or the state
    diverges (non-finite, or beyond 1e6 in any entry): then `info["diverged"]` is True, the state and
    observation stay at the last finite step, and the reward is 0. Truncation: the time limit only,
    1000 steps = 10 s (`max_episode_steps` of the registration).

    ## Arguments
    ```python
    import gymnasium as gym
    import quadcone_gym  # registers QuadCone-v0
    env = gym.make("QuadCone-v0", mode="rotor_loss", render_mode="rgb_array")
    ```

    | argument             | default          | meaning                                                     |
    |----------------------|------------------|-------------------------------------------------------------|
    | `mode`               | `"healthy"`      | `"healthy"`, `"rotor_loss"` or `"fault_injection"`          |
    | `phi`                | π/10             | cone angle φ [rad], in [0, π/4)                             |
    | `target`             | (0, 0, 1)        | target position [m]                                         |
    | `fault_window`       | (1.0, 5.0)       | window of the fault instant [s] (`fault_injection`)         |
    | `motor_tau`          | 0.0              | first-order time constant of all motors [s]; 0 = ideal      |
    | `cone_motor_tau`     | `motor_tau`      | cone motors' time constant [s]                              |
    | `rotor_motor_tau`    | `motor_tau`      | rotor motors' time constant [s]                             |
    | `terminate_distance` | 2.0              | termination distance from the target [m]                    |
    | `allow_reverse_cone` | False            | failed rotors: cone motors may also spin backwards          |
    | `substeps`           | 10               | 1 ms physics steps per control step                         |
    | `render_mode`        | None             | `"rgb_array"` or `"human"`                                  |
    | `render_size`        | (480, 480)       | image width and height [px]                                 |
    | any physics field    | Fig. 9           | e.g. `mass`, `k_f`, `dt`, `cone_rate_max` (see `default_params()`) |

    ## Version History
    - v0: initial release.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 100}

    def __init__(self, mode: str = "healthy", render_mode: str | None = None,
                 render_size: tuple[int, int] = (480, 480), **kwargs: Any) -> None:
        for k in kwargs:
            if k not in ENV_KWARGS and k not in _core.PARAMETER_NAMES and k != "body_inertia":
                raise TypeError(
                    f"QuadConeEnv got an unknown keyword argument {k!r}; allowed: {', '.join(ENV_KWARGS)}, "
                    f"or a physics parameter: {', '.join(_core.PARAMETER_NAMES)}, body_inertia"
                )
        if render_mode is not None:
            check_choice("render_mode", render_mode, tuple(self.metadata["render_modes"]))
        self._build_core(1, 1, 0, dict(kwargs, mode=mode))
        self.mode = mode
        self.render_mode = render_mode
        self.render_size = (int(render_size[0]), int(render_size[1]))
        self.observation_space = observation_space(self._core)  # type: ignore[assignment]
        self.action_space = action_space()  # type: ignore[assignment]
        self._renderer: Any = None
        self._seeded = False

    @property
    def params(self) -> dict[str, Any]:
        """The physics parameters in use, including the rate limits that scale the actions."""
        return dict(self._core.params())

    @property
    def control_dt(self) -> float:
        return float(self._core.control_dt)

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[NDArray[np.float32], dict[str, Any]]:
        super().reset(seed=seed)
        perturb = check_reset_options(options)
        if seed is not None:
            self._core.seed(0, int(seed) % 2**64)
        elif not self._seeded:
            self._core.seed(0, int(self.np_random.integers(0, 2**63)))
        self._seeded = True
        obs, info = self._core.reset_one(perturb)
        if self.render_mode == "human":
            self.render()
        return obs, info

    def step(self, action: Any) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        try:
            # A float32 array of shape (8,) goes straight to Rust, which checks shape and finiteness
            # (NaN or inf raise ValueError and change nothing); anything else raises TypeError there
            # and is converted here, with the checks that name the argument.
            out = self._core.step_one(action)
        except TypeError:
            out = self._core.step_one(as_real_array("action", action, (8,), dtype=np.float32))
        if self.render_mode == "human":
            self.render()
        return out

    def state(self) -> NDArray[np.float64]:
        """The raw simulator state (length 25, see `quadcone_gym.STATE_FIELDS`)."""
        return np.asarray(self._core.state(0))

    def set_state(self, state: Any) -> None:
        """Replaces the raw simulator state (length 25, finite; for tests and experiments)."""
        self._core.set_state(0, as_real_array("state", state, (25,)))

    def open_loop_action(self) -> NDArray[np.float32]:
        """The action commanding the paper's open-loop inputs for the current rotor state."""
        return open_loop_action(self._core, self._core.rotor_failed(0))

    def render(self) -> NDArray[np.uint8] | None:
        if self.render_mode is None:
            gym.logger.warn("render() called without a render_mode; pass render_mode='rgb_array' or 'human'")
            return None
        from ..render import Renderer

        if self._renderer is None:
            p = self._core.params()
            self._renderer = Renderer(self.target, p["mass"] * p["gravity"] / 4.0, *self.render_size)
        frame = self._renderer.draw(self._core.geometry(0), self._core.rotor_failed(0))
        if self.render_mode == "human":
            self._renderer.show(self.metadata["render_fps"])
            return None
        return frame

    @property
    def target(self) -> NDArray[np.float64]:
        """The target position [m]."""
        return np.asarray(self._core.target, dtype=np.float64)

    def close(self) -> None:
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None
