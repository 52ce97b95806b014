"""Speed of quadcone-gym against baselines measured in the same run (medians and ratios).

    python bench/bench.py                 # everything, writes bench/results.json and bench/results.md
    python bench/bench.py --quick         # fewer repeats
    python bench/bench.py --skip-ppo      # without the stable-baselines3 PPO measurement
    python bench/bench.py --memory        # 10^6 vector-env steps, resident memory before and after

A full run (the default --out) also refills the blocks of README.md and docs/benchmarks.md that quote
bench/results.md.

Every figure is the median over repeated blocks; the machines this runs on are shared and noisy, so the
ratios (to a baseline timed in the same run) are what to compare, not the absolute times.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np

import quadcone_gym  # noqa: F401  (registers QuadCone-v0)
from quadcone_gym import QuadConeVectorEnv
from quadcone_gym.evaluation.report import refill

HERE = Path(__file__).resolve().parent


def paired(blocks: dict[str, tuple[Callable[[], Any], int]], repeats: int) -> dict[str, float]:
    """Median cost per unit of each named block ``(fn, units)``, the blocks run in turn ``repeats``
    times (interleaved, so that a change in the machine's load hits every measurement alike) [s]."""
    for fn, _ in blocks.values():
        fn()
    times: dict[str, list[float]] = {name: [] for name in blocks}
    for _ in range(repeats):
        for name, (fn, units) in blocks.items():
            t0 = time.perf_counter()
            fn()
            times[name].append((time.perf_counter() - t0) / units)
    return {name: statistics.median(t) for name, t in times.items()}


def single_env_block(env_id: str, steps: int) -> tuple[Callable[[], None], int]:
    """A block of ``steps`` calls of ``gymnasium.make(env_id).step``, resetting when an episode ends."""
    env = gym.make(env_id)
    env.reset(seed=0)
    action = env.action_space.sample() if env_id != "CartPole-v1" else 0
    env.step(action)  # the passive checker's first-step checks, out of the timing
    if env_id.startswith("QuadCone"):
        env.reset(seed=0, options={"perturb": False})
        action = env.unwrapped.open_loop_action()  # type: ignore[attr-defined]

    def block() -> None:
        for _ in range(steps):
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()

    return block, steps


class NullEnv(gym.Env[np.ndarray, np.ndarray]):
    """An env with QuadCone-v0's spaces whose step does no work: under ``gymnasium.make`` it measures the
    floor that the wrapper chain (TimeLimit, OrderEnforcing, PassiveEnvChecker) and the calling loop put
    under any env's step."""

    observation_space = gym.spaces.Box(-1.0, 1.0, (35,), np.float32)
    action_space = gym.spaces.Box(-1.0, 1.0, (8,), np.float32)

    def __init__(self, **kwargs: Any) -> None:
        self._obs = np.zeros(35, dtype=np.float32)
        self._info: dict[str, Any] = {}

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None) -> Any:
        super().reset(seed=seed)
        return self._obs, self._info

    def step(self, action: Any) -> Any:
        return self._obs, 0.0, False, False, self._info


class FreshNullEnv(NullEnv):
    """`NullEnv` returning new outputs of QuadCone-v0's shape on every step, as Gymnasium asks: a copy of
    the observation and an info dict with the same entries (two arrays, four scalars, the reward terms)."""

    def __init__(self, **kwargs: Any) -> None:
        super().__init__()
        self._applied = np.zeros(8)

    def step(self, action: Any) -> Any:
        info = {"applied_rates": self._applied.copy(), "rotor_failed": False, "fault_time": -1.0,
                "diverged": False, "distance": 0.0, "time": 0.0,
                "reward_terms": {"alive": 1.0, "position": 0.0, "velocity": 0.0, "body_rate": 0.0, "tilt": 0.0}}
        return self._obs.copy(), 0.0, False, False, info


gym.register("BenchNull-v0", entry_point=NullEnv, max_episode_steps=1000)
gym.register("BenchFreshNull-v0", entry_point=FreshNullEnv, max_episode_steps=1000)
# The null env returns the same objects on every call on purpose (it is a floor, not an env to use).
warnings.filterwarnings("ignore", message=".*share an object.*")


def rust_only_block(num_envs: int, steps: int, threads: int = 1, **kwargs: Any) -> tuple[Callable[[], None], int]:
    """``steps`` batched control steps of the env core (configured by ``kwargs``), stepped inside Rust (one
    call)."""
    venv = QuadConeVectorEnv(num_envs, num_threads=threads, **kwargs)
    venv.reset(seed=0, options={"perturb": False})
    actions = np.stack([venv.open_loop_actions()[0]] * num_envs)
    return (lambda: venv._core.advance(actions, steps, "next_step")), steps


