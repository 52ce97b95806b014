"""Flying the protocol's episodes (EVALUATION.md): the per-episode records, the batched runner, the one-env
reference loop, and the public `evaluate`.

Every episode of a seed s is that of ``gym.make(env_id, **env_kwargs)`` reset with seed s. The batched runner
flies all of them at once, sub-env i of one native vector env (autoreset disabled) reset with its own seed,
the policy called once per step on the stacked observations; with a policy whose rows do not depend on each
other (`PPOPolicy` with ``rowwise=True``, the open-loop inputs) every record is bitwise that of the one-env loop
(`run_episode`).

Per episode: ``ret`` (sum of the env's reward), ``survived`` (reached the time limit without termination),
``success`` (`protocol.is_success`), ``pos_rms`` (RMS of the distances to the target at the reset and after
every step, m), ``max_tilt`` (largest angle between body Z and world Z, deg, of the true attitude: the
simulator's state, not the sensed and possibly delayed observation, `state_tilt_deg`), ``steps``,
``max_distance``, ``fault_time`` and ``action_rate``. With the tracking task (``QuadConeTrack-v1``) the distances
are to the reference r(t): ``pos_rms`` and ``max_distance`` are EVALUATION.md's ``track_rms`` and ``track_max``,
and ``track_tilt`` is the largest tilt from t = 2 s on (`TRACK_SETTLE`), after the start's own tilt has settled.
With the landing task (``QuadConeLand-v1``) the distances are to the descent reference, ``success`` is a landing
by EVALUATION.md's rule, and ``landing`` and ``touchdown`` are the env's ``info`` entries at the episode's end.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any, Protocol

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import quadcone_gym  # noqa: F401  (registers the envs)
from quadcone_gym import _core, observation_index
from quadcone_gym._cli import spec_kwargs

from ..protocol import ENV_ID, PROTOCOL_SEEDS, is_success
from .policies import NAMED_POLICIES, Policy, as_policy, load_policy

__all__ = ["COS_TILT_INDEX", "TRACK_SETTLE", "Episode", "Evaluation", "Trace", "episode_dict", "evaluate",
           "evaluate_batched", "evaluate_mode", "reset_draws", "run_episode", "state_cos_tilt", "state_tilt_deg",
           "summarize", "tilt_deg"]

#: The (3, 3) entry of the row-major body-to-world rotation matrix in the observation: cos of the tilt.
COS_TILT_INDEX = observation_index("rotation") + 8
#: Where the simulator state holds the attitude quaternion (w, x, y, z).
_QUAT = _core.STATE_FIELDS["quaternion"][0]
#: The tracking task's ``track_tilt`` is the largest tilt from this instant on [s] (EVALUATION.md).
TRACK_SETTLE = 2.0


class StepPolicy(Protocol):
    """What the one-env loop calls: one observation and the env in, one action out."""

    def __call__(self, obs: NDArray[np.float32], env: gym.Env[Any, Any]) -> Any: ...


@dataclass
class Episode:
    """One evaluation episode's record (EVALUATION.md)."""

    seed: int
    ret: float
    survived: bool
    success: bool
    pos_rms: float
    max_tilt: float
    steps: int
    max_distance: float
    fault_time: float | None = None
    #: Mean over the episode's steps after the first of mean_k |a_k(t) - a_k(t-1)|, the action (in
    #: [-1, 1]) moving from one control step to the next.
    action_rate: float | None = None
    #: The tracking task: the largest tilt from `TRACK_SETTLE` on (deg); None for hover, or an episode that
    #: ended before it.
    track_tilt: float | None = None
    #: The landing task: how the episode ended (``info["landing"]``: "landed", "hard", "sliding", "tilted",
    #: "off_pad", "left_volume", "airborne", "diverged"), and the touchdown's figures (``info["touchdown"]``;
    #: None without a touchdown). None for the other tasks.
    landing: str | None = None
    touchdown: dict[str, float] | None = None


def episode_dict(e: Episode) -> dict[str, Any]:
    """An episode as ``results.json`` writes it: its fields, ``track_tilt`` only for the tracking task and
    ``landing`` and ``touchdown`` only for the landing task."""
    d = asdict(e)
    for key in ("track_tilt", "landing", "touchdown"):
        if d[key] is None:
            del d[key]
    return d


