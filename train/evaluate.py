"""Measure hover on ``QuadCone-v0`` (and ``QuadCone-v1``: ``--suite``) by the project's one evaluation protocol
(EVALUATION.md).

For each requested mode, every controller flies the episodes with reset seeds 1000, 1001, ... (100 by
default) of ``QuadCone-v0`` in that mode with its defaults, all at once: one sub-env per episode of the
native vector env (``gym.make_vec(..., vectorization_mode="vector_entry_point")``, autoreset disabled,
sub-env i reset with its own seed), the controller called once per step on the stacked observations. A
sub-env reset with seed s flies bitwise the episode of ``gym.make("QuadCone-v0", mode=mode)`` reset with
seed s, and the PPO policy is evaluated row by row (`rowwise_linear`), so that every episode and metric is
bitwise the one of the one-env-at-a-time loop (`evaluate(..., batched=False)`, kept as the reference;
``tests/test_batched_eval.py``):

- ``ppo``: the trained policy ``models/<mode>/model.zip`` or ``--model MODE=PATH`` (deterministic
  actions), its observations normalised with the statistics saved with it, found by the naming rule of
  ``quadcone_gym.artifacts`` (``vecnormalize.pkl`` beside ``model.zip``, ``best_vecnormalize.pkl``
  beside ``best_model.zip``, ``<prefix>_vecnormalize_<steps>_steps.pkl`` beside a checkpoint
  ``<prefix>_<steps>_steps.zip``). Missing statistics are a usage error naming the file;
  ``--no-normalization`` evaluates on raw observations on purpose. A policy whose observation or action
  space differs from the env's is refused with both shapes named.
- ``open_loop``: the paper's open-loop inputs, ``env.unwrapped.open_loop_action()`` at every step
  (eq. 28-29 while the rotors are healthy, eq. 30-33 once they have failed),
- ``zero``: the zero action.

Per episode: ``return`` (sum of the env's reward), ``survived`` (reached the time limit without
termination), ``success`` (survived, and ``info["distance"]`` at reset and after every step never
above 0.5 m), ``pos_rms`` (RMS of those distances, m) and ``max_tilt`` (largest angle between body Z
and world Z over the reset and every step, deg; ``cos tilt = obs[14]``, the (3, 3) entry of the
row-major rotation matrix at obs[6:15]).

Writes ``results.json`` (rows and per-episode records), ``results.md`` (the table) and
``trajectories_<mode>.png`` into ``--out`` (default ``docs/results/``), and ``--report`` when given, each
atomically (a temporary file renamed into place), and prints the table.

``--suite`` runs the robustness suite instead (EVALUATION.md, "Robustness rows"): ``QuadCone-v1``, every
fault pattern of ``quadcone_gym.scenarios.PATTERNS`` (none; single, opposite, adjacent, triple and all four
rotor motors, at the first step or mid-flight) under every condition of ``scenarios.CONDITIONS`` (v1's
defaults; each realism part alone at the upper bound of its training range; all at once; 1.5x beyond;
ideal motors), for the controllers ``robust`` (``models/robust/model.zip``), ``v0_rotor_loss``
(``models/rotor_loss/model.zip`` on v0's observation layout) and ``open_loop``; then ``--sweeps`` of the
lag, the sensor noise and the model error over v1's defaults, each to the first value where success falls
below 50 %. Same episodes, seeds and success rule; the policies' layers run as plain matrix products over
the 100 episodes of a row (``PPOPolicy(rowwise=False)``), so a row is reproduced by its own command. Writes
``results.json``, ``results.md`` (every row with its command), ``summary.md``, ``targets.md`` and
``sweeps.png`` into ``--out`` (default ``docs/robust_policy/``); ``--readme`` refills the blocks of
``README.md`` and ``docs/robust_policy.md`` that quote them. ``--first-seed`` other than 1000 is for
choosing a training configuration on other seeds, never for reported numbers.

Example::

    python train/evaluate.py                      # all modes, all controllers, 100 episodes
    python train/evaluate.py --suite --readme     # the robustness suite, README and docs refilled
    python train/evaluate.py --modes rotor_loss --controllers ppo --episodes 10
    python train/evaluate.py --modes rotor_loss --controllers ppo \
        --model rotor_loss=runs/quickstart/model/checkpoints/ppo_rotor_loss_229376_steps.zip
"""

from __future__ import annotations

import argparse
import io
import math
import os
import shlex
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from numpy.typing import NDArray

import quadcone_gym  # noqa: F401  (registers QuadCone-v0)
from quadcone_gym import _core, artifacts, observation_index, scenarios
from quadcone_gym._cli import ArgumentParser, file_error, input_file, output_dir, output_file

MODES = tuple(_core.MODES)
CONTROLLERS = ("ppo", "open_loop", "zero")
ENV_ID = "QuadCone-v0"
FIRST_SEED = 1000
N_EPISODES = 100
SUCCESS_DISTANCE = 0.5
COS_TILT_INDEX = observation_index("rotation") + 8
#: Project targets on seeds 1000-1099 for the PPO rows: minimum success rate, maximum mean pos_rms [m].
TARGETS: dict[str, tuple[float, float | None]] = {
    "healthy": (0.99, 0.05),
    "rotor_loss": (0.90, None),
    "fault_injection": (0.80, None),
}
DEFAULT_TEMPLATE = Path(__file__).resolve().parent / "results_template.md"

Policy = Any  # policy(obs, env) -> action and policy.batch(obs (K, n), envs) -> actions (K, 8)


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


@dataclass
class Trace:
    """The time series of one episode for plotting."""

    time: list[float] = field(default_factory=list)
    distance: list[float] = field(default_factory=list)
    tilt: list[float] = field(default_factory=list)
    rates: list[list[float]] = field(default_factory=list)


def tilt_deg(obs: NDArray[np.float32]) -> float:
    """Angle between body Z and world Z (deg) from the observation's rotation matrix."""
    return math.degrees(math.acos(max(-1.0, min(1.0, float(obs[COS_TILT_INDEX])))))


def vecnormalize_path(model_path: Path) -> Path:
    """The normalisation statistics saved with a policy file (`quadcone_gym.artifacts.stats_path`):
    ``model.zip`` -> ``vecnormalize.pkl``, ``best_model.zip`` -> ``best_vecnormalize.pkl``,
    ``<prefix>_<steps>_steps.zip`` -> ``<prefix>_vecnormalize_<steps>_steps.pkl``."""
    return artifacts.stats_path(model_path)


