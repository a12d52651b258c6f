"""What the registries, the layouts and the warps say about a structurally valid config.

Every entry is constructed with its parameters (so a constructor's own ValueError or
TypeError becomes a problem at the entry's key path), every integrand x warp x dim is
paired with :func:`stratbench.warps.check_pairing` (a warp whose codomain is not the
integrand's domain), and every sample count is checked against every layout (an explicit ``ns``
list must be admissible; a range is rounded). The checks run on whatever parts of the config
parsed, so a structural error elsewhere does not hide them. Whether the cells fit the memory
budget is the run's plan (:mod:`stratbench.experiment.preflight`), not the config's.
"""

from __future__ import annotations

import copy
import math
import re
from dataclasses import dataclass, field
from typing import Any, Callable

import torch

from ... import integrands as _integrands
from ... import samplers as _samplers
from ... import techniques as _techniques
from ... import warps as _warps
from ...core.registry import Registry, did_you_mean
from .paths import Problem, key_path, shown
from .schema import DEFAULT_TECHNIQUE, DEFAULT_WARP, Entry, IntegrandEntry, NRange, resolve_ns


@dataclass
class Parts:
    """The parts of a config that parsed (None, or a missing entry, where one did not).

    Attributes
    ----------
    dims : tuple of int or None
        The top-level ``dims``.
    ns : tuple of int, NRange, dict or None
        The ``ns`` spec.
    integrands : list of (str, IntegrandEntry)
        ``(key path, entry)`` of each integrand entry that parsed.
    layouts, warps, techniques : list of (str, Entry)
        The same for the layouts, the top-level warps and the techniques.
    dtype : str or None
        ``"float64"`` or ``"float32"``.
    device : str or None
        The torch device.
    memory_budget : int or None
        The memory budget in bytes (not checked here: see
        :mod:`stratbench.experiment.preflight`).
    broken : frozenset of str
        Top-level keys present in the config that did not parse.
    """

    dims: tuple[int, ...] | None = None
    ns: Any = None
    integrands: list[tuple[str, IntegrandEntry]] = field(default_factory=list)
    layouts: list[tuple[str, Entry]] = field(default_factory=list)
    warps: list[tuple[str, Entry]] = field(default_factory=list)
    techniques: list[tuple[str, Entry]] = field(default_factory=list)
    dtype: str | None = "float64"
    device: str | None = "cpu"
    memory_budget: int | None = None
    #: top-level keys present in the config that did not parse
    broken: frozenset[str] = frozenset()


class _Collector:
    """Problems in the order found, each reported once."""

    def __init__(self):
        self.items: list[Problem] = []

    def add(self, path: str, message: str) -> None:
        if (path, message) not in self.items:
            self.items.append((path, message))


def _non_finite(value: Any) -> bool:
    if isinstance(value, float):
        return not math.isfinite(value)
    if isinstance(value, (list, tuple)):
        return any(_non_finite(v) for v in value)
    if isinstance(value, dict):
        return any(_non_finite(v) for v in value.values())
    return False


def _blame(path: str, params: dict, message: str, dim_path: str | None = None) -> str:
    """The key path a constructor's error message points at: the one parameter it names,
    else the dims (when it talks about dim), else the entry itself.
    """
    named = [p for p in params if re.search(rf"\b{re.escape(p)}\b", message)]
    if len(named) == 1:
        return key_path(path, named[0])
    if dim_path and re.search(r"\bdim\b", message):
        return dim_path
    return path


def _entry_ok(registry: Registry, entry: Entry, path: str, out: _Collector,
              hidden: tuple[str, ...] = ()) -> bool:
    """Check the name and the parameter names and values of ``entry``; False if any fail."""
    try:
        registry.lookup(entry.name)
    except (TypeError, ValueError) as exc:
        out.add(key_path(path, "name"), str(exc))
        return False
    accepted = [p for p in registry.parameters(entry.name) if p not in hidden]
    ok = True
    for key, value in entry.params.items():
        if key not in accepted:
            reserved = [r for r in type(entry).reserved if r != "name"]
            hint = did_you_mean(key, accepted + reserved)
            valid = ", ".join(accepted + reserved) or "none"
            extra = "; the dimensions are set by 'dims'" if key in hidden else ""
            out.add(key_path(path, key),
                    f"{registry.kind} {entry.name!r} has no parameter {key!r}{hint}; valid: "
                    f"{valid}{extra}")
            ok = False
        elif _non_finite(value):
            out.add(key_path(path, key), f"must be finite, got {shown(value)}")
            ok = False
    return ok