@dataclass
class Trace:
    """The time series of one episode for plotting."""

    time: list[float] = field(default_factory=list)
    distance: list[float] = field(default_factory=list)
    tilt: list[float] = field(default_factory=list)
    rates: list[list[float]] = field(default_factory=list)


def tilt_deg(obs: NDArray[np.float32]) -> float:
    """Angle between body Z and world Z (deg) from the observation's rotation matrix: the sensed attitude, with
    v1's sensor noise and delays in it (the evaluation's records use the true one, `state_tilt_deg`)."""
    return _tilt_of_cos(float(obs[COS_TILT_INDEX]))


def state_cos_tilt(states: NDArray[np.float64]) -> NDArray[np.float64]:
    """cos of the angle between body Z and world Z of simulator states (``(..., 25)``, `STATE_FIELDS`): the
    (3, 3) entry of the rotation of the unit quaternion (w, x, y, z), 1 − 2(x² + y²)."""
    q = np.asarray(states, dtype=np.float64)[..., _QUAT:_QUAT + 4]
    return np.asarray(1.0 - 2.0 * (q[..., 1] ** 2 + q[..., 2] ** 2) / (q**2).sum(axis=-1))


def state_tilt_deg(state: NDArray[np.float64]) -> float:
    """The true tilt of one simulator state (deg): the angle between body Z and world Z."""
    return _tilt_of_cos(float(state_cos_tilt(state)))


def _tilt_of_cos(cos: float) -> float:
    return math.degrees(math.acos(max(-1.0, min(1.0, cos))))


def episode_record(seed: int, ret: float, survived: bool, distances: NDArray[np.float64], max_tilt: float,
                   steps: int, fault_time: float, action_change: float, track_tilt: float | None = None,
                   landing: str | None = None, touchdown: dict[str, float] | None = None) -> Episode:
    """The record of one flown episode from its distances (at the reset and after every step), largest tilt,
    summed action change and the env's ``fault_time`` (negative or nan: no fault). With the landing task's
    ``landing`` (its outcome), success is a landing (EVALUATION.md's landed rule)."""
    success = landing == "landed" if landing is not None else is_success(survived, float(distances.max()))
    return Episode(
        track_tilt=track_tilt, landing=landing, touchdown=touchdown,
        seed=seed, ret=ret, survived=survived, success=success,
        pos_rms=float(np.sqrt(np.mean(distances**2))), max_tilt=max_tilt, steps=steps,
        max_distance=float(distances.max()),
        fault_time=fault_time if math.isfinite(fault_time) and fault_time >= 0 else None,
        action_rate=float(action_change / (steps - 1)) if steps > 1 else None,
    )


def run_episode(env: gym.Env[Any, Any], policy: StepPolicy, seed: int, trace: Trace | None = None) -> Episode:
    """Flies one episode from ``env.reset(seed=seed)`` and records it (``policy(obs, env)`` at every step)."""
    obs, info = env.reset(seed=seed)
    vehicle: Any = env.unwrapped  # the true state, which the tilt is measured on
    distances = [float(info["distance"])]
    tilts = [state_tilt_deg(vehicle.state())]
    if trace is not None:
        trace.time.append(float(info["time"]))
        trace.distance.append(distances[-1])
        trace.tilt.append(tilts[-1])
        trace.rates.append([float(v) for v in info["applied_rates"]])
    ret = 0.0
    steps = 0
    terminated = truncated = False
    prev: NDArray[np.float32] | None = None
    action_change = 0.0
    while not (terminated or truncated):
        action = np.asarray(policy(obs, env), dtype=np.float32)
        if prev is not None:
            action_change += float(np.abs(np.clip(action, -1, 1) - np.clip(prev, -1, 1)).mean())
        prev = action
        obs, reward, terminated, truncated, info = env.step(action)
        ret += float(reward)
        steps += 1
        distances.append(float(info["distance"]))
        tilts.append(state_tilt_deg(vehicle.state()))
        if trace is not None:
            trace.time.append(float(info["time"]))
            trace.distance.append(distances[-1])
            trace.tilt.append(tilts[-1])
            trace.rates.append([float(v) for v in info["applied_rates"]])
    survived = bool(truncated and not terminated)
    settle = settle_step(env)
    tracks = is_tracking(env)
    track_tilt = float(max(tilts[settle:])) if tracks and len(tilts) > settle else None
    touchdown = {k: float(v) for k, v in info["touchdown"].items()} if "touchdown" in info else None
    return episode_record(seed, ret, survived, np.asarray(distances), float(max(tilts)), steps,
                          float(info["fault_time"]), action_change, track_tilt, info.get("landing"), touchdown)