def rowwise_linear(x: Any, layer: Any) -> Any:
    """``layer(x)`` for a ``torch.nn.Linear``, each row's dot products summed in an order that does not
    depend on the other rows: BLAS picks its kernel (and with it the rounding) by batch size, so
    ``x @ W.T`` on 100 rows differs in the last bits from the same rows one at a time."""
    return (x[:, None, :] * layer.weight[None, :, :]).sum(-1) + layer.bias


class PPOPolicy:
    """A saved SB3 PPO model as a deterministic obs -> action function.

    Its statistics must be where `vecnormalize_path` puts them (`artifacts.MissingStatisticsError`
    otherwise) unless ``normalization=False``; its spaces must be those of the env made with
    ``env_kwargs`` (default: QuadCone-v0's; `artifacts.SpaceMismatchError`).

    The action is SB3's deterministic action (the Gaussian mean of the actor network, clipped into the
    action space), computed with `rowwise_linear` so that a batch of observations gives bitwise the
    actions of its rows one at a time. It equals ``model.predict(x, deterministic=True)`` up to float32
    rounding (a few 1e-7). ``rowwise=False`` uses the layers' own matrix products (25x faster on 100 rows;
    the same batch gives the same actions, but its rows differ from one-at-a-time in the last bits)."""

    def __init__(self, model_path: Path, normalization: bool = True, env_kwargs: dict[str, Any] | None = None,
                 rowwise: bool = True) -> None:
        import torch

        from quadcone_gym.sb3 import QuadConeSB3VecEnv

        torch.set_num_threads(1)
        env = QuadConeSB3VecEnv(1, **(env_kwargs or {}))
        loaded = artifacts.load(model_path, env, normalization=normalization, training=False)
        self.vecnormalize_file = loaded.stats_path
        self.use(loaded.model, loaded.vecnormalize)
        self.rowwise = rowwise

    @classmethod
    def from_model(cls, model: Any, vecnormalize: Any) -> PPOPolicy:
        """The policy of a model in memory (e.g. during training), with its statistics or None."""
        self = cls.__new__(cls)
        self.vecnormalize_file = None
        self.use(model, vecnormalize)
        self.rowwise = True
        return self

    def use(self, model: Any, vecnormalize: Any) -> None:
        self.model = model
        self.vecnormalize: Any = vecnormalize
        policy = self.model.policy
        self.layers = [*policy.mlp_extractor.policy_net, policy.action_net]
        space = self.model.action_space
        self.low = np.asarray(space.low, dtype=np.float32)
        self.high = np.asarray(space.high, dtype=np.float32)

    def actions(self, obs: NDArray[np.float32]) -> NDArray[np.float32]:
        """Deterministic actions for a batch of raw observations, shape (K, 35) -> (K, 8)."""
        import torch

        x = self.vecnormalize.normalize_obs(obs) if self.vecnormalize is not None else obs
        with torch.no_grad():
            h = torch.as_tensor(np.asarray(x)).float()
            for layer in self.layers:
                h = rowwise_linear(h, layer) if self.rowwise and isinstance(layer, torch.nn.Linear) else layer(h)
        return np.clip(h.numpy(), self.low, self.high).astype(np.float32)

    def __call__(self, obs: NDArray[np.float32], env: gym.Env[Any, Any]) -> NDArray[np.float32]:
        return self.actions(obs[None, :])[0]

    def batch(self, obs: NDArray[np.float32], envs: Any) -> NDArray[np.float32]:
        return self.actions(obs)


class OpenLoopPolicy:
    """The paper's open-loop inputs for each env's current rotor state (eq. 28-29, then eq. 30-33)."""

    def __call__(self, obs: NDArray[np.float32], env: gym.Env[Any, Any]) -> NDArray[np.float32]:
        return np.asarray(env.unwrapped.open_loop_action(), dtype=np.float32)  # type: ignore[attr-defined]

    def batch(self, obs: NDArray[np.float32], envs: Any) -> NDArray[np.float32]:
        return np.asarray(envs.unwrapped.open_loop_actions(), dtype=np.float32)


class ZeroPolicy:
    """The zero action."""

    def __call__(self, obs: NDArray[np.float32], env: gym.Env[Any, Any]) -> NDArray[np.float32]:
        return np.zeros(8, dtype=np.float32)

    def batch(self, obs: NDArray[np.float32], envs: Any) -> NDArray[np.float32]:
        return np.zeros((len(obs), 8), dtype=np.float32)


open_loop_policy = OpenLoopPolicy()
zero_policy = ZeroPolicy()


def run_episode(env: gym.Env[Any, Any], policy: Policy, seed: int,
                trace: Trace | None = None) -> Episode:
    """Flies one episode from ``env.reset(seed=seed)`` and records it."""
    obs, info = env.reset(seed=seed)
    distances = [float(info["distance"])]
    tilts = [tilt_deg(obs)]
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
        tilts.append(tilt_deg(obs))
        if trace is not None:
            trace.time.append(float(info["time"]))
            trace.distance.append(distances[-1])
            trace.tilt.append(tilts[-1])
            trace.rates.append([float(v) for v in info["applied_rates"]])
    survived = bool(truncated and not terminated)
    d = np.asarray(distances)
    fault_time = float(info["fault_time"])
    return Episode(
        seed=seed, ret=ret, survived=survived,
        success=survived and bool(d.max() <= SUCCESS_DISTANCE),
        pos_rms=float(np.sqrt(np.mean(d**2))), max_tilt=float(max(tilts)), steps=steps,
        max_distance=float(d.max()), fault_time=fault_time if math.isfinite(fault_time) and fault_time >= 0 else None,
        action_rate=action_change / (steps - 1) if steps > 1 else None,
    )


