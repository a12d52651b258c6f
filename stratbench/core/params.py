"""Parameter validation shared by the built-in layouts, integrands and warps.

Every helper takes the owner's registered name (``owner``) and the YAML name of the
parameter, and raises :class:`~stratbench.core.errors.StratbenchTypeError` for a value of the wrong
kind or :class:`~stratbench.core.errors.StratbenchValueError` for a wrong value, with a message that
names the integrand, the parameter, the value and what is valid.
"""

from __future__ import annotations

import functools
import math
import numbers
from collections.abc import Sequence

import torch

from .errors import StratbenchTypeError, StratbenchValueError


def _describe(low, high, low_open, high_open) -> str:
    parts = []
    if low is not None:
        parts.append(f"{'>' if low_open else '>='} {low:g}")
    if high is not None:
        parts.append(f"{'<' if high_open else '<='} {high:g}")
    return " and ".join(parts)


def real(
    value,
    name: str,
    owner: str,
    *,
    low: float | None = None,
    high: float | None = None,
    low_open: bool = False,
    high_open: bool = False,
) -> float:
    """Check a finite real number in the given range and return it as a Python float.

    Parameters
    ----------
    value : object
        The value supplied by the user.
    name : str
        The parameter's YAML name (e.g. ``"a[2]"``), used in messages.
    owner : str
        The registered name of the layout, integrand or warp, used in messages.
    low, high : float, optional
        Bounds of the valid range (None, the default: unbounded on that side).
    low_open, high_open : bool, default False
        Whether the bound itself is excluded.

    Returns
    -------
    float
        ``value`` as a float.

    Raises
    ------
    StratbenchTypeError
        If ``value`` is a bool or not a real number.
    StratbenchValueError
        If ``value`` is NaN, infinite or outside the range.
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        raise StratbenchTypeError(
            f"{owner}: parameter {name} must be a real number, got {value!r} "
            f"({type(value).__name__})"
        )
    number = float(value)
    if not math.isfinite(number):
        raise StratbenchValueError(f"{owner}: parameter {name} must be finite, got {value!r}")
    too_low = low is not None and (number <= low if low_open else number < low)
    too_high = high is not None and (number >= high if high_open else number > high)
    if too_low or too_high:
        raise StratbenchValueError(
            f"{owner}: parameter {name} must be {_describe(low, high, low_open, high_open)}, "
            f"got {value!r}"
        )
    return number


def integral(value):
    """Turn an integer-valued float into an int, leaving anything else unchanged.

    This is the one rule for counts in configs and in the Python API: YAML reads ``1e3`` as
    the float 1000.0, which counts as 1000.

    Parameters
    ----------
    value : object
        Any value.

    Returns
    -------
    object
        ``int(value)`` if ``value`` is a finite float with an integer value, else ``value``
        itself.
    """
    if isinstance(value, float) and math.isfinite(value) and value.is_integer():
        return int(value)
    return value


def count(value, name: str, owner: str | None = None, *, minimum: int = 1) -> int:
    """Check a count and return it as an int.

    Integer-valued floats (``1e3``) are accepted; bools, strings and other floats are not.

    Parameters
    ----------
    value : object
        The value supplied by the user.
    name : str
        The parameter's name, used in messages.
    owner : str, optional
        The registered name of the layout, integrand or warp, used in messages (None: the
        message names the parameter alone, as for a run's ``n`` or ``trials``).
    minimum : int, default 1
        The smallest valid count.

    Returns
    -------
    int
        ``value`` as an int.

    Raises
    ------
    StratbenchTypeError
        If ``value`` is not an integer (nor an integer-valued float), or is a bool.
    StratbenchValueError
        If ``value`` is below ``minimum``.

    Examples
    --------
    >>> count(1e3, "n")
    1000
    """
    where = f"{owner}: parameter {name}" if owner else name
    value = integral(value)
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        raise StratbenchTypeError(f"{where} must be an int, got {value!r}")
    if value < minimum:
        raise StratbenchValueError(f"{where} must be >= {minimum}, got {value}")
    return int(value)


def positive_int(value, name: str, owner: str) -> int:
    """Check a positive int parameter (:func:`count` with ``minimum=1``).

    Parameters
    ----------
    value : object
        The value supplied by the user.
    name : str
        The parameter's YAML name, used in messages.
    owner : str
        The registered name of the layout, integrand or warp, used in messages.

    Returns
    -------
    int
        ``value`` as an int >= 1.

    Raises
    ------
    StratbenchTypeError
        If ``value`` is not an integer (nor an integer-valued float), or is a bool.
    StratbenchValueError
        If ``value`` is below 1.
    """
    return count(value, name, owner)


#: dtype names accepted wherever a dtype is (YAML's ``dtype: float32`` and the Python API)
DTYPES = {"float64": torch.float64, "float32": torch.float32}


def dtype(value) -> torch.dtype:
    """Check a floating-point dtype given as a torch dtype or its name.

    Parameters
    ----------
    value : torch.dtype or str
        ``torch.float64`` or ``torch.float32``, or one of the names ``"float64"``,
        ``"float32"``, ``"torch.float64"``, ``"torch.float32"``.

    Returns
    -------
    torch.dtype
        ``torch.float64`` or ``torch.float32``.

    Raises
    ------
    StratbenchTypeError
        If ``value`` is any other dtype or value.
    """
    if isinstance(value, str):
        name = value.removeprefix("torch.")
        if name in DTYPES:
            return DTYPES[name]
    elif value in DTYPES.values():
        return value
    raise StratbenchTypeError(
        f"dtype must be torch.float64 or torch.float32 (or 'float64', 'float32'), got {value!r}")


def flag(value, name: str, owner: str) -> bool:
    """Check a bool parameter (YAML ``true``/``false``); no other value is accepted.

    Parameters
    ----------
    value : object
        The value supplied by the user.
    name : str
        The parameter's YAML name, used in messages.
    owner : str
        The registered name of the layout, integrand or warp, used in messages.

    Returns
    -------
    bool
        ``value`` itself.

    Raises
    ------
    StratbenchTypeError
        If ``value`` is not a bool (``0`` and ``1`` included).
    """
    if not isinstance(value, bool):
        raise StratbenchTypeError(f"{owner}: parameter {name} must be true or false, got {value!r}")
    return value


def choice(value, name: str, owner: str, options: tuple[str, ...]) -> str:
    """Check that a parameter is one of a fixed set of options.

    Parameters
    ----------
    value : object
        The value supplied by the user.
    name : str
        The parameter's YAML name, used in messages.
    owner : str
        The registered name of the layout, integrand or warp, used in messages.
    options : tuple of str
        The valid values.

    Returns
    -------
    str
        ``value`` itself.

    Raises
    ------
    StratbenchValueError
        If ``value`` is not in ``options``; the message suggests the closest option to a
        near-miss string.
    """
    if value not in options:
        from .registry import did_you_mean

        hint = did_you_mean(value, list(options)) if isinstance(value, str) else ""
        raise StratbenchValueError(
            f"{owner}: parameter {name} must be one of {', '.join(map(repr, options))}, "
            f"got {value!r}{hint}"
        )
    return value


def real_or_list(value, name: str, owner: str, **bounds) -> float | list[float]:
    """Check a finite number, or a non-empty list of them (one per dimension).

    Parameters
    ----------
    value : object
        The value supplied by the user: a real number, or a sequence (list, tuple, NumPy
        array, tensor) of them.
    name : str
        The parameter's YAML name, used in messages (an entry is named ``name[i]``).
    owner : str
        The registered name of the layout, integrand or warp, used in messages.
    **bounds
        ``low``, ``high``, ``low_open`` and ``high_open`` of :func:`real`, applied to every
        number.

    Returns
    -------
    float or list of float
        A float if ``value`` is a number, else a list of floats of the same length.

    Raises
    ------
    StratbenchTypeError
        If ``value`` is neither a number nor a sequence, or an entry is not a number.
    StratbenchValueError
        If the list is empty, or a number is not finite or out of bounds.
    """
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return real(value, name, owner, **bounds)
    items = _as_list(value, name, owner, "a number or a non-empty list of numbers")
    if not items:
        raise StratbenchValueError(f"{owner}: parameter {name} must be a number or a non-empty list, got []")
    return [real(v, f"{name}[{i}]", owner, **bounds) for i, v in enumerate(items)]


def _as_list(value, name: str, owner: str, what: str) -> list:
    if hasattr(value, "tolist") and not isinstance(value, numbers.Real):  # numpy array, tensor
        value = value.tolist()
    if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
        raise StratbenchTypeError(f"{owner}: parameter {name} must be {what}, got {value!r}")
    return list(value)


def per_dim(value, name: str, owner: str, dim: int, **bounds) -> tuple[float, ...]:
    """Check a per-dimension parameter: a scalar for every axis, or one number per axis.

    Parameters
    ----------
    value : object
        A real number (repeated ``dim`` times), or a sequence of exactly ``dim`` of them.
    name : str
        The parameter's YAML name, used in messages (an entry is named ``name[i]``).
    owner : str
        The registered name of the layout, integrand or warp, used in messages.
    dim : int
        The number of dimensions.
    **bounds
        ``low``, ``high``, ``low_open`` and ``high_open`` of :func:`real`, applied to every
        entry.

    Returns
    -------
    tuple of float
        ``dim`` floats.

    Raises
    ------
    StratbenchTypeError
        If ``value`` is neither a number nor a sequence, or an entry is not a number.
    StratbenchValueError
        If the sequence's length is not ``dim``, or a number is not finite or out of bounds.
    """
    if isinstance(value, numbers.Real) and not isinstance(value, bool):
        return (real(value, name, owner, **bounds),) * dim
    return vector(value, name, owner, dim, what="a number or a list of length dim", **bounds)


def vector(value, name: str, owner: str, length: int, *, what: str | None = None,
           **bounds) -> tuple[float, ...]:
    """Check a list of exactly ``length`` finite numbers.

    Parameters
    ----------
    value : object
        The value supplied by the user: a sequence (list, tuple, NumPy array, tensor) of
        real numbers.
    name : str
        The parameter's YAML name, used in messages (an entry is named ``name[i]``).
    owner : str
        The registered name of the layout, integrand or warp, used in messages.
    length : int
        The required number of entries.
    what : str, optional
        How the message describes the expected value, followed by ``length`` and
        "numbers" (default ``"a list of"``).
    **bounds
        ``low``, ``high``, ``low_open`` and ``high_open`` of :func:`real`, applied to every
        entry.

    Returns
    -------
    tuple of float
        ``length`` floats.

    Raises
    ------
    StratbenchTypeError
        If ``value`` is not a sequence (a string is not), or an entry is not a number.
    StratbenchValueError
        If the sequence's length is not ``length``, or a number is not finite or out of
        bounds.
    """
    what = what or "a list of"
    items = _as_list(value, name, owner, f"{what} {length} numbers")
    if len(items) != length:
        raise StratbenchValueError(
            f"{owner}: parameter {name} must be {what} {length} numbers, "
            f"got a list of length {len(items)}: {value!r}"
        )
    return tuple(real(v, f"{name}[{i}]", owner, **bounds) for i, v in enumerate(items))


def as_tensor(values, like: torch.Tensor) -> torch.Tensor:
    """Return parameter values as a tensor with another tensor's dtype and device, cached.

    The result is cached per values, dtype and device: integrands ask for their parameters
    on every block, and on an accelerator each fresh tensor would be a copy from the host.
    The tensor is shared: do not modify it in place.

    Parameters
    ----------
    values : float, sequence of float or torch.Tensor
        The values; a tensor is converted with ``Tensor.to`` and not cached.
    like : torch.Tensor
        A tensor whose dtype and device the result takes (the points being evaluated).

    Returns
    -------
    torch.Tensor
        A 0-d tensor for a number, a 1-d tensor of ``len(values)`` for a sequence.
    """
    if isinstance(values, torch.Tensor):
        return values.to(dtype=like.dtype, device=like.device)
    key = values if isinstance(values, (int, float)) else tuple(float(v) for v in values)
    return _constant(key, like.dtype, like.device)


@functools.lru_cache(maxsize=4096)
def _constant(values, dtype: torch.dtype, device: torch.device) -> torch.Tensor:
    return torch.as_tensor(values, dtype=dtype, device=device)


def torch_device(value, name: str, owner: str) -> str:
    """Check a torch device name (``"cpu"``, ``"cuda"``, ``"cuda:1"``, ...).

    Parameters
    ----------
    value : object
        The value supplied by the user.
    name : str
        The parameter's YAML name, used in messages.
    owner : str
        The registered name of the layout, used in messages.

    Returns
    -------
    str
        The device as torch writes it.

    Raises
    ------
    StratbenchTypeError
        If ``value`` is not a string or a ``torch.device``.
    StratbenchValueError
        If torch does not know the device, or it is not a CPU, CUDA or MPS device this
        machine has.
    """
    if not isinstance(value, (str, torch.device)):
        raise StratbenchTypeError(f"{owner}: {name} must be a device name such as 'cpu' or "
                                  f"'cuda', got {value!r}")
    try:
        device = torch.device(value)
    except (RuntimeError, ValueError) as exc:
        raise StratbenchValueError(f"{owner}: {name} {value!r} is not a torch device "
                                   f"(e.g. 'cpu', 'cuda', 'cuda:0')") from exc
    usable = {"cpu": True, "cuda": torch.cuda.is_available(),
              "mps": bool(getattr(torch.backends, "mps", None)) and torch.backends.mps.is_available()}
    if not usable.get(device.type, False):
        raise StratbenchValueError(f"{owner}: {name} {value!r} is not a device this machine can "
                                   f"compute on (cpu{', cuda' if usable['cuda'] else ''})")
    return str(device)
