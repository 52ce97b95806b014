"""The versions .ci/run tests as the lowest (.ci/min-versions.txt, installed into .venv-min) are the lower bounds
pyproject.toml declares: a bound raised or lowered without its pin, or a pin changed alone, fails here."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from packaging.requirements import Requirement
from packaging.utils import canonicalize_name
from packaging.version import Version

ROOT = Path(__file__).resolve().parent.parent
PINS = ROOT / ".ci" / "min-versions.txt"
# The environment's dependencies and the train extra's stable-baselines3 must be pinned at their floors.
REQUIRED = {"numpy", "gymnasium", "stable-baselines3"}


def project() -> dict[str, Any]:
    try:
        import tomllib
    except ModuleNotFoundError:  # Python 3.10
        import tomli as tomllib  # type: ignore[no-redef]
    return tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]


def pins() -> dict[str, Version]:
    found: dict[str, Version] = {}
    for line in PINS.read_text(encoding="utf-8").splitlines():
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        req = Requirement(line)
        (spec,) = req.specifier
        assert spec.operator == "==", f"{PINS.name}: {line!r} is not an exact pin"
        name = canonicalize_name(req.name)
        assert name not in found, f"{PINS.name}: {name} pinned twice"
        found[name] = Version(spec.version)
    return found


def lower_bounds() -> dict[str, set[Version]]:
    """Each package's lower bounds (>=) over the dependencies and every extra."""
    proj = project()
    bounds: dict[str, set[Version]] = {}
    for text in [*proj["dependencies"], *(r for extra in proj["optional-dependencies"].values() for r in extra)]:
        req = Requirement(text)
        for spec in req.specifier:
            if spec.operator == ">=":
                bounds.setdefault(canonicalize_name(req.name), set()).add(Version(spec.version))
    return bounds


def test_each_pin_is_the_lower_bound_pyproject_declares() -> None:
    pinned, bounds = pins(), lower_bounds()
    assert REQUIRED <= set(pinned), f"{PINS.name} lacks {sorted(REQUIRED - set(pinned))}"
    for name, version in pinned.items():
        assert name in bounds, f"{PINS.name} pins {name}, which pyproject.toml gives no lower bound"
        declared = ", ".join(f">={v}" for v in sorted(bounds[name]))
        assert bounds[name] == {version}, f"{name}: {PINS.name} pins {version}, pyproject.toml declares {declared}"


def test_ci_installs_with_the_pins() -> None:
    assert "-c .ci/min-versions.txt" in (ROOT / ".ci" / "run").read_text(encoding="utf-8")
