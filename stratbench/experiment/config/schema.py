"""The typed, frozen shape of an experiment config (pydantic v2, unknown keys forbidden).

This module checks structure only: keys, types, ranges. What the registries, the layouts'
admissible counts and the warps' codomains say about the values is checked by
:mod:`stratbench.experiment.config.checks`; :func:`stratbench.experiment.config.parse_config`
runs both and reports every problem at once.
"""

from __future__ import annotations

import math
from typing import Annotated, Any, ClassVar, Literal, Union

import numpy as np
from pydantic import (AfterValidator, BaseModel, BeforeValidator, ConfigDict, Discriminator,
                      Field, Strict, Tag, ValidationInfo, field_validator, model_validator)

from ...core.domains import DEFAULT_WARP
#: the technique of a config that names none (the plain estimate)
DEFAULT_TECHNIQUE = "plain"
from ...core.params import integral
from ...core.units import parse_bytes


def _integral(value: Any) -> Any:
    """Accept integer-valued floats (YAML ``1e6``) where an int is expected: the API's rule
    (:func:`stratbench.core.params.integral`)."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"must be a finite number, got {value}")
    return integral(value)


def _budget(value: Any) -> int | None:
    if value is None:
        return None
    try:
        return parse_bytes(value)
    except (TypeError, ValueError) as exc:  # pydantic reports ValueError only
        raise ValueError(str(exc)) from None


def _discrepancy_kind(value: str) -> str:
    from ...quality import check_kind

    try:
        return check_kind(value).name
    except (TypeError, ValueError) as exc:  # pydantic reports ValueError only
        raise ValueError(str(exc).removeprefix("discrepancy: parameter kind ")) from None


def _unique(values: tuple) -> tuple:
    repeated = sorted({v for v in values if values.count(v) > 1})
    if repeated:
        raise ValueError(f"repeated values {repeated}; list each once")
    return values


#: a positive int; integer-valued floats (``1e3``) are accepted, strings and bools are not
Count = Annotated[int, BeforeValidator(_integral), Strict(), Field(gt=0)]
Seed = Annotated[int, BeforeValidator(_integral), Strict(), Field(ge=0)]
Trials = Annotated[int, BeforeValidator(_integral), Strict(), Field(ge=2)]
#: largest sample count a config may ask for: 2^53, where float64 stops counting exactly (the
#: run's plan then refuses what does not fit the memory budget)
MAX_N = 2**53
SampleCount = Annotated[int, BeforeValidator(_integral), Strict(), Field(gt=0, le=MAX_N)]
Dims = Annotated[tuple[Count, ...], Field(min_length=1), AfterValidator(_unique)]
Name = Annotated[str, Strict(), Field(pattern=r"^[A-Za-z0-9][A-Za-z0-9_.-]*$", max_length=100)]
Label = Annotated[str, Strict(), Field(min_length=1)]
#: a discrepancy kind of :mod:`stratbench.quality` (unknown ones get a did-you-mean)
QualityKind = Annotated[str, Strict(), AfterValidator(_discrepancy_kind)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class NRange(_Strict):
    """A geometric range of sample counts, resolved per layout to admissible n.

    ``count`` values geometrically spaced from ``min`` to ``max`` (inclusive) are rounded to
    the layout's nearest admissible counts, then deduplicated (so a layout with sparse
    admissible n, e.g. jittered in high dimension, may get fewer than ``count``).

    Attributes
    ----------
    min, max : int
        The smallest and largest requested count (1 <= min <= max <= :data:`MAX_N`).
    count : int
        Geometrically spaced counts requested (1 to 1000).
    """

    min: SampleCount
    max: SampleCount
    count: Annotated[int, BeforeValidator(_integral), Strict(), Field(gt=0, le=1000)]

    @model_validator(mode="after")
    def _ordered(self) -> "NRange":
        if self.max < self.min:
            raise ValueError(f"max ({self.max}) must be >= min ({self.min})")
        return self

    def values(self) -> list[int]:
        """List the requested counts, before rounding to a layout.

        Returns
        -------
        list of int
            ``count`` values geometrically spaced from ``min`` to ``max``, rounded to ints,
            deduplicated and sorted; ``min`` and ``max`` are always included.

        Examples
        --------
        >>> from stratbench.experiment.config import NRange
        >>> NRange(min=16, max=1024, count=4).values()
        [16, 64, 256, 1024]
        """
        points = np.geomspace(self.min, self.max, self.count)
        return sorted({int(round(p)) for p in points} | {self.min, self.max})


def resolve_ns(spec: "tuple[int, ...] | NRange", sampler, dim: int,
               technique=None) -> list[tuple[int, int]]:
    """Resolve a sample-count spec to the counts one layout uses in one dimension.

    A range is rounded to the layout's admissible counts (the technique's, with one: an
    antithetic run needs n/2 admissible) and deduplicated; an explicit list is used as
    written (validation has checked it is admissible), duplicates dropped.

    Parameters
    ----------
    spec : tuple of int or NRange
        The ``ns`` spec for ``dim`` (:meth:`Experiment.ns_for`).
    sampler : Sampler
        The layout (its :meth:`~stratbench.samplers.Sampler.round_ns` rounds a range).
    dim : int
        Dimension of the unit cube.
    technique : Technique, optional
        The cell's technique (None or ``plain``: the layout's own counts).

    Returns
    -------
    list of (int, int)
        ``(requested, used)`` pairs, by increasing used n; equal for an explicit list.
    """
    if isinstance(spec, NRange):
        if technique is not None and technique.name != DEFAULT_TECHNIQUE:
            return technique.round_ns(spec.values(), sampler, dim)
        return sampler.round_ns(spec.values(), dim)
    return [(n, n) for n in sorted(set(spec))]


#: loc elements naming a union branch; dropped from key paths
UNION_TAGS = frozenset({"list", "range", "by_dim"})


def _ns_kind(value: Any) -> str | None:
    if isinstance(value, NRange):
        return "range"
    if isinstance(value, (list, tuple)):
        return "list"
    if isinstance(value, dict):
        if value and all(isinstance(k, int) and not isinstance(k, bool) for k in value):
            return "by_dim"
        return "range"
    return None


_NS_HELP = ("ns must be a list of sample counts, a range {min, max, count}, or a mapping "
            "from dim to either")

NList = Annotated[tuple[SampleCount, ...], Field(min_length=1), AfterValidator(_unique)]
NSpec = Annotated[
    Union[Annotated[NList, Tag("list")], Annotated[NRange, Tag("range")]],
    Discriminator(_ns_kind, custom_error_type="ns_type", custom_error_message=_NS_HELP),
]
NSpecByDim = Annotated[
    Union[
        Annotated[NList, Tag("list")],
        Annotated[NRange, Tag("range")],
        Annotated[dict[Count, NSpec], Tag("by_dim")],
    ],
    Discriminator(_ns_kind, custom_error_type="ns_type", custom_error_message=_NS_HELP),
]


class Entry(_Strict):
    """One registry entry: ``{name: ..., label: ..., <constructor parameters>...}``.

    A bare string ``"jittered"`` is short for ``{name: jittered}``. Every key other than the
    reserved ones is a constructor parameter, checked against the registry later.

    Attributes
    ----------
    name : str
        The registered name (of a layout, an integrand or a warp).
    label : str or None
        How tables and cells name the entry; None: by its name (see :attr:`key`).
    params : dict
        The constructor parameters: every key of the entry that is not reserved.
    """

    #: keys that are not constructor parameters
    reserved: ClassVar[tuple[str, ...]] = ("name", "label")

    name: Annotated[str, Strict(), Field(min_length=1)]
    label: Label | None = None
    params: dict[str, Any] = Field(default_factory=dict)

    @model_validator(mode="before")
    @classmethod
    def _split_params(cls, data: Any) -> Any:
        if isinstance(data, str):
            return {"name": data}
        if not isinstance(data, dict):
            return data
        own = {k: v for k, v in data.items() if k in cls.reserved}
        own["params"] = {k: v for k, v in data.items() if k not in cls.reserved}
        return own

    @property
    def key(self) -> str:
        """The label, or the name when no label is given: how cells and tables name it."""
        return self.label or self.name

    def as_yaml(self) -> dict[str, Any]:
        """Write the entry back as it appears in a config.

        Returns
        -------
        dict
            ``name``, ``label`` if any, then the parameters, in one flat mapping.
        """
        out: dict[str, Any] = {"name": self.name}
        if self.label:
            out["label"] = self.label
        out.update(self.params)
        return out




#: a two-sided confidence level, in the open interval (0, 1)
Level = Annotated[float, Strict(), Field(gt=0, lt=1)]
#: replicates per interval: at least 2 (an interval needs a spread)
Replicates = Annotated[int, BeforeValidator(_integral), Strict(), Field(ge=2)]


class CoverageSpec(_Strict):
    """How a config measures the coverage of replicate intervals (the ``coverage`` key).

    Each cell's trials are cut into blocks of R consecutive trials, for every R listed; each
    block's interval is scored against the exact value.

    Attributes
    ----------
    replicates : tuple of int
        The R to measure (each >= 2 and at most the config's ``trials``), e.g. ``[5, 10, 30]``.
    level : float
        Two-sided level of each interval, in (0, 1) (default 0.95).
    interval : {"t", "bootstrap_t"}
        Student's t (the default) or the bootstrap-t.
    """

    replicates: Annotated[tuple[Replicates, ...], Field(min_length=1), AfterValidator(_unique)]
    level: Level = 0.95
    interval: Literal["t", "bootstrap_t"] = "t"


class IntegrandEntry(Entry):
    """An integrand entry; ``dims`` and ``warps`` override the experiment's for this one.

    Attributes
    ----------
    name, label, params
        As for :class:`Entry`.
    dims : tuple of int or None
        The dimensions this integrand runs in (None: the experiment's ``dims``).
    warps : tuple of Entry or None
        The warps it runs with (None: the experiment's ``warps``).
    """

    reserved: ClassVar[tuple[str, ...]] = ("name", "label", "dims", "warps")

    dims: Dims | None = None
    warps: Annotated[tuple[Entry, ...], Field(min_length=1)] | None = None


class Experiment(_Strict):
    """A validated experiment: integrands x dims x layouts x warps x n, ``trials`` each.

    Built by :func:`stratbench.load_config`; the model itself checks structure only.

    Attributes
    ----------
    name : str
        The experiment's name (letters, digits, ``_ . -``; it names the result directory).
    description : str
        Free text for the report.
    plugins : tuple of str
        Plugin modules or files imported before the names are checked.
    seed : int
        The experiment seed (>= 0); each cell's seed derives from it and the cell's labels.
    trials : int
        Independent trials per cell (>= 2).
    dims : tuple of int or None
        Dimensions every integrand runs in, unless it gives its own.
    ns : tuple of int, NRange or dict
        Sample counts: a list, a range, or a mapping from dim to either.
    integrands, layouts, warps, techniques : tuple of Entry
        The registry entries crossed into cells (integrands are :class:`IntegrandEntry`);
        ``warps`` defaults to the domain's uniform warp, ``techniques`` to ``plain``.
    dtype : {"float64", "float32"}
        Floating-point type of the points and estimates.
    device : str
        The torch device, e.g. ``"cpu"``.
    memory_budget : int or None
        Bytes the engine may use (a config may write ``"2 GiB"``); None: the engine's default,
        which follows the machine's memory.
    threads : int or None
        Torch threads of the run (None: torch's default).
    quality : tuple of str
        Discrepancy kinds whose per-cell mean squared values join ``cells.csv``.
    confidence : float
        Two-sided level of each cell's Student-t interval of its mean (``ci_low``,
        ``ci_high``), in (0, 1); default 0.95.
    coverage : CoverageSpec or None
        The replicate counts whose interval coverage joins ``cells.csv`` (None: not measured).
    image : (int, int) or None
        ``[width, height]``: each cell's trials are the pixels of an image (trial t is pixel
        ``(t mod width, t div width)``; ``trials`` must be ``width * height``), and each cell
        stores its error image, spectrum and ``low_frequency_error``.
    """

    name: Name
    description: str = ""
    plugins: tuple[Annotated[str, Strict(), Field(min_length=1)], ...] = ()
    seed: Seed = 0
    trials: Trials
    dims: Dims | None = None
    ns: NSpecByDim
    integrands: Annotated[tuple[IntegrandEntry, ...], Field(min_length=1)]
    layouts: Annotated[tuple[Entry, ...], Field(min_length=1)]
    warps: Annotated[tuple[Entry, ...], Field(min_length=1)] = (Entry(name=DEFAULT_WARP),)
    techniques: Annotated[tuple[Entry, ...], Field(min_length=1)] = (Entry(name=DEFAULT_TECHNIQUE),)
    dtype: Literal["float64", "float32"] = "float64"
    device: Annotated[str, Strict(), Field(min_length=1)] = "cpu"
    #: bytes; None takes the engine's default (it follows the machine's memory)
    memory_budget: Annotated[int | None, BeforeValidator(_budget)] = None
    threads: Count | None = None
    #: discrepancy kinds whose per-cell mean squared values join cells.csv
    quality: Annotated[tuple[QualityKind, ...], AfterValidator(_unique)] = ()
    #: two-sided level of each cell's interval of its mean
    confidence: Level = 0.95
    #: replicate intervals whose coverage each cell measures
    coverage: CoverageSpec | None = None
    #: [width, height]: the trials are the pixels of an image
    image: tuple[Count, Count] | None = None

    @field_validator("image")
    @classmethod
    def _image_holds_the_trials(cls, image, info: ValidationInfo):
        trials = info.data.get("trials")
        if image is not None and trials is not None and image[0] * image[1] != trials:
            raise ValueError(f"an image of {image[0]} x {image[1]} pixels needs trials = "
                             f"{image[0] * image[1]} (one trial per pixel); got trials {trials}")
        return image

    def dims_of(self, integrand: IntegrandEntry) -> tuple[int, ...]:
        """Give the dimensions an integrand runs in.

        Parameters
        ----------
        integrand : IntegrandEntry
            One of the experiment's integrands.

        Returns
        -------
        tuple of int
            Its own ``dims``, else the experiment's, else empty.
        """
        return integrand.dims or self.dims or ()

    def warps_of(self, integrand: IntegrandEntry) -> tuple[Entry, ...]:
        """Give the warps an integrand runs with.

        Parameters
        ----------
        integrand : IntegrandEntry
            One of the experiment's integrands.

        Returns
        -------
        tuple of Entry
            Its own ``warps``, else the experiment's.
        """
        return integrand.warps or self.warps

    def ns_for(self, dim: int) -> tuple[int, ...] | NRange | None:
        """Give the sample-count spec of one dimension.

        Parameters
        ----------
        dim : int
            The dimension.

        Returns
        -------
        tuple of int, NRange or None
            The ``ns`` list or range for ``dim``; None if ``ns`` is a per-dim mapping without
            it.
        """
        return self.ns.get(dim) if isinstance(self.ns, dict) else self.ns

    def to_dict(self) -> dict[str, Any]:
        """Write the config back as plain data.

        Returns
        -------
        dict
            JSON-able data, entries written back in YAML form (:meth:`Entry.as_yaml`) and a
            per-dim ``ns`` keyed by int dims; parsing it gives an equal Experiment.
        """
        data = self.model_dump(mode="json")
        if isinstance(self.ns, dict):  # keep the dims as ints (JSON would make them strings)
            data["ns"] = {dim: data["ns"][str(dim)] for dim in self.ns}
        data["integrands"] = [
            {**i.as_yaml(), **({"dims": list(i.dims)} if i.dims else {}),
             **({"warps": [w.as_yaml() for w in i.warps]} if i.warps else {})}
            for i in self.integrands
        ]
        data["layouts"] = [e.as_yaml() for e in self.layouts]
        data["warps"] = [e.as_yaml() for e in self.warps]
        if self.techniques == (Entry(name=DEFAULT_TECHNIQUE),):
            data.pop("techniques")  # a config without techniques writes back as it was
        else:
            data["techniques"] = [e.as_yaml() for e in self.techniques]
        return data