def evaluate(mode: str, policy: Policy, seeds: list[int], trace_seeds: tuple[int, ...] = (),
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
    envs = gym.make_vec(env_id, num_envs=k, vectorization_mode="vector_entry_point", autoreset_mode="Disabled",
                        **kwargs)
    obs, info = envs.reset(seed=list(seeds))  # type: ignore[arg-type]  # one seed per sub-env
    limit = _core.EPISODE_STEPS
    distances = np.zeros((k, limit + 1))
    cos_tilt = np.ones((k, limit + 1), dtype=np.float32)
    distances[:, 0] = info["distance"]
    cos_tilt[:, 0] = obs[:, COS_TILT_INDEX]
    rets = np.zeros(k)
    steps = np.zeros(k, dtype=np.int64)
    done = np.zeros(k, dtype=bool)
    survived = np.zeros(k, dtype=bool)
    fault_times = np.full(k, np.nan)
    traced = {i: Trace() for i, s in enumerate(seeds) if s in trace_seeds}

    def record_traces(info: dict[str, Any], obs: NDArray[np.float32], live: NDArray[np.bool_]) -> None:
        for i, tr in traced.items():
            if live[i]:
                tr.time.append(float(info["time"][i]))
                tr.distance.append(float(info["distance"][i]))
                tr.tilt.append(tilt_deg(obs[i]))
                tr.rates.append([float(v) for v in info["applied_rates"][i]])

    record_traces(info, obs, ~done)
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
        cos_tilt[rows, steps[rows]] = obs[rows, COS_TILT_INDEX]
        record_traces(info, obs, live)
        ended = live & (terminated | truncated)
        survived[ended] = truncated[ended] & ~terminated[ended]
        fault_times[ended] = info["fault_time"][ended]
        done |= ended
    envs.close()
    episodes = []
    for i, seed in enumerate(seeds):
        d = distances[i, : steps[i] + 1]
        # tilt_deg decreases with cos tilt: the largest tilt is that of the smallest cos tilt.
        max_tilt = tilt_deg(np.array([0.0] * COS_TILT_INDEX + [cos_tilt[i, : steps[i] + 1].min()],
                                     dtype=np.float32))
        ft = float(fault_times[i])
        episodes.append(Episode(
            seed=seed, ret=float(rets[i]), survived=bool(survived[i]),
            success=bool(survived[i]) and bool(d.max() <= SUCCESS_DISTANCE),
            pos_rms=float(np.sqrt(np.mean(d**2))), max_tilt=max_tilt, steps=int(steps[i]),
            max_distance=float(d.max()), fault_time=ft if math.isfinite(ft) and ft >= 0 else None,
            action_rate=float(action_change[i] / (steps[i] - 1)) if steps[i] > 1 else None))
    return episodes, {seeds[i]: tr for i, tr in traced.items()}


def summarize(episodes: list[Episode]) -> dict[str, float]:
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
    }


def row_command(mode: str, controller: str, model: str | None, episodes: int, normalization: bool = True) -> str:
    """The command that reproduces one row on its own (written to runs/eval, not over docs/results)."""
    cmd = ["python", "train/evaluate.py", "--modes", mode, "--controllers", controller]
    if controller == "ppo" and model is not None and model != f"models/{mode}/model.zip":
        cmd += ["--model", f"{mode}={model}"]
    if controller == "ppo" and not normalization:
        cmd += ["--no-normalization"]
    if episodes != N_EPISODES:
        cmd += ["--episodes", str(episodes)]
    cmd += ["--out", "runs/eval"]
    return " ".join(shlex.quote(c) for c in cmd)


def training_record(model_path: Path) -> dict[str, Any] | None:
    """The ``training.json`` beside a policy file, None without one (`artifacts.read_record`: an error naming
    it when it cannot be read)."""
    for name in ("training.json", "TRAINING.json"):
        p = model_path.parent / name
        if p.exists():
            return artifacts.read_record(p)
    return None


def display_path(path: Path) -> str:
    try:
        return str(path.resolve().relative_to(Path.cwd().resolve()))
    except ValueError:
        return str(path)


