"""``python -m quadcone_gym.paper --out DIR`` (or ``quadcone-paper``): the figures and tables in one folder."""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Sequence

from .checks import checks
from .figures import run
from .plots import _PLOTTERS, FIGURE_FILES, _pyplot
from .report import CSV_FILE, MARKDOWN_FILE, _markdown, _rows, _write_csv, sync_doc

#: Every file `main` writes (with figures).
OUTPUT_FILES: tuple[str, ...] = (*FIGURE_FILES.values(), CSV_FILE, MARKDOWN_FILE)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m quadcone_gym.paper --out DIR``: figures, CSV and Markdown table into DIR."""
    parser = argparse.ArgumentParser(prog="python -m quadcone_gym.paper",
                                     description="Reproduce the paper's Figures 10-15 from the simulator.")
    parser.add_argument("--out", default="paper-results", help="output folder (created; default %(default)s)")
    parser.add_argument("--dpi", type=int, default=110, help="PNG resolution (default %(default)s)")
    parser.add_argument("--no-figures", action="store_true", help="write only the CSV and Markdown table")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    parser.add_argument("--doc", metavar="PATH",
                        help="also update the blocks of this Markdown file that quote results.md "
                             "(e.g. docs/paper.md)")
    args = parser.parse_args(None if argv is None else list(argv))
    if args.doc is not None and not os.path.isfile(args.doc):
        parser.error(f"--doc {args.doc} is invalid: no such file")
    if args.dpi < 10:
        parser.error(f"--dpi {args.dpi} is invalid: must be >= 10")
    plt = None if args.no_figures else _pyplot()  # fail early, before the sweeps
    start = time.perf_counter()
    data = run(progress=not args.no_progress)
    os.makedirs(args.out, exist_ok=True)
    written = []
    if plt is not None:
        for key, plot in _PLOTTERS.items():
            fig = plot(plt, data[key])
            path = os.path.join(args.out, FIGURE_FILES[key])
            fig.savefig(path, dpi=args.dpi, metadata={"Software": None})
            plt.close(fig)
            written.append(path)
    elapsed = time.perf_counter() - start
    _write_csv(os.path.join(args.out, CSV_FILE), _rows(data))
    flags = (" --no-figures" if args.no_figures else "") + (f" --dpi {args.dpi}" if args.dpi != 110 else "")
    flags += f" --doc {args.doc}" if args.doc is not None else ""
    command = f"python -m quadcone_gym.paper --out {args.out}{flags}"
    markdown = _markdown(data, command, elapsed)
    with open(os.path.join(args.out, MARKDOWN_FILE), "w", encoding="utf-8") as fh:
        fh.write(markdown)
    written += [os.path.join(args.out, CSV_FILE), os.path.join(args.out, MARKDOWN_FILE)]
    if args.doc is not None:
        with open(args.doc, encoding="utf-8") as fh:
            doc = fh.read()
        with open(args.doc, "w", encoding="utf-8") as fh:
            fh.write(sync_doc(doc, markdown))
        written.append(args.doc)
    results = checks(data)
    for c in results:
        print(f"{'pass' if c['passed'] else 'FAIL'}  {c['check']}: {c['value']:.3g} (limit {c['limit']:.3g})")
    print(f"wrote {len(written)} files to {args.out} in {elapsed:.1f} s")
    return 0 if all(c["passed"] for c in results) else 1
