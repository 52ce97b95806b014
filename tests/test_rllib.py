"""train/rllib_train.py (`quadcone_gym.training.rllib`): RLlib PPO on the native vector env, its checkpoints and
their protocol evaluation.

Needs ``quadcone-gym[rllib]`` (Ray RLlib and torch); skipped without it. The env runner tests use a local
``SingleAgentEnvRunner`` (no Ray cluster); the training test starts a local Ray with 2 CPUs and 2 env runners.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("ray.rllib")
pytest.importorskip("torch")

import quadcone_gym
from quadcone_gym.training import rllib, rllib_cli, rllib_eval

# RLlib registers its env runner's env under one gymnasium id, again for every runner it builds.
pytestmark = pytest.mark.filterwarnings("ignore:.*Overriding environment rllib-single-agent-env-v0")

ROOT = Path(__file__).resolve().parents[1]
SCRIPT = ROOT / "train" / "rllib_train.py"
#: Tiny PPO iterations: 2 runners x 4 sub-envs x 64 steps, one epoch of two minibatches.
SMALL = ["--num-env-runners", "2", "--envs-per-runner", "4",
         "--hp", "train_batch_size_per_learner=512", "minibatch_size=256", "num_epochs=1",
         "model.fcnet_hiddens=[32,32]"]


class CountingCore:
    """Stands in for a vector env's Rust core, counting its batched ``step`` calls."""

    def __init__(self, core: Any) -> None:
        self.core = core
        self.steps = 0

    def step(self, *args: Any) -> Any:
        self.steps += 1
        return self.core.step(*args)

    def __getattr__(self, name: str) -> Any:
        return getattr(self.core, name)


def local_runner(env_kwargs: dict[str, Any], n: int, seed: int) -> Any:
    from ray.rllib.env.single_agent_env_runner import SingleAgentEnvRunner

    hp = rllib.load_hyperparams(rllib.DEFAULT_HYPERPARAMS)
    # A small network with RLlib's state-dependent log-std starting near 0: wide exploration, so that the
    # replay test sees episodes both crash and reach their time limit.
    hp["model"] = {"fcnet_hiddens": [32, 32], "vf_share_layers": False}
    rllib.register_env()
    config = rllib.build_config("QuadCone-v0", env_kwargs, hp, num_env_runners=0, envs_per_runner=n, seed=seed)
    return SingleAgentEnvRunner(config=config)


def test_env_runner_steps_the_native_vector_env_one_rust_call_per_batch() -> None:
    n = 4
    runner = local_runner({"mode": "rotor_loss"}, n, seed=3)
    try:
        core_env = runner.env.unwrapped
        assert isinstance(core_env, quadcone_gym.QuadConeVectorEnv)
        assert runner.env.num_envs == n and core_env.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
        counter = CountingCore(core_env._core)
        core_env._core = counter
        episodes = runner.sample(num_timesteps=10 * n, explore=True)
        # 10 batched Rust steps for 40 sub-env steps (no episode of a fresh start ends within 10 steps).
        assert counter.steps == 10
        assert sum(len(e) for e in episodes) == 10 * n
    finally:
        runner.stop()