def markdown_table(rows: list[dict[str, Any]]) -> str:
    lines = [
        "| mode | controller | return (mean ± std) | success | survived | pos_rms [m] | max_tilt [deg] "
        "| command |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in rows:
        lines.append(
            f"| {r['mode']} | {r['controller']} | {r['return_mean']:.1f} ± {r['return_std']:.1f} "
            f"| {100 * r['success_rate']:.0f} % | {100 * r['survived_rate']:.0f} % "
            f"| {r['pos_rms_mean']:.3f} | {r['max_tilt_mean']:.1f} | `{r['command']}` |"
        )
    return "\n".join(lines) + "\n"


#: The README's results table: its modes in order, and the equations of each mode's open-loop inputs.
README_MODES = ("rotor_loss", "fault_injection", "healthy")
OPEN_LOOP_EQUATIONS = {"rotor_loss": "eq. 30-33", "fault_injection": "eq. 28-33", "healthy": "eq. 28-29"}


def readme_table(rows: list[dict[str, Any]]) -> str:
    """The README's results table: the PPO and open-loop rows of each mode."""
    lines = ["| mode | controller | return (mean ± std) | success | pos_rms [m] | max_tilt [deg] |",
             "|---|---|---|---|---|---|"]
    for mode in README_MODES:
        for controller in ("ppo", "open_loop"):
            r = next((r for r in rows if r["mode"] == mode and r["controller"] == controller), None)
            if r is None:
                continue
            name = "PPO" if controller == "ppo" else f"open loop ({OPEN_LOOP_EQUATIONS[mode]})"
            lines.append(f"| {mode} | {name} | {r['return_mean']:.1f} ± {r['return_std']:.1f} "
                         f"| {100 * r['success_rate']:.0f} % | {r['pos_rms_mean']:.3f} | {r['max_tilt_mean']:.1f} |")
    return "\n".join(lines) + "\n"


def targets_table(rows: list[dict[str, Any]], episodes: int) -> str:
    """The PPO rows against the project's targets, with the open-loop success beside them."""
    lines = ["| mode | target | PPO measured | open-loop success | met |", "|---|---|---|---|---|"]
    for mode, (min_success, max_rms) in TARGETS.items():
        ppo = next((r for r in rows if r["mode"] == mode and r["controller"] == "ppo"), None)
        if ppo is None:
            continue
        ol = next((r for r in rows if r["mode"] == mode and r["controller"] == "open_loop"), None)
        target = f"success ≥ {100 * min_success:.0f} %"
        measured = f"success {100 * ppo['success_rate']:.0f} %"
        met = ppo["success_rate"] >= min_success
        if max_rms is not None:
            target += f", pos_rms ≤ {max_rms:.2f} m"
            measured += f", pos_rms {ppo['pos_rms_mean']:.3f} m"
            met = met and ppo["pos_rms_mean"] <= max_rms
        if episodes != N_EPISODES:
            met = False  # the targets are defined on the full protocol only
        ol_text = f"{100 * ol['success_rate']:.0f} %" if ol is not None else "-"
        lines.append(f"| {mode} | {target} | {measured} | {ol_text} | {'yes' if met else '**no**'} |")
    return "\n".join(lines) + "\n"


def models_table(rows: list[dict[str, Any]]) -> str:
    """Where each PPO row's model came from (its training.json)."""
    lines = ["| mode | model | trained by | steps | wall time |", "|---|---|---|---|---|"]
    for r in rows:
        if r["controller"] != "ppo":
            continue
        rec = training_record(Path(r["model"])) or {}
        cmds = rec.get("commands") or ([rec["command"]] if "command" in rec else [])
        trained = "<br>".join(f"`{c}`" for c in cmds) or "unknown"
        steps = rec.get("total_timesteps", rec.get("timesteps", "?"))
        wall = rec.get("total_wall_time_s", rec.get("wall_time_s"))
        wall_text = f"{wall / 60:.1f} min" if isinstance(wall, (int, float)) else "?"
        lines.append(f"| {r['mode']} | `{r['model']}` | {trained} | {steps} | {wall_text} |")
    return "\n".join(lines) + "\n"


def write_report(path: Path, template: Path, result: dict[str, Any], out_dir: Path) -> None:
    """Fills the report template's ``{{...}}`` fields from this evaluation."""
    rel = Path(os.path.relpath(out_dir.resolve(), path.resolve().parent))
    plots = "\n".join(f"![trajectories, {mode}]({(rel / name).as_posix()})\n"
                      for mode, name in result["plots"].items())
    fields = {
        "command": result["command"],
        "episodes": str(result["episodes"]),
        "seeds": f"{result['seeds'][0]}-{result['seeds'][1]}",
        "table": markdown_table(result["rows"]),
        "targets": targets_table(result["rows"], result["episodes"]),
        "models": models_table(result["rows"]),
        "plots": plots,
        "json": (rel / "results.json").as_posix(),
    }
    text = template.read_text()
    for key, value in fields.items():
        text = text.replace("{{" + key + "}}", value.rstrip("\n"))
    path.parent.mkdir(parents=True, exist_ok=True)
    artifacts.atomic_write_text(path, text)


def save_png(fig: Any, path: Path) -> None:
    """Writes a matplotlib figure as a PNG atomically and closes it."""
    import matplotlib.pyplot as plt

    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    artifacts.atomic_write_bytes(path, buf.getvalue())


def plot_traces(mode: str, traces: dict[str, dict[int, Trace]], path: Path) -> None:
    """Distance to target, tilt and applied motor rates against time for a few episodes."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    controllers = [c for c in CONTROLLERS if c in traces and traces[c]]
    fig, axes = plt.subplots(3, len(controllers), figsize=(5.0 * len(controllers), 8.5), squeeze=False,
                             sharex=True)
    for j, c in enumerate(controllers):
        ax_d, ax_t, ax_r = axes[:, j]
        for seed, tr in sorted(traces[c].items()):
            ax_d.plot(tr.time, tr.distance, lw=1, label=f"seed {seed}")
            ax_t.plot(tr.time, tr.tilt, lw=1, label=f"seed {seed}")
        first_seed = min(traces[c])
        tr = traces[c][first_seed]
        rates = np.asarray(tr.rates)
        for k in range(4):
            ax_r.plot(tr.time, rates[:, k], lw=0.8, label=f"cone {k + 1}")
        for k in range(4):
            ax_r.plot(tr.time, rates[:, 4 + k], lw=0.8, ls="--", label=f"rotor {k + 1}")
        ax_d.axhline(SUCCESS_DISTANCE, color="k", lw=0.6, ls=":")
        ax_d.set_title(f"{mode}: {c}")
        ax_d.set_ylabel("distance to target [m]")
        ax_t.set_ylabel("tilt [deg]")
        ax_r.set_ylabel(f"applied rates, seed {first_seed} [rad/s]")
        ax_r.set_xlabel("time [s]")
        ax_d.legend(fontsize=7)
        ax_r.legend(fontsize=6, ncol=2)
        for ax in (ax_d, ax_t, ax_r):
            ax.grid(alpha=0.3)
    save_png(fig, path)


# ---------------------------------------------------------------------------------------------------
# The robustness suite (EVALUATION.md, "Robustness rows"): QuadCone-v1, fault patterns x conditions.

SUITE_ENV_ID = "QuadCone-v1"
SUITE_CONTROLLERS = ("robust", "v0_rotor_loss", "open_loop")
SUITE_MODELS = {"robust": Path("models/robust/model.zip"), "v0_rotor_loss": Path("models/rotor_loss/model.zip")}
#: Keyword arguments a controller needs beside the row's: the v0 policy reads v0's observation layout.
CONTROLLER_KWARGS: dict[str, dict[str, Any]] = {"v0_rotor_loss": {"observation": "v0"}}
#: Sweeps of one realism part over v1's defaults (every other part as in v1), to find where a policy
#: breaks: the values of each part (`sweep_kwargs` turns one into keyword arguments, `SWEEP_UNITS` names
#: their unit).
SWEEP_VALUES: dict[str, tuple[float, ...]] = {
    "lag": (0.05, 0.075, 0.1, 0.15, 0.2, 0.3),
    "noise": (1.0, 1.5, 2.0, 3.0, 5.0, 8.0),
    "model": (0.15, 0.225, 0.3, 0.4, 0.5),
}
SWEEP_UNITS = {"lag": "motor time constant [s]", "noise": "sensor noise and bias [x v1]",
               "model": "randomisation half-width r of mass, inertia, k_f, k_m"}
BREAK_SUCCESS = 0.5


def suite_target(pattern: str, condition: str) -> float:
    """The success target of one row: 99 % without faults and 95 % with at v1's defaults, 90 % at the
    training bounds, 80 % beyond them."""
    if condition == "defaults":
        return 0.99 if pattern == "none" else 0.95
    return 0.80 if scenarios.beyond_training(condition) else 0.90


def sweep_kwargs(part: str, value: float) -> dict[str, Any]:
    """v1's defaults with one part set to a sweep value (see `SWEEP_VALUES`)."""
    if part == "lag":
        return {"motor_tau_range": [value, value]}
    if part == "noise":
        return scenarios.part_at("noise", value)
    if part == "model":
        return {f"randomize_{name}": value for name in ("mass", "inertia", "k_f", "k_m")}
    raise ValueError(f"part must be one of {', '.join(SWEEP_VALUES)}, got {part!r}")


def suite_policy(controller: str, models: dict[str, Path], normalization: bool = True) -> Policy:
    if controller == "open_loop":
        return open_loop_policy
    kwargs = {"preset": "v1", **CONTROLLER_KWARGS.get(controller, {})}
    return PPOPolicy(models[controller], normalization=normalization, env_kwargs=kwargs, rowwise=False)


def suite_command(controller: str, models: dict[str, Path], episodes: int, *, pattern: str | None = None,
                  condition: str | None = None, sweep: str | None = None) -> str:
    """The command that reproduces one row (or one sweep) of the suite alone."""
    cmd = ["python", "train/evaluate.py", "--suite", "--controllers", controller]
    if pattern is not None:
        cmd += ["--patterns", pattern, "--conditions", str(condition), "--sweeps", "none"]
    else:
        cmd += ["--conditions", "none", "--sweeps", str(sweep)]
    if controller in models and models[controller] != SUITE_MODELS.get(controller):
        cmd += ["--model", f"{controller}={models[controller]}"]
    if episodes != N_EPISODES:
        cmd += ["--episodes", str(episodes)]
    cmd += ["--out", "runs/eval"]
    return " ".join(shlex.quote(c) for c in cmd)


def episode_columns(episodes: list[Episode]) -> dict[str, list[Any]]:
    """A row's episode records as one list per field, floats to 6 significant digits (the suite's
    results.json keeps them for the robust policy's rows only, to stay small)."""
    def short(v: Any) -> Any:
        return float(f"{v:.6g}") if isinstance(v, float) else v

    records = [asdict(e) for e in episodes]
    return {k: [short(r[k]) for r in records] for k in records[0]} if records else {}


def run_suite(args: argparse.Namespace, parser: argparse.ArgumentParser) -> int:
    models = dict(SUITE_MODELS)
    for item in args.model:
        name, sep, path = item.partition("=")
        if not sep or name not in SUITE_MODELS:
            parser.error(f"--model expects NAME=PATH with NAME in {', '.join(SUITE_MODELS)}, got {item!r}")
        models[name] = Path(path)
    controllers = [c for c in args.controllers if c in SUITE_CONTROLLERS]
    if controllers != list(args.controllers):
        parser.error(f"--suite: --controllers must be among {', '.join(SUITE_CONTROLLERS)}, got "
                     f"{' '.join(args.controllers)}")
    conditions = [] if args.conditions == ["none"] else list(args.conditions)
    patterns = list(args.patterns) if conditions else []
    for what, given, allowed in (("--patterns", patterns, scenarios.PATTERNS),
                                 ("--conditions", conditions, scenarios.CONDITIONS),
                                 ("--sweeps", [s for s in args.sweeps if s != "none"], tuple(SWEEP_VALUES))):
        bad = [g for g in given if g not in allowed]
        if bad:
            parser.error(f"{what}: {', '.join(bad)} not among {', '.join(allowed)}")
    sweeps = [s for s in args.sweeps if s != "none"]
    policies: dict[str, Policy] = {}
    for c in controllers:
        if c in models and not models[c].is_file():
            file_error(parser, f"--model: no trained policy for {c} at {models[c]}")
        try:
            policies[c] = suite_policy(c, models, not args.no_normalization)
            if c in models:
                training_record(models[c])
        except artifacts.MissingStatisticsError as exc:
            file_error(parser, f"--model: {exc}; pass --no-normalization to evaluate it on raw observations")
        except artifacts.ArtifactError as exc:
            file_error(parser, f"--model: {exc}")
    if args.first_seed != FIRST_SEED and FIRST_SEED - args.episodes < args.first_seed < FIRST_SEED + N_EPISODES:
        parser.error(f"--first-seed: development seeds {args.first_seed}.. must not overlap the protocol's "
                     f"{FIRST_SEED}-{FIRST_SEED + N_EPISODES - 1}")
    seeds = list(range(args.first_seed, args.first_seed + args.episodes))
    command = " ".join(shlex.quote(a) for a in ["python", *sys.argv])
    rows: list[dict[str, Any]] = []
    for c in controllers:
        for pattern in patterns:
            for cond in conditions:
                start = time.time()
                kwargs = {**scenarios.pattern(pattern), **scenarios.condition(cond), **CONTROLLER_KWARGS.get(c, {})}
                episodes, _ = evaluate_batched(None, policies[c], seeds, env_id=SUITE_ENV_ID, env_kwargs=kwargs)
                row = {"controller": c, "pattern": pattern, "condition": cond,
                       "beyond_training": scenarios.beyond_training(cond), "target": suite_target(pattern, cond),
                       **summarize(episodes), "env_kwargs": kwargs,
                       "command": suite_command(c, models, args.episodes, pattern=pattern, condition=cond),
                       "wall_time_s": round(time.time() - start, 1),
                       **({"episodes": episode_columns(episodes)} if c == "robust" else {})}
                rows.append(row)
                print(f"{c:14s} {pattern:15s} {cond:11s} success {100 * row['success_rate']:5.1f} %  "
                      f"return {row['return_mean']:7.1f}  pos_rms {row['pos_rms_mean']:.3f} m "
                      f"({row['wall_time_s']:.0f} s)", flush=True)
    sweep_rows: list[dict[str, Any]] = []
    for c in controllers:
        for part in sweeps:
            points = []
            for value in SWEEP_VALUES[part]:
                kwargs = {**sweep_kwargs(part, value), **CONTROLLER_KWARGS.get(c, {})}
                episodes, _ = evaluate_batched(None, policies[c], seeds, env_id=SUITE_ENV_ID, env_kwargs=kwargs)
                points.append({"value": value, **summarize(episodes), "env_kwargs": kwargs})
                print(f"{c:14s} sweep {part:6s} {value:<6g} success {100 * points[-1]['success_rate']:5.1f} %",
                      flush=True)
            breaks = next((p["value"] for p in points if p["success_rate"] < BREAK_SUCCESS), None)
            sweep_rows.append({"controller": c, "part": part, "unit": SWEEP_UNITS[part], "points": points,
                               "breaks_at": breaks,
                               "command": suite_command(c, models, args.episodes, sweep=part)})
    result = {
        "protocol": "EVALUATION.md (robustness rows)", "env_id": SUITE_ENV_ID, "seeds": [seeds[0], seeds[-1]],
        "episodes": args.episodes, "success_distance_m": SUCCESS_DISTANCE, "command": command,
        "models": {c: display_path(models[c]) for c in controllers if c in models},
        "training": {c: training_record(models[c]) for c in controllers if c in models},
        "conditions": {c: scenarios.condition(c) for c in conditions},
        "patterns": {p: scenarios.pattern(p) for p in patterns},
        "rows": rows, "sweeps": sweep_rows,
    }
    artifacts.atomic_write_json(args.out / "results.json", result, indent=None)
    text = suite_markdown(result)
    artifacts.atomic_write_text(args.out / "results.md", text)
    summary = suite_summary(result, args.out)
    artifacts.atomic_write_text(args.out / "summary.md", summary)
    targets = suite_targets(result)
    artifacts.atomic_write_text(args.out / "targets.md", targets)
    if sweep_rows:
        plot_sweeps(sweep_rows, args.out / "sweeps.png")
    if args.readme:
        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))
        from quote import refill

        for doc in (Path("README.md"), Path("docs/robust_policy.md")):
            refill(doc, display_path(args.out / "summary.md"), summary)
        refill(Path("docs/robust_policy.md"), display_path(args.out / "targets.md"), targets)
    print()
    print(text)
    return 0


