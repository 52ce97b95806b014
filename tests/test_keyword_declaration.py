"""Each keyword is declared once, in Rust (`src/env/config/keywords.rs`, exposed as `_core.KEYWORDS`): the
docstrings that list keywords, the core's `set`/`get` (the config) and the stubs of `_core.pyi` list exactly
the declared keywords, the committed stubs are what `python -m quadcone_gym._stubs` writes, and mypy's
stubtest finds the stubs consistent with the compiled module."""

from __future__ import annotations

import importlib.util
import re
import subprocess
import sys
from typing import Any

import pytest

from quadcone_gym import QuadConeBatchSim, QuadConeEnv, QuadConeSim, _core, _stubs

NAMES = [k["name"] for k in _core.KEYWORDS]
PHYSICS = [k["name"] for k in _core.KEYWORDS if k["physics"]]


def table_names(doc: str) -> list[str]:
    """The first column of a docstring's Markdown table rows, in order."""
    return [m.group(1) for m in re.finditer(r"^\s*\| `([a-z_0-9]+)` \|", doc, re.MULTILINE)]


def test_the_declaration_is_well_formed() -> None:
    assert len(NAMES) == len(set(NAMES))
    for k in _core.KEYWORDS:
        assert set(k) == {"name", "type", "unit", "meaning", "physics", "v0", "v1"}, k
        assert k["type"] and k["unit"] and k["meaning"], k
    # Every physics field of the simulator is a declared physics keyword, and nothing else is.
    assert set(PHYSICS) == set(_core.default_params()) | {"motor_tau"}


def test_the_docstrings_list_exactly_the_declared_keywords() -> None:
    assert table_names(QuadConeEnv.__doc__ or "") == NAMES + ["render_mode", "render_size"]
    assert table_names(QuadConeBatchSim.__doc__ or "") == PHYSICS


def test_the_config_reads_back_exactly_the_declared_keywords() -> None:
    for preset in ("v0", "v1"):
        cfg = _core.EnvCoreHandle(1, 1, 0, preset=preset).config()
        assert list(cfg) == [n for n in NAMES if n != "preset"]
        assert cfg == {k["name"]: k[preset] for k in _core.KEYWORDS if k["name"] != "preset"}


def candidates(v: Any, other: Any) -> list[Any]:
    """Values of the kind of `v` to try: the other preset's, `v` scaled or flipped, an arm list, a range."""
    out = [other]
    for s in (0.9, 1.1):
        if isinstance(v, bool):
            out.append(not v)
        elif isinstance(v, float):
            out.append(v * s if v else 0.01 * s)
        elif isinstance(v, int):
            out.append(v + 1)
        elif isinstance(v, tuple):
            out.append(tuple(x * s if isinstance(x, float) else x for x in v))
    # The choices of the text keywords that neither preset sets.
    return out + [(1,), (0.0, 0.01), "track", "land", "figure_eight", "smooth"]


@pytest.mark.parametrize("name", [n for n in NAMES if n != "preset"])
def test_every_declared_keyword_round_trips_through_the_config(name: str) -> None:
    """Set through the core's keyword arguments, read back through its config: a value other than the
    preset's, on the first preset that takes one (or v1 with the tracking or the landing task, whose keywords
    the hover task refuses)."""
    k = next(k for k in _core.KEYWORDS if k["name"] == name)
    for preset, other, extra in (("v0", "v1", {}), ("v1", "v0", {}), ("v1", "v0", {"task": "track"}),
                                 ("v1", "v0", {"task": "land"})):
        base = _core.EnvCoreHandle(1, 1, 0, preset=preset, **extra).config()[name]
        for value in candidates(base, k[other]):
            if value == base or name in extra:
                continue
            try:
                core = _core.EnvCoreHandle(1, 1, 0, preset=preset, **{**extra, name: value})
            except (TypeError, ValueError):
                continue
            got = core.config()[name]
            assert got == (value if not isinstance(value, list) else tuple(value)), (name, value, got)
            return
    pytest.fail(f"no value other than the presets' round-trips for {name}")


def test_the_unknown_keyword_errors_list_exactly_the_declared_keywords() -> None:
    with pytest.raises(TypeError, match="unexpected keyword argument 'frameskip'") as env_err:
        QuadConeEnv(frameskip=4)
    allowed = str(env_err.value).split("; allowed: ", 1)[1]
    task, physics = allowed.split(", or a physics parameter: ")
    assert task.split(", ") + physics.split(", ") == [n for n in NAMES if n not in PHYSICS] + PHYSICS
    with pytest.raises(TypeError, match="unexpected keyword argument 'frameskip'") as sim_err:
        QuadConeSim(frameskip=4)
    assert str(sim_err.value).split("; allowed: ", 1)[1].split(", ") == PHYSICS


@pytest.mark.parametrize("make", [lambda: QuadConeEnv(frameskip=None), lambda: QuadConeSim(frameskip=None),
                                  lambda: QuadConeBatchSim(2, frameskip=None), lambda: QuadConeSim(preset=None)],
                         ids=["env", "sim", "batch-sim", "sim-env-keyword"])
def test_an_unknown_keyword_is_refused_even_as_none(make: Any) -> None:
    """None keeps a declared keyword's preset value; an unknown name passed as None used to be dropped silently."""
    with pytest.raises(TypeError, match="unexpected keyword argument '(frameskip|preset)'"):
        make()


def stub_keywords(cls: str) -> list[str]:
    text = _stubs.STUBS.read_text(encoding="utf-8")
    body = text.split(f"class {cls}(", 1)[1].split("\n\n", 1)[0]
    return re.findall(r"^    ([a-z_0-9]+): ", body, re.MULTILINE)


def test_the_stubs_list_exactly_the_declared_keywords() -> None:
    assert stub_keywords("_PhysicsKeywords") == PHYSICS
    assert stub_keywords("_EnvKeywords") == [n for n in NAMES if n not in PHYSICS]


def test_the_committed_stubs_are_what_the_generator_writes() -> None:
    text = _stubs.STUBS.read_text(encoding="utf-8")
    assert _stubs.render(text) == text, "quadcone_gym/_core.pyi is out of date: run python -m quadcone_gym._stubs"
    assert _stubs.main(["--check"]) == 0


@pytest.mark.skipif(importlib.util.find_spec("mypy") is None, reason="mypy is not installed")
@pytest.mark.slow
def test_stubtest_finds_the_stubs_consistent_with_the_module() -> None:
    r = subprocess.run([sys.executable, "-m", "mypy.stubtest", "quadcone_gym._core"], capture_output=True,
                       text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