def vector_env_block(num_envs: int, steps: int, threads: int = 1) -> tuple[Callable[[], None], int]:
    """``steps`` calls of ``QuadConeVectorEnv.step``."""
    venv = gym.make_vec("QuadCone-v0", num_envs=num_envs, vectorization_mode="vector_entry_point",
                        num_threads=threads)
    venv.reset(seed=0, options={"perturb": False})
    actions = np.stack([venv.unwrapped.open_loop_actions()[0]] * num_envs)  # type: ignore[attr-defined]

    def block() -> None:
        for _ in range(steps):
            venv.step(actions)

    return block, steps


def sync_vector_env_block(num_envs: int, steps: int) -> tuple[Callable[[], None], int]:
    """``steps`` calls of ``SyncVectorEnv.step`` over the same env."""
    venv = gym.make_vec("QuadCone-v0", num_envs=num_envs, vectorization_mode="sync")
    venv.reset(seed=0, options={"perturb": False})
    # The same open-loop hover as the vector env's block: every sub-env steps its physics.
    action = venv.envs[0].unwrapped.open_loop_action()  # type: ignore[attr-defined]
    actions = np.stack([action] * num_envs)

    def block() -> None:
        for _ in range(steps):
            venv.step(actions)

    return block, steps


def ppo_throughput(total_steps: int, num_envs: int) -> dict[str, float]:
    """stable-baselines3 PPO on the native SB3 VecEnv: env steps per second and the share of the
    training wall time spent inside the env's step."""
    import torch
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecEnvWrapper

    from quadcone_gym.sb3 import QuadConeSB3VecEnv

    class Timed(VecEnvWrapper):
        def __init__(self, venv: Any) -> None:
            super().__init__(venv)
            self.seconds = 0.0

        def reset(self) -> Any:
            return self.venv.reset()

        def step_async(self, actions: np.ndarray) -> None:
            self._actions = actions

        def step_wait(self) -> Any:
            t0 = time.perf_counter()
            self.venv.step_async(self._actions)
            out = self.venv.step_wait()
            self.seconds += time.perf_counter() - t0
            return out

    from quadcone_gym.training.hyperparams import load_entry, ppo_arguments

    # The YAML read as train/train.py reads it (its env_kwargs for the env, the rest for PPO); the env's raw
    # step is timed, so no VecNormalize.
    env_id, hp = load_entry(HERE.parent / "train" / "hyperparams" / "rotor_loss.yml")
    ppo_kwargs, _, _ = ppo_arguments(hp, num_envs)
    torch.set_num_threads(1)
    env = Timed(QuadConeSB3VecEnv(num_envs, env_id=env_id, **hp["env_kwargs"]))
    model = PPO("MlpPolicy", env, device="cpu", seed=0, verbose=0, **ppo_kwargs)
    t0 = time.perf_counter()
    model.learn(total_timesteps=total_steps)
    wall = time.perf_counter() - t0
    return {"env_steps_per_s": total_steps / wall, "env_share": env.seconds / wall, "wall_s": wall,
            "total_steps": total_steps, "num_envs": num_envs}


def rss_mib() -> float:
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return float("nan")


