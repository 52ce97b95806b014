"""The command line of ``train/benchmark.py`` (its docstring is the help)."""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from .. import artifacts
from .._cli import ArgumentParser
from .cells import ALGORITHM_NAMES, HYPERPARAMS_DIR, SEEDS, TASKS, cells, parse_seeds, select

__all__ = ["build_parser", "main"]

ROOT = Path(__file__).resolve().parents[2]


def _names(allowed: tuple[str, ...], what: str):  # type: ignore[no-untyped-def]
    def parse(text: str) -> tuple[str, ...]:
        names = tuple(n for n in text.split(",") if n)
        for n in names:
            if n not in allowed:
                raise argparse.ArgumentTypeError(f"{what} must be among {', '.join(allowed)}, got {n!r}")
        return names

    return parse


def _positive(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"expected an integer >= 1, got {value}")
    return value


def build_parser() -> argparse.ArgumentParser:
    p = ArgumentParser(description="Train and evaluate the benchmark's cells (algorithm x task x training seed), "
                                   "resumably, then aggregate them (rliable) and write the report.",
                       formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    p.add_argument("--cells", nargs="+", default=None, metavar="ALGO/TASK/SEED",
                   help="run only the cells whose id matches one of these shell-style patterns, e.g. 'sac/*/*' "
                        "or '*/v0_rotor_loss/0' (default: every cell)")
    p.add_argument("--algorithms", type=_names(ALGORITHM_NAMES, "--algorithms"), default=ALGORITHM_NAMES,
                   help="comma-separated algorithms (rl-zoo3's names)")
    p.add_argument("--tasks", type=_names(tuple(TASKS), "--tasks"), default=tuple(TASKS), help="comma-separated tasks")
    p.add_argument("--seeds", default=",".join(map(str, SEEDS)), help="comma-separated training seeds")
    p.add_argument("--results", type=Path, default=Path("docs/benchmark"),
                   help="where the cell records, aggregate.json and the plots go (committed)")
    p.add_argument("--runs", type=Path, default=Path("runs/benchmark"),
                   help="where each cell keeps its checkpoints and final policy")
    p.add_argument("--hyperparams-dir", type=Path, default=HYPERPARAMS_DIR,
                   help="the folder of <algo>_<task>.yml files")
    p.add_argument("--doc", type=Path, default=Path("docs/benchmark.md"), help="the report to write")
    p.add_argument("--budget", type=_positive, default=None,
                   help="env steps per cell instead of the task's (a short suite; the files must say the same)")
    p.add_argument("--curve-points", type=_positive, default=None, help="learning-curve points per cell")
    p.add_argument("--curve-episodes", type=_positive, default=None, help="development episodes per curve point")
    p.add_argument("--final-episodes", type=_positive, default=None,
                   help="protocol seeds per final row (default: all 100)")
    p.add_argument("--conditions", nargs="*", default=None, metavar="CONDITION",
                   help="robustness-suite conditions every final policy flies (default: defaults all all_x1.5)")
    p.add_argument("--reps", type=_positive, default=None, help="bootstrap replications of the final intervals")
    p.add_argument("--curve-reps", type=_positive, default=None, help="bootstrap replications of the curve bands")
    p.add_argument("--report", action="store_true", help="train nothing: aggregate the records and write the report")
    p.add_argument("--no-report", action="store_true", help="train the cells, leave the aggregate and report")
    p.add_argument("--readme", action="store_true",
                   help="also refill the README's quote of the final tables (<results>/summary.md)")
    p.add_argument("--list", action="store_true", help="list the cells and their state, and stop")
    p.add_argument("--search", action="store_true",
                   help="the hyperparameter search instead (quadcone_gym.benchmark.search: every candidate of "
                        "--algorithms on --tasks, development seeds only); with --report, its report only")
    p.add_argument("--search-records", type=Path, default=Path("docs/benchmark/search"),
                   help="where the search's records go (committed)")
    p.add_argument("--search-runs", type=Path, default=Path("runs/search"), help="the search's work files")
    p.add_argument("--search-doc", type=Path, default=Path("docs/benchmark_search.md"), help="the search's report")
    p.add_argument("--device", default="cpu", help="torch device")
    p.add_argument("--torch-threads", type=_positive, default=1, help="torch.set_num_threads (recorded per cell)")
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    argv = list(sys.argv[1:] if argv is None else argv)
    args = parser.parse_args(argv)
    try:
        seeds = parse_seeds(args.seeds)
        chosen = select(cells(args.algorithms, args.tasks, seeds), args.cells)
    except ValueError as exc:
        parser.error(str(exc))
    if args.conditions is not None:
        from .. import scenarios

        for c in args.conditions:
            if c not in scenarios.CONDITIONS:
                parser.error(f"--conditions: {c!r} is not one of {', '.join(scenarios.CONDITIONS)}")
    if args.search:
        from .search import run_search, write_search_report

        if not args.report:
            try:
                run_search(args.search_runs, args.search_records, args.tasks, args.algorithms,
                           hyperparams_dir=args.hyperparams_dir, budget=args.budget, curve_points=args.curve_points,
                           curve_episodes=args.curve_episodes, device=args.device, torch_threads=args.torch_threads,
                           command=" ".join(shlex.quote(a) for a in ["python", "train/benchmark.py", *argv]),
                           log=lambda m: print(m, flush=True))
            except ValueError as exc:
                parser.error(str(exc))
        write_search_report(args.search_records, args.search_doc)
        print(f"wrote {args.search_doc}", flush=True)
        return 0
    if args.list:
        for cell in chosen:
            progress = cell.work_dir(args.runs) / "progress.json"
            state = ("done" if cell.result_path(args.results).is_file()
                     else "started" if progress.is_file() else "to do")
            print(f"{cell.id}: {state}")
        return 0
    if not args.report:
        from .runner import SUITE_CONDITIONS, run_cell

        command = " ".join(shlex.quote(a) for a in ["python", "train/benchmark.py", *argv])
        conditions = SUITE_CONDITIONS if args.conditions is None else tuple(args.conditions)
        for i, cell in enumerate(chosen):
            print(f"[{i + 1}/{len(chosen)}] {cell.id}", flush=True)
            try:
                state = run_cell(cell, args.results, args.runs, hyperparams_dir=args.hyperparams_dir,
                                 budget=args.budget, curve_points=args.curve_points,
                                 curve_episodes=args.curve_episodes, final_episodes=args.final_episodes,
                                 conditions=conditions, device=args.device, torch_threads=args.torch_threads,
                                 command=command, log=lambda m: print(m, flush=True))
            except ValueError as exc:
                parser.error(f"{cell.id}: {exc}")
            if state == "done":
                print(f"{cell.id}: done before; skipped", flush=True)
            elif state == "busy":
                print(f"{cell.id}: another run is training it; skipped", flush=True)
    if args.no_report:
        return 0
    from .aggregate import CURVE_REPS, REPS, load_records, write_aggregate
    from .report import readme_tables, write_report

    if not load_records(args.results):
        print(f"no finished cell under {args.results}; no report written", flush=True)
        return 0
    try:
        agg = write_aggregate(args.results, args.reps or REPS, args.curve_reps or CURVE_REPS)
    except ValueError as exc:
        parser.error(str(exc))
    write_report(args.results, args.doc)
    summary = args.results / "summary.md"
    artifacts.atomic_write_text(summary, readme_tables(agg))
    print(f"wrote {args.results / 'aggregate.json'}, {summary} and {args.doc}", flush=True)
    if args.readme:
        from ..evaluation.report import display_path, refill

        refill(ROOT / "README.md", display_path(summary), summary.read_text())
    return 0
