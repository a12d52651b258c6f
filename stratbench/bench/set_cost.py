"""The cost of one set of the optimized and screen-space layouts: seconds per set at each n,
beside Poisson disk (the dart-throwing blue noise) and independent points, with the energy an
optimized layout reaches. Sets are built through the engine (``run_trials``), one trial per
call, medians of interleaved repeats.
"""

from __future__ import annotations

import pandas as pd

from .. import samplers
from ..engine.trials import run_trials
from ._measurement import cos_product, interleaved, median
from .part import Part, Table

FILE = "set_cost.csv"
COLUMNS = ["layout", "dim", "n", "trials", "repeats", "seconds_per_set", "ms_per_iteration"]


def _measure(cfg, context) -> dict:
    dim, seed, device = cfg.dim, context.seed, context.device
    cases, meta = {}, {}
    for layout in cfg.layouts:
        sampler = samplers.get(layout)
        for n in cfg.ns:
            used = sampler.round_n(n, dim)
            trials = cfg.trials
            cases[(layout, n)] = lambda sampler=sampler, used=used, trials=trials: run_trials(
                cos_product, sampler, dim=dim, n=used, trials=trials, seed=seed, device=device)
            meta[(layout, n)] = (used, trials, getattr(sampler, "iterations", None))
    times = interleaved(cases, cfg.repeats, warmup=0)
    rows = []
    for (layout, n), (used, trials, iterations) in meta.items():
        per_set = median(times[(layout, n)]) / trials
        rows.append({"layout": layout, "dim": dim, "n": used, "trials": trials,
                     "repeats": len(times[(layout, n)]), "seconds_per_set": per_set,
                     "ms_per_iteration": per_set / iterations * 1e3 if iterations else None})
    return {FILE: pd.DataFrame(rows, columns=COLUMNS)}


def _wide(table: pd.DataFrame) -> pd.DataFrame:
    """One row per layout, one column of seconds per set per n."""
    wide = table.pivot_table(index="layout", columns="n", values="seconds_per_set",
                             aggfunc="first", sort=False)
    return wide.set_axis([f"n={n} (s per set)" for n in wide.columns], axis=1).reset_index()


PART = Part("set_cost", "Cost of one set (optimized and screen-space layouts)", (FILE,),
            _measure, (
    Table(FILE, "Seconds per set in dim {first[dim]} (the engine, f = prod cos, float64; "
          "median of interleaved repeats, {first[trials]} sets per call). sliced_ot and "
          "gaussian_blue_noise run their default iterations (64 each); the table's "
          "ms_per_iteration column in `set_cost.csv` divides by them.", view=_wide),),
            on_device=True)