def memory(total_steps: int, num_envs: int) -> dict[str, float]:
    """Resident memory of a ``num_envs`` vector env, and after ``total_steps`` env steps."""
    before = rss_mib()
    venv = QuadConeVectorEnv(num_envs)
    venv.reset(seed=0)
    created = rss_mib()
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (num_envs, 8)).astype(np.float32)
    calls = total_steps // num_envs
    samples = []
    for k in range(calls):
        venv.step(actions)
        if k % max(1, calls // 10) == 0:
            samples.append(rss_mib())
    after = rss_mib()
    return {"num_envs": num_envs, "env_steps": calls * num_envs, "rss_before_mib": before,
            "rss_env_mib": created - before, "rss_after_first_steps_mib": samples[0], "rss_end_mib": after,
            "growth_mib": after - samples[0]}


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    cpu = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    return f"{cpu}, {os.cpu_count()} cores, Linux {platform.release()}, Python {platform.python_version()}"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    ap.add_argument("--skip-ppo", action="store_true", help="skip the PPO training measurement")
    ap.add_argument("--memory", action="store_true", help="only the 10^6-step memory check")
    ap.add_argument("--out", type=Path, default=HERE, help="folder for results.json and results.md")
    args = ap.parse_args(argv)
    repeats = 3 if args.quick else 7

    if args.memory:
        result = memory(1_000_000, 4096)
        print(json.dumps(result, indent=2))
        args.out.mkdir(parents=True, exist_ok=True)
        (args.out / "memory.json").write_text(json.dumps(result, indent=2) + "\n")
        return

    rows: list[tuple[str, str, float, str]] = []
    res: dict[str, Any] = {"machine": machine(), "repeats": repeats}

    single = paired({"cartpole": single_env_block("CartPole-v1", 2000),
                     "quadcone": single_env_block("QuadCone-v0", 2000),
                     "null": single_env_block("BenchNull-v0", 2000),
                     "fresh_null": single_env_block("BenchFreshNull-v0", 2000),
                     "rust": rust_only_block(1, 2000)}, 2 * repeats + 1)
    cart, quad, null, rust1 = single["cartpole"], single["quadcone"], single["null"], single["rust"]
    fresh = single["fresh_null"]
    res["single"] = {"cartpole_us": cart * 1e6, "quadcone_us": quad * 1e6, "rust_only_us": rust1 * 1e6,
                     "null_env_us": null * 1e6, "fresh_null_env_us": fresh * 1e6}
    rows += [
        ("single env step", "QuadCone-v0 / CartPole-v1", quad / cart, f"{quad * 1e6:.2f} µs / {cart * 1e6:.2f} µs"),
        ("Python overhead", "QuadCone-v0 step / Rust-only step", quad / rust1,
         f"{quad * 1e6:.2f} µs / {rust1 * 1e6:.2f} µs"),
        ("Python overhead", "of which gymnasium.make's wrappers and the loop (null env)", null / (quad - rust1),
         f"{null * 1e6:.2f} µs of {(quad - rust1) * 1e6:.2f} µs"),
        ("Python overhead", "null env returning fresh outputs of this shape / QuadCone-v0's overhead",
         fresh / (quad - rust1), f"{fresh * 1e6:.2f} µs / {(quad - rust1) * 1e6:.2f} µs"),
    ]

    res["vector"] = {}
    for n in (64, 1024, 4096):
        steps = max(4, 40000 // n)
        blocks = {"vector": vector_env_block(n, steps), "rust": rust_only_block(n, steps)}
        if n in (64, 1024):
            blocks["sync"] = sync_vector_env_block(n, max(2, 4000 // n))
        if n == 1024:
            blocks["vector_2"] = vector_env_block(n, steps, threads=2)
        t = paired(blocks, repeats)
        vec, rust = t["vector"], t["rust"]
        entry = {"vector_us_per_env": vec / n * 1e6, "rust_us_per_env": rust / n * 1e6}
        rows.append((f"vector env, N = {n}", "per env-step: vector env / Rust-only", vec / rust,
                     f"{vec / n * 1e6:.3f} / {rust / n * 1e6:.3f} µs"))
        if "sync" in t:
            sync = t["sync"]
            entry["sync_us_per_env"] = sync / n * 1e6
            rows.append((f"vector env, N = {n}", "SyncVectorEnv / vector env (speed-up)", sync / vec,
                         f"{sync / n * 1e6:.3f} / {vec / n * 1e6:.3f} µs"))
        if "vector_2" in t:
            vec2 = t["vector_2"]
            entry["vector_2_threads_us_per_env"] = vec2 / n * 1e6
            rows.append((f"vector env, N = {n}", "SyncVectorEnv / vector env on 2 threads (speed-up)",
                         t["sync"] / vec2, f"{t['sync'] / n * 1e6:.3f} / {vec2 / n * 1e6:.3f} µs"))
        res["vector"][str(n)] = entry
    # The scenario model's cost: QuadCone-v1 with every part on (random faults at the start or mid-flight,
    # motor lag drawn in 10-50 ms, a 5 ms delay, sensor noise and bias, randomised parameters, wind and
    # gusts) against QuadCone-v0 flying the same faults with the same motor-lag range (the other parts off),
    # and that against v0's healthy hover with a 30 ms lag, where no cone motor turns. No episode ends
    # (terminate_distance 100 m). A small difference between two long steps: longer blocks, more pairs.
    same = dict(mode="fault_injection", failed_rotors="random", fault_at_start_probability=0.5,
                motor_tau_range=(0.01, 0.05), terminate_distance=100.0)
    t = paired({"v0_healthy_lag": rust_only_block(1024, 40, motor_tau=0.03, terminate_distance=100.0),
                "v0_lag": rust_only_block(1024, 40, **same),
                "v1_all": rust_only_block(1024, 40, preset="v1", action_delay=5, wind_max=0.1,
                                          gust_moment_max=0.01, terminate_distance=100.0)}, 4 * repeats + 1)
    v0h, v0l, v1a = (t[k] / 1024 * 1e6 for k in ("v0_healthy_lag", "v0_lag", "v1_all"))
    res["scenario_1024"] = {"v0_healthy_lag_us_per_env": v0h, "v0_lag_us_per_env": v0l, "v1_us_per_env": v1a}
    rows.append(("v1 scenario, N = 1024", "v1 step, everything on / v0 step, same faults and motor lag", v1a / v0l,
                 f"{v1a:.3f} / {v0l:.3f} µs"))
    rows.append(("v1 scenario, N = 1024", "v0 step, same faults and lag / v0 healthy hover, 30 ms lag", v0l / v0h,
                 f"{v0l:.3f} / {v0h:.3f} µs"))
    # The tasks past hover against QuadCone-v1's hover, on v1's defaults (every scenario part on); the tracking
    # task draws a mixed reference and previews it, the landing task looks for the ground at every physics step.
    # No episode ends (terminate_distance 100 m; the landing start hovers 2.25 m up, 0.4 s from touching down).
    t = paired({"v1": rust_only_block(1024, 40, preset="v1", terminate_distance=100.0),
                "track": rust_only_block(1024, 40, preset="v1", task="track", terminate_distance=100.0),
                "land": rust_only_block(1024, 40, preset="v1", task="land", terminate_distance=100.0)},
               4 * repeats + 1)
    v1h, v1t, v1l = (t[k] / 1024 * 1e6 for k in ("v1", "track", "land"))
    res["tasks_1024"] = {"v1_hover_us_per_env": v1h, "track_us_per_env": v1t, "land_us_per_env": v1l}
    rows.append(("tasks, N = 1024", "QuadConeTrack-v1 step / QuadCone-v1 step", v1t / v1h,
                 f"{v1t:.3f} / {v1h:.3f} µs"))
    rows.append(("tasks, N = 1024", "QuadConeLand-v1 step / QuadCone-v1 step", v1l / v1h,
                 f"{v1l:.3f} / {v1h:.3f} µs"))
    # The thread pair is the most sensitive to other load on the machine: twice the blocks.
    t = paired({"one": rust_only_block(4096, 10, threads=1), "two": rust_only_block(4096, 10, threads=2)},
               2 * repeats + 1)
    t1, t2 = t["one"], t["two"]
    res["threads_4096"] = {"one_thread_ms": t1 * 1e3, "two_threads_ms": t2 * 1e3}
    rows.append(("Rust batch, N = 4096", "1 thread / 2 threads (speed-up)", t1 / t2,
                 f"{t1 * 1e3:.2f} / {t2 * 1e3:.2f} ms"))

    if not args.skip_ppo:
        try:
            ppo = ppo_throughput(16384 if args.quick else 65536, 16)
        except ImportError:
            print("stable-baselines3 not installed: PPO measurement skipped")
        else:
            res["ppo"] = ppo
            rows.append(("SB3 PPO, 16 envs (rotor_loss.yml)", "env steps per second", ppo["env_steps_per_s"],
                         f"{ppo['total_steps']} steps in {ppo['wall_s']:.1f} s"))
            rows.append(("SB3 PPO, 16 envs (rotor_loss.yml)", "share of wall time stepping the env",
                         ppo["env_share"], ""))

    res["rows"] = [{"what": w, "measure": m, "value": v, "detail": d} for w, m, v, d in rows]
    res["targets"] = targets(res)
    lines = [f"Machine: {res['machine']}. Medians of {repeats} blocks; `python bench/bench.py`.", "",
             "| what | measure | value | detail |", "|---|---|---|---|"]
    lines += [f"| {w} | {m} | {v:.3g} | {d} |" for w, m, v, d in rows]
    lines += ["", "| speed target | required | measured | |", "|---|---|---|---|"]
    lines += [f"| {t['target']} | {t['required']} | {t['measured']:.3g} | {'met' if t['met'] else 'missed'} |"
              for t in res["targets"]]
    lines += ["", *requirements(res)]
    table = "\n".join(lines)
    print(table)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "results.json").write_text(json.dumps(res, indent=2) + "\n")
    (args.out / "results.md").write_text(table + "\n")
    if args.out == HERE and not args.quick and not args.skip_ppo:
        for doc in ("README.md", "docs/benchmarks.md"):
            refill(HERE.parent / doc, "bench/results.md", table)


def targets(res: dict[str, Any]) -> list[dict[str, Any]]:
    """The project's speed targets against this run's measurements."""
    single, vec = res["single"], res["vector"]["1024"]
    out = [
        ("single env step / CartPole-v1", "<= 0.5", single["quadcone_us"] / single["cartpole_us"], 0.5, "le"),
        ("Python overhead factor", "<= 1.3", single["quadcone_us"] / single["rust_only_us"], 1.3, "le"),
        ("vector env / Rust-only, N = 1024", "<= 1.1", vec["vector_us_per_env"] / vec["rust_us_per_env"], 1.1, "le"),
        ("v1 step, everything on / v0 step with the same faults and motor lag, N = 1024", "<= 1.15",
         res["scenario_1024"]["v1_us_per_env"] / res["scenario_1024"]["v0_lag_us_per_env"], 1.15, "le"),
        ("QuadConeTrack-v1 step / QuadCone-v1 step, N = 1024", "<= 1.1",
         res["tasks_1024"]["track_us_per_env"] / res["tasks_1024"]["v1_hover_us_per_env"], 1.1, "le"),
        ("QuadConeLand-v1 step / QuadCone-v1 step, N = 1024", "<= 1.1",
         res["tasks_1024"]["land_us_per_env"] / res["tasks_1024"]["v1_hover_us_per_env"], 1.1, "le"),
        ("2 threads vs 1, N = 4096", ">= 1.7",
         res["threads_4096"]["one_thread_ms"] / res["threads_4096"]["two_threads_ms"], 1.7, "ge"),
        ("speed-up over SyncVectorEnv, N = 1024", ">= 30",
         vec["sync_us_per_env"] / min(vec["vector_us_per_env"], vec["vector_2_threads_us_per_env"]), 30.0, "ge"),
    ]
    if "ppo" in res:
        out.append(("env share of PPO wall time", "<= 0.10", res["ppo"]["env_share"], 0.10, "le"))
    return [{"target": t, "required": r, "measured": m, "met": m <= lim if op == "le" else m >= lim}
            for t, r, m, lim, op in out]


def requirements(res: dict[str, Any]) -> list[str]:
    """What the missed targets would need, from this run's own measurements."""
    single, vec = res["single"], res["vector"]["1024"]
    cart, quad, rust, null, fresh = (single[k] for k in ("cartpole_us", "quadcone_us", "rust_only_us", "null_env_us",
                                                         "fresh_null_env_us"))
    over = quad - rust
    # Step = p + o (physics p, per-step Python cost o). Both single-env targets: p + o <= 0.5 C and
    # o <= 0.3 p, so o <= 0.3 (0.5 C - o), i.e. o <= 0.15 C / 1.3.
    joint = 0.15 * cart / 1.3
    # SyncVectorEnv steps each sub-env through the same physics: sync = p + O per env, the vector env
    # p / T (T: thread speed-up). Speed-up 30 needs (p + O) T / p >= 30, i.e. p <= O T / (30 - T).
    threads = res["threads_4096"]["one_thread_ms"] / res["threads_4096"]["two_threads_ms"]
    rust_1024 = vec["rust_us_per_env"]
    sync_over = vec["sync_us_per_env"] - rust_1024
    p_needed = sync_over * threads / (30.0 - threads)
    sc = res["scenario_1024"]
    v1, faults, healthy = sc["v1_us_per_env"], sc["v0_lag_us_per_env"], sc["v0_healthy_lag_us_per_env"]
    return [
        f"- Single env: the step costs {rust:.2f} µs of Rust and {over:.2f} µs of Python per step, "
        f"{null:.2f} µs of which is gymnasium.make's wrapper chain and the loop around a null env. "
        f"Both single-env targets together need the Python part <= 0.15 x CartPole / 1.3 = {joint:.2f} µs; "
        f"a null env that only returns fresh outputs of QuadCone-v0's shape (observation copy, info dict) "
        f"already takes {fresh:.2f} µs.",
        f"- SyncVectorEnv runs each sub-env's physics too: {vec['sync_us_per_env']:.2f} µs per env, "
        f"{sync_over:.2f} µs above the Rust cost. With the measured {threads:.2f}x thread speed-up, 30x "
        f"needs the physics of one control step <= {sync_over:.2f} x {threads:.2f} / (30 - {threads:.2f}) "
        f"= {p_needed:.2f} µs; it takes {rust_1024:.2f} µs per vehicle (x{rust_1024 / p_needed:.1f}).",
        f"- Scenario: against v0's healthy hover with a 30 ms lag a v1 step costs {v1 / healthy:.2f}x. Of that, "
        f"{faults / healthy:.2f}x is v0's own cost of the same faults (turning cone motors move their rotor axes "
        f"at every RK4 stage, as in v0's rotor_loss), and {v1 / faults:.2f}x the scenario's parts.",
    ]


if __name__ == "__main__":
    main()