def _construct(make: Callable[[], Any], entry: Entry, path: str, out: _Collector,
               dim_path: str | None = None, context: str = "") -> Any:
    try:
        return make()
    except (TypeError, ValueError) as exc:
        out.add(_blame(path, entry.params, str(exc), dim_path), f"{exc}{context}")
        return None


def _unique_labels(entries: list[tuple[str, Entry]], out: _Collector) -> None:
    first: dict[str, str] = {}
    for path, entry in entries:
        if entry.key in first:
            out.add(key_path(path, "label") if entry.label else path,
                    f"{entry.key!r} is already used by {first[entry.key]}; give each entry a "
                    f"distinct label")
        else:
            first[entry.key] = path


def _build_warps(entries: list[tuple[str, Entry]], out: _Collector) -> dict[str, Any]:
    """path -> Warp (None for the domain default); invalid entries are left out."""
    built = {}
    _unique_labels(entries, out)
    for path, entry in entries:
        if entry.name == DEFAULT_WARP and not entry.params:
            built[path] = None
        elif entry.name == DEFAULT_WARP:
            out.add(path, f"warp {DEFAULT_WARP!r} takes no parameters; got {sorted(entry.params)}")
        elif _entry_ok(_warps.registry, entry, path, out):
            warp = _construct(lambda e=entry: _warps.get(e.name, **e.params), entry, path, out)
            if warp is not None:
                built[path] = warp
    return built


def _device(device: str, out: _Collector) -> None:
    try:
        kind = torch.device(device).type
    except (RuntimeError, TypeError, ValueError) as exc:
        out.add("device", f"not a torch device: {exc} (got {device!r}; e.g. 'cpu', 'cuda')")
        return
    available = {"cpu": True, "cuda": torch.cuda.is_available(),
                 "mps": getattr(torch.backends, "mps", None) is not None
                 and torch.backends.mps.is_available()}
    if not available.get(kind, False):
        out.add("device", f"device {device!r} is not available on this machine; use 'cpu'")


def _ns_items(spec, base: str, dim: int, sampler, technique=None) -> list[tuple[str, int, int]]:
    """``(path, requested, used)`` for the sample counts of one layout (and technique) in
    ``dim``."""
    if isinstance(spec, NRange):
        return [(key_path(base, "max"), req, used)
                for req, used in resolve_ns(spec, sampler, dim, technique)]
    return [(key_path(base, k), n, n) for k, n in enumerate(spec)]


def _check_layouts(parts: Parts, out: _Collector) -> dict[str, tuple[Entry, Any]]:
    """Construct every layout: path -> (entry, Sampler) of those that are valid."""
    layouts = {}
    _unique_labels(parts.layouts, out)
    for path, entry in parts.layouts:
        if _entry_ok(_samplers.registry, entry, path, out):
            sampler = _construct(lambda e=entry: _samplers.get(e.name, **e.params), entry,
                                 path, out)
            if sampler is not None:
                layouts[path] = (entry, sampler)
    return layouts


def _check_integrands(parts: Parts, out: _Collector) -> tuple[list[tuple[int, Any]], set[int]]:
    """Construct every integrand in each of its dims and resolve it with each of its warps.

    Returns the ``(dim, Integrand)`` pairs built and every dim some integrand runs in.
    """
    global_warps = _build_warps(parts.warps, out)
    _unique_labels(parts.integrands, out)
    built, used_dims = [], set()
    for path, entry in parts.integrands:
        dims = entry.dims or parts.dims
        used_dims.update(dims or ())
        ok = _entry_ok(_integrands.registry, entry, path, out, hidden=("dim",))
        if not dims and "dims" not in parts.broken:
            out.add(key_path(path, "dims"),
                    "no dimensions: set the top-level 'dims' or this entry's 'dims'")
        if not (ok and dims):
            continue
        if entry.warps:
            warps = [(key_path(path, "warps", j), w) for j, w in enumerate(entry.warps)]
            built_warps = _build_warps(warps, out)
        else:
            built_warps = global_warps
        dim_path = key_path(path, "dims")
        source = "" if entry.dims else " of the top-level dims; give this entry its own dims"
        made, failed = {}, {}
        for dim in dims:
            try:
                made[dim] = _integrands.get(entry.name, dim=dim, **entry.params)
            except (TypeError, ValueError) as exc:
                failed[dim] = exc
        for dim, exc in failed.items():
            # the dim is the fix only where the entry builds in some dims, or its message
            # talks about the dim; an error in every dim alike is reported once, plainly
            about_dim = made or _blame(path, entry.params, str(exc), dim_path) == dim_path
            context = f" (in dim {dim}{source})" if about_dim else ""
            out.add(_blame(path, entry.params, str(exc), dim_path), f"{exc}{context}")
        for dim, f in made.items():
            built.append((dim, f))
            for wpath, warp in built_warps.items():
                try:
                    _warps.check_pairing(f, warp or _warps.get(f.domain.default_warp), dim)
                except (TypeError, ValueError) as exc:
                    out.add(wpath, f"{exc} (integrand {entry.key}, dim {dim})")
    return built, used_dims


