"""The single-vehicle environment ``QuadCone-v0``."""

from __future__ import annotations

import threading
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces
from gymnasium.error import ResetNeeded
from numpy.typing import NDArray

from .. import _core
from .._validate import as_action, as_real_array, check_choice, check_seed, check_size

__all__ = ["MODES", "OBSERVATION_KEYWORDS", "QuadConeEnv", "make_core", "observation_index", "RESET_OPTIONS",
           "concurrent_use", "shared_columns"]

MODES = tuple(_core.MODES)
RESET_OPTIONS = ("perturb",)


def observation_index(name: str, preset: str = "v0") -> int:
    """First index of the observation block `name` (e.g. ``"rotation"``) in a preset's layout, from the Rust
    core's layout table."""
    given: dict[str, Any] = {"preset": preset}  # any string: the core names a wrong one
    for block, start, *_ in _core.EnvCoreHandle(1, 1, 0, **given).observation_layout():
        if block == name:
            return int(start)
    raise KeyError(f"no observation block {name!r} in the {preset} layout")


#: The keywords that shape the observation: a trained policy flies with its training's values of these (e.g.
#: the robust policy's ``action_history``), since its network reads that observation.
OBSERVATION_KEYWORDS = ("observation", "action_history", "reference_preview", "observe_loop")


def shared_columns(task_kwargs: dict[str, Any], own_kwargs: dict[str, Any]) -> list[int]:
    """The columns of the observation of an env made with ``task_kwargs`` that make up, block by block, the
    observation of one made with ``own_kwargs``."""
    task = {name: (start, n) for name, start, n, *_ in _core.EnvCoreHandle(1, 1, 0, **task_kwargs).observation_layout()}
    columns: list[int] = []
    for name, _, n, *_ in _core.EnvCoreHandle(1, 1, 0, **own_kwargs).observation_layout():
        start, width = task.get(name, (0, -1))
        if width != n:
            raise ValueError(f"the observation of {task_kwargs} has no block {name!r} of {n} entries, which the "
                             f"observation of {own_kwargs} has")
        columns += range(start, start + n)
    return columns


def make_core(num_envs: int, num_threads: int, max_steps: int, **kwargs: Any) -> Any:
    """Builds the environment's Rust core (`_core.EnvCoreHandle`) from its keyword arguments (`preset`,
    `mode`, the scenario and the physics parameters). The core checks every one, once: an unknown name or
    a value of the wrong kind raises `TypeError`, a bad value `ValueError`, each naming the argument, the
    value and what is allowed."""
    return _core.EnvCoreHandle(num_envs, num_threads, max_steps, **kwargs)


def concurrent_use(owner: object, method: str, also: str = "") -> RuntimeError:
    """The error of an env called while another thread is stepping or resetting it."""
    name = type(owner).__name__
    return RuntimeError(
        f"{name}.{method}() was called while another call was stepping or resetting this env: it was stepped "
        f"from two threads at once{also}. A {name} is not thread-safe; give each thread its own env, or "
        f"serialise the calls with a lock"
    )


