"""Reproduce the paper's Figures 10-15 and the numbers behind them from the simulator, in one command.

::

    python -m quadcone_gym.paper --out DIR      # or: quadcone-paper --out DIR

writes into ``DIR`` the six figures (`FIGURE_FILES`), ``results.csv`` (one row per number, long format)
and ``results.md`` (the same numbers as Markdown tables, with the pass/fail checks). The exit code is 0
when every check passes and 1 otherwise.

Every computation is an importable function returning plain data (dicts of floats and numpy arrays),
so it can be used without plotting:

- `fig10_data`: eq. 28-29 hover rotor rates over φ, and the simulator's vertical acceleration at them.
- `fig11_data`: θ̇_c(φ) found by searching the simulator (`search_fault_hover_rate`) beside eq. 32-33.
- `fig12_data`: the fault-hover vertical acceleration at φ = π/10 and its power spectral density.
- `fig13_data`: the power (squared amplitude) of that oscillation against θ̇_c, beside (g·tan²φ)².
- `fig14_data`: the Pareto frontier of (−R, F_C) by the weighted sum of eq. 36 over a sweep of μ.
- `fig15_data`: the admissible region of eq. 37 and the environment's action range drawn into it.

matplotlib (figures) and tqdm (progress bars) are optional and imported only when used; the data
functions need neither. Parameters are those of Fig. 9 (`quadcone_gym.default_params()`).

The modules: `figures` (the data of each figure, and `run` for all of them), `checks` (the pass/fail
checks and their limits), `plots` (the matplotlib figures), `report` (``results.csv``, ``results.md``
and the documents quoting it) and `command` (`main`, the command line).
"""

from __future__ import annotations

from .checks import HOVER_AZ_LIMIT, MAPPING_ERROR_LIMIT, PEAK_HZ_LIMIT, POWER_REL_LIMIT, RATE_REL_LIMIT, checks
from .command import OUTPUT_FILES, main
from .figures import (
    CONE_HOVER_ANGLES,
    DEFAULT_FAULT_PHIS,
    DEFAULT_HOVER_PHIS,
    DEFAULT_MU_FRACTIONS,
    fault_hover_acceleration,
    fig10_data,
    fig11_data,
    fig12_data,
    fig13_data,
    fig14_data,
    fig15_data,
    mean_vertical_acceleration,
    mu_zero,
    periodogram,
    run,
    search_fault_hover_rate,
)
from .plots import FIGURE_FILES
from .report import CSV_FILE, MARKDOWN_FILE, results_sections, sync_doc

__all__ = [
    "CONE_HOVER_ANGLES",
    "CSV_FILE",
    "DEFAULT_FAULT_PHIS",
    "DEFAULT_HOVER_PHIS",
    "DEFAULT_MU_FRACTIONS",
    "FIGURE_FILES",
    "HOVER_AZ_LIMIT",
    "MAPPING_ERROR_LIMIT",
    "MARKDOWN_FILE",
    "OUTPUT_FILES",
    "PEAK_HZ_LIMIT",
    "POWER_REL_LIMIT",
    "RATE_REL_LIMIT",
    "checks",
    "fault_hover_acceleration",
    "fig10_data",
    "fig11_data",
    "fig12_data",
    "fig13_data",
    "fig14_data",
    "fig15_data",
    "main",
    "mean_vertical_acceleration",
    "mu_zero",
    "periodogram",
    "results_sections",
    "run",
    "search_fault_hover_rate",
    "sync_doc",
]
