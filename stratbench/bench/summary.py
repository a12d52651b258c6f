"""Every bench part (:data:`PARTS`) and ``report.md``: the manifest's header, every part's
targets with their measured figures and pass/miss, and every part's section, all computed
from a bench folder's stored files (:func:`write_report`).
"""

from __future__ import annotations

import json
from pathlib import Path

import pandas as pd

from ..core.files import atomic_write_text, read_table
from ..experiment.store import MANIFEST, REPORT
from ..report.formatting import fmt, frame_table
from . import (cluster, discrepancy_speed, efficiency, families, generation, growth, memory,
               point_cost, precision, set_cost, startup, throughput, tolerance)
from .settings import load as load_config

#: part name -> :class:`~stratbench.bench.part.Part`, in the order of ``report.md``
PARTS = {part.name: part for part in (
    throughput.PART, generation.PART, growth.PART, precision.PART, memory.MEMORY,
    memory.STREAMING, point_cost.PART, efficiency.PART, discrepancy_speed.PART, families.PART,
    tolerance.PART, set_cost.PART, startup.PART, cluster.PART)}
#: the manifest's fields shown in the header, in order
HEADER = ("date", "torch", "numpy", "scipy", "python", "torch_threads", "cpu_count", "cpu",
          "machine", "device", "device_name", "git_commit", "git_dirty", "load_start",
          "load_end", "wall_seconds")
RESULT = {True: "pass", False: "**miss**", None: "not measured"}


def load(out_dir: str | Path) -> dict:
    """The manifest and every part's file present in a bench folder.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        The bench folder.

    Returns
    -------
    dict
        File name -> DataFrame (``.csv``), dict (``.json``) or path (``.png``).
    """
    stored = {}
    for name in (MANIFEST, *(name for part in PARTS.values() for name in part.files)):
        path = Path(out_dir) / name
        if path.exists():
            stored[name] = read_table(path) if name.endswith(".csv") else path \
                if name.endswith(".png") else json.loads(path.read_text(encoding="utf-8"))
    return stored


def _header(manifest: dict) -> list[str]:
    lines = ["# stratbench bench: speed against error", ""]
    for key in (key for key in HEADER if manifest.get(key) is not None):
        value = manifest[key]
        value = ", ".join(f"{v:.2f}" for v in value) if isinstance(value, list) else \
            f"{value:.1f}" if isinstance(value, float) else value
        lines.append(f"- {key.replace('_', ' ')}: {value}")
    if manifest.get("parts"):
        lines.append("- parts: " + "; ".join(f"{k} ({v['seconds']:.0f} s, {v['date']})"
                                               for k, v in manifest["parts"].items()))
    return lines + ["", "A shared, noisy machine: throughput and float32 ratios are medians of "
                    "back-to-back pairs, growth and efficiency use medians of interleaved "
                    "repeats; compare ratios measured in the same run, not absolute times (the "
                    "load average above says how busy the machine was).", ""]


def build_report(stored: dict) -> str:
    """The markdown of ``report.md``.

    Parameters
    ----------
    stored : dict
        A bench folder's files, as :func:`load` returns them.

    Returns
    -------
    str
    """
    config = stored.get(MANIFEST, {}).get("config") or {}
    limits = load_config({"targets": config.get("targets", {})}).targets.model_dump()
    present = [part for part in PARTS.values() if any(name in stored for name in part.files)]
    checks = [check for part in present if part.targets for check in part.targets(stored, limits)]
    lines = _header(stored.get(MANIFEST, {}))
    if checks:
        lines += ["## Targets", "", frame_table(pd.DataFrame([{
            "target": c.target, "rule": c.rule, "result": RESULT[c.passed],
            "measured": fmt(c.measured) + (f" ({c.note})" if c.note else "")} for c in checks]),
            ["target", "rule", "measured", "result"]), ""]
    return "\n".join(lines + [line for part in present
                              for line in part.section(stored, config)]).rstrip() + "\n"


def write_report(out_dir: str | Path) -> Path:
    """Rebuild ``report.md`` in a bench folder from its stored files, atomically.

    Parameters
    ----------
    out_dir : str or pathlib.Path
        The bench folder.

    Returns
    -------
    pathlib.Path
    """
    path = Path(out_dir) / REPORT
    atomic_write_text(path, build_report(load(out_dir)))
    return path
