"""The bench's settings (``configs/bench.yaml``): a small pydantic model, unknown keys refused.

Every section has defaults equal to the committed ``configs/bench.yaml``, so the bench runs
without a file too. :func:`quick` shrinks a config to smoke-test sizes.
"""

from __future__ import annotations

from pathlib import Path
from typing import Literal

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from ..core.errors import ConfigError
from ..core.strict_yaml import read_yaml
from .growth import FLAG_MARGIN

ALL = "all"
#: in the order they run (memory first, while this process is small: see bench.memory)
PARTS = ("memory", "streaming", "throughput", "point_cost", "growth", "precision",
         "efficiency", "discrepancy", "families")


#: layouts that "all" leaves out: their cost is an acceptance loop, far from the engine's
#: per-point cost, and is measured in its own row (:mod:`stratbench.bench.families`)
OWN_ROWS = ("poisson_disk",)


def _layout_names() -> list[str]:
    from .. import samplers

    return samplers.buildable()


def _check_layouts(value):
    if value == ALL:
        return [name for name in _layout_names() if name not in OWN_ROWS]
    names = _layout_names()
    for name in value:
        if name not in names:
            raise ValueError(f"unknown layout {name!r}; valid: {', '.join(names)}")
    if len(set(value)) != len(value):
        raise ValueError("layouts must not repeat")
    return list(value)


def _fit_points(values: list[int]) -> list[int]:
    """Distinct positive values, at least 3 (a power-law fit has 2 parameters), sorted."""
    if len(values) < 3 or any(v < 1 for v in values):
        raise ValueError("needs at least 3 positive values (a fit has 2 parameters)")
    return sorted(set(values))


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, validate_default=True)

    @field_validator("layouts", "accuracy_layouts", check_fields=False)
    @classmethod
    def _layouts(cls, value):
        return _check_layouts(value)


#: layout variants the throughput table times beside every registered layout's default
DEFAULT_VARIANTS = {
    "sobol_none": {"name": "sobol", "scramble": "none"},
    "sobol_shift": {"name": "sobol", "scramble": "shift"},
    "sobol_owen": {"name": "sobol", "scramble": "owen"},
    "sobol_fast_owen": {"name": "sobol", "scramble": "fast_owen"},
    "halton_owen": {"name": "halton", "scramble": "owen"},
}


def _check_variants(value: dict) -> dict:
    """Each variant names a registered layout and parameters it accepts."""
    from .. import samplers

    names = _layout_names()
    for label, entry in value.items():
        if not isinstance(entry, dict) or "name" not in entry:
            raise ValueError(f"variant {label!r} must be a mapping with a layout 'name'")
        if entry["name"] not in names:
            raise ValueError(f"variant {label!r}: unknown layout {entry['name']!r}; "
                             f"valid: {', '.join(names)}")
        if label in names:
            raise ValueError(f"variant label {label!r} is a layout name; pick another label")
        params = {k: v for k, v in entry.items() if k != "name"}
        try:
            samplers.get(entry["name"], **params)
        except (TypeError, ValueError) as exc:
            raise ValueError(f"variant {label!r}: {exc}") from None
    return dict(value)


class Throughput(_Section):
    """Engine throughput on f = prod cos x against torch.rand, naive torch, numpy and scipy."""

    dim: int = Field(4, gt=0)
    n: int = Field(4096, gt=0)
    trials: int = Field(256, gt=0)
    repeats: int = Field(21, gt=0)
    warmup: int = Field(1, ge=0)
    layouts: list[str] | Literal["all"] = ALL
    #: label -> {name: layout, parameters...}: variants timed beside the layouts' defaults
    variants: dict[str, dict] = DEFAULT_VARIANTS
    scipy: bool = True
    #: torch.quasirandom.SobolEngine(scramble=True) looped over the trials
    torch_sobol: bool = True
    #: many tiny trials: sobol against independent at tiny_trials x tiny_n (dim as above)
    tiny_trials: int = Field(100000, gt=0)
    tiny_n: int = Field(16, gt=0)
    tiny_repeats: int = Field(5, gt=0)

    _variants = field_validator("variants")(classmethod(lambda cls, v: _check_variants(v)))



