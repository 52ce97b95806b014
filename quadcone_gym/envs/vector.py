"""The native Gymnasium vector env of ``QuadCone-v0``: every sub-env stepped in one Rust call."""

from __future__ import annotations

from typing import Any

import numpy as np
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space
from numpy.typing import NDArray

from .. import _core
from .._validate import as_action, check_count, check_seed
from .quadcone import (
    CoreOwner,
    action_space,
    check_reset_options,
    concurrent_use,
    observation_space,
    open_loop_actions,
)

__all__ = ["MAX_ENVS", "QuadConeVectorEnv", "vector_infos"]

#: The most sub-envs of one vector env (a documented bound; within it, an allocation that fails is a
#: MemoryError naming ``num_envs``).
MAX_ENVS = 2**24

_AUTORESET = {
    AutoresetMode.NEXT_STEP: "next_step",
    AutoresetMode.SAME_STEP: "same_step",
    AutoresetMode.DISABLED: "disabled",
}


def _masked(values: dict[str, Any], mask: NDArray[np.bool_], zeroed: bool = False) -> dict[str, Any]:
    """``values`` (arrays with one row per sub-env, or dicts of them) as Gymnasium's vector envs report the
    entries of some sub-envs' infos: the rows outside ``mask`` zero (``zeroed``: they already are), each entry
    beside its ``_key`` mask."""
    out: dict[str, Any] = {}
    every = zeroed or bool(mask.all())
    for key, v in values.items():
        if isinstance(v, dict):
            out[key] = _masked(v, mask, every)
        elif every:
            out[key] = v
        else:
            out[key] = np.where(mask.reshape(-1, *([1] * (v.ndim - 1))), v, np.zeros((), v.dtype))
        out["_" + key] = mask.copy()
    return out


def _step_entries(d: dict[str, Any], prefix: str, control_dt: float) -> dict[str, Any]:
    """The entries every info of the single env has (`QuadConeEnv`'s reset and step), one row per sub-env,
    from the details ``d`` of the last step (``prefix`` "") or of the episodes it ended ("final_")."""
    failed = d[prefix + "failed_mask"]
    # The core reports the live episodes' any-arm flag; an ended episode's is derived from its mask.
    rotor_failed = failed.any(axis=1) if prefix else d["rotor_failed"]
    entries = {"applied_rates": d[prefix + "applied_rates"], "rotor_failed": rotor_failed, "failed_mask": failed,
               "fault_time": d[prefix + "fault_time"], "diverged": d[prefix + "diverged"],
               "distance": d[prefix + "distance"], "time": d[prefix + "elapsed_steps"] * control_dt}
    if prefix + "reference" in d:  # the tracking task's r(t), the landing task's descent reference
        entries["reference"] = d[prefix + "reference"]
    return entries


def landing_entries(d: dict[str, Any], prefix: str) -> tuple[dict[str, Any], NDArray[np.bool_],
                                                              NDArray[np.object_], NDArray[np.bool_]]:
    """The landing task's entries of the single env's info, one row per sub-env: ``touchdown`` (a dict of the
    figures of ``TOUCHDOWN_FIGURES``) where ``touched`` and ``landing`` (the outcome's name; None elsewhere)
    where ``ended``."""
    figures = d[prefix + "touchdown"]
    touchdown = {name: (figures[:, j].astype(np.int64) if name == "physics_step" else figures[:, j])
                 for j, name in enumerate(_core.TOUCHDOWN_FIGURES)}
    codes = d[prefix + "outcome"]
    ended = codes != 0
    landing = np.full(len(codes), None, dtype=object)
    for i in np.flatnonzero(ended):
        landing[i] = _core.OUTCOMES[codes[i]]
    return touchdown, d[prefix + "touched_down"].copy(), landing, ended


def _add_landing(infos: dict[str, Any], d: dict[str, Any], prefix: str, rows: NDArray[np.bool_]) -> None:
    """Adds the landing task's entries of the sub-envs of ``rows`` to ``infos``, as SyncVectorEnv does."""
    if prefix + "outcome" not in d:
        return
    touchdown, touched, landing, ended = landing_entries(d, prefix)
    touched &= rows
    ended &= rows
    landing[~ended] = None
    if touched.any():
        infos.update(_masked({"touchdown": touchdown}, touched))
    if ended.any():
        infos["landing"] = landing  # None outside ``ended`` already
        infos["_landing"] = ended


def _terms(terms: NDArray[np.float64]) -> dict[str, Any]:
    return {k: terms[:, j] for j, k in enumerate(_core.REWARD_TERMS)}


