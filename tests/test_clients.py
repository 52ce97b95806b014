"""docs/clients.md's recipes run as written, one test per client, on tiny budgets.

Each recipe is the fenced block after its ``<!-- recipe: NAME -->`` line. A Python block runs in a fresh
interpreter, as a user would paste it into a file; a bash block runs from the repository's root with this
interpreter's ``python`` and ``pip`` first on PATH. Only the budgets (and output folders) change: a
replacement that no longer matches fails, so that a recipe whose budget was edited does not run its full
length here. Every recipe loads torch, so each recipe's test is marked slow (CI runs them all). RLlib's recipe
is README.md's, tested by tests/test_rllib.py in its own virtual environment (.ci/run).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "clients.md"
TEXT = DOC.read_text(encoding="utf-8")
PATCH = ROOT / "docs" / "cleanrl_ppo_continuous_action.patch"


def recipe(name: str) -> tuple[str, str]:
    """The language and the text of the block of recipe ``name``."""
    found = re.findall(rf"<!-- recipe: {re.escape(name)} -->\n```(\w+)\n(.*?)```", TEXT, re.S)
    assert len(found) == 1, f"docs/clients.md has {len(found)} blocks of recipe {name!r}, not one"
    return found[0][0], found[0][1]


def shrunk(name: str, budgets: dict[str, str]) -> tuple[str, str]:
    lang, code = recipe(name)
    for old, new in budgets.items():
        assert old in code, f"recipe {name!r} no longer has {old!r}"
        code = code.replace(old, new)
    return lang, code


def run(name: str, budgets: dict[str, str], tmp_path: Path, timeout: float = 600, check: bool = True) -> str:
    """Runs recipe ``name`` with ``budgets`` replaced; returns its stdout and stderr (``check``: it must
    succeed)."""
    lang, code = shrunk(name, budgets)
    env = dict(os.environ, PATH=f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}",
               PYTHONUNBUFFERED="1")
    if lang == "python":
        script = tmp_path / f"recipe_{name.replace('-', '_')}.py"  # not skrl.py, which would shadow skrl
        script.write_text(code, encoding="utf-8")
        cmd, cwd = [sys.executable, str(script)], tmp_path
    else:
        assert lang == "bash", f"recipe {name!r} is a {lang} block"
        cmd, cwd = ["bash", "-euo", "pipefail", "-c", code], ROOT
    r = subprocess.run(cmd, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    out = r.stdout + r.stderr
    assert r.returncode == 0 or not check, f"recipe {name!r} failed:\n{out[-5000:]}"
    return out if r.returncode == 0 else f"recipe {name!r} failed:\n{out}"


def test_every_recipe_is_tested() -> None:
    names = re.findall(r"<!-- recipe: ([\w-]+) -->", TEXT)
    tested = {"sb3", "sb3-contrib", "rl-zoo3", "torchrl-gymenv", "torchrl-vector", "cleanrl", "skrl"}
    assert sorted(names) == sorted(tested), "a recipe of docs/clients.md has no test here, or a test no recipe"


@pytest.mark.slow
def test_stable_baselines3(tmp_path: Path) -> None:
    # One rollout (64 envs x 64 steps), then the protocol's 100 episodes.
    out = run("sb3", {"total_timesteps=160_000": "total_timesteps=4096"}, tmp_path)
    assert re.search(r"success rate \d\.\d\d, mean return -?\d+", out), out


@pytest.mark.slow
def test_sb3_contrib(tmp_path: Path) -> None:
    out = run("sb3-contrib", {"total_timesteps=160_000": "total_timesteps=4096"}, tmp_path)
    assert re.search(r"success rate \d\.\d\d, mean return -?\d+", out), out


@pytest.mark.slow
def test_rl_zoo3(tmp_path: Path) -> None:
    # One rollout of 64 envs x 64 steps; enjoy's 5000 steps as written (at least 5 episodes).
    out = run("rl-zoo3", {"-n 65536": "-n 4096", "-f runs/rl_zoo3": f"-f {tmp_path}/rl_zoo3"}, tmp_path)
    assert (tmp_path / "rl_zoo3" / "ppo" / "QuadCone-v0_1" / "QuadCone-v0.zip").is_file()
    assert re.search(r"Mean reward: -?\d+\.\d+", out), out[-3000:]


@pytest.mark.slow
def test_torchrl_gymenv_by_id(tmp_path: Path) -> None:
    # The whole recipe: 100 steps of GymEnv("QuadCone-v1").
    out = run("torchrl-gymenv", {}, tmp_path)
    assert re.search(r"torch.Size\(\[100\]\) reward -?\d+\.\d+", out), out


#: Two batches of 16 envs x 10 steps.
TWO_SMALL_BATCHES = {"frames_per_batch=1600, total_frames=16_000": "frames_per_batch=160, total_frames=320"}


@pytest.mark.slow
def test_torchrl_collector_over_the_native_vector_env(tmp_path: Path) -> None:
    # The distance read from the infos through the declared info dict reader.
    out = run("torchrl-vector", TWO_SMALL_BATCHES, tmp_path)
    assert re.search(r"320 frames, batch torch.Size\(\[16, 10\]\), mean distance \d+\.\d+ m", out), out


#: What TorchRL 0.15 raises on the native vector env with same-step autoreset (docs/clients.md, TorchRL).
SAME_STEP_ERROR = "AttributeError: 'Tensor' object has no attribute 'batch_size'"


@pytest.mark.slow
def test_torchrl_same_step_fails_as_the_doc_says(tmp_path: Path) -> None:
    """TorchRL 0.15 builds a spec for the nested info['scenario'] of the reset and fails on the steps without it;
    gymnasium's SyncVectorEnv of QuadCone-v1 envs fails alike. An expected failure, until TorchRL reads it."""
    out = run("torchrl-vector", {**TWO_SMALL_BATCHES, 'autoreset_mode="Disabled"': 'autoreset_mode="SameStep"'},
              tmp_path, check=False)
    assert not re.search(r"320 frames, batch", out), "TorchRL now runs SameStep: update docs/clients.md"
    assert SAME_STEP_ERROR in out, out[-5000:]
    pytest.xfail(f"TorchRL 0.15 under SameStep: {SAME_STEP_ERROR} (docs/clients.md)")


