"""Any n in bounded memory: one run of n = 2^30 points per streaming layout, each in a fresh
subprocess that reports its own peak resident set (``VmHWM``), and the thread scaling of a
single big trial.

Each child runs ``run_trials(f, layout, dim=2, n=2**30, trials=2)`` (or the layout's largest
admissible n below that) with the default memory budget on f = prod cos(x_i) and reports seconds, peak RSS, the estimate and two error bars:
the standard error of the two trials, and the plain Monte Carlo bound
sqrt(Var_plain f / (trials * n)), which bounds every unbiased layout here whose variance does
not exceed plain sampling's (the ``z`` column is the error in units of that bound).

Run by hand: ``python -m stratbench.bench.streaming --layout jittered --n 1073741824``.
"""

from __future__ import annotations

import argparse
import json
import math
import subprocess
import sys
import time

import pandas as pd

from .memory import GIB, _vm_hwm

COLUMNS = ["layout", "dim", "n", "trials", "chunks", "workers", "threads", "seconds",
           "peak_rss_bytes", "peak_rss_gib", "limit_gib", "pass_memory", "estimate", "exact",
           "error", "trial_stderr", "plain_bound", "z", "pass_error"]
THREAD_COLUMNS = ["layout", "dim", "n", "threads", "repeats", "seconds", "seconds_min",
                  "speedup"]


def plain_variance(dim: int) -> float:
    """Var of f = prod cos(x_i) under independent uniform points: (1/2 + sin 2 / 4)^d - sin(1)^(2d)."""
    return (0.5 + math.sin(2.0) / 4) ** dim - math.sin(1.0) ** (2 * dim)


def child(layout: str, dim: int, n: int, trials: int, seed: int) -> dict:
    """One big run inside the fresh process."""
    import torch

    from .. import samplers
    from ..engine.trials import run_trials
    from ._common import cos_product, cos_product_exact

    n = samplers.get(layout).round_n(n, dim)  # the lattice's table stops at 2^20
    start = time.perf_counter()
    result = run_trials(cos_product, layout, dim=dim, n=n, trials=trials, seed=seed)
    seconds = time.perf_counter() - start
    exact = cos_product_exact(dim)
    bound = math.sqrt(plain_variance(dim) / (trials * n))
    error = result.mean - exact
    return {
        "layout": layout, "dim": dim, "n": n, "trials": trials, "chunks": result.chunks,
        "workers": result.workers, "threads": torch.get_num_threads(), "seconds": seconds,
        "peak_rss_bytes": _vm_hwm(), "estimate": result.mean, "exact": exact, "error": error,
        "trial_stderr": result.stderr, "plain_bound": bound, "z": error / bound,
    }


def _spawn(args: list[str], timeout: float) -> dict:
    command = [sys.executable, "-m", "stratbench.bench.streaming", *args]
    done = subprocess.run(command, capture_output=True, text=True, timeout=timeout)
    if done.returncode != 0:
        raise RuntimeError(f"streaming run failed (exit {done.returncode}): {done.stderr.strip()[-2000:]}")
    return json.loads(done.stdout.strip().splitlines()[-1])


def run_big(cfg, seed: int = 0, say=None) -> pd.DataFrame:
    """One subprocess per layout of ``cfg.layouts`` at ``cfg.n`` points, ``cfg.trials`` trials."""
    from ..core.stats import Z

    rows = []
    for layout in cfg.layouts:
        if say:
            say(f"streaming {layout} n={cfg.n} ...")
        row = _spawn(["--layout", layout, "--dim", str(cfg.dim), "--n", str(cfg.n),
                      "--trials", str(cfg.trials), "--seed", str(seed)], cfg.timeout_s)
        row.update(peak_rss_gib=row["peak_rss_bytes"] / GIB, limit_gib=cfg.limit_gib,
                   pass_memory=row["peak_rss_bytes"] < cfg.limit_gib * GIB,
                   pass_error=abs(row["z"]) <= Z)
        rows.append(row)
        if say:
            say(f"  {row['seconds']:.1f} s, peak {row['peak_rss_gib']:.2f} GiB, z = {row['z']:.2f}")
    return pd.DataFrame(rows, columns=COLUMNS)


def thread_scaling(cfg, seed: int = 0) -> pd.DataFrame:
    """One trial of ``cfg.scaling_n`` points on 1 and on ``cfg.scaling_threads`` threads,
    interleaved repeats in this process; ``speedup`` = median seconds(1) / seconds(k)."""
    import torch

    from ..engine.trials import run_trials
    from ._common import cos_product, median

    before = torch.get_num_threads()
    counts = sorted({1, cfg.scaling_threads})
    times: dict[int, list[float]] = {k: [] for k in counts}
    try:
        for r in range(cfg.scaling_repeats + 1):
            for k in (counts if r % 2 else counts[::-1]):
                torch.set_num_threads(k)
                start = time.perf_counter()
                run_trials(cos_product, cfg.scaling_layout, dim=cfg.dim, n=cfg.scaling_n,
                           trials=1, seed=seed)
                if r:  # the first round warms up
                    times[k].append(time.perf_counter() - start)
    finally:
        torch.set_num_threads(before)
    one = median(times[1])
    return pd.DataFrame([{
        "layout": cfg.scaling_layout, "dim": cfg.dim, "n": cfg.scaling_n, "threads": k,
        "repeats": len(v), "seconds": median(v), "seconds_min": min(v),
        "speedup": one / median(v)} for k, v in times.items()], columns=THREAD_COLUMNS)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m stratbench.bench.streaming",
                                     description="one big run_trials call (JSON)")
    parser.add_argument("--layout", default="independent")
    parser.add_argument("--dim", type=int, default=2)
    parser.add_argument("--n", type=int, default=2**30)
    parser.add_argument("--trials", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args(argv)
    print(json.dumps(child(args.layout, args.dim, args.n, args.trials, args.seed)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
