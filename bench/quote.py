"""Refill the blocks of a Markdown file that quote a generated file.

A quoted block is written as ``<!-- begin FILE -->``, the quoted text, ``<!-- end FILE -->``, where FILE is
the generated file's path from the repository root (``bench/results.md``). The scripts that write FILE
call `refill` so that the README never holds a stale copy; ``tests/test_readme.py`` checks that it does not.
"""

from __future__ import annotations

import re
from pathlib import Path


def refill(doc: Path, source: str, content: str) -> None:
    """Replace every block of ``doc`` that quotes ``source`` with ``content``."""
    text = doc.read_text(encoding="utf-8")
    name = re.escape(source)
    pattern = re.compile(rf"(<!-- begin {name} -->\n)(?:.*?\n)?(<!-- end {name} -->)", re.S)
    new, count = pattern.subn(lambda m: m.group(1) + content.strip("\n") + "\n" + m.group(2), text)
    if count == 0:
        raise SystemExit(f"{doc} has no block quoting {source} (<!-- begin {source} --> ... <!-- end {source} -->)")
    doc.write_text(new, encoding="utf-8")