def is_tracking(env: Any) -> bool:
    """Whether ``env`` (an env or a vector env) poses the tracking task, whose records have ``track_tilt``."""
    return bool(env.unwrapped._core.task == "track")


def settle_step(env: Any) -> int:
    """The control step of `TRACK_SETTLE` in ``env``'s episodes."""
    return round(TRACK_SETTLE / float(env.unwrapped._core.control_dt))


def evaluate_mode(mode: str, policy: Any, seeds: list[int], trace_seeds: tuple[int, ...] = (),
                  batched: bool = True) -> tuple[list[Episode], dict[int, Trace]]:
    """Runs ``policy`` on the given reset seeds of ``QuadCone-v0`` in ``mode``: all episodes at once in one
    vector env (`evaluate_batched`), or with ``batched=False`` in one env, one after another (the
    reference loop; same episodes bitwise)."""
    if batched:
        return evaluate_batched(mode, policy, seeds, trace_seeds)
    env = gym.make(ENV_ID, mode=mode)
    episodes: list[Episode] = []
    traces: dict[int, Trace] = {}
    for seed in seeds:
        trace = Trace() if seed in trace_seeds else None
        episodes.append(run_episode(env, policy, seed, trace))
        if trace is not None:
            traces[seed] = trace
    env.close()
    return episodes, traces


def reset_draws(seeds: list[int], env_id: str = ENV_ID, env_kwargs: dict[str, Any] | None = None,
                ) -> dict[str, NDArray[Any]]:
    """The episodes' draws (``info["scenario"]`` at reset: fault, parameters, gusts, delays, ...) for the reset
    seeds ``seeds`` of ``env_id`` with ``env_kwargs``, one row per seed: those of the episodes `evaluate_batched`
    flies with the same arguments (the draws are made at reset, from the seed alone)."""
    envs, _, info = _reset_episodes(seeds, env_id, dict(env_kwargs or {}))
    envs.close()
    return {k: np.asarray(v) for k, v in info["scenario"].items() if not k.startswith("_")}


#: How long after a gust's end an instant still counts as the gust's (`gusts_at`) [s]: the vehicle's response
#: to a gust outlasts it.
AFTER_GUST = 0.3


def gusts_at(draws: dict[str, NDArray[Any]], times: NDArray[np.float64], after: float = AFTER_GUST,
             ) -> tuple[NDArray[np.bool_], NDArray[np.float64]]:
    """Which episodes of `reset_draws`'s ``draws`` have a gust blowing at their instant ``times[i]`` [s] (within
    a gust's window, from its onset to ``after`` s past its end; a NaN time is in none), and the peak horizontal
    acceleration [m/s²] of the strongest such gust (its peak force's horizontal part over the episode's mass;
    0 where none blows)."""
    onset, duration = draws["gust_onset"], draws["gust_duration"]
    t = np.asarray(times, dtype=np.float64)[:, None]
    blowing = (t >= onset) & (t <= onset + duration + after)
    horizontal = np.hypot(draws["gust_force"][..., 0], draws["gust_force"][..., 1]) / draws["mass"][:, None]
    return blowing.any(axis=1), np.where(blowing, horizontal, 0.0).max(axis=1, initial=0.0)


def _reset_episodes(seeds: list[int], env_id: str, kwargs: dict[str, Any]) -> tuple[Any, Any, dict[str, Any]]:
    """The native vector env the episodes of ``seeds`` are flown in (autoreset disabled), sub-env i reset with
    ``seeds[i]``: the env, the observations and the infos of the reset."""
    envs = gym.make_vec(env_id, num_envs=len(seeds), vectorization_mode="vector_entry_point",
                        autoreset_mode="Disabled", **kwargs)
    obs, info = envs.reset(seed=list(seeds))  # type: ignore[arg-type]  # one seed per sub-env
    return envs, obs, info


