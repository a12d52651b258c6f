"""Full validation of config data: the schema's problems and the semantic checks', at once.

When the schema rejects part of a config, the semantic checks still run on every part that
parses on its own (each entry, each top-level value), so one mistake does not hide another.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

from pydantic import TypeAdapter, ValidationError

from ...core.errors import ConfigError
from ...core.plugins import PluginError, load_plugin
from .checks import Parts, check_parts
from .paths import Problem, from_pydantic, key_path
from .schema import (DEFAULT_TECHNIQUE, DEFAULT_WARP, UNION_TAGS, Count, CoverageSpec, Entry,
                     Experiment, IntegrandEntry, NRange)

#: loc elements that are not config keys
_SKIP = UNION_TAGS | {"params"}


def _keys_at(loc: list) -> list[str]:
    """Valid keys of the mapping at ``loc`` (top level, or an ns range)."""
    head = list(loc[:1])
    model = NRange if head == ["ns"] else CoverageSpec if head == ["coverage"] else Experiment
    return list(model.model_fields)


def _field(name: str, value: Any) -> Any:
    """``value`` validated as the Experiment field ``name``; raises ValidationError."""
    info = Experiment.model_fields[name]
    kind = Annotated[(info.annotation, *info.metadata)] if info.metadata else info.annotation
    return TypeAdapter(kind).validate_python(value)


def _entries(raw: Any, base: str, model) -> list[tuple[str, Any]]:
    """The items of the list ``raw`` that parse as ``model``, with their key paths."""
    if not isinstance(raw, (list, tuple)):
        return []
    adapter = TypeAdapter(model)
    parsed = []
    for i, item in enumerate(raw):
        try:
            parsed.append((key_path(base, i), adapter.validate_python(item)))
        except ValidationError:
            pass
    return parsed


def _parts(raw: dict, full: Experiment | None) -> Parts:
    """What the semantic checks can use: everything from ``full``, else each part that parses."""
    if full is not None:
        return Parts(
            dims=full.dims, ns=full.ns,
            integrands=[(key_path("integrands", i), e) for i, e in enumerate(full.integrands)],
            layouts=[(key_path("layouts", i), e) for i, e in enumerate(full.layouts)],
            warps=[(key_path("warps", i), e) for i, e in enumerate(full.warps)],
            techniques=[(key_path("techniques", i), e) for i, e in enumerate(full.techniques)],
            dtype=full.dtype, device=full.device, memory_budget=full.memory_budget,
        )
    parts = Parts(
        integrands=_entries(raw.get("integrands"), "integrands", IntegrandEntry),
        layouts=_entries(raw.get("layouts"), "layouts", Entry),
        warps=_entries(raw.get("warps", [DEFAULT_WARP]), "warps", Entry),
        techniques=_entries(raw.get("techniques", [DEFAULT_TECHNIQUE]), "techniques", Entry),
    )
    broken = set()
    for name in ("dims", "ns", "dtype", "device", "memory_budget"):
        try:
            value = raw[name] if name in raw else Experiment.model_fields[name].get_default()
            setattr(parts, name, _field(name, value))
        except (ValidationError, KeyError):
            setattr(parts, name, None)
            broken.add(name)
    if parts.dims is None and isinstance(raw.get("dims"), (list, tuple)):
        parts.dims = tuple(d for _, d in _entries(raw["dims"], "dims", Count)) or None
    parts.broken = frozenset(broken & set(raw))
    return parts


def _in_config_order(problems: list[Problem], raw: dict) -> list[Problem]:
    """Sort problems by the position of their top-level key in the config (stable)."""
    order = {key: i for i, key in enumerate(raw)}

    def rank(problem: Problem) -> int:
        head = problem[0].split(".")[0].split("[")[0]
        return order.get(head, len(order))

    return sorted(problems, key=rank)


def _load_plugins(specs: Any, base: Path | None = None) -> list[Problem]:
    """Import the config's plugins (so their layouts, integrands and warps are registered
    before the names are checked); a plugin that fails is a problem at ``plugins[i]``."""
    if not isinstance(specs, (list, tuple)):
        return []  # the schema reports the wrong type
    problems = []
    for i, spec in enumerate(specs):
        if isinstance(spec, str):
            try:
                load_plugin(spec, base=base)
            except PluginError as exc:
                problems.append((key_path("plugins", i), str(exc)))
    return problems


def _coverage_problems(full: Experiment | None) -> list[Problem]:
    """Each coverage R must fit the trials of a cell (one whole block at least)."""
    if full is None or full.coverage is None:
        return []
    return [(key_path("coverage.replicates", i),
             f"{r} replicates per interval exceed the {full.trials} trials of a cell; list R "
             f"<= trials (blocks per cell = trials // R)")
            for i, r in enumerate(full.coverage.replicates) if r > full.trials]


def parse_config(raw: Any, base: Path | None = None) -> Experiment:
    """Validate config data in full and build the Experiment.

    The config's plugins are imported first, so the names they register are known. Whether
    the cells fit the memory budget is not checked here but by
    :func:`stratbench.experiment.run.load_config`.

    Parameters
    ----------
    raw : mapping
        The config data, e.g. parsed YAML.
    base : pathlib.Path, optional
        The folder relative ``plugins:`` paths of files are found in (the config file's;
        default the current directory).

    Returns
    -------
    Experiment
        The typed, frozen config.

    Raises
    ------
    ConfigError
        Listing every problem found, each with its key path, in config order: a config that
        is not a mapping, plugins that fail to import, unknown keys, wrong types, non-finite
        numbers, non-positive counts, unknown names, bad parameters, an unavailable device,
        sample counts a layout does not admit, warps that do not map onto an integrand's
        domain, techniques whose parameters or sample counts do not fit.
    """
    if not isinstance(raw, dict):
        raise ConfigError([("", f"a config must be a mapping of keys to values, got "
                                f"{type(raw).__name__}")])
    problems: list[Problem] = _load_plugins(raw.get("plugins", ()), base)
    full = None
    try:
        full = Experiment.model_validate(raw)
    except ValidationError as exc:
        problems += from_pydantic(exc.errors(), _SKIP, _keys_at)
    problems += [p for p in check_parts(_parts(raw, full)) if p not in problems]
    problems += _coverage_problems(full)
    if problems:
        raise ConfigError(_in_config_order(problems, raw))
    return full