def test_env_runner_episodes_are_the_single_env_episodes_of_distinct_training_seeds() -> None:
    """NEXT_STEP autoreset as RLlib records it: each sub-env's consecutive episodes, replayed in one
    ``gym.make`` env from its training seed with the actions the runner sent, give the same observations,
    rewards and terminated/truncated flags; the reset step between two episodes is not an episode step."""
    n, seed, limit = 3, 5, 80  # with these seeds some first episodes crash before step 80
    kwargs = {"mode": "rotor_loss", "max_episode_steps": limit}
    runner = local_runner(kwargs, n, seed=seed)
    try:
        episodes = runner.sample(num_timesteps=200 * n, explore=True)
    finally:
        runner.stop()
    seeds = [2**20 + seed * n + i for i in range(n)]  # quadcone_gym.protocol.runner_seeds
    assert not set(seeds) & set(range(1000, 1100))
    replayed = set()
    ends = set()
    for i in range(n):
        env = gym.make("QuadCone-v0", **kwargs)
        obs, _ = env.reset(seed=seeds[i])
        while True:
            match = [e for e in episodes if np.array_equal(e.get_observations(0), obs)]
            if not match:
                break
            (ep,) = match
            observations, actions, rewards = ep.get_observations(), ep.get_actions(), ep.get_rewards()
            for t in range(len(ep)):
                obs, reward, terminated, truncated, _ = env.step(np.clip(actions[t], -1, 1))
                np.testing.assert_array_equal(obs, observations[t + 1])
                assert reward == pytest.approx(rewards[t], abs=1e-12)
                assert not (terminated or truncated) or t == len(ep) - 1
            replayed.add(id(ep))
            assert (terminated, truncated) == (bool(ep.is_terminated), bool(ep.is_truncated))
            if not (terminated or truncated):
                break  # the episode still running when sampling stopped
            assert len(ep) <= limit and (len(ep) == limit) == truncated
            ends.add("terminated" if terminated else "truncated")
            obs, _ = env.reset()
        env.close()
    assert replayed == {id(e) for e in episodes}  # every episode belongs to one sub-env's sequence
    assert ends == {"terminated", "truncated"}


def test_policy_from_a_module_checkpoint_gives_the_runners_deterministic_actions(tmp_path: Path) -> None:
    n = 3
    runner = local_runner({"mode": "rotor_loss"}, n, seed=7)
    try:
        runner.module.save_to_path(str(tmp_path / "module"))
        episodes = runner.sample(num_timesteps=5 * n, explore=False)
    finally:
        runner.stop()
    policy = rllib_eval.RLlibPolicy(tmp_path / "module")
    for ep in episodes:
        obs = np.asarray(ep.get_observations()[:-1], dtype=np.float32)
        expected = np.clip(np.asarray(ep.get_actions()), -1, 1)
        np.testing.assert_allclose(policy.batch(obs, None), expected, rtol=0, atol=1e-6)


@pytest.mark.slow
def test_readme_rllib_block_runs_as_written(tmp_path: Path) -> None:
    """The README's RLlib commands as written, from the clone's root (tests/fixtures/readme_shell.py; before the
    tests below start a Ray of their own): train/rllib.yml's 60 iterations into runs/rllib_rotor_loss, then the
    protocol evaluation of that folder. .ci/run creates the environment by the block's first line."""
    from fixtures import readme_shell

    (block,) = [b for b in readme_shell.blocks() if b.rllib]
    (out,) = block.outputs

    def check_the_files_the_readme_lists() -> None:
        run = readme_shell.ROOT / out
        assert (run / "checkpoint" / "rllib_checkpoint.json").is_file() and list(run.glob("checkpoints/iter_*"))
        record = json.loads((run / "training.json").read_text())
        assert record["status"] == "finished" and len(record["iterations"]) == 60
        assert json.loads((run / "evaluation.json").read_text())["seeds"] == [1000, 1099]  # 100 protocol episodes

    for step, seconds in readme_shell.run_block(block, tmp_path, after=check_the_files_the_readme_lists):
        print(f"{seconds:7.1f} s  {step}")


