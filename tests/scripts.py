"""Loading the scripts under ``train/`` (not a package) as modules, for the tests that call their functions."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

ROOT = Path(__file__).resolve().parents[1]
TRAIN = ROOT / "train"


def load_script(name: str, alias: str) -> ModuleType:
    """``train/<name>.py`` as the module ``alias`` (a test file's own copy: its module state is its own).
    ``train/`` goes on ``sys.path`` first, as when the script runs, so that its own imports (``cli``) resolve."""
    if str(TRAIN) not in sys.path:
        sys.path.insert(0, str(TRAIN))
    spec = importlib.util.spec_from_file_location(alias, TRAIN / f"{name}.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up there
    spec.loader.exec_module(module)
    return module
