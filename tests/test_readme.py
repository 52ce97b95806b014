"""The README's Python examples run as written."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parents[1] / "README.md"


PYTHON_BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)


def test_readme_has_python_examples() -> None:
    assert len(PYTHON_BLOCKS) >= 3, "README has lost Python examples"


@pytest.mark.parametrize("index", range(len(PYTHON_BLOCKS)))
@pytest.mark.slow
def test_readme_python_example_runs_on_its_own(index: int) -> None:
    """Each block as a user pastes it, alone, in a fresh namespace: it brings its own imports."""
    pytest.importorskip("pygame")
    pytest.importorskip("stable_baselines3")
    namespace: dict = {}
    exec(compile(PYTHON_BLOCKS[index], f"{README} (Python block {index + 1})", "exec"), namespace)  # noqa: S102
    if "open_loop_action" in PYTHON_BLOCKS[index]:  # the block stepping the open-loop fault hover
        assert namespace["info"]["applied_rates"][4:].tolist() == [0.0] * 4


def assert_quotes(doc: str, source: str, rerun: str) -> None:
    """``doc``'s block quoting ``source`` holds exactly the committed ``source``; ``rerun`` says how to refresh it."""
    text = (README.parent / doc).read_text(encoding="utf-8")
    block = re.search(rf"<!-- begin {re.escape(source)} -->\n(.*?)\n<!-- end {re.escape(source)} -->", text, re.S)
    assert block, f"{doc} has no block quoting {source}"
    generated = (README.parent / source).read_text(encoding="utf-8").strip("\n")
    assert block.group(1) == generated, f"{doc}'s copy of {source} is stale: {rerun}"


@pytest.mark.parametrize("doc", ["README.md", "docs/benchmarks.md"])
@pytest.mark.parametrize("source", ["bench/results.md", "bench/criterion.md"])
def test_docs_quote_the_committed_benchmark_tables(doc: str, source: str) -> None:
    # bench/bench.py and bench/criterion_table.py refill these blocks; a hand edit or a stale copy fails.
    assert_quotes(doc, source, "rerun the script that writes it")


def test_readme_quotes_the_time_to_a_policy() -> None:
    # bench/time_to_policy.py --readme refills this block.
    assert_quotes("README.md", "bench/time_to_policy.md", "rerun python bench/time_to_policy.py --readme")


@pytest.mark.parametrize(("doc", "source", "script"), [
    ("README.md", "docs/robust_policy/summary.md", "train/evaluate.py --suite --readme"),
    ("docs/robust_policy.md", "docs/robust_policy/summary.md", "train/evaluate.py --suite --readme"),
    ("docs/robust_policy.md", "docs/robust_policy/targets.md", "train/evaluate.py --suite --readme"),
    ("docs/robust_policy.md", "docs/robust_policy/seeds.md", "train/seeds.py --doc docs/robust_policy.md"),
    ("README.md", "docs/tracking/summary.md", "train/evaluate.py --suite --env-id QuadConeTrack-v1 --readme"),
    ("docs/tracking.md", "docs/tracking/summary.md", "train/evaluate.py --suite --env-id QuadConeTrack-v1 --readme"),
    ("docs/tracking.md", "docs/tracking/targets.md", "train/evaluate.py --suite --env-id QuadConeTrack-v1 --readme"),
    ("README.md", "docs/landing/summary.md", "train/evaluate.py --suite --env-id QuadConeLand-v1 --readme"),
    ("docs/landing.md", "docs/landing/summary.md", "train/evaluate.py --suite --env-id QuadConeLand-v1 --readme"),
    ("docs/landing.md", "docs/landing/targets.md", "train/evaluate.py --suite --env-id QuadConeLand-v1 --readme"),
    ("docs/landing.md", "docs/landing/ground_effect.md", "train/ground_effect.py"),
])
def test_docs_quote_the_robustness_report(doc: str, source: str, script: str) -> None:
    assert_quotes(doc, source, f"rerun python {script}")
