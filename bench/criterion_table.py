"""The medians of the last ``cargo bench --bench step`` run, as a Markdown table.

    cargo bench --bench step && python bench/criterion_table.py

Reads criterion's estimates under ``target/criterion``, writes ``bench/criterion.md`` and refills the
blocks of README.md and docs/benchmarks.md that quote it (``--no-readme`` to leave them alone).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from quadcone_gym.evaluation.report import refill

ROOT = Path(__file__).resolve().parent.parent
ROWS = [
    ("derivative", "one derivative evaluation (the full model, with its four sin/cos)", 1),
    ("control_step_10_substeps", "one control step (10 RK4 substeps), one vehicle", 1),
    *((f"batch_control_step/threads_{t}/{n}", f"batched control step, N = {n}, {t} thread{'s' * (t > 1)}", n)
      for n in (1, 64, 1024, 4096) for t in (1, 2)),
]


def median_ns(path: Path) -> float:
    return float(json.loads(path.read_text())["median"]["point_estimate"])


def fmt(ns: float) -> str:
    for unit, scale in (("ms", 1e6), ("µs", 1e3)):
        if ns >= scale:
            return f"{ns / scale:.3g} {unit}"
    return f"{ns:.3g} ns"


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--criterion", type=Path, default=ROOT / "target" / "criterion",
                    help="criterion's output folder (default: target/criterion)")
    ap.add_argument("--no-readme", action="store_true", help="do not refill README.md")
    args = ap.parse_args(argv)
    lines = ["`cargo bench --bench step`, medians (`python bench/criterion_table.py`):", "",
             "| benchmark | median | per vehicle |", "|---|---|---|"]
    missing = []
    for key, label, n in ROWS:
        path = args.criterion / key / "new" / "estimates.json"
        if not path.is_file():
            missing.append(key)
            continue
        ns = median_ns(path)
        lines.append(f"| {label} | {fmt(ns)} | {fmt(ns / n) if n > 1 else ''} |")
    if missing:
        raise SystemExit(f"no criterion results for {', '.join(missing)}: run `cargo bench --bench step` first")
    table = "\n".join(lines) + "\n"
    print(table, end="")
    (ROOT / "bench" / "criterion.md").write_text(table, encoding="utf-8")
    if not args.no_readme:
        for doc in ("README.md", "docs/benchmarks.md"):
            refill(ROOT / doc, "bench/criterion.md", table)


if __name__ == "__main__":
    main()