def vector_infos(d: dict[str, Any], control_dt: float, stepped: NDArray[np.bool_],
                 started: NDArray[np.bool_] | None = None, scenarios: dict[str, Any] | None = None,
                 done: NDArray[np.bool_] | None = None) -> dict[str, Any]:
    """The per-env details of the last step or reset (``core.details()``) as the infos Gymnasium's
    SyncVectorEnv and AsyncVectorEnv build from single `QuadConeEnv`s, key for key, shape for shape and
    value for value: the sub-envs of ``stepped`` report a step's info (with ``reward_terms``), those of
    ``started`` a reset's (with ``scenario``, the dict of arrays ``core.scenarios(started)``), and those of
    ``done`` (same-step autoreset) the ended episode's last observation and step info in ``final_obs`` and
    ``final_info``. Every entry is an array of a fixed shape with its ``_key`` mask; rows outside the mask
    are zero."""
    present = stepped if started is None else stepped | started
    infos = _masked(_step_entries(d, "", control_dt), present)
    if stepped.any():
        infos.update(_masked({"reward_terms": _terms(d["reward_terms"])}, stepped))
        _add_landing(infos, d, "", stepped)
    if started is not None and started.any():
        infos.update(_masked({"scenario": scenarios}, started, zeroed=True))  # core.scenarios zeroes the others
    if done is not None and done.any():
        final = _step_entries(d, "final_", control_dt)
        final["reward_terms"] = _terms(d["final_reward_terms"])
        # Gymnasium keeps the final observations unbatched: an object array, None outside ``done``.
        final_obs = np.full(len(done), None, dtype=object)
        for i in np.flatnonzero(done):
            final_obs[i] = d["final_observation"][i]
        infos.update({"final_obs": final_obs, "_final_obs": done.copy()})
        infos.update(_masked({"final_info": final}, done))
        _add_landing(infos["final_info"], d, "final_", done)
    return infos


