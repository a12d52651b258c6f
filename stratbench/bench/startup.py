"""Start-up times (the ``startup`` part): fresh interpreters running ``import torch``,
``import stratbench``, the layouts, ``stratbench --help`` and ``stratbench list``, interleaved
round by round so that load on the machine falls on every case alike; medians of the rounds.

The targets compare within one run: ``--help`` and ``list`` in absolute seconds (they import no
torch), ``import stratbench`` with its layouts against ``import torch``: the median over the
rounds of the difference within each round.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd

from ._measurement import median, spread
from .part import Check, Part, Table

FILE = "startup.csv"
#: the package's folder's parent: the interpreters import this checkout's stratbench
ROOT = Path(__file__).resolve().parents[2]
#: case -> the interpreter's arguments (after ``python``)
CASES = {
    "python": ["-c", "pass"],
    "import torch": ["-c", "import torch"],
    "import stratbench": ["-c", "import stratbench"],
    "import stratbench + layouts": ["-c", "import stratbench as sb; sb.samplers; sb.integrands; "
                                          "sb.warps; sb.run_trials"],
    "stratbench --help": ["-m", "stratbench", "--help"],
    "stratbench list": ["-m", "stratbench", "list"],
}
COLUMNS = ["case", "seconds", "seconds_min", "seconds_max", "spread", "over_torch", "rounds"]


def _time(arguments: list[str]) -> float:
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    start = time.perf_counter()
    subprocess.run([sys.executable, *arguments], check=True, cwd=ROOT, env=env,
                   stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def _measure(cfg, context) -> dict:
    times = {case: [] for case in CASES}
    for _ in range(cfg.warmup):  # fill the OS file cache
        for arguments in CASES.values():
            _time(arguments)
    for round_ in range(cfg.repeats):
        order = list(CASES)[round_ % len(CASES):] + list(CASES)[:round_ % len(CASES)]
        for case in order:
            times[case].append(_time(CASES[case]))
    torch_times = times["import torch"]
    rows = [{"case": case, "seconds": median(values), "seconds_min": min(values),
             "seconds_max": max(values), "spread": spread(values),
             # paired within each round (load drifts between rounds, less within one)
             "over_torch": median([a - b for a, b in zip(values, torch_times)]),
             "rounds": cfg.repeats}
            for case, values in times.items()]
    return {FILE: pd.DataFrame(rows, columns=COLUMNS)}


def _targets(tables, limits) -> list[Check]:
    if FILE not in tables:
        return []
    rows = tables[FILE].set_index("case")
    return [
        Check("`stratbench --help`, seconds (imports no torch)",
              rows.loc["stratbench --help", "seconds"], "<=", limits["startup_help_seconds"]),
        Check("`stratbench list`, seconds (imports no torch)",
              rows.loc["stratbench list", "seconds"], "<=", limits["startup_list_seconds"]),
        Check("`import stratbench` with the layouts, seconds over `import torch`",
              rows.loc["import stratbench + layouts", "over_torch"], "<=",
              limits["startup_import_over_torch"]),
    ]


PART = Part("startup", "Start-up", (FILE,), _measure, (Table(
    FILE, "Fresh interpreters, interleaved round by round (each round starts at the next case); "
    "seconds = median of {first.rounds} rounds, over_torch = median over the rounds of the case "
    "minus `import torch` in the same round.", {c: c for c in COLUMNS if c != "rounds"}),), _targets)
