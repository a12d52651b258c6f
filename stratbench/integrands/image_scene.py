"""A scene seen through the pixels of an image: pixel (px, py) of a w x h image integrates the
scene over its own footprint ``[px/w, (px+1)/w] x [py/h, (py+1)/h]`` of the image plane.

The integrand of a pixel is the scene shifted by the pixel (and scaled to the unit square), so
the per-pixel exact values differ; :meth:`ImageDisk.pixel_values` and
:meth:`ImageDisk.pixel_exact` are what the engine uses when a run has ``image=(w, h)``.
Called plainly, the integrand is the whole image plane as one pixel.
"""

from __future__ import annotations

import torch

from ..core.errors import StratbenchValueError
from ..core.params import as_tensor, real, vector
from .base import Integrand
from .scenes import disk_box_area


def pixel_plane(x: torch.Tensor, pixels: torch.Tensor, image: tuple[int, int]) -> torch.Tensor:
    """Image-plane positions of pixel-local points.

    Parameters
    ----------
    x : torch.Tensor
        ``(sets, n, 2)``: points in each set's pixel, on the unit square.
    pixels : torch.Tensor
        int64 ``(sets, 2)``: each set's pixel ``(px, py)``.
    image : (int, int)
        ``(width, height)``.

    Returns
    -------
    torch.Tensor
        ``(sets, n, 2)``: ``((px + x0) / w, (py + x1) / h)``.
    """
    size = torch.tensor(image, dtype=x.dtype, device=x.device)
    return (pixels.to(device=x.device, dtype=x.dtype).unsqueeze(1) + x) / size


class ImageDisk(Integrand):
    """A disk in the image plane [0, 1]^2, seen through each pixel: pixel (px, py) integrates
    ``1[|X - center| < radius]`` over its footprint, X the image-plane point.

    Parameters
    ----------
    dim : int
        Must be 2 (the pixel).
    center : list of float
        The disk's centre in the image plane (default [0.5, 0.5]).
    radius : float
        Its radius (default 0.35), > 0.

    Raises
    ------
    StratbenchValueError
        If ``dim`` is not 2 or ``radius`` is not positive.

    Notes
    -----
    Plainly called, f is the disk's indicator on the whole image plane and the exact value
    its area in the unit square; per pixel the exact value is the area of the disk within
    the pixel's footprint times w h (:func:`~stratbench.integrands.scenes.disk_box_area`).
    Pixels wholly inside or outside the disk have no error; those on the circle carry it.
    """

    smoothness = "discontinuous"
    fixed_dim = 2

    def __init__(self, dim: int = 2, center=(0.5, 0.5), radius: float = 0.35):
        super().__init__(dim)
        self.center = vector(center, "center", self.name, 2)
        self.radius = real(radius, "radius", self.name, low=0.0, low_open=True)

    def _evaluate(self, x):
        return (((x - as_tensor(self.center, x)) ** 2).sum(-1) < self.radius**2).to(x.dtype)

    def _exact(self):
        return disk_box_area(self.center[0], self.center[1], self.radius)

    def pixel_values(self, x: torch.Tensor, pixels: torch.Tensor,
                     image: tuple[int, int]) -> torch.Tensor:
        """f of each set's pixel at its points.

        Parameters
        ----------
        x : torch.Tensor
            ``(sets, n, 2)`` points on the unit square.
        pixels : torch.Tensor
            int64 ``(sets, 2)``: each set's pixel.
        image : (int, int)
            ``(width, height)``.

        Returns
        -------
        torch.Tensor
            ``(sets, n)``.
        """
        return self._evaluate(pixel_plane(x, pixels, image))

    def pixel_exact(self, image: tuple[int, int]) -> torch.Tensor:
        """The exact value of every pixel.

        Parameters
        ----------
        image : (int, int)
            ``(width, height)``.

        Returns
        -------
        torch.Tensor
            float64 ``(height, width)``.

        Raises
        ------
        StratbenchValueError
            For an image side below 1.
        """
        width, height = image
        if width < 1 or height < 1:
            raise StratbenchValueError(f"{self.name}: image sides must be >= 1, got {image!r}")
        cx, cy = self.center
        out = torch.empty(height, width, dtype=torch.float64)
        for py in range(height):
            for px in range(width):
                out[py, px] = disk_box_area(cx, cy, self.radius, px / width, (px + 1) / width,
                                            py / height, (py + 1) / height) * width * height
        return out
