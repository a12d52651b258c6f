"""float32 against float64: speed per layout, and the float32 estimate's accuracy at a big n.

Speed: the same layout, n and trials through :func:`stratbench.run_trials` with
``dtype=float32`` and ``float64``, back to back; ``speedup`` = the median over repeats of
seconds(float64) / seconds(float32) within each pair. Two reference rows show what float32 can buy at most on this machine:
``torch:rand`` (the random numbers alone) and ``torch:naive`` (random numbers and f), each in
float32 against float64.

Accuracy: at n = 2^24 (few trials, one trial per call), the float32 path (points drawn
natively in float32 and f in float32, sums in float64 by the engine) against the float64 path
with the same seed, and both against the exact value sin(1)^dim. Index-wise layouts draw
float32 uniforms of their own, so the two estimates are independent draws of the same
distribution: their difference is judged against its statistical error, the plain Monte Carlo
bound sqrt(2 Var f / n) (``z`` = difference / bound).
"""

from __future__ import annotations

import math

import pandas as pd
import torch

from .. import samplers
from ..engine.trials import run_trials
from ._common import (cos_product, cos_product_exact, median, paired, random_numbers, spread,
                      synchronize)

SPEED_COLUMNS = ["case", "kind", "layout", "dim", "n", "trials", "repeats", "seconds_float64",
                 "seconds_float32", "spread_float64", "spread_float32", "speedup"]
ACCURACY_COLUMNS = ["layout", "dim", "n", "trial_seed", "exact", "estimate_float64",
                    "estimate_float32", "relative_difference", "relative_error_float64",
                    "relative_error_float32", "seconds_float64", "seconds_float32",
                    "difference_bound", "z"]


def _engine(layout, dim, n, trials, seed, dtype, device):
    def case():
        return run_trials(cos_product, layout, dim=dim, n=n, trials=trials, seed=seed,
                          dtype=dtype, device=device).estimates
    return case


def _naive(device):
    def make(dim, n, trials, seed, dtype):
        def case():
            g = torch.Generator(device=device).manual_seed(seed)
            values = cos_product(torch.rand(trials, n, dim, generator=g, dtype=dtype,
                                            device=device))
            estimates = values.sum(-1, dtype=torch.float64) / n
            synchronize(device)
            return estimates
        return case
    return make


def speed(cfg, seed: int = 0, device: torch.device = torch.device("cpu")) -> pd.DataFrame:
    """float64 / float32 seconds per layout of ``cfg.layouts`` plus the two references, on
    ``device``."""
    dim, trials = cfg.dim, cfg.trials
    cases, meta = {}, {}
    for layout in cfg.layouts:
        n = samplers.get(layout).round_n(cfg.n, dim)
        for dtype in (torch.float64, torch.float32):
            cases[(f"engine:{layout}", dtype)] = _engine(layout, dim, n, trials, seed, dtype, device)
        meta[f"engine:{layout}"] = ("engine", layout, n)
    for name, make in (("torch:rand", random_numbers(device)), ("torch:naive", _naive(device))):
        for dtype in (torch.float64, torch.float32):
            cases[(name, dtype)] = make(dim, cfg.n, trials, seed, dtype)
        meta[name] = ("reference", None, cfg.n)
    pairs = [((name, torch.float64), (name, torch.float32)) for name in meta]
    times, ratios = paired(cases, pairs, cfg.repeats, warmup=1)
    rows = []
    for (key64, key32) in pairs:
        name = key64[0]
        kind, layout, n = meta[name]
        t64, t32 = times[key64], times[key32]
        rows.append({
            "case": name, "kind": kind, "layout": layout, "dim": dim, "n": n, "trials": trials,
            "repeats": len(t64), "seconds_float64": median(t64), "seconds_float32": median(t32),
            "spread_float64": spread(t64), "spread_float32": spread(t32),
            "speedup": median(ratios[(key64, key32)]),
        })
    return pd.DataFrame(rows, columns=SPEED_COLUMNS)


def accuracy(cfg, seed: int = 0, device: torch.device = torch.device("cpu")) -> pd.DataFrame:
    """The float32 estimate against float64 (same seed) and the exact value, one row per trial,
    on ``device``."""
    from .streaming import plain_variance

    exact = cos_product_exact(cfg.dim)
    rows = []
    for layout in cfg.accuracy_layouts:
        n = samplers.get(layout).round_n(cfg.accuracy_n, cfg.dim)
        for t in range(cfg.accuracy_trials):
            results = {}
            for dtype in (torch.float64, torch.float32):
                results[dtype] = run_trials(
                    cos_product, layout, dim=cfg.dim, n=n, trials=1, seed=seed + t, dtype=dtype,
                    memory_budget=cfg.accuracy_memory_budget, device=device)
            e64 = float(results[torch.float64].estimates[0])
            e32 = float(results[torch.float32].estimates[0])
            rows.append({
                "layout": layout, "dim": cfg.dim, "n": n, "trial_seed": seed + t, "exact": exact,
                "estimate_float64": e64, "estimate_float32": e32,
                "relative_difference": abs(e32 - e64) / abs(e64) if e64 else math.nan,
                "relative_error_float64": abs(e64 - exact) / abs(exact),
                "relative_error_float32": abs(e32 - exact) / abs(exact),
                "seconds_float64": results[torch.float64].seconds,
                "seconds_float32": results[torch.float32].seconds,
                "difference_bound": math.sqrt(2 * plain_variance(cfg.dim) / n),
                "z": (e32 - e64) / math.sqrt(2 * plain_variance(cfg.dim) / n),
            })
    return pd.DataFrame(rows, columns=ACCURACY_COLUMNS)


def run(cfg, seed: int = 0,
        device: torch.device = torch.device("cpu")) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Both parts: ``(speed table, accuracy table)``."""
    return speed(cfg, seed, device), accuracy(cfg, seed, device)
