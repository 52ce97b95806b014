"""Time to a policy (``bench/time_to_policy.py``, whose docstring is the ``--help`` text): env steps and
training wall time until the quickstart's PPO flies the protocol, the policy evaluated between updates by
the batched runner (`quadcone_gym.evaluation.evaluate_mode`) with the clock stopped. The training env and PPO
are built as ``train/train.py`` builds them (`quadcone_gym.training`).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time
from pathlib import Path
from typing import Any

from .. import _core
from ..evaluation.policies import PPOPolicy
from ..evaluation.report import refill
from ..evaluation.runner import evaluate_mode
from ..protocol import check_seed_range, protocol_seeds, seed_span
from .hyperparams import load_hyperparams, ppo_arguments

#: The source tree (the default hyperparameters and output are in it).
ROOT = Path(__file__).resolve().parents[2]


def build_model(hp: dict[str, Any], mode: str, seed: int, n_envs: int | None) -> tuple[Any, Any]:
    """PPO and its training env exactly as train.py builds them for a fresh run; returns (model, timer),
    the timer wrapping the native vector env's step."""
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecEnvWrapper, VecMonitor, VecNormalize

    from quadcone_gym.sb3 import QuadConeSB3VecEnv

    class StepTimer(VecEnvWrapper):
        """Counts the time spent inside the native vector env's step."""

        def __init__(self, venv: Any) -> None:
            super().__init__(venv)
            self.seconds = 0.0

        def reset(self) -> Any:
            return self.venv.reset()

        def step_wait(self) -> Any:
            t = time.perf_counter()
            out = self.venv.step_wait()
            self.seconds += time.perf_counter() - t
            return out

    n = int(n_envs or hp.get("n_envs", 8))
    venv = QuadConeSB3VecEnv(n, mode=mode, max_episode_steps=_core.EPISODE_STEPS)
    venv.seed(seed)
    timer = StepTimer(venv)
    env: Any = VecMonitor(timer)
    ppo_kwargs, normalize, norm_kwargs = ppo_arguments(hp, n)
    if normalize:
        env = VecNormalize(env, gamma=float(ppo_kwargs.get("gamma", 0.99)), **norm_kwargs)
    model = PPO(hp.get("policy", "MlpPolicy"), env, seed=seed, device="cpu", verbose=0, **ppo_kwargs)
    return model, timer


def run_seed(hp: dict[str, Any], args: argparse.Namespace, seed: int) -> dict[str, Any]:
    import torch
    from stable_baselines3.common.callbacks import BaseCallback

    torch.set_num_threads(args.torch_threads)
    model, timer = build_model(hp, args.mode, seed, args.n_envs)
    eval_seeds = protocol_seeds(args.eval_episodes)
    curve: list[dict[str, Any]] = []

    class Checkpoints(BaseCallback):
        """At an update boundary past each multiple of --eval-every: stop the clock, evaluate, restart it."""

        def __init__(self) -> None:
            super().__init__()
            self.next_eval = args.eval_every
            self.train_seconds = 0.0
            self.eval_seconds = 0.0
            self.crossed = False

        def _on_training_start(self) -> None:
            self.clock = time.perf_counter()

        def _on_rollout_start(self) -> None:
            if int(self.model.num_timesteps) < self.next_eval:
                return
            self.train_seconds += time.perf_counter() - self.clock
            self.evaluate()
            self.clock = time.perf_counter()

        def evaluate(self) -> None:
            steps = int(self.model.num_timesteps)
            t = time.perf_counter()
            policy = PPOPolicy.from_model(self.model, self.model.get_vec_normalize_env())
            episodes, _ = evaluate_mode(args.mode, policy, eval_seeds)
            success = sum(e.success for e in episodes) / len(episodes)
            self.eval_seconds += time.perf_counter() - t
            curve.append({"steps": steps, "train_wall_s": round(self.train_seconds, 2), "success": success,
                          "survived": sum(e.survived for e in episodes) / len(episodes),
                          "episode_steps_mean": sum(e.steps for e in episodes) / len(episodes),
                          "max_distance_median": round(statistics.median(e.max_distance for e in episodes), 3),
                          "env_wall_s": round(timer.seconds, 2)})
            self.crossed = self.crossed or success >= args.threshold
            while self.next_eval <= steps:
                self.next_eval += args.eval_every

        def _on_step(self) -> bool:
            return not (args.stop_at_crossing and self.crossed)

        def _on_training_end(self) -> None:
            self.train_seconds += time.perf_counter() - self.clock
            if int(self.model.num_timesteps) >= self.next_eval and not (args.stop_at_crossing and self.crossed):
                self.evaluate()  # the policy at the end of the budget

    cb = Checkpoints()
    model.learn(total_timesteps=args.timesteps, callback=cb, progress_bar=False)
    steps = int(model.num_timesteps)
    crossing = next((c for c in curve if c["success"] >= args.threshold), None)
    return {
        "seed": seed,
        "steps": steps,
        "train_wall_s": round(cb.train_seconds, 2),
        "eval_wall_s": round(cb.eval_seconds, 2),
        "env_wall_s": round(timer.seconds, 2),
        "ppo_steps_per_s": round(steps / cb.train_seconds, 1),
        "env_steps_per_s": round(steps / timer.seconds, 1),
        "crossing": crossing,
        "final_success": curve[-1]["success"] if curve else None,
        "curve": curve,
    }