def _check_techniques(parts: Parts, out: _Collector) -> dict[str, Any]:
    """Construct every technique: path -> Technique of those that are valid."""
    built = {}
    _unique_labels(parts.techniques, out)
    for path, entry in parts.techniques:
        if _entry_ok(_techniques.registry, entry, path, out):
            technique = _construct(lambda e=entry: _techniques.get(e.name, **e.params), entry,
                                   path, out)
            if technique is not None:
                built[path] = technique
    return built


def _check_bindings(techniques: dict, integrands: list, out: _Collector) -> None:
    """Every technique with every integrand in each dim: its controls and warps fit."""
    for tpath, technique in techniques.items():
        for dim, f in integrands:
            try:
                copy.copy(technique).bind(f, _warps.get(f.domain.default_warp), dim)
            except (TypeError, ValueError) as exc:
                out.add(tpath, f"{exc} (integrand {f.name}, dim {dim})")


def _check_counts(parts: Parts, layouts: dict, dims: set[int], out: _Collector,
                  techniques: dict | None = None) -> None:
    """Every layout x dim x n (x technique): the layout supports the dim and n is admissible."""
    techniques = techniques or {None: None}
    for dim in sorted(dims):
        spec = parts.ns.get(dim) if isinstance(parts.ns, dict) else parts.ns
        base = key_path("ns", dim) if isinstance(parts.ns, dict) else "ns"
        if spec is None:
            out.add("ns", f"no sample counts for dim {dim}; the mapping covers dims "
                          f"{sorted(parts.ns)}")
            continue
        for lpath, (entry, sampler) in layouts.items():
            if sampler.max_dim is not None and dim > sampler.max_dim:
                out.add(lpath, f"{entry.name} supports dim <= {sampler.max_dim}; got dim {dim}")
                continue
            for tpath, technique in techniques.items():
                plain = technique is None or technique.name == DEFAULT_TECHNIQUE
                try:
                    items = _ns_items(spec, base, dim, sampler, None if plain else technique)
                except (TypeError, ValueError) as exc:
                    out.add(lpath if plain else tpath, f"{exc} (dim {dim})")
                    continue
                where = f"layout {entry.key} ({lpath}), dim {dim}" + \
                    ("" if plain else f", technique {tpath}")
                for npath, _, n in items:
                    try:
                        if plain:
                            sampler.check(n, dim)
                            part_counts = [(sampler, n, dim)]
                        else:
                            part_counts = [(p.layout, p.n, p.dim)
                                           for p in technique.parts(n, sampler, dim)]
                        if parts.dtype == "float32":
                            for layout, m, d in part_counts:
                                layout.check_dtype(m, d, "float32")
                    except (TypeError, ValueError) as exc:
                        out.add(npath, f"{exc}; {where}")


def check_parts(parts: Parts) -> list[Problem]:
    """Find every semantic problem of the parts of a config that parsed.

    The device must exist on this machine; every layout, integrand (in each of its dims),
    warp and technique is constructed; every integrand is paired with each of its warps and
    bound to each technique; every sample count is checked against every layout (and
    technique) in every dim that runs.

    Parameters
    ----------
    parts : Parts
        What parsed (see :func:`stratbench.experiment.config.parse_config`).

    Returns
    -------
    list of (str, str)
        ``(key path, message)`` of each problem, each once, in the order found.
    """
    out = _Collector()
    if parts.device is not None:
        _device(parts.device, out)
    layouts = _check_layouts(parts, out)
    techniques = _check_techniques(parts, out)
    built, dims = _check_integrands(parts, out)
    _check_bindings(techniques, built, out)
    if parts.ns is not None:
        _check_counts(parts, layouts, dims, out, techniques)
    return out.items