@pytest.fixture(scope="module")
def local_ray() -> Iterator[None]:
    import ray

    ray.init(address="local", num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield
    ray.shutdown()


@pytest.fixture(scope="module")
def trained(local_ray: None, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("rllib") / "run"
    code = rllib_cli.main(["--mode", "rotor_loss", "--iterations", "2", *SMALL, "--eval-episodes", "1", "--seed", "11",
                    "--out", str(out)])
    assert code == 0
    return out


def test_training_writes_a_checkpoint_and_a_record_of_native_vector_env_runners(trained: Path) -> None:
    record = json.loads((trained / "training.json").read_text())
    assert record["status"] == "finished" and len(record["iterations"]) == 2
    assert record["total_env_steps"] >= 2 * 512 and record["env_steps_per_s"] > 0
    assert record["env_id"] == "QuadCone-v0" and record["env_kwargs"] == {"mode": "rotor_loss"}
    envs = record["env_runner_envs"]
    assert len(envs) == 2
    for env in envs:
        assert env["env"] == "quadcone_gym.envs.vector.QuadConeVectorEnv"
        assert env["num_envs"] == 4 and env["autoreset_mode"] == "NextStep"
    assert (trained / "checkpoint" / "rllib_checkpoint.json").is_file()
    assert (trained / "checkpoint" / "learner_group" / "learner" / "rl_module" / "default_policy").is_dir()


def test_checkpoint_reloads_and_flies_a_protocol_episode(trained: Path) -> None:
    policy = rllib_eval.RLlibPolicy(trained / "checkpoint")
    # The free log-std started at the file's log_std_init (-1) and moved little in two small iterations.
    np.testing.assert_allclose(policy.module.pi.log_std.detach().numpy(), -1.0, atol=0.05)
    from quadcone_gym.evaluation import evaluate_batched

    episodes, _ = evaluate_batched("rotor_loss", policy, [1000])
    (ep,) = episodes
    assert ep.seed == 1000 and 1 <= ep.steps <= 1000
    for value in (ep.ret, ep.pos_rms, ep.max_tilt, ep.max_distance):
        assert math.isfinite(value)
    assert ep.success == (ep.survived and ep.max_distance <= 0.5)
    # The evaluation written after training flew the same episode with the same policy.
    written = json.loads((trained / "evaluation.json").read_text())
    assert written["seeds"] == [1000, 1000] and written["records"][0] == vars(ep)


def test_evaluate_cli_prints_the_summary_of_a_checkpoint(trained: Path) -> None:
    # A relative path, as the README writes it (RLlib restores from URIs, which a relative path is not).
    out = subprocess.run([sys.executable, str(SCRIPT), "--evaluate", trained.name, "--eval-episodes", "2"],
                         capture_output=True, text=True, cwd=trained.parent, timeout=300)
    assert out.returncode == 0, out.stderr
    summary = json.loads(out.stdout.strip().splitlines()[-1])
    assert summary["env_id"] == "QuadCone-v0" and summary["env_kwargs"] == {"mode": "rotor_loss"}
    assert summary["seeds"] == [1000, 1001] and 0.0 <= summary["summary"]["success_rate"] <= 1.0
    assert "| QuadCone-v0 | rotor_loss | 2 |" in out.stdout


@pytest.mark.parametrize(
    ("args", "named"),
    [
        (["--mode", "bogus"], ["--mode", "'bogus'", "rotor_loss"]),
        (["--env", "QuadCone-v9"], ["--env", "'QuadCone-v9'", "QuadCone-v1"]),
        (["--iterations", "0"], ["--iterations", "0"]),
        (["--envs-per-runner", "many"], ["--envs-per-runner", "'many'"]),
        (["--eval-episodes", "101"], ["--eval-episodes", "101", "1000-1099"]),
        (["--env-kwargs", "no_such_kwarg=1"], ["--env-kwargs", "no_such_kwarg"]),
        (["--env-kwargs", "autoreset_mode=SameStep"], ["--env-kwargs", "autoreset_mode"]),
        (["--hyperparams", "/nonexistent.yml"], ["--hyperparams", "/nonexistent.yml"]),
        (["--evaluate", "/nonexistent/run"], ["--evaluate", "/nonexistent/run"]),
        (["--hp", "no_such_setting=1"], ["--hp", "no_such_setting"]),
    ],
)
def test_bad_arguments_are_one_line_usage_errors(args: list[str], named: list[str]) -> None:
    out = subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True, cwd=ROOT,
                         timeout=120)
    assert out.returncode == 2, out.stderr
    assert "Traceback" not in out.stderr, out.stderr
    errors = [line for line in out.stderr.splitlines() if "error:" in line]
    assert len(errors) == 1, out.stderr
    for word in named:
        assert word in errors[0], out.stderr
