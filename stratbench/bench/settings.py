"""The bench's settings. ``configs/bench.yaml`` holds every default, and its comments say what
each key does; a ``--config`` file or a mapping overrides any of them. This module declares
only each key's type and constraints (:data:`SECTIONS`: every key required, unknown keys
refused), with the experiment schema's count types (``1e6`` accepted, bools refused) and its
key paths with a did-you-mean in every :class:`~stratbench.core.errors.ConfigError`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Literal

from pydantic import (AfterValidator, BaseModel, BeforeValidator, ConfigDict, Field,
                      ValidationError, create_model)

from .. import samplers
from ..core.errors import ConfigError
from ..core.registry import did_you_mean
from ..core.strict_yaml import read_yaml
from ..experiment.config.paths import from_pydantic
from ..experiment.config.schema import Count, Seed, Trials

#: every default (a checkout's file: without it, a config must give every key)
SHIPPED = Path(__file__).resolve().parents[2] / "configs" / "bench.yaml"
#: in the order they run (memory first, while this process is small: see bench.memory)
PARTS = ("memory", "streaming", "throughput", "generation", "point_cost", "growth", "precision",
         "efficiency", "discrepancy", "families", "tolerance", "set_cost", "startup", "cluster")
#: run only when named in ``--parts``: minutes of Dask clusters, on a layouts run's cells; and
#: the start-up times (fresh interpreters, a minute or so of importing torch)
NAMED_ONLY = ("cluster", "startup")
#: layouts that "all" leaves out: their cost is an acceptance loop, far from the engine's
#: per-point cost, and is measured in its own row (:mod:`stratbench.bench.families`)
OWN_ROWS = ("poisson_disk", "sliced_ot", "gaussian_blue_noise")


def _layouts(value):
    names = samplers.buildable()
    if value == "all":
        return [name for name in names if name not in OWN_ROWS]
    if not isinstance(value, list):
        raise ValueError(f"must be 'all' or a list of layout names, got {value!r}")
    for name in value:
        if name not in names:
            raise ValueError(f"unknown layout {name!r}{did_you_mean(name, names)}; "
                             f"valid: {', '.join(names)}")
    if len(set(value)) != len(value):
        raise ValueError("layouts must not repeat")
    return value


def _at_least_3(values: list[int]) -> list[int]:
    if len(set(values)) < 3:
        raise ValueError("needs at least 3 distinct values (a power-law fit has 2 parameters)")
    return sorted(set(values))


def _variants(value: dict) -> dict:
    names = samplers.buildable()
    for label, entry in value.items():
        if not isinstance(entry, dict) or entry.get("name") not in names:
            raise ValueError(f"variant {label!r} must be a mapping with a layout 'name' of: "
                             f"{', '.join(names)}")
        if label in names:
            raise ValueError(f"variant label {label!r} is a layout name; pick another label")
        try:
            samplers.get(entry["name"], **{k: v for k, v in entry.items() if k != "name"})
        except (TypeError, ValueError) as exc:
            raise ValueError(f"variant {label!r}: {exc}") from None
    return value


#: "all" (every buildable layout but :data:`OWN_ROWS`) or a list of layout names
Layouts = Annotated[list[str], BeforeValidator(_layouts)]
Layout = Annotated[str, AfterValidator(lambda name: _layouts([name])[0])]
#: the x values of a power-law fit: at least 3 distinct positive counts, sorted
FitPoints = Annotated[list[Count], AfterValidator(_at_least_3)]
Positive = Annotated[float, Field(gt=0)]
Seconds = Annotated[float, Field(ge=0)]

#: section -> key -> type (a dict: a nested section); the defaults are in configs/bench.yaml
SECTIONS = {
    "throughput": dict(
        dim=Count, n=Count, trials=Count, repeats=Count, warmup=Seed, layouts=Layouts,
        variants=Annotated[dict[str, dict], AfterValidator(_variants)], scipy=bool,
        torch_sobol=bool, tiny_trials=Count, tiny_n=Count, tiny_repeats=Count),
    "generation": dict(
        dim=Count, n=Count, sets=Count, repeats=Count, runs=Count, layouts=Layouts,
        variants=Annotated[dict[str, dict], AfterValidator(_variants)],
        dtypes=Annotated[list[Literal["float64", "float32"]], Field(min_length=1)],
        scipy=bool, qmcpy=bool, torch_sobol=bool, nested_sets=Count,
        breakdown_layouts=list[str], breakdown_repeats=Count),
    "growth": dict(
        layouts=Layouts, repeats=Count, dim=Count, ns=FitPoints, points_per_call=Count, n=Count,
        trials=FitPoints, dims=FitPoints, dim_trials=Count, flag_margin=Positive),
    "precision": dict(
        layouts=Layouts, dim=Count, n=Count, trials=Count, repeats=Count,
        accuracy_layouts=Layouts, accuracy_n=Count, accuracy_trials=Count,
        accuracy_memory_budget=str),
    "memory": dict(enabled=bool, layout=Layout, dim=Count, n=Count, trials=Count,
                   limit_gib=Positive, timeout_s=Positive),
    "streaming": dict(
        enabled=bool, layouts=Layouts, dim=Count, n=Count, trials=Count, limit_gib=Positive,
        timeout_s=Positive, scaling_layout=Layout, scaling_n=Count, scaling_threads=Trials,
        scaling_repeats=Count),
    "point_cost": dict(layouts=Layouts, dim=Count, ns=list[Count], points_per_run=Count,
                       repeats=Count, plot=bool),
    "efficiency": dict(
        integrand=str, layouts=Layouts, dims=list[Count], ns=FitPoints, trials=Trials,
        repeats=Count, min_timing_seconds=Seconds, target_relative_rmse=Positive, plot=bool,
        by_dim=dict(dims=Annotated[list[Count], Field(min_length=1),
                                   AfterValidator(lambda v: sorted(set(v)))],
                    coordinates=FitPoints, min_trials=Trials, max_trials=Trials,
                    max_coordinates=Count, times=Annotated[list[Positive], Field(min_length=1)],
                    threshold=Positive, repeats=Count, min_timing_seconds=Seconds)),
    "discrepancy": dict(n=Count, dim=Count, trials=Count, repeats=Count, warmup=Seed,
                        kinds=list[Literal["l2_star", "centered", "wrap_around", "mixture"]]),
    "families": dict(
        cbc_log2_n=Annotated[Count, Field(le=30)], cbc_dims=Count, cbc_repeats=Count,
        poisson_n=Count, poisson_dim=Annotated[Count, Field(le=4)],
        poisson_radius=Annotated[float, Field(gt=0, le=1)], poisson_sets=Count,
        poisson_repeats=Count, acceptance_ns=list[Count]),
    "tolerance": dict(
        integrands=Annotated[list[str], Field(min_length=1)], dim=Count, layouts=Layouts,
        tolerances=Annotated[list[Positive], Field(min_length=1)], replicates=Trials,
        level=Annotated[float, Field(gt=0, lt=1)], runs=Count, max_n=Count),
    "set_cost": dict(layouts=list[str], dim=Count, ns=list[Count], trials=Count, repeats=Count),
    "cluster": dict(trials=Trials, repeats=Count, cells=str),
    "startup": dict(repeats=Count, warmup=Seed),
    "targets": dict(
        layout_vs_independent=Annotated[dict[str, float],
                                        AfterValidator(lambda v: _layouts(list(v)) and v)],
        variant_vs_independent=dict[str, float], generation_vs_write=dict[str, float],
        generation_vs_rng=dict[str, float], float32_generation_speedup=dict[str, float],
        **dict.fromkeys(("generation_vs_qmcpy", "nested_vs_qmcpy", "float32_not_slower"),
                        float),
        **dict.fromkeys((
            "independent_vs_naive", "independent_vs_raw_rand", "tiny_sobol_vs_independent",
            "vs_peer", "float32_speedup", "float32_relative_difference",
            "discrepancy_vs_scipy", "one_trial_thread_speedup", "cbc_seconds",
            "startup_help_seconds", "startup_list_seconds", "startup_import_over_torch"),
            float)),
}


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


def _model(name: str, fields: dict) -> type[BaseModel]:
    return create_model(name, __base__=_Section, **{
        key: (_model(key, kind) if isinstance(kind, dict) else kind, ...)
        for key, kind in fields.items()})


#: all of ``configs/bench.yaml``
FIELDS = {"seed": Seed, "threads": Count | None, **SECTIONS}
#: the validated config: ``config.throughput.n`` and so on
BenchConfig = _model("BenchConfig", FIELDS)


def _keys_at(loc) -> list[str]:
    """Valid keys of the section at ``loc`` (for the unknown-key messages)."""
    spec = FIELDS
    for key in loc:
        if not isinstance(spec.get(key), dict):
            break
        spec = spec[key]
    return list(spec)


def _merged(base: dict, update: dict, spec: dict = FIELDS) -> dict:
    """``base`` with the keys of ``update``; sections are merged key by key, values replaced."""
    out = dict(base)
    for key, value in update.items():
        section = isinstance(spec.get(key), dict) and isinstance(value, dict) and \
            isinstance(base.get(key), dict)
        out[key] = _merged(base[key], value, spec[key]) if section else value
    return out


def load(source: str | Path | dict | None = None) -> BenchConfig:
    """A validated bench config: :data:`SHIPPED` overridden by a YAML file or a mapping.

    Parameters
    ----------
    source : str, pathlib.Path, dict or None
        A YAML file (read strictly: duplicate keys are errors), its parsed mapping, or None
        for the defaults.

    Returns
    -------
    BenchConfig

    Raises
    ------
    ConfigError
        Naming every problem by its key path (``throughput.n``, ``efficiency.by_dim.dims``).
    """
    data = read_yaml(source) if isinstance(source, (str, Path)) else source
    if not isinstance(data, (dict, type(None))):
        raise ConfigError([("", f"bench config must be a mapping, got {type(data).__name__}")])
    try:
        return BenchConfig.model_validate(
            _merged(read_yaml(SHIPPED) if SHIPPED.is_file() else {}, data or {}))
    except ValidationError as exc:
        raise ConfigError(from_pydantic(exc.errors(), frozenset(), _keys_at)) from None


#: section -> sizes at which every part runs in seconds (numbers are not meaningful)
QUICK = {
    "throughput": {"dim": 2, "n": 256, "trials": 8, "repeats": 2, "warmup": 0, "tiny_trials": 64,
                   "tiny_repeats": 1},
    "generation": {"dim": 2, "n": 256, "sets": 4, "repeats": 1, "runs": 2, "nested_sets": 1,
                   "breakdown_repeats": 1},
    "growth": {"repeats": 1, "ns": [64, 128, 256], "points_per_call": 2**12, "n": 64,
               "trials": [4, 8, 16], "dims": [1, 2, 4], "dim_trials": 8},
    "precision": {"n": 256, "trials": 8, "repeats": 2, "accuracy_n": 2**12,
                  "accuracy_trials": 2},
    "memory": {"n": 2**10, "trials": 16, "dim": 4},
    "streaming": {"n": 2**12, "scaling_n": 2**12, "scaling_repeats": 1},
    "point_cost": {"ns": [2**6, 2**8], "points_per_run": 2**10, "repeats": 1},
    "efficiency": {"dims": [2], "ns": [16, 64, 256], "trials": 8, "repeats": 1,
                   "min_timing_seconds": 0.002,
                   "by_dim": {"dims": [1, 2, 3], "coordinates": [256, 4096, 65536],
                              "min_trials": 8, "max_trials": 16, "max_coordinates": 2**14,
                              "repeats": 1, "min_timing_seconds": 0.002}},
    "discrepancy": {"n": 128, "trials": 2, "repeats": 1, "warmup": 0},
    "families": {"cbc_log2_n": 8, "cbc_dims": 4, "cbc_repeats": 1, "poisson_n": 64,
                 "poisson_sets": 2, "poisson_repeats": 1, "acceptance_ns": [16, 64]},
    "tolerance": {"tolerances": [1e-2, 1e-3], "runs": 2, "max_n": 1024},
    "set_cost": {"ns": [64, 128], "repeats": 1},
    "cluster": {"trials": 8, "repeats": 1},
}


def quick(config: BenchConfig) -> BenchConfig:
    """``config`` at the :data:`QUICK` sizes: every part runs in seconds.

    Parameters
    ----------
    config : BenchConfig
        The config to shrink (its layouts, targets and other settings are kept).

    Returns
    -------
    BenchConfig
    """
    return BenchConfig.model_validate(_merged(config.model_dump(), QUICK))