@pytest.mark.slow
def test_cleanrl_ppo_continuous_action(tmp_path: Path) -> None:
    """CleanRL's script from its PyPI wheel, with the documented patch, prints episodic returns."""
    # One rollout of 4 envs x 512 steps; random actions crash within about 100 steps, so episodes end.
    out = run("cleanrl", {"runs/cleanrl": str(tmp_path / "cleanrl"),
                          "--total-timesteps 40960": "--total-timesteps 2048"}, tmp_path)
    returns = re.findall(r"global_step=\d+, episodic_return=(-?\d+\.\d+)", out)
    assert returns, "CleanRL printed no episodic_return:\n" + out[-3000:]
    assert "SPS:" in out, out[-3000:]


def test_cleanrl_patch_is_the_doc_s() -> None:
    quoted = re.search(r"<!-- begin docs/cleanrl_ppo_continuous_action.patch -->\n```diff\n(.*?)```\n"
                       r"<!-- end docs/cleanrl_ppo_continuous_action.patch -->", TEXT, re.S)
    assert quoted, "docs/clients.md does not quote docs/cleanrl_ppo_continuous_action.patch"
    assert quoted.group(1) == PATCH.read_text(encoding="utf-8"), "docs/clients.md's copy of the patch is stale"


@pytest.mark.slow
def test_skrl(tmp_path: Path) -> None:
    out = run("skrl", {'"timesteps": 2500': '"timesteps": 64'}, tmp_path)
    assert re.search(r"success rate \d\.\d\d, mean return -?\d+", out), out