class Growth(_Section):
    """Cost against n (constant points per call), trials and dim; power-law exponents."""

    layouts: list[str] | Literal["all"] = ALL
    repeats: int = Field(3, gt=0)
    dim: int = Field(4, gt=0)
    ns: list[int] = [2**k for k in range(10, 17)]
    points_per_call: int = Field(2**19, gt=0)
    n: int = Field(4096, gt=0)
    trials: list[int] = [32, 64, 128, 256, 512]
    dims: list[int] = [1, 2, 3, 4, 6, 8]
    dim_trials: int = Field(128, gt=0)
    #: an exponent is flagged when its CI's lower bound exceeds the expected one by this
    flag_margin: float = Field(FLAG_MARGIN, gt=0)


    _fit_points = field_validator("ns", "trials", "dims")(classmethod(lambda cls, v: _fit_points(v)))


class Precision(_Section):
    """float32 against float64: speed per layout, accuracy at a large n."""

    layouts: list[str] | Literal["all"] = ["independent", "jittered", "latin_hypercube", "sobol"]
    dim: int = Field(4, gt=0)
    n: int = Field(4096, gt=0)
    trials: int = Field(256, gt=0)
    repeats: int = Field(5, gt=0)
    accuracy_layouts: list[str] | Literal["all"] = ["independent", "jittered"]
    accuracy_n: int = Field(2**24, gt=0)
    accuracy_trials: int = Field(2, gt=0)
    accuracy_memory_budget: str = "3GiB"



class Memory(_Section):
    """Peak RSS of one big chunked run in a fresh subprocess."""

    enabled: bool = True
    layout: str = "independent"
    dim: int = Field(8, gt=0)
    n: int = Field(2**20, gt=0)
    trials: int = Field(1000, gt=0)
    limit_gib: float = Field(1.5, gt=0)
    timeout_s: float = Field(900, gt=0)

    @field_validator("layout")
    @classmethod
    def _layout(cls, value):
        return _check_layouts([value])[0]


class Streaming(_Section):
    """Any n in bounded memory: n = 2^30 per streaming layout in fresh subprocesses, and the
    thread scaling of one big trial."""

    enabled: bool = True
    layouts: list[str] | Literal["all"] = ["independent", "jittered", "grid", "padded",
                                           "correlated_multi_jittered", "latin_hypercube",
                                           "multi_jittered", "sobol", "pmj02", "halton",
                                           "kronecker", "lattice"]
    dim: int = Field(2, gt=0)
    #: points per trial, or a layout's largest admissible count below it (lattice: 2^20)
    n: int = Field(2**30, gt=0)
    trials: int = Field(2, gt=0)
    limit_gib: float = Field(1.0, gt=0)
    timeout_s: float = Field(3600, gt=0)
    scaling_layout: str = "independent"
    scaling_n: int = Field(2**26, gt=0)
    scaling_threads: int = Field(2, gt=1)
    scaling_repeats: int = Field(5, gt=0)

    @field_validator("scaling_layout")
    @classmethod
    def _scaling_layout(cls, value):
        return _check_layouts([value])[0]


class PointCost(_Section):
    """Nanoseconds per point per layout against n, beside the random-number bound."""

    layouts: list[str] | Literal["all"] = ALL
    dim: int = Field(2, gt=0)
    ns: list[int] = [2**12, 2**16, 2**20, 2**24]
    points_per_run: int = Field(2**22, gt=0)
    repeats: int = Field(3, gt=0)
    plot: bool = True


class ByDim(_Section):
    """Where stratification stops paying: jittered against independent by dim, matched time."""

    dims: list[int] = [1, 2, 3, 4, 5, 6, 7, 8]
    #: coordinates per trial (n * dim); n = coordinates / dim rounded to jittered's M^d
    coordinates: list[int] = [2**12, 2**14, 2**16, 2**18, 2**20]
    min_trials: int = Field(32, gt=1)
    max_trials: int = Field(1024, gt=1)
    #: runs cheaper than this many coordinates get more trials (up to max_trials)
    max_coordinates: int = Field(2**22, gt=0)
    times: list[float] = [1e-3, 1e-2]
    threshold: float = Field(1.05, gt=0)
    repeats: int = Field(2, gt=0)
    #: each point is timed over at least this many seconds per repeat (as in the sweeps)
    min_timing_seconds: float = Field(0.05, ge=0)

    @field_validator("dims")
    @classmethod
    def _dims(cls, value):
        if not value or any(v < 1 for v in value):
            raise ValueError("dims must be positive")
        return sorted(set(value))

    @field_validator("coordinates")
    @classmethod
    def _coordinates(cls, value):
        if len(value) < 3 or any(v < 1 for v in value):
            raise ValueError("needs at least 3 positive values")
        return sorted(set(value))

    @field_validator("times")
    @classmethod
    def _times(cls, value):
        if not value or any(not v > 0 for v in value):
            raise ValueError("times must be positive seconds per trial")
        return list(value)


