"""Shared pieces of the bench parts: the integrand they time, devices, the timing loops.

Every comparison in the bench is a ratio of medians measured side by side in one process:
each repeat runs every case once, in an order rotated from one repeat to the next, so slow
drifts of a shared, noisy machine fall on all cases alike.
"""

from __future__ import annotations

import math
import os
import statistics
import time
from collections.abc import Callable, Mapping
from pathlib import Path
from typing import Any

import torch

from .. import samplers


def cos_product(x: torch.Tensor) -> torch.Tensor:
    """The bench's integrand f(x) = prod_i cos(x_i)."""
    return torch.cos(x).prod(-1)


def cos_product_exact(dim: int) -> float:
    """Exact integral of :func:`cos_product` over the unit cube: sin(1)^dim."""
    return math.sin(1.0) ** dim


def plain_variance(dim: int) -> float:
    """Var f under independent uniform points: (1/2 + sin 2 / 4)^d - sin(1)^(2d)."""
    return (0.5 + math.sin(2.0) / 4) ** dim - math.sin(1.0) ** (2 * dim)


def random_numbers(device: torch.device, dim: int, n: int, trials: int, seed: int,
                   dtype=torch.float64, then: Callable | None = None):
    """A case: ``torch.rand(trials, n, dim)`` on ``device`` from one seeded generator (the raw
    cost of the random numbers there), optionally followed by ``then(points)``; synchronized
    (the work queued on a device is part of the time)."""
    backend = getattr(torch, device.type, None) if device.type != "cpu" else None

    def case():
        g = torch.Generator(device=device).manual_seed(seed)
        points = torch.rand(trials, n, dim, generator=g, dtype=dtype, device=device)
        result = points if then is None else then(points)
        if hasattr(backend, "synchronize"):
            backend.synchronize()
        return result
    return case


def time_call(fn: Callable[[], Any]) -> float:
    """Wall seconds of one call of ``fn``."""
    start = time.perf_counter()
    fn()
    return time.perf_counter() - start


def rotated(items: list, repeats: int):
    """Yield ``(r, items)`` for each repeat r, the items starting from item ``r mod len``."""
    for r in range(repeats):
        shift = r % len(items)
        yield r, items[shift:] + items[:shift]


def interleaved(cases: Mapping[Any, Callable[[], Any]], repeats: int,
                warmup: int = 1) -> dict[Any, list[float]]:
    """Time every case ``repeats`` times in :func:`rotated` order, after ``warmup`` untimed
    rounds; returns name -> wall seconds, one per repeat."""
    names = list(cases)
    for _ in range(warmup):
        for name in names:
            cases[name]()
    times: dict[Any, list[float]] = {name: [] for name in names}
    for _, order in rotated(names, repeats):
        for name in order:
            times[name].append(time_call(cases[name]))
    return times


def paired(cases: Mapping[Any, Callable[[], Any]], pairs, repeats: int, warmup: int = 1):
    """Time ``pairs`` of cases back to back and take the ratio within each pair.

    Each repeat runs every pair ``(a, b)`` once, in :func:`rotated` order, ``a`` first on even
    repeats and ``b`` first on odd ones, and records ``seconds(a) / seconds(b)`` of the two
    adjacent runs: a slow drift of the machine's load cancels inside each pair, and the median
    over repeats discards repeats hit by a burst. Returns ``(times, ratios)``: case -> every
    wall time measured for it, and pair -> the per-repeat ratios.
    """
    pairs, names = list(pairs), list(cases)
    for _ in range(warmup):
        for name in names:
            cases[name]()
    times: dict[Any, list[float]] = {name: [] for name in names}
    ratios: dict[tuple, list[float]] = {pair: [] for pair in pairs}
    for r, order in rotated(pairs, repeats):
        for a, b in order:
            measured = {name: time_call(cases[name]) for name in ((a, b) if r % 2 == 0 else (b, a))}
            for name, value in measured.items():
                times[name].append(value)
            ratios[(a, b)].append(measured[a] / measured[b])
    return times, ratios


def grouped(cases: Mapping[Any, Callable[[], Any]], groups, repeats: int, warmup: int = 1):
    """Time ``groups`` of cases back to back and take ratios within each group.

    ``groups`` is a list of ``(members, pairs)``: each repeat runs every group once, in
    :func:`rotated` order, its members in order on even repeats and reversed on odd ones, and
    records ``seconds(a) / seconds(b)`` for each pair ``(a, b)`` of its members (the
    generalisation of :func:`paired` to a case beside several references: one run of each).
    Returns ``(times, ratios)`` as :func:`paired` does.
    """
    groups = [(tuple(members), list(pairs)) for members, pairs in groups]
    for _ in range(warmup):
        for name in cases:
            cases[name]()
    times: dict[Any, list[float]] = {name: [] for name in cases}
    ratios: dict[tuple, list[float]] = {pair: [] for _, pairs in groups for pair in pairs}
    for r, order in rotated(groups, repeats):
        for members, pairs in order:
            measured = {name: time_call(cases[name])
                        for name in (members if r % 2 == 0 else members[::-1])}
            for name, value in measured.items():
                times[name].append(value)
            for a, b in pairs:
                ratios[(a, b)].append(measured[a] / measured[b])
    return times, ratios


def median(values) -> float:
    """Median of a non-empty sequence of floats."""
    return float(statistics.median(values))


def spread(values) -> float:
    """Relative half-range of the middle half: (q3 - q1) / (2 * median); 0 for < 2 values."""
    values = sorted(values)
    if len(values) < 2:
        return 0.0
    q1, _, q3 = statistics.quantiles(values, n=4, method="inclusive")
    mid = statistics.median(values)
    return float((q3 - q1) / (2 * mid)) if mid > 0 else math.nan


def timing(values) -> dict[str, float]:
    """The columns every timed row has: repeats, median seconds, fastest, spread."""
    return {"repeats": len(values), "seconds": median(values),
            "seconds_min": float(min(values)), "spread": spread(values)}


def layout_order(names) -> list[str]:
    """Layout names in registration order, then any others by name."""
    order = samplers.registry.registered()
    names = [n for n in dict.fromkeys(names) if isinstance(n, str)]
    return sorted(names, key=lambda n: (order.index(n) if n in order else len(order), n))


def load_average() -> list[float] | None:
    """The 1, 5 and 15 minute load averages (None where the system has none)."""
    try:
        return list(os.getloadavg())
    except OSError:
        return None


def cpu_model() -> str | None:
    """The processor's model name from ``/proc/cpuinfo`` (None where unreadable)."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return None
