"""The cost of one point: nanoseconds per point per layout at n = 2^12 ... 2^24, beside the
random-number bound (``torch.rand`` of the same shape, float64).

Every run draws about ``points_per_run`` points (trials = points_per_run / n, at least one),
so small and large n do the same work; cases are interleaved over repeats and the figure is
the median. A flat row means the layout costs the same per point at every n (streaming
layouts build chunks of fixed size); a rising row means the whole set is built at once and
falls out of cache, or the layout sorts.
"""

from __future__ import annotations

from pathlib import Path

import pandas as pd
import torch

from .. import samplers
from ..engine.trials import run_trials
from ._common import cos_product, interleaved, median, random_numbers

COLUMNS = ["case", "layout", "dim", "n", "trials", "repeats", "seconds", "ns_per_point",
           "rng_ns_per_point", "vs_rng"]
RNG = "torch:rand"


def run(cfg, seed: int = 0, device: torch.device = torch.device("cpu")) -> pd.DataFrame:
    """One row per layout of ``cfg.layouts`` and n of ``cfg.ns`` (rounded per layout), plus the
    bound's rows, on ``device``."""
    dim = cfg.dim
    cases, meta = {}, {}
    for n in cfg.ns:
        trials = max(1, cfg.points_per_run // n)

        cases[(RNG, n)] = random_numbers(device)(dim, n, trials, seed)
        meta[(RNG, n)] = (None, n, trials)
        for layout in cfg.layouts:
            used = samplers.get(layout).round_n(n, dim)
            t = max(1, cfg.points_per_run // used)
            cases[(layout, n)] = (lambda layout=layout, used=used, t=t: run_trials(
                cos_product, layout, dim=dim, n=used, trials=t, seed=seed, device=device))
            meta[(layout, n)] = (layout, used, t)
    times = interleaved(cases, cfg.repeats, warmup=1)
    rng = {n: median(times[(RNG, n)]) / (meta[(RNG, n)][1] * meta[(RNG, n)][2]) * 1e9
           for n in cfg.ns}
    rows = []
    for (name, n), values in times.items():
        layout, used, trials = meta[(name, n)]
        seconds = median(values)
        ns = seconds / (used * trials) * 1e9
        rows.append({"case": name if layout is None else f"engine:{layout}", "layout": layout,
                     "dim": dim, "n": used, "trials": trials, "repeats": len(values),
                     "seconds": seconds, "ns_per_point": ns, "rng_ns_per_point": rng[n],
                     "vs_rng": ns / rng[n]})
    return pd.DataFrame(rows, columns=COLUMNS)


def plot(table: pd.DataFrame, path: str | Path) -> bool:
    """ns per point against n, one line per layout and the bound dashed (a Figure, no pyplot
    state); False when matplotlib is not installed."""
    try:
        from matplotlib.figure import Figure
    except ImportError:
        return False
    figure = Figure(figsize=(7, 4.5), layout="constrained")
    axes = figure.add_subplot()
    for case, rows in table.groupby("case", sort=False):
        rows = rows.sort_values("n")
        style = {"linestyle": "--", "color": "black"} if case == RNG else {"marker": "o"}
        axes.plot(rows["n"], rows["ns_per_point"], label=case.replace("engine:", ""), **style)
    axes.set_xscale("log", base=2)
    axes.set_yscale("log")
    axes.set_xlabel("points per trial n")
    axes.set_ylabel("ns per point")
    axes.set_title(f"Cost of one point (dim {int(table['dim'].iloc[0])}, f = prod cos)")
    axes.legend(fontsize=7, ncol=2, loc="upper left", bbox_to_anchor=(1.01, 1.0))
    figure.savefig(path, dpi=120)
    return True
