"""Screen-space error: how a run's error is distributed across the pixels of an image.

A run with ``image=(w, h)`` lays its trials out as pixels; its error image is
``estimate - exact`` per pixel (:meth:`~stratbench.engine.trials.TrialResult.error_image`).
Its periodogram is ``P(k) = |DFT(e)(k)|^2 / (w h)`` at the integer frequencies of the image
(``E P(k) = Var e`` at every k for errors independent across pixels: white noise), radially
averaged over the rings ``r - 1/2 <= |k| < r + 1/2``, |k| in cycles per image side for a
square image (frequencies are scaled by ``min(w, h)`` over each side otherwise). Blue-noise
error (Georgiev and Fajardo 2016; Heitz and Belcour 2019; Ahmed and Wonka 2020) has little
power at low frequencies, which a viewer and a denoiser's low-pass filter see.

:func:`low_frequency_error` is the share of the error's energy (Parseval: the sum of
``|DFT|^2`` is ``w h sum e^2``) at frequencies below a radius, the zero frequency (the image's
mean error) included; for white noise its expectation is the share of frequencies below the
radius (:func:`white_share`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch

from ..core.errors import StratbenchValueError

#: the default radius of :func:`low_frequency_error`, as a fraction of the Nyquist frequency
LOW_FREQUENCY_RADIUS = 0.25


def _check(error: torch.Tensor) -> torch.Tensor:
    if not isinstance(error, torch.Tensor) or error.dim() != 2 or min(error.shape) < 2:
        raise StratbenchValueError(
            f"an error image must be a 2D tensor (height, width), both sides >= 2; got "
            f"{getattr(error, 'shape', type(error).__name__)}")
    if not bool(torch.isfinite(error).all()):
        raise StratbenchValueError("the error image holds NaN or infinite values")
    return error.to(torch.float64)


def frequency_radius(height: int, width: int) -> torch.Tensor:
    """|k| of every DFT frequency of an image, as a fraction of the Nyquist frequency.

    Parameters
    ----------
    height, width : int
        The image's sides.

    Returns
    -------
    torch.Tensor
        float64 ``(height, width)``: ``sqrt((2 ky / h)^2 + (2 kx / w)^2)``, ky and kx the
        signed integer frequencies (``torch.fft.fftfreq`` times the side), so 1 is the
        Nyquist frequency along an axis.
    """
    ky = torch.fft.fftfreq(height, dtype=torch.float64) * 2
    kx = torch.fft.fftfreq(width, dtype=torch.float64) * 2
    return torch.sqrt(ky[:, None] ** 2 + kx[None, :] ** 2)


def periodogram(error: torch.Tensor) -> torch.Tensor:
    """The periodogram of an error image.

    Parameters
    ----------
    error : torch.Tensor
        ``(height, width)`` per-pixel errors.

    Returns
    -------
    torch.Tensor
        float64 ``(height, width)``: ``|DFT(e)|^2 / (w h)`` in the DFT's order (zero
        frequency first).

    Raises
    ------
    StratbenchValueError
        For a tensor that is not 2D with both sides >= 2, or that holds NaN or inf.
    """
    error = _check(error)
    return torch.fft.fft2(error).abs().square() / error.numel()


@dataclass(frozen=True)
class ErrorSpectrum:
    """The radially averaged power spectrum of an error image.

    Attributes
    ----------
    radius : torch.Tensor
        float64 ``(rings,)``: ring r's radius in cycles per image (1, 2, ...).
    power : torch.Tensor
        float64 ``(rings,)``: the mean periodogram over the ring, divided by the error's mean
        square (so white noise is 1 at every ring).
    mean_square : float
        The error's mean square over the pixels.
    """

    radius: torch.Tensor
    power: torch.Tensor
    mean_square: float


def error_spectrum(error: torch.Tensor) -> ErrorSpectrum:
    """The radially averaged power spectrum of an error image, white noise at 1.

    Parameters
    ----------
    error : torch.Tensor
        ``(height, width)`` per-pixel errors.

    Returns
    -------
    ErrorSpectrum
        Rings 1 .. min(h, w) / 2 (in cycles per the shorter side).

    Raises
    ------
    StratbenchValueError
        As :func:`periodogram`, or for an image whose errors are all zero.
    """
    power = periodogram(error)
    height, width = power.shape
    side = min(height, width)
    radius = frequency_radius(height, width) * (side / 2)
    ring = torch.round(radius).to(torch.int64).flatten()
    rings = side // 2
    keep = (ring >= 1) & (ring <= rings)
    counts = torch.bincount(ring[keep] - 1, minlength=rings).clamp(min=1)
    sums = torch.zeros(rings, dtype=torch.float64).index_add_(0, ring[keep] - 1,
                                                              power.flatten()[keep])
    mean_square = float(error.to(torch.float64).square().mean())
    if mean_square == 0:
        raise StratbenchValueError("the error image is zero everywhere: no spectrum")
    return ErrorSpectrum(torch.arange(1, rings + 1, dtype=torch.float64),
                         sums / counts / mean_square, mean_square)


def low_frequency_error(error: torch.Tensor, radius: float = LOW_FREQUENCY_RADIUS) -> float:
    """The share of an error image's energy below a frequency radius.

    Parameters
    ----------
    error : torch.Tensor
        ``(height, width)`` per-pixel errors.
    radius : float, default 0.25
        The radius as a fraction of the Nyquist frequency, in (0, sqrt(2)].

    Returns
    -------
    float
        ``sum_{|k| < radius} P(k) / sum_k P(k)`` in [0, 1], the zero frequency included
        (:func:`frequency_radius`); white noise gives :func:`white_share` on average.

    Raises
    ------
    StratbenchValueError
        As :func:`periodogram`, for a radius outside (0, sqrt(2)], or an all-zero image.
    """
    if not 0 < radius <= math.sqrt(2):
        raise StratbenchValueError(f"radius must be in (0, sqrt(2)] (a fraction of the Nyquist "
                                   f"frequency); got {radius!r}")
    power = periodogram(error)
    total = float(power.sum())
    if total == 0:
        raise StratbenchValueError("the error image is zero everywhere: no low-frequency share")
    below = frequency_radius(*power.shape) < radius
    return float(power[below].sum()) / total


def white_share(height: int, width: int, radius: float = LOW_FREQUENCY_RADIUS) -> float:
    """The expected :func:`low_frequency_error` of white noise: the share of frequencies below
    the radius.

    Parameters
    ----------
    height, width : int
        The image's sides.
    radius : float, default 0.25
        As in :func:`low_frequency_error`.

    Returns
    -------
    float
        The fraction of the image's DFT frequencies with ``|k| < radius`` (about
        ``pi radius^2 / 4``).
    """
    return float((frequency_radius(height, width) < radius).to(torch.float64).mean())