def markdown(result: dict[str, Any]) -> str:
    s = result["summary"]
    th = f"{100 * result['threshold']:.0f} %"
    lines = [
        f"`{result['command']}`: `{result['hyperparams_file']}`, mode {result['mode']}, training seeds "
        f"{', '.join(str(r['seed']) for r in result['runs'])}; every {result['eval_every']} steps the policy is "
        f"evaluated on reset seeds {seed_span(n=result['eval_episodes'])} (success by docs/EVALUATION.md). "
        f"Machine: {result['machine']}, load {result['load_before']:.2f} before the run.",
        "",
        f"| training seed | env steps to success ≥ {th} | training wall time to it | PPO steps/s "
        "| env-only steps/s | success at the end |",
        "|---|---|---|---|---|---|",
    ]
    for r in result["runs"]:
        c = r["crossing"]
        cross = (f"{c['steps']} | {c['train_wall_s']:.1f} s") if c else "not reached | -"
        final = f"{100 * r['final_success']:.0f} % ({r['steps']} steps)" if r["final_success"] is not None else "-"
        lines.append(f"| {r['seed']} | {cross} | {r['ppo_steps_per_s']:.0f} | {r['env_steps_per_s']:.0f} "
                     f"| {final} |")
    med_steps = f"{s['median_steps']:.0f}" if s["median_steps"] is not None else "not reached"
    med_wall = f"{s['median_train_wall_s']:.1f} s" if s["median_train_wall_s"] is not None else "-"
    lines.append(f"| **median** | **{med_steps}** | **{med_wall}** | **{s['median_ppo_steps_per_s']:.0f}** "
                 f"| {s['median_env_steps_per_s']:.0f} | |")
    return "\n".join(lines) + "\n"


def median_or_none(values: list[float]) -> float | None:
    """The median, or None when more than half of the runs did not cross (their values are infinite)."""
    v = sorted(values)
    m = statistics.median(v)
    return None if m == float("inf") else float(m)


def main(argv: list[str] | None = None, doc: str | None = None) -> int:
    """``bench/time_to_policy.py``: ``doc`` is its docstring (the ``--help`` text)."""
    ap = argparse.ArgumentParser(description=doc or __doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--hyperparams", type=Path, default=ROOT / "train" / "hyperparams" / "quickstart.yml")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="override a hyperparameter of the file (VALUE read as YAML), for trials")
    ap.add_argument("--mode", default="rotor_loss")
    ap.add_argument("--seeds", type=int, nargs="+", default=[0, 100, 200], help="training seeds")
    ap.add_argument("--timesteps", type=int, default=None,
                    help="training budget per seed (default: the file's n_timesteps, the quickstart's budget)")
    ap.add_argument("--n-envs", type=int, default=None, help="override the YAML n_envs")
    ap.add_argument("--eval-every", type=int, default=10_000)
    ap.add_argument("--eval-episodes", type=int, default=20)
    ap.add_argument("--threshold", type=float, default=0.9)
    ap.add_argument("--torch-threads", type=int, default=2, help="as train/quickstart.py passes to train.py")
    ap.add_argument("--stop-at-crossing", action="store_true", help="stop each run at its crossing")
    ap.add_argument("--out", type=Path, default=ROOT / "bench" / "time_to_policy")
    ap.add_argument("--readme", action="store_true", help="refill the README block quoting the Markdown")
    args = ap.parse_args(argv)
    for s in args.seeds:
        check_seed_range(s, 64, "training")
    hp = load_hyperparams(args.hyperparams)
    import yaml

    for item in args.set:
        key, sep, value = item.partition("=")
        if not sep:
            ap.error(f"--set expects KEY=VALUE, got {item!r}")
        hp[key] = yaml.safe_load(value)
    if args.timesteps is None:
        args.timesteps = int(hp["n_timesteps"])
    load_before = os.getloadavg()[0]
    runs = []
    for seed in args.seeds:
        r = run_seed(hp, args, seed)
        c = r["crossing"]
        print(f"seed {seed}: crossing {c}, {r['ppo_steps_per_s']:.0f} steps/s (env only {r['env_steps_per_s']:.0f})",
              flush=True)
        runs.append(r)
    inf = float("inf")
    summary = {
        "median_steps": median_or_none([r["crossing"]["steps"] if r["crossing"] else inf for r in runs]),
        "median_train_wall_s": median_or_none([r["crossing"]["train_wall_s"] if r["crossing"] else inf
                                               for r in runs]),
        "median_ppo_steps_per_s": statistics.median(r["ppo_steps_per_s"] for r in runs),
        "median_env_steps_per_s": statistics.median(r["env_steps_per_s"] for r in runs),
        "crossed": sum(r["crossing"] is not None for r in runs),
    }
    try:
        hp_file = str(args.hyperparams.resolve().relative_to(ROOT))
    except ValueError:
        hp_file = str(args.hyperparams)
    cpu = next((line.split(":", 1)[1].strip() for line in open("/proc/cpuinfo") if line.startswith("model name")),
               platform.processor()) if Path("/proc/cpuinfo").exists() else platform.processor()
    result = {
        "command": " ".join(["python", "bench/time_to_policy.py",
                             *(a for a in (argv if argv is not None else sys.argv[1:]) if a != "--readme")]),
        "hyperparams_file": hp_file, "overrides": args.set, "hyperparams": {k: str(v) for k, v in hp.items()},
        "mode": args.mode,
        "timesteps": args.timesteps, "eval_every": args.eval_every, "eval_episodes": args.eval_episodes,
        "threshold": args.threshold, "torch_threads": args.torch_threads,
        "machine": f"{cpu}, {os.cpu_count()} cores", "load_before": load_before,
        "load_after": os.getloadavg()[0], "summary": summary, "runs": runs,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    Path(f"{args.out}.json").write_text(json.dumps(result, indent=1) + "\n")
    md = markdown(result)
    Path(f"{args.out}.md").write_text(md)
    print(md)
    if args.readme:
        refill(ROOT / "README.md", "bench/time_to_policy.md", md)
    return 0

