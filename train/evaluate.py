"""Measure hover on ``QuadCone-v0`` by the project's one evaluation protocol (EVALUATION.md).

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

Example::

    python train/evaluate.py                      # all modes, all controllers, 100 episodes
    python train/evaluate.py --modes rotor_loss --controllers ppo --episodes 10
    python train/evaluate.py --modes rotor_loss --controllers ppo \
        --model rotor_loss=runs/quickstart/model/checkpoints/ppo_rotor_loss_229376_steps.zip
"""

from __future__ import annotations

import argparse
import io
import json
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
from quadcone_gym import _core, artifacts, observation_index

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
    otherwise) unless ``normalization=False``; its spaces must be QuadCone-v0's
    (`artifacts.SpaceMismatchError`).

    The action is SB3's deterministic action (the Gaussian mean of the actor network, clipped into the
    action space), computed with `rowwise_linear` so that a batch of observations gives bitwise the
    actions of its rows one at a time. It equals ``model.predict(x, deterministic=True)`` up to float32
    rounding (a few 1e-7)."""

    def __init__(self, model_path: Path, normalization: bool = True) -> None:
        import torch

        from quadcone_gym.sb3 import QuadConeSB3VecEnv

        torch.set_num_threads(1)
        loaded = artifacts.load(model_path, QuadConeSB3VecEnv(1), normalization=normalization, training=False)
        self.vecnormalize_file = loaded.stats_path
        self.use(loaded.model, loaded.vecnormalize)

    @classmethod
    def from_model(cls, model: Any, vecnormalize: Any) -> PPOPolicy:
        """The policy of a model in memory (e.g. during training), with its statistics or None."""
        self = cls.__new__(cls)
        self.vecnormalize_file = None
        self.use(model, vecnormalize)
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
                h = rowwise_linear(h, layer) if isinstance(layer, torch.nn.Linear) else layer(h)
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
    while not (terminated or truncated):
        obs, reward, terminated, truncated, info = env.step(policy(obs, env))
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


def evaluate_batched(mode: str, policy: Policy, seeds: list[int],
                     trace_seeds: tuple[int, ...] = ()) -> tuple[list[Episode], dict[int, Trace]]:
    """`run_episode` for every seed at once: sub-env i of one native vector env (autoreset disabled) is
    reset with ``seeds[i]`` and flies exactly one episode; ``policy.batch`` is called once per step on
    all observations. A sub-env keeps stepping after its episode has ended (its records stop there)."""
    k = len(seeds)
    envs = gym.make_vec(ENV_ID, num_envs=k, vectorization_mode="vector_entry_point", mode=mode,
                        autoreset_mode="Disabled")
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
    while not done.all():
        obs, reward, terminated, truncated, info = envs.step(policy.batch(obs, envs))
        live = ~done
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
            max_distance=float(d.max()), fault_time=ft if math.isfinite(ft) and ft >= 0 else None))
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
    for name in ("training.json", "TRAINING.json"):
        p = model_path.parent / name
        if p.exists():
            with open(p) as f:
                rec: dict[str, Any] = json.load(f)
            return rec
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
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=90)
    plt.close(fig)
    artifacts.atomic_write_bytes(path, buf.getvalue())


def parse_model_overrides(items: list[str]) -> dict[str, Path]:
    out: dict[str, Path] = {}
    for item in items:
        mode, sep, path = item.partition("=")
        if not sep or mode not in MODES:
            raise SystemExit(f"--model expects MODE=PATH with MODE in {', '.join(MODES)}, got {item!r}")
        out[mode] = Path(path)
    return out


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        description="Evaluate hover controllers on QuadCone-v0 by EVALUATION.md (seeds 1000, 1001, ...).",
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    p.add_argument("--modes", nargs="+", choices=MODES, default=list(MODES))
    p.add_argument("--controllers", nargs="+", choices=CONTROLLERS, default=list(CONTROLLERS))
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
    if not 1 <= args.episodes <= N_EPISODES:
        parser.error(f"--episodes must be in 1..{N_EPISODES} (reset seeds {FIRST_SEED}-{FIRST_SEED + N_EPISODES - 1}), "
                     f"got {args.episodes}")
    if args.plot_episodes < 0:
        parser.error(f"--plot-episodes must be >= 0, got {args.plot_episodes}")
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
                parser.error(f"{which}: no trained policy for {mode} at {path}")
            try:
                policies[mode] = PPOPolicy(path, normalization=not args.no_normalization)
            except artifacts.MissingStatisticsError as exc:
                parser.error(f"{which}: {exc}; pass --no-normalization to evaluate it on raw observations")
            except (artifacts.SpaceMismatchError, artifacts.StatisticsMismatchError) as exc:
                parser.error(f"{which}: {exc}")
    seeds = list(range(FIRST_SEED, FIRST_SEED + args.episodes))
    trace_seeds = tuple(seeds[: args.plot_episodes])
    command = " ".join(shlex.quote(a) for a in ["python", *sys.argv])
    args.out.mkdir(parents=True, exist_ok=True)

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