class CoreOwner:
    """Owns a Rust core built by `make_core`; pickling and deep copies rebuild it from its arguments and
    restore its snapshot (state, generator position, counters), so a copy continues exactly.

    ``_busy`` is the non-blocking lock the vector envs hold while they step or reset their core, so that
    a second thread gets `concurrent_use`'s error instead of a half-stepped batch."""

    _core: Any
    _core_args: tuple[int, int, int, dict[str, Any]]
    _busy: threading.Lock
    #: Per sub-env: not reset since the core was built or rebuilt (a step is refused until it is); and whether
    #: any is, kept beside it so that a step's check is one attribute read (`_mark_reset` updates both).
    _unreset: NDArray[np.bool_]
    _any_unreset: bool

    def _build_core(self, num_envs: int, num_threads: int, max_steps: int, kwargs: dict[str, Any]) -> None:
        self._core_args = (num_envs, num_threads, max_steps, dict(kwargs))
        self._core = make_core(num_envs, num_threads, max_steps, **kwargs)
        self._busy = threading.Lock()
        self._unreset, self._any_unreset = np.ones(num_envs, dtype=bool), True

    def _mark_reset(self, mask: NDArray[np.bool_] | None = None) -> None:
        """Records that the sub-envs of ``mask`` (None: all) have been reset."""
        self._unreset[slice(None) if mask is None else mask] = False
        self._any_unreset = bool(self._unreset.any())

    def _check_reset(self, method: str) -> None:
        """Refuses a step while a sub-env has not been reset since the core was built or reconfigured."""
        if self._any_unreset:
            which = "" if len(self._unreset) == 1 else f" (sub-envs {np.flatnonzero(self._unreset).tolist()})"
            raise ResetNeeded(f"{type(self).__name__}.{method}() before reset(){which}: call reset() first, after "
                              f"building the env and after reconfigure()")

    def reconfigure(self, **kwargs: Any) -> None:
        """Rebuilds the env with its keyword arguments updated by ``kwargs`` (e.g. a narrower
        ``motor_tau_range`` in a training curriculum). The core checks them as at construction (the
        error names the argument); the observation space must stay the same (ValueError otherwise), and
        the env is left unchanged by a refused call.

        The episodes in flight are discarded: call ``reset()`` before the next step. That reset draws
        from a new seed (the one passed to it, or one from the env's own generator), since the rebuilt
        core starts new random streams."""
        if not self._busy.acquire(False):
            raise concurrent_use(self, "reconfigure")
        try:
            n, threads, max_steps, old = self._core_args
            merged = {**old, **kwargs}
            core = make_core(n, threads, max_steps, **merged)
            before, after = observation_space(self._core), observation_space(core)
            if before != after:
                raise ValueError(f"reconfigure: {', '.join(sorted(kwargs))} would change the observation space "
                                 f"from {before} to {after}; it must stay the same")
            self._core_args = (n, threads, max_steps, merged)
            self._core = core
            self._seeded = False
            self._unreset, self._any_unreset = np.ones(n, dtype=bool), True
            self._rebuilt(kwargs)
        finally:
            self._busy.release()

    def _rebuilt(self, kwargs: dict[str, Any]) -> None:
        """Refreshes what an owner keeps from its core after `reconfigure` changed ``kwargs``."""

    def __getstate__(self) -> dict[str, Any]:
        state = dict(self.__dict__)
        try:
            state["_core"] = self._core.snapshot()
        except RuntimeError as exc:  # the core is inside a step, reset or restore of another thread
            raise concurrent_use(self, "__getstate__", " (a copy or pickle was taken meanwhile)") from exc
        state.pop("_renderer", None)
        state.pop("_busy", None)
        return state

    def __setstate__(self, state: dict[str, Any]) -> None:
        snapshot = state.pop("_core")
        self.__dict__.update(state)
        self._renderer = None
        self._busy = threading.Lock()
        if getattr(self, "_actions", None) is not None:
            self._busy.acquire()  # a copy taken between step_async and step_wait: its step is pending too
        n, threads, max_steps, kwargs = self._core_args
        self._core = make_core(n, threads, max_steps, **kwargs)
        self._core.restore(snapshot)
        if "_unreset" not in state:  # a pickle of an earlier release: its envs had been reset or not, unknown
            self._unreset = np.zeros(n, dtype=bool)
        self._any_unreset = bool(self._unreset.any())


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
    r"""Hover the quad-cone-rotor at a target with healthy rotors, after losing rotor motors, or through
    that loss mid-flight; in `QuadCone-v1`, under the faults, lags, sensor errors, model errors and gusts
    of a real vehicle; in `QuadConeTrack-v1` (`task="track"`), follow a moving reference instead; in
    `QuadConeLand-v1` (`task="land"`), come down and touch down on a pad.

    ## Description
    The quad-cone-rotor (Shen, Ma, Tsuchiya) is a tilt quadrotor: each of its four propellers sits on a
    cone motor that swings the thrust axis around a cone of half-angle φ. Its eight inputs are the
    cone-motor rates θ̇_1..4 and the rotor-motor rates ϖ_1..4. Because a spinning cone motor also spins
    its propeller (Ω_i = θ̇_i cos φ + ϖ_i, eq. 26), the vehicle can still make lift when every rotor
    motor has failed. The dynamics are the paper's 8-input Newton-Euler model (eq. 6-27), integrated by
    RK4 at 1 ms in Rust; the policy acts at 100 Hz.

    Modes (`mode`) say when the faults strike; `failed_rotors` and the other fault options say which:
    - `"healthy"`: no fault; the start is the symmetric hover of Section IV (θ = (0, π, 0, π)).
    - `"rotor_loss"`: the faults are present from the first step. Arms whose rotor motor has failed
      start at the open-loop fault-hover cone rate θ̇_c (eq. 30-33), their cones in phase.
    - `"fault_injection"`: healthy hover until an instant drawn uniformly among the control steps inside
      `fault_window`, then the faults strike: failed rotor motors stop at once (ϖ = 0, Prop. 6). With
      `fault_at_start_probability` p, an episode has its faults from the first step instead, with
      probability p.

    ## Action Space
    `Box(-1, 1, (8,), float32)`: cone-motor commands for arms 1..4, then rotor-motor commands. Finite
    values outside [-1, 1] are clipped; NaN or infinity raise `ValueError` and leave the state unchanged.
    The mapping to motor rates is linear per arm, then clipped into the admissible region of eq. 37:

    | arm's rotor | cone rate θ̇_i                        | rotor rate ϖ_i              | eq. 37 clipping        |
    |-------------|---------------------------------------|-----------------------------|------------------------|
    | working     | a_i · ϖ_max / 10                      | (a_{4+i} + 1)/2 · ϖ_max     | θ̇_i ∈ [−ϖ_i/10, ϖ_i/10] |
    | failed      | (a_i + 1)/2 · θ̇_max (speed motor)     | 0                           | θ̇_i ≥ 0 (Fig. 15)      |

    With `allow_reverse_cone=True` a failed arm's cone rate is a_i · θ̇_max (eq. 37 leaves it
    unrestricted). By default ϖ_max = 2·ϖ_2 of eq. 29 and θ̇_max = 2·θ̇_c of eq. 32-33 (≈ 804 and
    799 rad/s at φ = π/10, from the nominal parameters), so the zero action commands the fault hover
    exactly and is within 10 % of the healthy hover. After the fault, a rotor motor of effectiveness
    η < 1 delivers η·ϖ (θ̇ clipped again into eq. 37) and a stuck cone motor θ̇ = 0. With
    `action_delay` d, the rates take effect d physics steps (1 ms each) after the step that commanded
    them (`action_delay_range`: d drawn per episode). `info["applied_rates"]` holds the eight rates
    applied at the end of the step (rad/s).

    ## Observation Space
    `Box`, float32; every entry is clipped into the bounds below. `QuadCone-v0` (`observation="v0"`),
    35 entries:

{v0_table}

    `QuadCone-v1` (`observation="v1"`), 38 entries: the motor rates as the motors' speed sensors report
    them (they lag the commands when the motors lag), and a fault flag per arm:

{v1_table}

    With sensor noise, each group (position, velocity, attitude, body rates, cone angles, motor rates)
    gets fresh Gaussian noise every step and a constant bias drawn per episode, from the env's own
    generator; the attitude error is a small rotation about the body axes. With `observation_delay` d
    (or d drawn per episode from `observation_delay_range`), the observation after a step is the one
    sensed d physics steps earlier (the start's, for instants before the episode). With `action_history`
    h, the policy's last h actions follow the sensed part (8 entries each, newest first, clipped to
    [-1, 1]; zeros before the episode's first step), undelayed: what a controller knows of the commands
    still on their way to the motors. Reward, termination
    and `info["distance"]` always use the true state, at once.

    With `task="track"` (`QuadConeTrack-v1`) each episode draws a reference r(t) (`reference`: a
    figure-eight or a smooth random path through the target, speed and acceleration bounded by
    `reference_speed_max` and `reference_accel_max`), drawn after every other part of the episode. The
    position error is measured to r(t), and the sensed part is followed by `reference_velocity` ṙ(t) (3
    entries) and `reference_preview`, r(t + τ) − r(t) for each τ of the keyword `reference_preview` (3
    entries each), before the action history. `info["reference"]` is r(t) (docs/tracking.md).

    With `task="land"` (`QuadConeLand-v1`) the ground is the plane z = 0 with a pad under `target`; the
    start is drawn about a height in `start_height` (1.5-3 m) over the pad instead of the target's. The
    position error is measured to a descent reference straight down over the pad (at `descent_speed`'s
    approach speed, 0.5 m/s, then its touchdown speed, 0.25 m/s, from 0.5 m above the contact height on;
    it goes on 0.1 m below the ground). The sensed part is followed by `reference_velocity` (the descent
    reference's, 3 entries) and `pad_offset` (measured x and y from the pad, and the measured height of the
    lowest point above the ground). The feet are `landing_gear` (0.05 m) below the thrust points; the
    lowest of the feet and the hub touches down (docs/landing.md).

    ## Rewards
    Per step: `r = 1 − ‖p − p_target‖ − 0.1‖v‖ − 0.02‖ω_B‖ − 0.5(1 − cos tilt)`, tilt being the angle
    between body Z and world Z; with the tracking task `r = 1 − w_p‖p − r(t)‖ − w_v‖v − ṙ(t)‖ − ...`. The
    weights are the keywords `reward_position`, `reward_velocity`, `reward_body_rate`, `reward_tilt`.
    `info["reward_terms"]` gives the five terms (`alive`, `position`, `velocity`, `body_rate`, `tilt`);
    their sum is the reward. A diverged step gets reward 0. With the landing task the goal is the descent
    reference, and the touchdown's step adds to `alive` the alive bonus of the steps left to the time limit,
    scaled by the touchdown's quality q = max(0, 1 − ½·e²), e the largest of the touchdown's vertical speed,
    horizontal speed, tilt and distance to the pad each over its landed limit (q ≥ ½ when landed): a good
    landing is worth hovering to the end, and nothing pays for staying up.

    ## Starting State
    Drawn from the seed of `reset(seed=...)` by a per-environment Rust generator: position target ±0.1 m
    per axis, velocity ±0.1 m/s per axis, roll and pitch ±5°, yaw ±10°, body rates ±0.1 rad/s, cone
    angles nominal ±0.05 rad (nominal (0, π, 0, π) for working rotors; for rotors failed from the start,
    a common phase uniform in [0, 2π)), all uniform. Motor rates start at the nominal hover (eq. 28-29,
    or θ̇_c for failed rotors). `reset(options={"perturb": False})` gives the nominal start exactly (at
    the target, level, at rest, phase 0). Then the episode's scenario is drawn, each part only when it
    is switched on: the fault pattern, the vehicle's parameters, the motor time constants, the sensor
    bias, the wind and the gusts, the delays. They are in `info["scenario"]` after `reset`, every entry of
    a fixed shape (`action_delay` and `observation_delay` in physics steps, like the keywords): its
    `fault_mask` (4 bools, arms 1-4) says whose rotor motor fails in the episode, and the gusts are
    `gust_onset`, `gust_duration` (shape (gusts,)), `gust_force` and `gust_moment` (gusts, 3), padded to
    the configured count `gusts` (an absent gust has duration 0); the tracking task adds its reference's
    parameters (`reference_family`, `reference_centre`, ...: docs/tracking.md) and the landing task its
    `start_height`. At every step `info["failed_mask"]`
    (4 bools, arms 1-4) says which rotor motors have failed so far and `info["rotor_failed"]` whether any
    has. A vector env's infos are those gymnasium's SyncVectorEnv builds from these: arrays with `_key`
    masks.

    ## Episode End
    Landing task: the episode terminates at the touchdown, the physics step at whose end the vehicle's
    lowest point reaches the ground. `info["touchdown"]` then holds `time` and `physics_step` (of the
    contact, interpolated inside the step), `vertical_speed`, `horizontal_speed` (m/s), `tilt` (deg),
    `body_rate` (rad/s) and `distance` (horizontal, to the pad's centre, m) at contact. `info["landing"]`
    says how the episode ended: `"landed"` (vertical speed ≤ 0.5 m/s, horizontal speed ≤ 0.3 m/s, tilt
    ≤ 15°, distance ≤ 0.3 m), `"hard"`, `"sliding"`, `"tilted"`, `"off_pad"` (the first limit broken),
    `"left_volume"` (farther than `terminate_distance` from the pad horizontally, or 1 m above the highest
    start; terminates), `"airborne"` (the time limit) or `"diverged"`.

    Termination: the distance to the target (to r(t) when tracking) exceeds `terminate_distance` (2 m), or the state
    diverges (non-finite, or beyond 1e6 in any entry): then `info["diverged"]` is True, the state and
    observation stay at the last finite step, and the reward is 0. Truncation: the time limit only,
    1000 steps = 10 s (`max_episode_steps` of the registration).

    ## Arguments
    ```python
    import gymnasium as gym
    import quadcone_gym  # registers QuadCone-v0, QuadCone-v1, QuadConeTrack-v1 and QuadConeLand-v1
    env = gym.make("QuadCone-v0", mode="rotor_loss", render_mode="rgb_array")
    env = gym.make("QuadCone-v1")                      # the realistic preset
    env = gym.make("QuadCone-v1", gust_max=0.0)        # ... without gusts
    env = gym.make("QuadCone-v0", failed_rotors=[1, 3], mode="fault_injection")
    ```

    Every keyword below is checked once, in the Rust core: an unknown name or a value of the wrong kind
    raises `TypeError`, a bad value `ValueError`, each naming the argument. v0 is `preset="v0"` with its
    defaults; v1 is `preset="v1"`, whose values are in the last column. Any keyword overrides the preset;
    where two act on the same quantity (a motor time constant and `motor_tau_range`, a nominal value and its
    `randomize_*` width, `failed_rotors` and `fault_pattern_weights`), the one passed is applied or the pair
    is refused, naming both (docs/SCENARIO.md). `motor_tau_range=None` switches the lag draw off.

{arguments_table}

    ## Version History
    - v1: the scenario model: faults per arm (any pattern, drawn per episode; partial loss of a rotor
      motor; stuck cone motors), first-order motor lag drawn per episode, actuation delay, sensor noise
      and bias, domain randomisation of mass, inertia, k_f, k_m and arm length, wind and gusts; the
      observation with measured motor rates and a fault flag per arm (38 entries).
    - keywords `observation_delay`, `action_delay_range` and `observation_delay_range` (off by default in
      v0 and v1, which stay bitwise as released): the loop latency, fixed or drawn per episode.
    - `QuadConeTrack-v1`: v1 with `task="track"`; the keywords `task`, `reference*` and `reward_*` (v0 and v1
      keep their defaults and stay bitwise as released).
    - `QuadConeLand-v1`: v1 with `task="land"`; the keywords `start_height`, `landing_gear` and
      `descent_speed`, the infos `touchdown` and `landing`.
    - v0: initial release; frozen: its spaces, defaults and trajectories stay bitwise as released.
    """

    metadata = {"render_modes": ["human", "rgb_array"], "render_fps": 100}

    def __init__(self, mode: str | None = None, render_mode: str | None = None,
                 render_size: tuple[int, int] = (480, 480), **kwargs: Any) -> None:
        if render_mode is not None:
            check_choice("render_mode", render_mode, tuple(self.metadata["render_modes"]))
        check_size("render_size", render_size)
        if mode is not None:
            kwargs["mode"] = mode
        self._build_core(1, 1, 0, kwargs)
        self.mode = self._core.mode
        self.render_mode = render_mode
        self.render_size = check_size("render_size", render_size)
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

    def _rebuilt(self, kwargs: dict[str, Any]) -> None:
        self.mode = self._core.mode

    def reset(self, *, seed: int | None = None,
              options: dict[str, Any] | None = None) -> tuple[NDArray[np.float32], dict[str, Any]]:
        if seed is not None:
            seed = check_seed("seed", seed)
        perturb = check_reset_options(options)
        self._check_episode_length()
        super().reset(seed=seed)
        try:
            if seed is not None:
                self._core.seed(0, seed)
            elif not self._seeded:
                self._core.seed(0, int(self.np_random.integers(0, 2**63)))
            self._seeded = True
            obs, info = self._core.reset_one(perturb)
        except RuntimeError as exc:  # the core is inside a step of another thread
            raise concurrent_use(self, "reset") from exc
        self._mark_reset()
        if self.render_mode == "human":
            self.render()
        return obs, info

    def _check_episode_length(self) -> None:
        """Made by ``gym.make``, the env runs under its registration's time limit: the settings must fit that
        episode (a mid-flight fault window must end inside it), as the vector envs' cores check when built.
        Checked at each reset, since ``gym.make`` sets the spec after building the env (a check of the
        settings, not of the episode); a time limit given to ``gym.make`` as ``max_episode_steps`` is not
        visible to the env."""
        if self.spec is None or self.spec.id not in gym.registry:
            return
        steps = gym.spec(self.spec.id).max_episode_steps
        if steps:
            self._core.check_episode_steps(int(steps))

    def step(self, action: Any) -> tuple[NDArray[np.float32], float, bool, bool, dict[str, Any]]:
        self._check_reset("step")
        # A float32 array of shape (8,) goes straight to Rust, which checks shape and finiteness (NaN or
        # inf raise ValueError and change nothing); anything else raises TypeError there and is converted
        # here, with the checks that name the argument (outside the handler, so that an error is not
        # reported as raised while handling the TypeError).
        out = None
        try:
            try:
                out = self._core.step_one(action)
            except TypeError:
                pass
            if out is None:
                out = self._core.step_one(as_action("action", action, (8,)))
        except RuntimeError as exc:
            # The core is inside a step or reset of another thread (the GIL can change hands within one
            # when the garbage collector runs Python code); this step did not happen.
            raise concurrent_use(self, "step") from exc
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
            # The landing task: the ground and the pad under the target (its radius, the landed rule's 0.3 m).
            # The tracking task: a 3 m view of the target and the reference moving through it.
            task = self._core.task
            pad = (float(self.target[0]), float(self.target[1]), 0.3) if task == "land" else None
            self._renderer = Renderer(self.target, p["mass"] * p["gravity"] / 4.0, *self.render_size, pad=pad,
                                      span=3.0 if task == "track" else None)
        goal = self._core.details()["reference"][0] if self._core.task == "track" else None
        frame = self._renderer.draw(self._core.geometry(0), self._core.rotor_failed(0), goal)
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