class Efficiency(_Section):
    """Work-normalised efficiency from sweep rows, time to a target RMSE, and the by-dim claim."""

    integrand: str = "product_exp"
    layouts: list[str] | Literal["all"] = ALL
    dims: list[int] = [2, 4]
    ns: list[int] = [256, 1024, 4096, 16384, 65536]
    trials: int = Field(64, gt=1)
    repeats: int = Field(3, gt=0)
    #: each point is timed over at least this many seconds per repeat (more calls of the same
    #: size when one is shorter), so timer noise does not zigzag the curves at small n
    min_timing_seconds: float = Field(0.05, ge=0)
    #: target RMSE relative to |exact| for the time-to-target column
    target_relative_rmse: float = Field(1e-3, gt=0)
    plot: bool = True
    by_dim: ByDim = ByDim()


    _fit_points = field_validator("ns")(classmethod(lambda cls, v: _fit_points(v)))


class Discrepancy(_Section):
    """quality.discrepancy batched over trials against scipy.stats.qmc looped over them."""

    n: int = Field(4096, gt=0)
    dim: int = Field(4, gt=0)
    trials: int = Field(8, gt=0)
    repeats: int = Field(5, gt=0)
    warmup: int = Field(1, ge=0)
    kinds: list[Literal["l2_star", "centered", "wrap_around", "mixture"]] = [
        "l2_star", "centered", "wrap_around", "mixture"]


class Families(_Section):
    """Layouts whose cost is not the engine's per-point cost: the lattice's fast CBC
    construction, and Poisson disk sets against scipy.stats.qmc.PoissonDisk."""

    cbc_log2_n: int = Field(20, gt=0, le=30)
    cbc_dims: int = Field(32, gt=0)
    cbc_repeats: int = Field(3, gt=0)
    poisson_n: int = Field(1024, gt=0)
    poisson_dim: int = Field(2, gt=0, le=4)
    poisson_radius: float = Field(0.75, gt=0, le=1)
    poisson_sets: int = Field(4, gt=0)
    poisson_repeats: int = Field(3, gt=0)
    acceptance_ns: list[int] = [64, 256, 1024, 4096]


class Targets(_Section):
    """The bench targets: ratios of seconds (lower is faster) unless named otherwise."""

    independent_vs_naive: float = 0.8
    independent_vs_raw_rand: float = 1.1
    layout_vs_independent: dict[str, float] = {
        "jittered": 1.2, "latin_hypercube": 1.5, "multi_jittered": 2.0,
        "correlated_multi_jittered": 1.5, "padded": 2.0, "sobol": 1.0,
        "lattice": 1.0, "kronecker": 1.0, "orthogonal_array": 2.0, "halton": 2.0,
        "pmj02": 3.0,
    }
    #: throughput variant label -> limit on its seconds / engine independent
    variant_vs_independent: dict[str, float] = {
        "sobol_none": 1.0, "sobol_shift": 1.0, "sobol_owen": 3.0, "sobol_fast_owen": 1.5,
    }
    #: many tiny trials: engine sobol / engine independent
    tiny_sobol_vs_independent: float = 2.0
    #: engine layout seconds / scipy.stats.qmc (or numpy) counterpart seconds
    vs_peer: float = 0.5
    float32_speedup: float = 1.4
    #: for tables written before float32 drew its own uniforms (then judged by z)
    float32_relative_difference: float = 1e-6
    #: quality.discrepancy seconds per set / scipy.stats.qmc.discrepancy's: 10x faster
    discrepancy_vs_scipy: float = 0.1
    one_trial_thread_speedup: float = 1.7
    #: seconds of one uncached fast CBC construction at the families part's size
    cbc_seconds: float = 10.0

    @field_validator("layout_vs_independent")
    @classmethod
    def _names(cls, value):
        _check_layouts(list(value))
        return dict(value)


