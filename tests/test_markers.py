"""The ``slow`` mark: a bare ``pytest`` leaves the marked tests out (pyproject.toml's addopts), while every
pytest command of .ci/run, and the README's test command, runs them too.

The selection is checked on a small suite run with this project's pytest configuration and each command's
options; which tests of this suite carry the mark is read from their source."""

from __future__ import annotations

import ast
import re
import shlex
from pathlib import Path

import pytest

pytest_plugins = ["pytester"]

ROOT = Path(__file__).resolve().parents[1]
PYPROJECT = ROOT / "pyproject.toml"
CI_RUN = ROOT / ".ci" / "run"
README = ROOT / "README.md"

SUITE = '''
import pytest

def test_unmarked():
    pass

@pytest.mark.slow
def test_marked():
    pass

@pytest.mark.parametrize("case", [1, pytest.param(2, marks=pytest.mark.slow)])
def test_cases(case):
    pass
'''
SLOW_MODULE = '''
import pytest

pytestmark = pytest.mark.slow

def test_in_a_marked_module():
    pass
'''
#: In SUITE and SLOW_MODULE: the tests without the mark, and all of them.
UNMARKED, ALL = 2, 5


def pytest_options() -> str:
    """pyproject.toml's [tool.pytest.ini_options] table, as written."""
    text = PYPROJECT.read_text(encoding="utf-8")
    table = re.search(r"^\[tool\.pytest\.ini_options\]\n.*?(?=^\[|\Z)", text, re.S | re.M)
    assert table, "pyproject.toml has no [tool.pytest.ini_options]"
    return table.group(0)


#: Options whose value names tests of this project: left out with it, as the test paths are.
PATH_OPTIONS = ("--deselect", "--ignore", "--ignore-glob")


def without_paths(args: list[str]) -> list[str]:
    """``args`` without the test paths and the ``PATH_OPTIONS`` with their values."""
    kept: list[str] = []
    for i, a in enumerate(args):
        if a.startswith("tests/") or a.split("=")[0] in PATH_OPTIONS or (i and args[i - 1] in PATH_OPTIONS):
            continue
        kept.append(a)
    return kept


def pytest_arguments(shell: str) -> list[list[str]]:
    """The arguments of each pytest run in the shell text ``shell`` (``pytest ...`` or ``python -m pytest ...``),
    the test paths left out."""
    runs = []
    for line in shell.replace("\\\n", " ").splitlines():
        lexer = shlex.shlex(line, posix=True, punctuation_chars=True)
        lexer.whitespace_split = True
        lexer.commenters = "#"
        words, command = [*lexer, ";"], []
        for word in words:
            if word not in ("&&", "||", ";", "|", "&"):
                command.append(word)
                continue
            if command and Path(command[0]).name == "pytest":
                args = command[1:]
            elif command and Path(command[0]).name.startswith("python") and command[1:3] == ["-m", "pytest"]:
                args = command[3:]
            else:
                args = None
            if args is not None:
                runs.append(without_paths(args))
            command = []
    return runs


def readme_test_command() -> str:
    block = re.search(r"^Run the tests.*?\n```bash\n(.*?)```", README.read_text(encoding="utf-8"), re.S | re.M)
    assert block, 'README has no "Run the tests" block'
    return block.group(1)


@pytest.fixture
def suite(pytester: pytest.Pytester) -> pytest.Pytester:
    pytester.makepyprojecttoml(pytest_options())
    tests = pytester.mkdir("tests")
    (tests / "test_suite.py").write_text(SUITE, encoding="utf-8")
    (tests / "test_slow_module.py").write_text(SLOW_MODULE, encoding="utf-8")
    return pytester


def test_a_bare_pytest_leaves_out_the_slow_tests(suite: pytest.Pytester) -> None:
    result = suite.runpytest()
    # deselected, not skipped (assert_outcomes counts skips too): tests/conftest.py fails a skip in CI
    result.assert_outcomes(passed=UNMARKED, deselected=ALL - UNMARKED)


def test_the_commands_of_ci_and_the_readme_run_the_slow_tests(suite: pytest.Pytester) -> None:
    ci = CI_RUN.read_text(encoding="utf-8")
    runs = pytest_arguments(ci)
    assert len(runs) >= 2, f"found no pytest commands in .ci/run: {runs}"  # the README's, the RLlib venv's
    readme = readme_test_command()
    assert readme.strip() in ci, ".ci/run does not run the README's test command"
    assert pytest_arguments(readme) and pytest_arguments(readme)[0] in runs
    for args in runs:
        result = suite.runpytest(*args)
        outcomes = result.parseoutcomes()
        assert result.ret == pytest.ExitCode.OK and outcomes.get("passed") == ALL and "deselected" not in outcomes, \
            f"`{shlex.join(['pytest', *args])}` does not run every test: {outcomes}"


def test_the_parser_finds_the_pytest_runs_and_their_options() -> None:
    # What the check above reads of a command: every pytest run, in or out of an && list, without its test paths.
    assert pytest_arguments('. .venv/bin/activate && pip install -e ".[test]" pytest && pytest || exit 1') == [[]]
    assert pytest_arguments('.venv/bin/python -m pytest -m "" tests/test_env.py \\\n    tests/test_v1.py  # x') == [
        ["-m", ""]]
    assert pytest_arguments("python3 -m pytest --deselect tests/a.py::b tests/a.py -x; cargo test") == [["-x"]]


def slow_marks(path: Path) -> int:
    """How many times the module's source names ``pytest.mark.slow``."""
    return sum(isinstance(node, ast.Attribute) and node.attr == "slow" and isinstance(node.value, ast.Attribute)
               and node.value.attr == "mark" for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))))


def test_the_suite_has_tests_marked_slow() -> None:
    # Else a bare pytest would leave out nothing. (The suites above are strings: they do not count.)
    assert any(slow_marks(p) for p in (ROOT / "tests").glob("test_*.py"))
