"""Low-level simulators: one vehicle (`QuadConeSim`) or many (`QuadConeBatchSim`).

Both drive the same Rust batch (`_core.Simulator`): a single vehicle is the N = 1 case. Units are SI;
the world frame has Z up; quaternions are (w, x, y, z), body to world; motor rates are in the paper's
order and sign conventions (θ̇_1..4 of the cone motors, then ϖ_1..4 of the rotor motors, rad/s).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._validate import as_real_array

__all__ = ["STATE_FIELDS", "QuadConeBatchSim", "QuadConeSim", "ideal_motor_params"]

#: State fields, their offsets and lengths in the packed 25-vector of `_core` (the state layout of
#: src/model.rs).
STATE_FIELDS: dict[str, tuple[int, int]] = dict(_core.STATE_FIELDS)


class QuadConeBatchSim:
    """N quad-cone-rotors with shared parameters, stepped together in one Rust call.

    Keyword arguments override the parameters of Fig. 9 (see ``quadcone_gym.default_params()``); ``None``
    keeps a default, and ``motor_tau`` sets both motor time constants (the specific ones override it):

    {physics_table}
    """

    def __init__(self, num_vehicles: int = 1, *, num_threads: int = 1, **params: Any) -> None:
        for name, value in (("num_vehicles", num_vehicles), ("num_threads", num_threads)):
            if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
                raise TypeError(f"{name} must be an int, got {value!r}")
            if value < 1:
                raise ValueError(f"{name} = {value} is invalid: must be >= 1")
        self._sim = _core.Simulator(int(num_vehicles), int(num_threads), **params)
        self._n = int(num_vehicles)

    @property
    def num_vehicles(self) -> int:
        return self._n

    @property
    def params(self) -> dict[str, Any]:
        """The parameters in use."""
        return dict(self._sim.params())

    @property
    def time(self) -> float:
        """Simulated time [s]."""
        return float(self._sim.time)

    def set_state(self, *, position: ArrayLike | None = None, velocity: ArrayLike | None = None,
                  quaternion: ArrayLike | None = None, body_rates: ArrayLike | None = None,
                  cone_angles: ArrayLike | None = None, cone_rates: ArrayLike | None = None,
                  rotor_rates: ArrayLike | None = None, time: float | None = None) -> None:
        """Sets the given fields (shape (N, k)); omitted fields keep their value.

        The quaternion (w, x, y, z) is normalised. ``cone_rates`` and ``rotor_rates`` set the motors'
        current rates (they matter with motor lag; ideal motors take the next command at once).
        """
        states = self._sim.states()
        given = {"position": position, "velocity": velocity, "quaternion": quaternion,
                 "body_rates": body_rates, "cone_angles": cone_angles, "cone_rates": cone_rates,
                 "rotor_rates": rotor_rates}
        for name, value in given.items():
            if value is None:
                continue
            start, length = STATE_FIELDS[name]
            states[:, start:start + length] = self._field(name, value, length)
        self._sim.set_states(states)
        if time is not None:
            from ._validate import check_real

            self._sim.time = check_real("time", time)

    def _field(self, name: str, value: ArrayLike, length: int) -> NDArray[np.float64]:
        return as_real_array(name, value, (self._n, length))

    def step(self, cone_rates: ArrayLike, rotor_rates: ArrayLike, n: int = 1) -> None:
        """Advances ``n`` physics steps holding the commanded motor rates (shape (N, 4) each, rad/s).

        Commands are saturated to the motor ranges (``cone_rate_max``, ``rotor_rate_max``; ϖ ≥ 0).
        """
        if isinstance(n, bool) or not isinstance(n, (int, np.integer)):
            raise TypeError(f"n must be an int, got {n!r}")
        if n < 0:
            raise ValueError(f"n = {n} is invalid: must be >= 0")
        u = np.empty((self._n, 8))
        u[:, :4] = self._field("cone_rates", cone_rates, 4)
        u[:, 4:] = self._field("rotor_rates", rotor_rates, 4)
        self._sim.step(u, int(n))

    def state(self) -> dict[str, NDArray[np.float64]]:
        """The state as a dict of (N, k) float64 arrays, plus ``euler`` (roll, pitch, yaw of
        eq. 17-18), ``acceleration`` (world-frame linear acceleration at the current state and last
        inputs), ``angular_momentum`` (world frame, body + cones + rotors) and ``time``."""
        states = self._sim.states()
        out = {name: states[:, s:s + k].copy() for name, (s, k) in STATE_FIELDS.items()}
        out["euler"] = self._sim.euler()
        out["acceleration"] = self._sim.acceleration()
        out["angular_acceleration"] = self._sim.angular_acceleration()
        out["angular_momentum"] = self._sim.angular_momentum()
        out["inputs"] = self._sim.inputs()
        out["time"] = np.full(self._n, self._sim.time)
        return out


class QuadConeSim:
    """One quad-cone-rotor: the N = 1 case of `QuadConeBatchSim`, with unbatched arrays.

    >>> sim = QuadConeSim(phi=np.pi / 10)
    >>> sim.set_state(cone_angles=[0, np.pi, 0, np.pi])
    >>> sim.step([0, 0, 0, 0], hover_inputs()[4:], n=1000)
    """

    def __init__(self, **params: Any) -> None:
        self._batch = QuadConeBatchSim(1, **params)

    @property
    def params(self) -> dict[str, Any]:
        return self._batch.params

    @property
    def time(self) -> float:
        return self._batch.time

    def set_state(self, **fields: Any) -> None:
        """Sets the given fields (see `QuadConeBatchSim.set_state`), each a 1-D array."""
        batched: dict[str, Any] = {}
        for name, value in fields.items():
            if name == "time" or value is None:
                batched[name] = value
                continue
            if name not in STATE_FIELDS:
                raise TypeError(f"set_state() got an unexpected field {name!r}; allowed: "
                                f"{', '.join(STATE_FIELDS)}, time")
            length = STATE_FIELDS[name][1]
            batched[name] = as_real_array(name, value, (length,))[None, :]
        self._batch.set_state(**batched)

    def step(self, cone_rates: ArrayLike, rotor_rates: ArrayLike, n: int = 1) -> None:
        """Advances ``n`` physics steps holding the commanded rates (length 4 each, rad/s)."""
        c = as_real_array("cone_rates", cone_rates, (4,))[None, :]
        r = as_real_array("rotor_rates", rotor_rates, (4,))[None, :]
        self._batch.step(c, r, n)

    def state(self) -> dict[str, Any]:
        """The state as a dict of float64 arrays (see `QuadConeBatchSim.state`); ``time`` is a float."""
        out: dict[str, Any] = {k: v[0] for k, v in self._batch.state().items()}
        out["time"] = float(out["time"])
        return out


def ideal_motor_params(params: Any) -> dict[str, Any]:
    """The simulator's keywords of a parameter dict (``env.params``, ``default_params()`` or a drawn vehicle's)
    with ideal motors (both time constants 0): the vehicle whose state derivative is the paper's at the
    given motor rates."""
    names = {k["name"] for k in _core.KEYWORDS if k["physics"]}
    out = {k: v for k, v in dict(params).items() if k in names and k != "motor_tau"}
    out["cone_motor_tau"] = 0.0
    out["rotor_motor_tau"] = 0.0
    return out


def _physics_table() -> str:
    """The physics keywords with their unit and meaning (from the Rust declaration, `_core.KEYWORDS`)."""
    lines = ["| argument | unit | meaning |", "|---|---|---|"]
    lines += [f"| `{k['name']}` | {k['unit']} | {k['meaning']} |" for k in _core.KEYWORDS if k["physics"]]
    return "\n".join("    " + line for line in lines).lstrip()


if QuadConeBatchSim.__doc__:
    QuadConeBatchSim.__doc__ = QuadConeBatchSim.__doc__.replace("{physics_table}", _physics_table())