class BenchConfig(_Section):
    """All of ``configs/bench.yaml``."""

    seed: int = Field(0, ge=0)
    #: torch intra-op threads (and engine workers); null keeps torch's default
    threads: int | None = Field(None, gt=0)
    throughput: Throughput = Throughput()
    growth: Growth = Growth()
    precision: Precision = Precision()
    memory: Memory = Memory()
    streaming: Streaming = Streaming()
    point_cost: PointCost = PointCost()
    efficiency: Efficiency = Efficiency()
    discrepancy: Discrepancy = Discrepancy()
    families: Families = Families()
    targets: Targets = Targets()


def _location(error: dict) -> str:
    parts = []
    for item in error.get("loc", ()):
        if isinstance(item, int):
            parts[-1] = f"{parts[-1]}[{item}]" if parts else f"[{item}]"
        else:
            parts.append(str(item))
    return ".".join(parts) or "<root>"


def validate(data: dict | None) -> BenchConfig:
    """A :class:`BenchConfig` from a plain mapping; raises ConfigError naming the key."""
    if data is None:
        data = {}
    if not isinstance(data, dict):
        raise ConfigError([("", f"bench config must be a mapping, got {type(data).__name__}")])
    try:
        return BenchConfig.model_validate(data)
    except ValidationError as exc:
        raise ConfigError([(_location(e), e["msg"]) for e in exc.errors()]) from None


def load(path: str | Path | None = None) -> BenchConfig:
    """Load and validate a bench config with the strict YAML loader (duplicate keys are
    errors); None gives the defaults."""
    if path is None:
        return BenchConfig()
    return validate(read_yaml(path))


def default_path() -> Path | None:
    """``configs/bench.yaml`` in the working directory, else next to the package, else None."""
    for candidate in (Path("configs") / "bench.yaml",
                      Path(__file__).resolve().parents[2] / "configs" / "bench.yaml"):
        if candidate.is_file():
            return candidate
    return None


def quick(config: BenchConfig) -> BenchConfig:
    """Smoke-test sizes: every part runs in seconds (numbers are not meaningful)."""
    return config.model_copy(update={
        "throughput": config.throughput.model_copy(
            update={"n": 256, "trials": 8, "repeats": 2, "warmup": 0, "tiny_trials": 64,
                    "tiny_repeats": 1}),
        "growth": config.growth.model_copy(update={
            "repeats": 1, "ns": [64, 128, 256], "points_per_call": 2**12, "n": 64,
            "trials": [4, 8, 16], "dims": [1, 2, 4], "dim_trials": 8}),
        "precision": config.precision.model_copy(update={
            "n": 256, "trials": 8, "repeats": 2, "accuracy_n": 2**12, "accuracy_trials": 2}),
        "memory": config.memory.model_copy(update={"n": 2**10, "trials": 16, "dim": 4}),
        "discrepancy": config.discrepancy.model_copy(
            update={"n": 128, "trials": 2, "repeats": 1, "warmup": 0}),
        "families": config.families.model_copy(update={
            "cbc_log2_n": 8, "cbc_dims": 4, "cbc_repeats": 1, "poisson_n": 64, "poisson_sets": 2,
            "poisson_repeats": 1, "acceptance_ns": [16, 64]}),
        "streaming": config.streaming.model_copy(update={
            "n": 2**12, "scaling_n": 2**12, "scaling_repeats": 1}),
        "point_cost": config.point_cost.model_copy(update={
            "ns": [2**6, 2**8], "points_per_run": 2**10, "repeats": 1}),
        "efficiency": config.efficiency.model_copy(update={
            "dims": [2], "ns": [16, 64, 256], "trials": 8, "repeats": 1,
            "min_timing_seconds": 0.002,
            "by_dim": config.efficiency.by_dim.model_copy(update={
                "dims": [1, 2, 3], "coordinates": [256, 4096, 65536], "min_trials": 8,
                "max_trials": 16, "max_coordinates": 2**14, "repeats": 1,
                "min_timing_seconds": 0.002})}),
    })
