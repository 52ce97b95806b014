"""pytest configuration of the test suite: in CI, a skipped test is a failure.

When the environment variable ``CI`` is set and non-empty, a test that skips (``pytest.skip``, a
``skip``/``skipif`` mark, ``pytest.importorskip`` of a missing or broken package) is reported as failed,
with its reason, and a module that skips as a whole at collection makes the run fail too; both are
listed at the end under "skips are failures in CI". A CI run therefore cannot pass while some of the
suite did not run (for instance the committed-model tests after a broken torch install). Expected
failures (``xfail``) are not skips and are left alone. Locally (``CI`` unset or empty) skips stay skips.
"""

from __future__ import annotations

import os
from collections.abc import Generator
from typing import Any

import pytest

SECTION = "skips are failures in CI"
_skips: list[tuple[str, str]] = []


def in_ci() -> bool:
    return bool(os.environ.get("CI"))


def skip_reason(report: pytest.CollectReport | pytest.TestReport) -> str:
    longrepr: Any = report.longrepr
    if isinstance(longrepr, tuple) and len(longrepr) == 3:
        return str(longrepr[2]).removeprefix("Skipped: ")
    return str(longrepr)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Generator[None, Any, None]:
    outcome = yield
    report: pytest.TestReport = outcome.get_result()
    if in_ci() and report.skipped and not hasattr(report, "wasxfail"):
        reason = skip_reason(report)
        _skips.append((report.nodeid, reason))
        report.outcome = "failed"
        report.longrepr = f"skipped in CI (CI={os.environ['CI']!r}), which counts as a failure: {reason}"


def pytest_sessionstart(session: pytest.Session) -> None:
    _skips.clear()


def pytest_collectreport(report: pytest.CollectReport) -> None:
    if in_ci() and report.skipped:
        _skips.append((report.nodeid, skip_reason(report)))


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    if in_ci() and _skips and session.exitstatus == pytest.ExitCode.OK:
        session.exitstatus = pytest.ExitCode.TESTS_FAILED


def pytest_terminal_summary(terminalreporter: Any, exitstatus: int, config: pytest.Config) -> None:
    if in_ci() and _skips:
        terminalreporter.section(SECTION, red=True)
        for nodeid, reason in _skips:
            terminalreporter.line(f"SKIPPED {nodeid}: {reason}")
