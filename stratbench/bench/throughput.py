"""Engine throughput per layout against the cost of the random numbers and peer libraries.

On f(x) = prod cos(x_i) (dim 4, n 4096, 256 trials by default) every ratio is the median
over repeats of back-to-back pairs (:func:`stratbench.bench._common.paired`): each case
against engine independent, and each engine layout against its peer; seconds are medians of
every run of a case. The cases:

* ``engine:<layout>``: :func:`stratbench.run_trials` (per-trial generators, cache-sized
  blocks on ``torch.get_num_threads()`` workers, float64 sums);
* ``torch:rand``: ``torch.rand(trials, n, dim, dtype=float64)`` from one generator, the raw
  cost of the random numbers (the bound for any estimator drawing them with torch); on the
  bench's device, as the engine cases are (``stratbench bench --device``), while the numpy,
  scipy and SobolEngine peers run on the CPU;
* ``torch:naive``: ``f(torch.rand(...)).mean(-1)``, what a user writes by hand;
* ``numpy:plain`` / ``numpy:jittered``: the same in numpy (``Generator.random``);
* ``scipy:LatinHypercube`` / ``scipy:Sobol`` / ``scipy:Halton``: ``scipy.stats.qmc`` looped over
  the trials, a new seeded engine per trial, then the same f in numpy;
* ``torch:SobolEngine``: ``torch.quasirandom.SobolEngine(scramble=True)`` looped over the
  trials, a new seeded engine per trial, then the same f in torch;
* ``engine:<variant>``: a configured layout variant (e.g. ``sobol_owen``: sobol with
  ``scramble: owen``), compared with its layout's peer;
* ``tiny:<layout>``: many tiny trials (``tiny_trials`` x ``tiny_n``) of engine sobol and
  independent, the per-trial overhead; each compared with ``tiny:independent``.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import torch

from .. import samplers
from ..engine.trials import run_trials
from ._common import cos_product, median, paired, random_numbers, spread, synchronize

#: engine layout -> the peer a user would pick instead (seconds compared as engine / peer)
PEERS = {
    "independent": "numpy:plain",
    "jittered": "numpy:jittered",
    "latin_hypercube": "scipy:LatinHypercube",
    "sobol": "scipy:Sobol",
    "halton": "scipy:Halton",
}
#: the peer of a variant is its layout's
PEER_OF_LAYOUT = {"sobol": "scipy:Sobol", "halton": "scipy:Halton"}
TINY_BASE = "tiny:independent"

BASE = "engine:independent"

COLUMNS = ["case", "kind", "layout", "dim", "n", "trials", "repeats", "seconds", "seconds_min",
           "spread", "points_per_s", "coords_per_s", "vs_engine_independent", "peer",
           "peer_seconds", "vs_peer"]


def numpy_f(x: np.ndarray) -> np.ndarray:
    """f(x) = prod cos(x_i) in numpy, one estimate per trial (mean over points)."""
    return np.cos(x).prod(-1).mean(-1)


def _engine_case(layout, dim: int, n: int, trials: int, seed: int,
                 device: torch.device = torch.device("cpu")):
    def case():
        return run_trials(cos_product, layout, dim=dim, n=n, trials=trials, seed=seed,
                          device=device).estimates
    return case


def _torch_cases(dim: int, n: int, trials: int, seed: int,
                 device: torch.device = torch.device("cpu")) -> dict:
    def naive():
        g = torch.Generator(device=device).manual_seed(seed)
        points = torch.rand(trials, n, dim, generator=g, dtype=torch.float64, device=device)
        estimates = cos_product(points).mean(-1)
        synchronize(device)
        return estimates

    return {"torch:rand": random_numbers(device)(dim, n, trials, seed), "torch:naive": naive}


def _torch_sobol_case(dim: int, n: int, trials: int, seed: int):
    from torch.quasirandom import SobolEngine

    def case():
        out = torch.empty(trials, dtype=torch.float64)
        for t in range(trials):
            points = SobolEngine(dim, scramble=True, seed=seed + t).draw(n, dtype=torch.float64)
            out[t] = cos_product(points).mean()
        return out
    return case


def _numpy_cases(dim: int, n: int, n_jittered: int, trials: int, seed: int) -> dict:
    m = round(n_jittered ** (1.0 / dim))
    axes = np.meshgrid(*[np.arange(m, dtype=np.float64)] * dim, indexing="ij")
    corners = np.stack([a.ravel() for a in axes], axis=-1)  # (m^dim, dim)

    def plain():
        rng = np.random.default_rng(seed)
        return numpy_f(rng.random((trials, n, dim)))

    def jittered():
        rng = np.random.default_rng(seed)
        x = rng.random((trials, corners.shape[0], dim))
        x += corners
        x /= m
        return numpy_f(x)

    return {"numpy:plain": plain, "numpy:jittered": jittered}


def _scipy_cases(dim: int, n: int, n_sobol: int, trials: int, seed: int) -> dict:
    from scipy.stats import qmc

    m = n_sobol.bit_length() - 1

    def looped(make, draw):
        def case():
            out = np.empty(trials)
            for t in range(trials):
                engine = make(np.random.default_rng(seed + t))
                out[t] = numpy_f(draw(engine))
            return out
        return case

    return {
        "scipy:LatinHypercube": looped(lambda rng: qmc.LatinHypercube(dim, rng=rng),
                                       lambda e: e.random(n)),
        "scipy:Sobol": looped(lambda rng: qmc.Sobol(dim, scramble=True, rng=rng),
                              lambda e: e.random_base2(m)),
        "scipy:Halton": looped(lambda rng: qmc.Halton(dim, scramble=True, rng=rng),
                               lambda e: e.random(n)),
    }


def run(cfg, seed: int = 0, device: torch.device = torch.device("cpu")) -> pd.DataFrame:
    """Measure every case of ``cfg`` (a :class:`~stratbench.bench.config.Throughput`), the
    engine and ``torch`` references on ``device``.

    Returns
    -------
    pandas.DataFrame
        One row per case, columns :data:`COLUMNS`; seconds are medians over ``cfg.repeats``.
    """
    dim, n, trials = cfg.dim, cfg.n, cfg.trials
    used = {layout: samplers.get(layout).round_n(n, dim) for layout in cfg.layouts}
    n_jittered = samplers.get("jittered").round_n(n, dim)
    n_sobol = samplers.get("sobol").round_n(n, dim)
    cases, meta = {}, {}
    for layout in cfg.layouts:
        cases[f"engine:{layout}"] = _engine_case(layout, dim, used[layout], trials, seed, device)
        meta[f"engine:{layout}"] = ("engine", layout, used[layout])
    peers = dict(PEERS)
    for label, entry in cfg.variants.items():
        params = {k: v for k, v in entry.items() if k != "name"}
        sampler = samplers.get(entry["name"], **params)
        n_used = sampler.round_n(n, dim)
        cases[f"engine:{label}"] = _engine_case(sampler, dim, n_used, trials, seed, device)
        meta[f"engine:{label}"] = ("engine", label, n_used)
        if entry["name"] in PEER_OF_LAYOUT:
            peers[label] = PEER_OF_LAYOUT[entry["name"]]
    if cfg.torch_sobol:
        cases["torch:SobolEngine"] = _torch_sobol_case(dim, n_sobol, trials, seed)
        meta["torch:SobolEngine"] = ("peer", None, n_sobol)
    tiny_n = samplers.get("sobol").round_n(cfg.tiny_n, dim)
    tiny = {}
    for layout in ("independent", "sobol"):
        tiny[f"tiny:{layout}"] = _engine_case(layout, dim, tiny_n, cfg.tiny_trials, seed, device)
        meta[f"tiny:{layout}"] = ("tiny", layout, tiny_n)
    for name, case in _torch_cases(dim, n, trials, seed, device).items():
        cases[name], meta[name] = case, ("reference", None, n)
    for name, case in _numpy_cases(dim, n, n_jittered, trials, seed).items():
        cases[name] = case
        meta[name] = ("peer", None, n_jittered if name == "numpy:jittered" else n)
    if cfg.scipy:
        for name, case in _scipy_cases(dim, n, n_sobol, trials, seed).items():
            cases[name] = case
            meta[name] = ("peer", None, n_sobol if name == "scipy:Sobol" else n)
    pairs = comparisons(cases, peers)
    times, ratios = paired(cases, pairs, cfg.repeats, warmup=cfg.warmup)
    tiny_times, tiny_ratios = paired(tiny, [("tiny:sobol", TINY_BASE)], cfg.tiny_repeats,
                                     warmup=min(cfg.warmup, 1))
    times.update(tiny_times)
    ratios.update(tiny_ratios)
    seconds = {name: median(values) for name, values in times.items()}
    ratio_of = {pair: median(values) for pair, values in ratios.items()}
    rows = []
    for name, values in times.items():
        kind, layout, n_used = meta[name]
        sec = seconds[name]
        peer = peers.get(layout) if kind == "engine" else None
        peer = TINY_BASE if kind == "tiny" and name != TINY_BASE else peer
        peer = peer if peer in seconds else None
        count = cfg.tiny_trials if kind == "tiny" else trials
        rows.append({
            "case": name, "kind": kind, "layout": layout, "dim": dim, "n": n_used,
            "trials": count, "repeats": len(values), "seconds": sec,
            "seconds_min": float(min(values)), "spread": spread(values),
            "points_per_s": n_used * count / sec, "coords_per_s": n_used * count * dim / sec,
            # tiny rows: against engine independent at the same tiny size
            "vs_engine_independent": ratio_of.get(
                (name, TINY_BASE if kind == "tiny" else BASE),
                1.0 if name in (BASE, TINY_BASE) else math.nan),
            "peer": peer, "peer_seconds": seconds[peer] if peer else math.nan,
            "vs_peer": ratio_of.get((name, peer), math.nan) if peer else math.nan,
        })
    return pd.DataFrame(rows, columns=COLUMNS)


def comparisons(cases, peers=None) -> list[tuple[str, str]]:
    """The ratios the bench reports, each measured from back-to-back pairs: every case against
    engine independent, and every engine layout (or variant) against its peer (``peers``:
    layout or variant label -> peer case; default :data:`PEERS`)."""
    peers = PEERS if peers is None else peers
    pairs = [(name, BASE) for name in cases if name != BASE and BASE in cases]
    for name in cases:
        layout = name.split(":", 1)[1] if name.startswith("engine:") else None
        if layout in peers and peers[layout] in cases:
            pairs.append((name, peers[layout]))
    return pairs


def ratio(table: pd.DataFrame, case: str, reference: str) -> float:
    """seconds(case) / seconds(reference) from a throughput table (NaN if either is missing):
    the median of back-to-back pairs where the table has it (``reference`` engine independent
    or the case's peer), else the ratio of the median seconds.
    """
    rows = table.set_index("case")
    if case not in rows.index or reference not in rows.index:
        return math.nan
    if reference == BASE:
        return float(rows.loc[case, "vs_engine_independent"])
    if case == BASE:
        return float(1.0 / rows.loc[reference, "vs_engine_independent"])
    if rows.loc[case, "peer"] == reference:
        return float(rows.loc[case, "vs_peer"])
    return float(rows.loc[case, "seconds"] / rows.loc[reference, "seconds"])