def _fmt(v: Any) -> str:
    """A keyword's value as the docstring shows it."""
    if isinstance(v, bool) or v is None:
        return str(v)
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, tuple):
        return "(" + ", ".join(_fmt(x) for x in v) + ")"
    if isinstance(v, str):
        return f'"{v}"'
    return str(v)


def _observation_table(core: Any) -> str:
    """The observation layout of a core as a Markdown table (from the Rust layout and bounds)."""
    low, high = core.observation_bounds()
    lines = ["| index | observation | unit | bounds |", "|-------|-------------|------|--------|"]
    for name, start, length, meaning, unit in core.observation_layout():
        index = str(start) if length == 1 else f"{start}-{start + length - 1}"
        bounds = "±2·terminate_distance" if name == "position_error" else f"[{low[start]:g}, {high[start]:g}]"
        lines.append(f"| {index} | {meaning} (`{name}`) | {unit} | {bounds} |")
    return "\n".join("    " + line for line in lines)


def _arguments_table() -> str:
    """Every keyword argument with its unit, meaning and v0/v1 defaults (from the Rust declaration,
    `_core.KEYWORDS`)."""
    lines = ["| argument | unit | meaning | v0 default | v1 default |", "|---|---|---|---|---|"]
    for k in _core.KEYWORDS:
        name = k["name"]
        d0 = "v0" if name == "preset" else _fmt(k["v0"])
        d1 = "v1" if name == "preset" else _fmt(k["v1"])
        lines.append(f"| `{name}` | {k['unit']} | {k['meaning']} | {d0} | {d1} |")
    lines.append("| `render_mode` | - | `\"rgb_array\"` or `\"human\"` | None | None |")
    lines.append("| `render_size` | px | image width and height | (480, 480) | (480, 480) |")
    return "\n".join("    " + line for line in lines)


if QuadConeEnv.__doc__:
    QuadConeEnv.__doc__ = (
        QuadConeEnv.__doc__.replace("{v0_table}", _observation_table(_core.EnvCoreHandle(1, 1, 0)))
        .replace("{v1_table}", _observation_table(_core.EnvCoreHandle(1, 1, 0, preset="v1")))
        .replace("{arguments_table}", _arguments_table())
    )