def suite_summary(result: dict[str, Any], out_dir: Path) -> str:
    """The README's block: the robust policy's success matrix, every controller's success over all
    patterns per condition, and where each breaks."""
    rows, sweeps = result["rows"], result["sweeps"]
    lines = [f"`{result['command']}`: {result['env_id']}, reset seeds {result['seeds'][0]}-{result['seeds'][1]} per "
             f"row; full report with every row's command: `{display_path(out_dir / 'results.md')}`.\n"]
    if any(r["controller"] == "robust" for r in rows):
        lines.append("\nSuccess [%] of the robust policy (`" + result["models"].get("robust", "?") + "`); bold: below "
                     "target; †: beyond the training ranges.\n\n" + suite_matrix(rows, "robust"))
    controllers = list(dict.fromkeys(r["controller"] for r in rows))
    conditions = list(dict.fromkeys(r["condition"] for r in rows))
    if len(controllers) > 1:
        head = " | ".join(c + (" †" if scenarios.beyond_training(c) else "") for c in conditions)
        lines.append("\nMean success [%] over the fault patterns, per controller, and the mean |Δa| per step at "
                     "v1's defaults:\n\n"
                     f"| controller | {head} | mean abs(Δa) |\n|---|" + "---|" * (len(conditions) + 1) + "\n")
        for c in controllers:
            mine = [r for r in rows if r["controller"] == c]
            cells = [pct(float(np.mean([r["success_rate"] for r in mine if r["condition"] == k]))) for k in conditions]
            rate = [r["action_rate_mean"] for r in mine if r["condition"] == "defaults" and "action_rate_mean" in r]
            rate_text = f"{np.mean(rate):.3f}" if rate else "-"
            lines.append(f"| {c} | " + " | ".join(cells) + f" | {rate_text} |\n")
    if sweeps:
        parts = list(dict.fromkeys(s["part"] for s in sweeps))
        lines.append("\nWhere each breaks (first swept value with success below 50 %; v1's fault patterns, every other "
                     "part as in v1):\n\n| controller | " + " | ".join(f"{p} ({SWEEP_UNITS[p]})" for p in parts)
                     + " |\n|---|" + "---|" * len(parts) + "\n")
        for c in dict.fromkeys(s["controller"] for s in sweeps):
            cells = []
            for part in parts:
                sw = next((s for s in sweeps if s["controller"] == c and s["part"] == part), None)
                if sw is None:
                    cells.append("")
                elif sw["breaks_at"] is None:
                    cells.append(f"> {sw['points'][-1]['value']:g}")
                else:
                    cells.append(f"{sw['breaks_at']:g}")
            lines.append(f"| {c} | " + " | ".join(cells) + " |\n")
    return "".join(lines)