class QuadConeVectorEnv(CoreOwner, VectorEnv[NDArray[np.float32], NDArray[np.float32], NDArray[Any]]):
    """``num_envs`` copies of `QuadConeEnv` stepped together in one Rust call, the GIL released.

    Sub-env ``i`` reset with seed ``s + i`` (``reset(seed=s)``) follows exactly the trajectory of a
    single `QuadConeEnv` reset with seed ``s + i`` under the same actions.

    Autoreset: ``autoreset_mode`` is Gymnasium's ``NEXT_STEP`` by default: the step after a sub-env
    terminates or truncates resets it, ignores its action and returns its first observation with
    reward 0. ``SAME_STEP`` resets at once and puts the terminal observation in
    ``info["final_obs"]`` and its step info in ``info["final_info"]``. The infos are those SyncVectorEnv
    builds from single envs (`vector_infos`): fixed-shape arrays with ``_key`` masks. Episodes are truncated after
    ``max_episode_steps`` (default 1000). With ``num_threads`` > 1 the sub-envs are split across worker
    threads (for 64 envs or more).

    Keyword arguments are those of `QuadConeEnv`, except rendering, which returns the image of
    sub-env 0 (``render_mode="rgb_array"``).
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 100, "autoreset_mode": AutoresetMode.NEXT_STEP}

    def __init__(self, num_envs: int = 1, *, num_threads: int = 1,
                 autoreset_mode: AutoresetMode | str = AutoresetMode.NEXT_STEP,
                 max_episode_steps: int = _core.EPISODE_STEPS, render_mode: str | None = None, **kwargs: Any) -> None:
        num_envs = check_count("num_envs", num_envs, high=MAX_ENVS)
        num_threads = check_count("num_threads", num_threads)
        max_episode_steps = check_count("max_episode_steps", max_episode_steps)
        try:
            mode = AutoresetMode(autoreset_mode)
        except ValueError as exc:
            raise ValueError(f"autoreset_mode = {autoreset_mode!r} is invalid: must be one of "
                             f"{', '.join(m.value for m in AutoresetMode)}") from exc
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode = {render_mode!r} is invalid: must be None or 'rgb_array'")
        self._build_core(num_envs, num_threads, max_episode_steps, kwargs)
        self._autoreset = _AUTORESET[mode]
        self.num_envs = num_envs
        self.metadata = dict(self.metadata, autoreset_mode=mode)
        # The attributes SyncVectorEnv and AsyncVectorEnv have (clients such as TorchRL read them): the
        # autoreset mode, and "same" for sub-envs whose spaces are one space batched.
        self.autoreset_mode = mode
        self.observation_mode = "same"
        self.render_mode = render_mode
        self.single_observation_space = observation_space(self._core)
        self.single_action_space = action_space()
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._control_dt = float(self._core.control_dt)
        self._seeded = False
        self._renderer: Any = None

    def _rebuilt(self, kwargs: dict[str, Any]) -> None:
        self._control_dt = float(self._core.control_dt)

    def reset(self, *, seed: int | list[int | None] | None = None,
              options: dict[str, Any] | None = None) -> tuple[NDArray[np.float32], dict[str, Any]]:
        """Resets every sub-env (or those of ``options["reset_mask"]``); ``seed`` is an int (sub-env i
        gets ``seed + i``) or one seed per sub-env. ``options["perturb"]=False``: nominal starts."""
        if not self._busy.acquire(False):
            raise concurrent_use(self, "reset")
        try:
            return self._reset(seed, options)
        finally:
            self._busy.release()

    def _reset(self, seed: int | list[int | None] | None,
               options: dict[str, Any] | None) -> tuple[NDArray[np.float32], dict[str, Any]]:
        # Every argument is checked before anything changes: a refused reset leaves every sub-env as it was.
        n = self.num_envs
        seeds: list[int | None]
        if seed is None:
            seeds = [None] * n
        elif isinstance(seed, (list, tuple)):
            if len(seed) != n:
                raise ValueError(f"seed must be None, an int or a list of {n} seeds, got a list of {len(seed)}")
            seeds = [None if s is None else check_seed(f"seed[{i}]", s) for i, s in enumerate(seed)]
        else:
            first = check_seed("seed", seed, span=n)
            seeds = [first + i for i in range(n)]
        perturb = check_reset_options(options, extra=("reset_mask",))
        mask = np.ones(n, dtype=bool)
        if options is not None and "reset_mask" in options:
            mask = np.asarray(options["reset_mask"])
            if mask.dtype != np.bool_ or mask.shape != (n,):
                raise ValueError(f"options['reset_mask'] must be a bool array of shape ({n},)")
        super().reset(seed=seeds[0] if isinstance(seed, (list, tuple)) else seed)
        for i in np.flatnonzero(mask):
            s = seeds[i]
            if s is not None:
                self._core.seed(int(i), s)
            elif not self._seeded:
                self._core.seed(int(i), int(self.np_random.integers(0, 2**63)))
            self._core.reset(int(i), perturb)
        self._seeded = True
        self._mark_reset(mask)
        obs, _, _, _ = self._core.outputs()
        infos = vector_infos(self._core.details(), self._control_dt, np.zeros(n, dtype=bool), mask,
                             self._core.scenarios(mask))
        return obs, infos

    def step(self, actions: Any) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_],
                                          NDArray[np.bool_], dict[str, Any]]:
        if not self._busy.acquire(False):
            raise concurrent_use(self, "step")
        try:
            return self._step(actions)
        finally:
            self._busy.release()

    def _step(self, actions: Any) -> tuple[NDArray[np.float32], NDArray[np.float64], NDArray[np.bool_],
                                           NDArray[np.bool_], dict[str, Any]]:
        self._check_reset("step")
        a = as_action("actions", actions, (self.num_envs, 8))
        obs, reward, terminated, truncated = self._core.step(a, self._autoreset)
        d = self._core.details()
        started = d["reset"]
        if not started.any():
            return obs, reward, terminated, truncated, vector_infos(d, self._control_dt, ~started)
        # Sub-envs reset by the autoreset report their new episode's reset info, as under SyncVectorEnv;
        # with same-step autoreset, also the episode they ended.
        done = started if self._autoreset == "same_step" else None
        infos = vector_infos(d, self._control_dt, ~started, started, self._core.scenarios(started), done)
        return obs, reward, terminated, truncated, infos

    def open_loop_actions(self) -> NDArray[np.float32]:
        """Per sub-env, the action commanding the paper's open-loop inputs for its rotor state."""
        return open_loop_actions(self._core)

    def render(self) -> Any:
        if self.render_mode != "rgb_array":
            return None
        from ..render import Renderer

        if self._renderer is None:
            p = self._core.params()
            self._renderer = Renderer(np.asarray(self._core.target), p["mass"] * p["gravity"] / 4.0)
        return self._renderer.draw(self._core.geometry(0), self._core.rotor_failed(0))

    def close_extras(self, **kwargs: Any) -> None:
        self._renderer = None
