"""The generated block of the stubs `_core.pyi`: the module's exports (`__all__`) and, from the Rust
declaration of every keyword (`_core.KEYWORDS`, src/env/config/keywords.rs), one `TypedDict` of the
physics keywords (taken by the simulator and the closed forms too) and one of every env keyword, used as
``**kwargs: Unpack[...]``. The rest of the stubs is written by hand and checked by `mypy.stubtest`.

    python -m quadcone_gym._stubs           # rewrites quadcone_gym/_core.pyi
    python -m quadcone_gym._stubs --check   # exits 1 if the committed stubs differ
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from pathlib import Path

from . import _core

BEGIN = "# BEGIN GENERATED: written by `python -m quadcone_gym._stubs` from `_core`; do not edit."
END = "# END GENERATED"
STUBS = Path(__file__).with_name("_core.pyi")


def keyword_block() -> str:
    """The block between the markers (markers included): the exports, and every declared keyword with its
    type (`None` keeps the preset's or default value)."""
    lines = [BEGIN, "__all__ = ["]
    lines += [f'    "{name}",' for name in _core.__all__]
    lines += ["]", ""]
    for cls, base, physics in (("_PhysicsKeywords", "TypedDict", True), ("_EnvKeywords", "_PhysicsKeywords", False)):
        lines += ["@type_check_only", f"class {cls}({base}, total=False):"]
        for k in _core.KEYWORDS:
            if k["physics"] == physics:
                lines.append(f"    {k['name']}: {k['type']} | None")
        lines.append("")
    lines[-1] = END
    return "\n".join(lines)


def render(stubs: str) -> str:
    """`stubs` with its keyword block replaced by the declared one."""
    start, end = stubs.index(BEGIN), stubs.index(END) + len(END)
    return stubs[:start] + keyword_block() + stubs[end:]


def main(argv: Sequence[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m quadcone_gym._stubs", description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only compare; exit 1 if the stubs differ")
    args = parser.parse_args(argv)
    current = STUBS.read_text(encoding="utf-8")
    wanted = render(current)
    if args.check:
        if current != wanted:
            print(f"{STUBS} is out of date: run python -m quadcone_gym._stubs", file=sys.stderr)
            return 1
        return 0
    if current != wanted:
        STUBS.write_text(wanted, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
