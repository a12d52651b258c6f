"""Helpers shared by the built-in warps: parameter validation and open-interval clamps."""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence

import torch

from ..errors import StratbenchTypeError, StratbenchValueError


def real_param(who: str, name: str, value) -> float:
    """``value`` as a finite Python float, else an error naming ``who``'s parameter ``name``."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise StratbenchTypeError(
            f"warp {who} parameter {name} must be a real number, got {value!r} "
            f"({type(value).__name__})"
        )
    value = float(value)
    if not math.isfinite(value):
        raise StratbenchValueError(f"warp {who} parameter {name} must be finite, got {value!r}")
    return value


def real_or_list_param(who: str, name: str, value) -> float | list[float]:
    """A finite float, or a non-empty list of finite floats (one per dimension)."""
    if isinstance(value, Sequence) and not isinstance(value, (str, bytes)):
        if len(value) == 0:
            raise StratbenchValueError(
                f"warp {who} parameter {name} must be a number or a non-empty list, got []"
            )
        return [real_param(who, f"{name}[{i}]", v) for i, v in enumerate(value)]
    return real_param(who, name, value)


def inner_radius(dtype: torch.dtype) -> float:
    """The largest radius a disk point is given, so that ``|x| < 1`` survives rounding."""
    return 1.0 - 4.0 * torch.finfo(dtype).eps


def batch_zeros(u: torch.Tensor, value: float = 0.0) -> torch.Tensor:
    """A constant of shape ``u.shape[:-1]`` with ``u``'s dtype and device."""
    return torch.full(u.shape[:-1], value, dtype=u.dtype, device=u.device)
