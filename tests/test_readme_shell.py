"""The README's shell blocks run as written, from the clone's root (tests/fixtures/readme_shell.py says how a
block is read and run). Every block is accounted for: its setup and test steps are what .ci/run runs, the steps CI
cannot run are declared with their reasons, and the rest run here or, for the RLlib block, in
tests/test_rllib.py in the RLlib virtual environment."""

from __future__ import annotations

import shlex
import subprocess
from pathlib import Path

import pytest

from fixtures import readme_shell as rs

BLOCKS = rs.blocks()
RUN_HERE = [b for b in BLOCKS if b.run_steps and not b.rllib]


def pairs(words: list[str]) -> list[list[str]]:
    return [words[i:i + 2] for i in range(len(words) - 1)]


def all_steps() -> list[str]:
    return [s for b in BLOCKS for s in b.steps]


def test_readme_has_shell_blocks() -> None:
    assert len(BLOCKS) >= 8, "README has lost shell blocks"
    assert RUN_HERE and any(b.rllib for b in BLOCKS)


def test_the_steps_left_to_ci_are_what_ci_runs() -> None:
    steps = all_steps()
    assert rs.BY_CI <= set(steps), f"no longer in the README: {sorted(rs.BY_CI - set(steps))}"
    missing = [s for s in steps if s in rs.BY_CI and rs.ci_covers(s) is None]
    assert not missing, f".ci/run does not run these steps of the README (nor more than them): {missing}"
    # The README's test command is .ci/run's, verbatim.
    (tests,) = [b for b in BLOCKS if b.steps[-1].startswith("pytest")]
    assert tests.commands[0] in rs.ci_text()


def test_ci_covers_only_what_it_runs() -> None:
    # The check above can fail: an extra or a package the CI environments do not install is not covered.
    for step in ['pip install -e ".[nonexistent]"', "pip install numpy-but-not-this", "python3 -m venv .venv-other",
                 '.venv-rllib/bin/pip install -e ".[test]"']:
        assert rs.ci_covers(step) is None, step
    assert rs.ci_covers('pip install -e ".[train]"') == 'pip install -e ".[test]"'


def test_the_blocks_ci_cannot_run_are_exactly_the_declared_ones() -> None:
    steps = all_steps()
    assert set(rs.CANNOT_RUN) <= set(steps), f"no longer in the README: {sorted(set(rs.CANNOT_RUN) - set(steps))}"
    not_run = [b for b in BLOCKS if not b.run_steps and not all(s in rs.BY_CI for s in b.steps)]
    declared = [b for b in BLOCKS if any(s in rs.CANNOT_RUN for s in b.steps)]
    assert not_run == declared, "a block CI does not run must have all its steps declared in CANNOT_RUN, with reasons"
    for block in declared:
        assert all(s in rs.CANNOT_RUN for s in block.steps), f"block {block.index} runs only in part: {block.steps}"


def test_the_declared_exceptions_name_steps_of_the_readme() -> None:
    steps = all_steps()
    for start in [*rs.SHRUNK, *rs.DEFAULT_OUTPUTS]:
        assert len([s for s in steps if s.startswith(start)]) == 1, start
    assert rs.OTHER_MACHINE <= set(steps)


def test_outputs_are_in_folders_git_ignores() -> None:
    outputs = [p for b in BLOCKS for p in b.outputs]
    assert outputs
    for path in outputs:
        assert rs.is_output_path(path), path
        assert subprocess.run(["git", "check-ignore", "-q", str(path)], cwd=rs.ROOT).returncode == 0, path


def test_the_rllib_block_runs_in_its_own_environment_in_ci() -> None:
    (block,) = [b for b in BLOCKS if b.rllib]
    assert all(s.startswith(f"{rs.RLLIB_VENV}/bin/python ") for s in block.run_steps), block.run_steps
    # .ci/run's pytest of tests/test_rllib.py in that environment, the tests marked slow included.
    runs = [shlex.split(s) for s in rs.ci_steps() if s.startswith(f"{rs.RLLIB_VENV}/bin/python -m pytest ")]
    assert any("tests/test_rllib.py" in words and ["-m", ""] in pairs(words) for words in runs), runs
    assert "def test_readme_rllib_block_runs_as_written" in (rs.ROOT / "tests" / "test_rllib.py").read_text()


@pytest.mark.slow
@pytest.mark.parametrize("block", RUN_HERE, ids=[b.name for b in RUN_HERE])
def test_readme_shell_block_runs_as_written(block: rs.Block, tmp_path: Path) -> None:
    times = rs.run_block(block, tmp_path)
    for step, seconds in times:
        print(f"{seconds:7.1f} s  {rs.step_command(step)}")