def evaluate_batched(mode: str | None, policy: Policy, seeds: list[int], trace_seeds: tuple[int, ...] = (),
                     env_id: str = ENV_ID, env_kwargs: dict[str, Any] | None = None,
                     ) -> tuple[list[Episode], dict[int, Trace]]:
    """`run_episode` for every seed at once: sub-env i of one native vector env (autoreset disabled) is
    reset with ``seeds[i]`` and flies exactly one episode; ``policy.batch`` is called once per step on
    all observations. A sub-env keeps stepping after its episode has ended (its records stop there).
    The env is ``env_id`` in ``mode`` (None: its default) with ``env_kwargs``."""
    k = len(seeds)
    kwargs = dict(env_kwargs or {})
    if mode is not None:
        kwargs["mode"] = mode
    envs, obs, info = _reset_episodes(seeds, env_id, kwargs)
    limit = _core.EPISODE_STEPS
    vehicles: Any = envs.unwrapped
    core = vehicles._core  # the true states, which the tilt is measured on
    distances = np.zeros((k, limit + 1))
    cos_tilt = np.ones((k, limit + 1))
    distances[:, 0] = info["distance"]
    cos_tilt[:, 0] = state_cos_tilt(core.states())
    tracking = is_tracking(envs)
    landings: list[str | None] = [None] * k
    touchdowns: list[dict[str, float] | None] = [None] * k
    rets = np.zeros(k)
    steps = np.zeros(k, dtype=np.int64)
    done = np.zeros(k, dtype=bool)
    survived = np.zeros(k, dtype=bool)
    fault_times = np.full(k, np.nan)
    traced = {i: Trace() for i, s in enumerate(seeds) if s in trace_seeds}

    def record_traces(info: dict[str, Any], cos: NDArray[np.float64], live: NDArray[np.bool_]) -> None:
        for i, tr in traced.items():
            if live[i]:
                tr.time.append(float(info["time"][i]))
                tr.distance.append(float(info["distance"][i]))
                tr.tilt.append(_tilt_of_cos(float(cos[i])))
                tr.rates.append([float(v) for v in info["applied_rates"][i]])

    record_traces(info, cos_tilt[:, 0], ~done)
    prev: NDArray[np.float32] | None = None
    action_change = np.zeros(k)
    while not done.all():
        action = np.asarray(policy.batch(obs, envs), dtype=np.float32)
        live = ~done
        if prev is not None:
            action_change[live] += np.abs(np.clip(action[live], -1, 1) - np.clip(prev[live], -1, 1)).mean(axis=1)
        prev = action
        obs, reward, terminated, truncated, info = envs.step(action)
        rets[live] += reward[live]
        steps[live] += 1
        rows = np.flatnonzero(live)
        distances[rows, steps[rows]] = info["distance"][rows]
        cos = state_cos_tilt(core.states())
        cos_tilt[rows, steps[rows]] = cos[rows]
        record_traces(info, cos, live)
        ended = live & (terminated | truncated)
        survived[ended] = truncated[ended] & ~terminated[ended]
        fault_times[ended] = info["fault_time"][ended]
        for j in map(int, np.flatnonzero(ended & info["_landing"]) if "_landing" in info else ()):
            landings[j] = str(info["landing"][j])
            if "_touchdown" in info and info["_touchdown"][j]:
                touchdowns[j] = {name: float(v[j]) for name, v in info["touchdown"].items()
                                 if not name.startswith("_")}
        done |= ended
    settle = settle_step(envs)
    envs.close()

    def largest_tilt(cos: NDArray[np.float64]) -> float:
        # The tilt decreases with its cos: the largest tilt is that of the smallest cos.
        return _tilt_of_cos(float(cos.min()))

    episodes = []
    for i, seed in enumerate(seeds):
        flown = cos_tilt[i, : steps[i] + 1]
        track_tilt = largest_tilt(flown[settle:]) if tracking and len(flown) > settle else None
        episodes.append(episode_record(seed, float(rets[i]), bool(survived[i]), distances[i, : steps[i] + 1],
                                       largest_tilt(flown), int(steps[i]), float(fault_times[i]),
                                       float(action_change[i]), track_tilt, landings[i], touchdowns[i]))
    return episodes, {seeds[i]: tr for i, tr in traced.items()}


