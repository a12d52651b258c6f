"""Fixed point sets under one uniform (Cranley-Patterson) shift per set, built by index."""

from __future__ import annotations

import torch

from . import in_place
from .base import RandomizedSets
from .cell_points import uniform_streams
from .digital import point_range


class ShiftedSets(RandomizedSets):
    """Mixin for layouts whose set is a fixed point set shifted modulo 1 by one uniform vector.

    Lattice rules and Kronecker sequences take one uniform shift per set [1]_: the shift is
    the set's randomization, and makes every point uniform in the cube.

    Subclasses write ``base_points(index, n, dim)``, the unshifted points at int64 indices
    (``(k, dim)`` float64 in [0, 1)), and may override :meth:`whole_base` (a table cached for
    n) and :meth:`shifted` (the wrap, then a periodization). Put it before ``Sampler`` in the
    bases.

    References
    ----------
    .. [1] R. Cranley and T. N. L. Patterson, "Randomization of number theoretic methods for
       multiple integration", SIAM Journal on Numerical Analysis 13(6), 1976.
    """

    def randomize(self, n: int, dim: int, generators: list[torch.Generator]) -> torch.Tensor:
        """Draw one uniform shift per set.

        Parameters
        ----------
        n : int
            Points per set (the shift does not depend on it).
        dim : int
            Dimension of the cube.
        generators : list of torch.Generator
            One CPU stream per set.

        Returns
        -------
        torch.Tensor
            float64 ``(len(generators), dim)`` in [0, 1), row k from ``generators[k]``.
        """
        return uniform_streams(generators, dim)

    def key_bytes(self, n, dim):
        """A shift's size: 8 bytes per dimension.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube.

        Returns
        -------
        int
            ``8 * dim``.
        """
        return 8 * dim

    def points(self, shifts: torch.Tensor, n: int, dim: int, start: int = 0,
               stop: int | None = None) -> torch.Tensor:
        """Points ``[start, stop)`` of each shifted set.

        Parameters
        ----------
        shifts : torch.Tensor
            float64 ``(sets, dim)`` from :meth:`randomize`.
        n : int
            Points per set.
        dim : int
            Dimension of the cube.
        start : int, default 0
            First point index.
        stop : int, optional
            One past the last index; default n.

        Returns
        -------
        torch.Tensor
            float64 ``(sets, stop - start, dim)`` in [0, 1) (a whole set from
            :meth:`whole_base`).

        Raises
        ------
        StratbenchValueError
            For a range outside ``[0, n]``.
        """
        stop = point_range(self.name, n, start, stop)
        if start == 0 and stop == n:
            return self.shifted(self.whole_base(n, dim), shifts)
        return self.shifted(self.base_points(torch.arange(start, stop, dtype=torch.int64), n, dim),
                            shifts)

    def folds(self) -> bool | None:
        """Whether :meth:`shifted` applies the tent map after the wrap, for the in-place loop.

        Returns
        -------
        bool or None
            False for the plain wrap; None where a subclass's :meth:`shifted` does something
            else (its sets are then formed by :meth:`shifted` and copied).
        """
        return False if type(self).shifted is ShiftedSets.shifted else None

    def _form_into(self, n, dim, start, stop, keys, generators, out):
        """The shifted points straight into ``out`` (:func:`~stratbench.samplers.in_place.
        shifted_into`), from the same base points."""
        tent = self.folds()
        if tent is None or not in_place.served(out) or keys.dtype != torch.float64:
            return False
        counts = in_place.cell_counts(self.strata(n, dim), dim, out.dtype)
        if counts is None:
            return False
        base = self.whole_base(n, dim) if (start, stop) == (0, n) else \
            self.base_points(torch.arange(start, stop, dtype=torch.int64), n, dim)
        in_place.shifted_into(base, keys, tent, counts, out, self.name)
        return True

    def whole_base(self, n: int, dim: int) -> torch.Tensor:
        """The n unshifted points of the set.

        Parameters
        ----------
        n : int
            Points per set.
        dim : int
            Dimension of the cube.

        Returns
        -------
        torch.Tensor
            float64 ``(n, dim)`` in [0, 1).
        """
        return self.base_points(torch.arange(n, dtype=torch.int64), n, dim)

    def shifted(self, base: torch.Tensor, shifts: torch.Tensor) -> torch.Tensor:
        """Shift a base point set modulo 1, once per set.

        Parameters
        ----------
        base : torch.Tensor
            float64 ``(k, dim)`` in [0, 1).
        shifts : torch.Tensor
            float64 ``(sets, dim)`` in [0, 1).

        Returns
        -------
        torch.Tensor
            ``frac(base + shift)``: float64 ``(sets, k, dim)`` in [0, 1).
        """
        x = base.unsqueeze(0) + shifts.unsqueeze(1)
        return x.sub_((x >= 1.0).to(x.dtype))  # both lie in [0, 1): one wrap at most