def suite_targets(result: dict[str, Any]) -> str:
    """The robust policy's rows against the targets: per group of rows its worst row and whether every
    row of the group meets its target (targets hold on the full protocol only)."""
    rows = [r for r in result["rows"] if r["controller"] == "robust"]
    # (group, target, condition, whether the no-fault row belongs to it)
    groups: list[tuple[str, str, str, bool | None]] = [
        ("v1 defaults, no fault", "≥ 99 %", "defaults", True),
        ("v1 defaults, every fault pattern", "≥ 95 % each", "defaults", False),
        *((f"{part} alone at its training bound", "≥ 90 % each", part, None) for part in scenarios.PARTS),
        ("everything together at the bounds", "≥ 90 % each", "all", None),
        *((f"{c} †", "≥ 80 % each", c, None) for c in scenarios.CONDITIONS if scenarios.beyond_training(c)),
    ]
    lines = ["| rows (robust policy) | target | worst row | rows below target | met |", "|---|---|---|---|---|"]
    for name, target, cond, no_fault in groups:
        mine = [r for r in rows
                if r["condition"] == cond and (no_fault is None or (r["pattern"] == "none") == no_fault)]
        if not mine:
            continue
        worst = min(mine, key=lambda r: r["success_rate"])
        below = [r for r in mine if r["success_rate"] < r["target"]]
        met = not below and result["episodes"] == N_EPISODES
        below_text = ", ".join(f"{r['pattern']} ({pct(r['success_rate'])} %)" for r in below) or "none"
        lines.append(f"| {name} | {target} | {worst['pattern']}: {pct(worst['success_rate'])} % | {below_text} "
                     f"| {'yes' if met else '**no**'} |")
    return "\n".join(lines) + "\n"


def pct(x: float) -> str:
    return f"{100 * x:.0f}"


