"""tests/conftest.py: with CI set, skipped tests fail the run and are named with their reasons."""

from __future__ import annotations

from pathlib import Path

import pytest

pytest_plugins = ["pytester"]

CONFTEST = Path(__file__).with_name("conftest.py")

TESTS = '''
import pytest

def test_runs():
    pass

def test_skips_inside():
    pytest.skip("no GPU here")

@pytest.mark.skipif(True, reason="not on this platform")
def test_marked_skipif():
    pass

def test_importorskip_inside():
    pytest.importorskip("a_module_that_is_not_installed")

@pytest.fixture
def needs_hardware():
    pytest.skip("no hardware attached")

def test_skips_in_setup(needs_hardware):
    pass

@pytest.mark.xfail(reason="a known bug", strict=True)
def test_expected_failure():
    assert False
'''

SKIPPED_MODULE = '''
import pytest

pytest.importorskip("another_module_that_is_not_installed")

def test_never_collected():
    pass
'''


@pytest.fixture
def suite(pytester: pytest.Pytester) -> pytest.Pytester:
    pytester.makeconftest(CONFTEST.read_text(encoding="utf-8"))
    pytester.makepyfile(test_things=TESTS, test_skipped_module=SKIPPED_MODULE)
    return pytester


@pytest.mark.parametrize("value", ["1", "true"])
def test_in_ci_every_skip_fails_the_run_and_is_named(suite: pytest.Pytester, monkeypatch: pytest.MonkeyPatch,
                                                     value: str) -> None:
    monkeypatch.setenv("CI", value)
    result = suite.runpytest("-ra")
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    # skips in a test body fail it; skips at setup (skipif marks, fixtures) turn into setup errors
    result.assert_outcomes(passed=1, failed=2, errors=2, xfailed=1, skipped=1)
    out = result.stdout.str()
    assert "skips are failures in CI" in out
    for name, reason in [("test_skips_inside", "no GPU here"), ("test_marked_skipif", "not on this platform"),
                         ("test_importorskip_inside", "a_module_that_is_not_installed"),
                         ("test_skips_in_setup", "no hardware attached"),
                         ("test_skipped_module.py", "another_module_that_is_not_installed")]:
        assert any(name in line and reason in line for line in out.splitlines() if line.startswith("SKIPPED ")), \
            f"{name} ({reason}) not listed:\n{out}"
    assert "test_expected_failure" not in "".join(line for line in out.splitlines() if line.startswith("SKIPPED "))


def test_a_module_skipped_at_collection_alone_fails_the_run(pytester: pytest.Pytester,
                                                           monkeypatch: pytest.MonkeyPatch) -> None:
    pytester.makeconftest(CONFTEST.read_text(encoding="utf-8"))
    pytester.makepyfile(test_ok="def test_ok():\n    pass\n", test_skipped_module=SKIPPED_MODULE)
    monkeypatch.setenv("CI", "1")
    result = pytester.runpytest()
    result.assert_outcomes(passed=1, skipped=1)
    assert result.ret == pytest.ExitCode.TESTS_FAILED
    result.stdout.fnmatch_lines(["*skips are failures in CI*", "SKIPPED test_skipped_module.py*another_module*"])


@pytest.mark.parametrize("value", [None, ""])
def test_outside_ci_skips_stay_skips(suite: pytest.Pytester, monkeypatch: pytest.MonkeyPatch,
                                     value: str | None) -> None:
    if value is None:
        monkeypatch.delenv("CI", raising=False)
    else:
        monkeypatch.setenv("CI", value)
    result = suite.runpytest()
    assert result.ret == pytest.ExitCode.OK
    result.assert_outcomes(passed=1, skipped=5, xfailed=1)
    assert "skips are failures in CI" not in result.stdout.str()