def summarize(episodes: list[Episode]) -> dict[str, float]:
    """The aggregates of a row: mean and std of the return, success and survival rates, mean pos_rms,
    max_tilt and (when any episode has one) action_rate and track_tilt."""
    rets = np.array([e.ret for e in episodes])
    return {
        "return_mean": float(rets.mean()),
        "return_std": float(rets.std()),
        "success_rate": float(np.mean([e.success for e in episodes])),
        "survived_rate": float(np.mean([e.survived for e in episodes])),
        "pos_rms_mean": float(np.mean([e.pos_rms for e in episodes])),
        "max_tilt_mean": float(np.mean([e.max_tilt for e in episodes])),
        **({"action_rate_mean": float(np.mean(rates))}
           if (rates := [e.action_rate for e in episodes if e.action_rate is not None]) else {}),
        **({"track_tilt_mean": float(np.mean(tilts))}
           if (tilts := [e.track_tilt for e in episodes if e.track_tilt is not None]) else {}),
        **(landing_summary(episodes) if any(e.landing is not None for e in episodes) else {}),
    }


def landing_summary(episodes: list[Episode]) -> dict[str, float]:
    """The landing task's aggregates: the touchdown rate, the mean touchdown vertical and horizontal speed and
    distance (over the episodes that touched down) and the rate of each way of ending."""
    touched = [e.touchdown for e in episodes if e.touchdown is not None]
    out: dict[str, float] = {"touchdown_rate": len(touched) / len(episodes)}
    for name in ("vertical_speed", "horizontal_speed", "distance", "tilt"):
        if touched:
            out[f"touchdown_{name}_mean"] = float(np.mean([t[name] for t in touched]))
    for outcome in _core.OUTCOMES[1:]:
        out[f"{outcome}_rate"] = float(np.mean([e.landing == outcome for e in episodes]))
    return out


@dataclass
class Evaluation:
    """What `evaluate` returns: the env, the seeds, one `Episode` per seed (in order), the aggregates
    (`summarize`) and the traces of ``trace_seeds``."""

    env_id: str
    env_kwargs: dict[str, Any]
    seeds: list[int]
    episodes: list[Episode]
    summary: dict[str, float]
    traces: dict[int, Trace] = field(default_factory=dict)

    def records(self) -> list[dict[str, Any]]:
        """The episodes as dicts (as ``results.json`` writes them)."""
        return [episode_dict(e) for e in self.episodes]


def evaluate(policy: Any, env_id: str = ENV_ID, seeds: Iterable[int] = PROTOCOL_SEEDS, *,
             trace_seeds: tuple[int, ...] = (), **env_kwargs: Any) -> Evaluation:
    """Flies ``policy`` by the protocol: one episode of ``gym.make(env_id, **env_kwargs)`` per reset seed
    (default: the protocol's, 1000-1099), all at once (`evaluate_batched`), and returns the records and the
    aggregates.

    ``policy`` is a `Policy` (``batch(obs (K, n), envs) -> actions (K, 8)``), any callable obs (K, n) ->
    actions (K, 8) (`CallablePolicy`; wrap a one-observation function in ``CallablePolicy(fn, batched=False)``),
    ``"open_loop"`` or ``"zero"``, or a policy file (a path: `load_policy`, its spaces checked against this
    env). Example::

        from quadcone_gym.evaluation import evaluate
        result = evaluate("models/rotor_loss/model.zip", mode="rotor_loss", seeds=range(1000, 1010))
        print(result.summary["success_rate"], result.episodes[0].pos_rms)
    """
    if isinstance(policy, Path) or isinstance(policy, str) and policy not in NAMED_POLICIES:
        policy = load_policy(policy, env_kwargs=spec_kwargs(env_id, env_kwargs))
    seed_list = [int(s) for s in seeds]
    episodes, traces = evaluate_batched(None, as_policy(policy), seed_list, trace_seeds, env_id=env_id,
                                        env_kwargs=env_kwargs)
    return Evaluation(env_id=env_id, env_kwargs=dict(env_kwargs), seeds=seed_list, episodes=episodes,
                      summary=summarize(episodes), traces=traces)