def suite_matrix(rows: list[dict[str, Any]], controller: str) -> str:
    """Success [%] of one controller, fault patterns down, conditions across; a row below its target in
    bold, conditions beyond the training ranges marked †."""
    mine = [r for r in rows if r["controller"] == controller]
    patterns = list(dict.fromkeys(r["pattern"] for r in mine))
    conditions = list(dict.fromkeys(r["condition"] for r in mine))
    head = [c + (" †" if scenarios.beyond_training(c) else "") for c in conditions]
    lines = ["| pattern | " + " | ".join(head) + " |", "|---|" + "---|" * len(conditions)]
    for p in patterns:
        cells = []
        for c in conditions:
            r = next((r for r in mine if r["pattern"] == p and r["condition"] == c), None)
            if r is None:
                cells.append("")
                continue
            cell = pct(r["success_rate"])
            cells.append(f"**{cell}**" if r["success_rate"] < r["target"] else cell)
        lines.append(f"| {p} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def suite_markdown(result: dict[str, Any]) -> str:
    rows, sweeps = result["rows"], result["sweeps"]
    out = [f"Generated by `{result['command']}`: {result['env_id']}, {result['episodes']} episodes per row, reset "
           f"seeds {result['seeds'][0]}-{result['seeds'][1]}, success as in EVALUATION.md.\n"]
    for c in dict.fromkeys(r["controller"] for r in rows):
        model = result["models"].get(c)
        out.append(f"\n### Success [%]: {c}" + (f" (`{model}`)" if model else "") + "\n\n"
                   "Bold: below the row's target (99 % without faults and 95 % with at v1's defaults, 90 % at "
                   "the training bounds, 80 % beyond them, marked †).\n\n" + suite_matrix(rows, c))
    if sweeps:
        out.append(f"\n### Where it breaks (first swept value with success below {pct(BREAK_SUCCESS)} %; "
                   "v1's fault patterns and every other part as in v1)\n\n"
                   "| controller | part | values (success %) | breaks at | command |\n|---|---|---|---|---|\n")
        for s in sweeps:
            pts = ", ".join(f"{p['value']:g} ({pct(p['success_rate'])})" for p in s["points"])
            br = f"{s['breaks_at']:g}" if s["breaks_at"] is not None else f"> {s['points'][-1]['value']:g}"
            out.append(f"| {s['controller']} | {s['part']}: {s['unit']} | {pts} | {br} | `{s['command']}` |\n")
    if result["conditions"]:
        out.append("\n### Conditions (keyword arguments over the v1 preset)\n\n| condition | keyword arguments |\n"
                   "|---|---|\n")
        for name, kw in result["conditions"].items():
            out.append(f"| {name}{' †' if scenarios.beyond_training(name) else ''} | "
                       f"`{scenarios.describe(kw) or '(v1 as it is)'}` |\n")
    if rows:
        out.append("\n### Rows\n\n| controller | pattern | condition | success | target | return (mean ± std) "
                   "| pos_rms [m] | max_tilt [deg] | command |\n|---|---|---|---|---|---|---|---|---|\n")
        for r in rows:
            out.append(f"| {r['controller']} | {r['pattern']} | {r['condition']} | {pct(r['success_rate'])} % "
                       f"| {pct(r['target'])} % | {r['return_mean']:.1f} ± {r['return_std']:.1f} "
                       f"| {r['pos_rms_mean']:.3f} | {r['max_tilt_mean']:.1f} | `{r['command']}` |\n")
    return "".join(out)


def plot_sweeps(sweeps: list[dict[str, Any]], path: Path) -> None:
    """Success against each swept part, one panel per part, one line per controller."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    parts = list(dict.fromkeys(s["part"] for s in sweeps))
    fig, axes = plt.subplots(1, len(parts), figsize=(4.5 * len(parts), 3.6), squeeze=False)
    for ax, part in zip(axes[0], parts, strict=True):
        for s in (s for s in sweeps if s["part"] == part):
            ax.plot([p["value"] for p in s["points"]], [100 * p["success_rate"] for p in s["points"]], "o-",
                    label=s["controller"])
        ax.axhline(100 * BREAK_SUCCESS, color="k", lw=0.6, ls=":")
        ax.set_xlabel(next(s["unit"] for s in sweeps if s["part"] == part))
        ax.set_ylabel("success [%]")
        ax.set_ylim(-3, 103)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    save_png(fig, path)


def parse_model_overrides(items: list[str]) -> dict[str, Path]:
    out: dict[str, Path] = {}
    for item in items:
        mode, sep, path = item.partition("=")
        if not sep or mode not in MODES:
            raise SystemExit(f"--model expects MODE=PATH with MODE in {', '.join(MODES)}, got {item!r}")
        out[mode] = Path(path)
    return out


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(
        description="Evaluate hover controllers on QuadCone-v0 by EVALUATION.md (seeds 1000, 1001, ...).",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--modes", nargs="+", choices=MODES, default=list(MODES))
    p.add_argument("--controllers", nargs="+", choices=tuple(dict.fromkeys(CONTROLLERS + SUITE_CONTROLLERS)),
                   default=None,
                   help=f"controllers (default: {' '.join(CONTROLLERS)}; with --suite: "
                        f"{' '.join(SUITE_CONTROLLERS)})")
    p.add_argument("--suite", action="store_true",
                   help="the robustness suite on QuadCone-v1: --patterns x --conditions, and --sweeps; "
                        "--model takes NAME=PATH with NAME robust or v0_rotor_loss")
    p.add_argument("--patterns", nargs="+", default=list(scenarios.PATTERNS),
                   help="--suite: fault patterns (quadcone_gym.scenarios.PATTERNS)")
    p.add_argument("--conditions", nargs="+", default=list(scenarios.CONDITIONS),
                   help="--suite: conditions (quadcone_gym.scenarios.CONDITIONS; 'none': no rows, sweeps only)")
    p.add_argument("--sweeps", nargs="+", default=list(SWEEP_VALUES),
                   help="--suite: parts swept to find where each controller breaks ('none': no sweeps)")
    p.add_argument("--readme", action="store_true",
                   help="--suite: refill the blocks of README.md and docs/robust_policy.md quoting <out>/summary.md "
                        "and <out>/targets.md")
    p.add_argument("--first-seed", type=int, default=FIRST_SEED,
                   help=f"--suite: first reset seed; the protocol's is {FIRST_SEED}, any other is for "
                        "development (choosing a training configuration), never reported")
    p.add_argument("--models-dir", type=Path, default=Path("models"),
                   help="trained policies as <models-dir>/<mode>/model.zip")
    p.add_argument("--model", action="append", default=[], metavar="MODE=PATH",
                   help="use this policy for MODE instead of <models-dir>/<mode>/model.zip (a model, best model "
                        "or checkpoint; its statistics are found by the naming rule)")
    p.add_argument("--no-normalization", action="store_true",
                   help="evaluate the PPO policies on raw observations, without their statistics (only for "
                        "policies trained without normalisation; by default missing statistics are an error)")
    p.add_argument("--episodes", type=int, default=N_EPISODES,
                   help=f"episodes per row, reset seeds {FIRST_SEED}, {FIRST_SEED + 1}, ... (the protocol "
                        f"reports {N_EPISODES}; fewer only for quick checks)")
    p.add_argument("--out", type=Path, default=Path("docs/results"), help="output directory")
    p.add_argument("--report", type=Path, default=None,
                   help="also write this Markdown report (e.g. docs/results.md) from --template")
    p.add_argument("--template", type=Path, default=DEFAULT_TEMPLATE, help="template of --report")
    p.add_argument("--plot-episodes", type=int, default=3,
                   help="episodes per controller drawn in the trajectory plots (0: no plots)")
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.suite and args.out == parser.get_default("out"):
        args.out = Path("docs/robust_policy")
    if args.controllers is None:
        args.controllers = list(SUITE_CONTROLLERS if args.suite else CONTROLLERS)
    if not 1 <= args.episodes <= N_EPISODES:
        parser.error(f"--episodes must be in 1..{N_EPISODES} (reset seeds {FIRST_SEED}-{FIRST_SEED + N_EPISODES - 1}), "
                     f"got {args.episodes}")
    if args.plot_episodes < 0:
        parser.error(f"--plot-episodes must be >= 0, got {args.plot_episodes}")
    if args.first_seed < 0:
        parser.error(f"--first-seed must be >= 0, got {args.first_seed}")
    output_dir(parser, "--out", args.out)
    if args.report is not None:
        output_file(parser, "--report", args.report)
        input_file(parser, "--template", args.template, "report template")
    if args.suite:
        return run_suite(args, parser)
    bad = [c for c in args.controllers if c not in CONTROLLERS]
    if bad:
        parser.error(f"--controllers: {', '.join(bad)} only with --suite (without it: {', '.join(CONTROLLERS)})")
    try:
        overrides = parse_model_overrides(args.model)
    except SystemExit as exc:
        parser.error(str(exc))
    policies: dict[str, PPOPolicy] = {}
    if "ppo" in args.controllers:
        for mode in args.modes:
            path = overrides.get(mode, args.models_dir / mode / "model.zip")
            which = "--model" if mode in overrides else "--models-dir"
            if not path.is_file():
                file_error(parser, f"{which}: no trained policy for {mode} at {path}")
            try:
                policies[mode] = PPOPolicy(path, normalization=not args.no_normalization)
                training_record(path)
            except artifacts.MissingStatisticsError as exc:
                file_error(parser, f"{which}: {exc}; pass --no-normalization to evaluate it on raw observations")
            except artifacts.ArtifactError as exc:
                file_error(parser, f"{which}: {exc}")
    seeds = list(range(FIRST_SEED, FIRST_SEED + args.episodes))
    trace_seeds = tuple(seeds[: args.plot_episodes])
    command = " ".join(shlex.quote(a) for a in ["python", *sys.argv])

    rows: list[dict[str, Any]] = []
    plots: dict[str, str] = {}
    for mode in args.modes:
        traces: dict[str, dict[int, Trace]] = {}
        for controller in args.controllers:
            start = time.time()
            extra: dict[str, Any] = {}
            model_str: str | None = None
            if controller == "ppo":
                model_path = overrides.get(mode, args.models_dir / mode / "model.zip")
                policy: Policy = policies[mode]
                model_str = display_path(model_path)
                rec = training_record(model_path)
                extra = {
                    "model": model_str,
                    "vecnormalize": display_path(policy.vecnormalize_file) if policy.vecnormalize_file
                    else None,
                    "training_command": rec.get("commands", rec.get("command")) if rec else None,
                }
            elif controller == "open_loop":
                policy = open_loop_policy
            else:
                policy = zero_policy
            episodes, traces[controller] = evaluate(mode, policy, seeds, trace_seeds)
            row = {"mode": mode, "controller": controller, **summarize(episodes),
                   "command": row_command(mode, controller, model_str, args.episodes, not args.no_normalization),
                   **extra,
                   "wall_time_s": round(time.time() - start, 1),
                   "episodes": [asdict(e) for e in episodes]}
            rows.append(row)
            print(f"{mode:16s} {controller:10s} success {100 * row['success_rate']:5.1f} %  "
                  f"return {row['return_mean']:7.1f} ± {row['return_std']:6.1f}  "
                  f"pos_rms {row['pos_rms_mean']:.3f} m  max_tilt {row['max_tilt_mean']:5.1f} deg  "
                  f"({row['wall_time_s']:.0f} s)", flush=True)
        if trace_seeds:
            png = args.out / f"trajectories_{mode}.png"
            plot_traces(mode, traces, png)
            plots[mode] = png.name

    result = {
        "protocol": "EVALUATION.md",
        "env_id": ENV_ID,
        "env_kwargs": "defaults except mode",
        "seeds": [seeds[0], seeds[-1]],
        "episodes": args.episodes,
        "success_distance_m": SUCCESS_DISTANCE,
        "command": command,
        "plots": plots,
        "rows": rows,
    }
    artifacts.atomic_write_json(args.out / "results.json", result, indent=1)
    table = markdown_table(rows)
    artifacts.atomic_write_text(args.out / "results.md", f"Generated by `{command}`: {args.episodes} episodes per "
                                f"row, reset seeds {seeds[0]}-{seeds[-1]}.\n\n" + table)
    if args.report is not None:
        write_report(args.report, args.template, result, args.out)
    print()
    print(table)
    print(targets_table(rows, args.episodes))
    print("README table:\n")
    print(readme_table(rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
