"""The project's own convergence checks: every row of the theory table (docs/theory.md's, from `stratbench list --theory`), measured.

Each :class:`SlopeCase` is one sweep and one fit; the test suite asserts them (at a 1e-4
false-alarm rate each) and ``python -m stratbench.selfcheck [OUT.md]`` prints the table of
fitted slope +- CI against expected, with the wall time.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import pandas as pd

from . import integrands as _integrands
from . import samplers as _samplers
from . import warps as _warps
from .analysis import expected_slope, halving_factor, verdict
from .report.formatting import frame_table
from .testing import DEFAULT_CONFIDENCE, measure_convergence


@dataclass(frozen=True)
class SlopeCase:
    """One convergence check: a layout on an integrand, and the slope it must show.

    ``expected`` None takes :func:`stratbench.expected_slope`; ``bound`` instead asks for a
    slope interval entirely below the bound (steeper).

    Attributes
    ----------
    label : str
        The case in words (its row of the table).
    sampler : str
        The registered layout name.
    integrand : str
        The registered integrand name.
    dim : int
        Dimension of the unit cube.
    ns : tuple of int
        The sample counts swept (admissible for the layout).
    trials : int
        Trials per n (default 200).
    integrand_params, sampler_params : dict
        Constructor parameters of the integrand and the layout (default none).
    warp : str or None
        A registered warp name (default None: the integrand domain's uniform warp).
    warp_params : dict
        The warp's constructor parameters.
    expected : float or None
        The slope the fit must be consistent with (None: the layout's theory).
    bound : float or None
        Instead of ``expected``: the slope interval must lie entirely below it.
    window : {"all", "asymptotic"}
        Fit every n, or drop the pre-asymptotic small n (default ``"all"``).
    seed : int
        Seed of the sweep (default 2026).
    """

    label: str
    sampler: str
    integrand: str
    dim: int
    ns: tuple[int, ...]
    trials: int = 200
    integrand_params: dict = field(default_factory=dict)
    sampler_params: dict = field(default_factory=dict)
    warp: str | None = None
    warp_params: dict = field(default_factory=dict)
    expected: float | None = None
    bound: float | None = None
    window: str = "all"
    seed: int = 2026

    def build(self):
        """Build the integrand, layout and warp of the case.

        Returns
        -------
        tuple
            ``(integrand, sampler, warp)``; ``warp`` is None without one.
        """
        f = _integrands.get(self.integrand, dim=self.dim, **self.integrand_params)
        layout = _samplers.get(self.sampler, **self.sampler_params)
        warp = None if self.warp is None else _warps.get(self.warp, **self.warp_params)
        return f, layout, warp

    def target(self, f, layout) -> float | None:
        """Give the slope the case's fit is judged against.

        Parameters
        ----------
        f : Integrand
            The case's integrand (its ``smoothness`` and ``additive`` choose the theory).
        layout : Sampler
            The case's layout.

        Returns
        -------
        float or None
            ``expected`` when the case sets it, or when it sets a ``bound`` (then usually
            None); otherwise :func:`stratbench.expected_slope` of the layout, which is None
            where the theory has no rate.
        """
        if self.bound is not None or self.expected is not None:
            return self.expected
        return expected_slope(layout, f.smoothness, self.dim,
                              additive=getattr(f, "additive", False))


def _powers(dim: int, ms) -> tuple[int, ...]:
    return tuple(m**dim for m in ms)


JITTER_MS = {1: (16, 64, 256, 1024, 4096), 2: (4, 8, 16, 32, 64), 3: (3, 5, 8, 12, 16),
             4: (2, 3, 5, 8, 12), 5: (2, 3, 4, 6, 8), 6: (2, 3, 4, 5, 6)}
POW2 = (16, 64, 256, 1024, 4096)
SQUARES = _powers(2, (4, 8, 16, 32, 64))

CASES: list[SlopeCase] = [
    *[SlopeCase(f"jittered smooth d={d}", "jittered", "product_exp", d, _powers(d, JITTER_MS[d]))
      for d in range(1, 7)],
    *[SlopeCase(f"jittered discontinuous d={d}", "jittered", "ball", d, _powers(d, JITTER_MS[d]),
                integrand_params={"radius": 0.45}) for d in range(1, 7)],
    *[SlopeCase(f"independent d={d}", "independent", "product_exp", d, POW2) for d in range(1, 7)],
    SlopeCase("grid M=4 d=2 (fixed strata)", "grid", "product_exp", 2, (16, 64, 256, 1024, 4096),
              sampler_params={"strata": 4}),
    SlopeCase("latin_hypercube additive d=4", "latin_hypercube", "sum_exp", 4, POW2),
    SlopeCase("latin_hypercube sum_squared d=4", "latin_hypercube", "sum_squared", 4, POW2),
    SlopeCase("multi_jittered smooth d=2 (interaction)", "multi_jittered", "product_exp", 2,
              SQUARES, integrand_params={"centered": True}),
    SlopeCase("multi_jittered discontinuous d=2", "multi_jittered", "ball", 2, SQUARES,
              integrand_params={"radius": 0.45}),
    SlopeCase("correlated_multi_jittered smooth d=2", "correlated_multi_jittered", "product_exp", 2,
              SQUARES),
    SlopeCase("correlated_multi_jittered additive d=2", "correlated_multi_jittered", "sum_exp", 2,
              SQUARES),
    SlopeCase("multi_jittered additive d=2", "multi_jittered", "sum_exp", 2, SQUARES),
    SlopeCase("correlated_multi_jittered discontinuous d=2", "correlated_multi_jittered", "ball",
              2, SQUARES, integrand_params={"radius": 0.45}),
    # even m only: in 2D the variance alternates between odd and even m, and scrambled
    # Sobol' errors are heavy-tailed (kurtosis ~ 10-80), so 1000 trials per n
    SlopeCase("sobol smooth d=2 (n = 4^k)", "sobol", "product_exp", 2,
              tuple(4**k for k in range(3, 8)), trials=1000, bound=-2.5),
    SlopeCase("padded non-separable d=4", "padded", "product_exp", 4, _powers(2, (8, 16, 32, 64, 128))),
    SlopeCase("padded additive across blocks d=4", "padded", "sum_exp", 4, SQUARES),
    SlopeCase("jittered + truncated_normal warp d=2", "jittered", "genz_gaussian", 2, SQUARES,
              integrand_params={"a": 3.0, "u": 0.5}, warp="truncated_normal",
              warp_params={"mean": 0.5, "std": 0.3}),
    SlopeCase("jittered + power warp d=3", "jittered", "product_exp", 3, _powers(3, JITTER_MS[3]),
              warp="power", warp_params={"alpha": 0.3}),
]


def measure(case: SlopeCase, confidence: float = DEFAULT_CONFIDENCE) -> dict:
    """Run one case: sweep, fit, and judge the slope.

    Parameters
    ----------
    case : SlopeCase
        The case.
    confidence : float
        Confidence of the slope interval (default
        :data:`stratbench.core.stats.SLOPE_CONFIDENCE`, a 1e-4 false-alarm rate).

    Returns
    -------
    dict
        ``case``, ``slope``, ``ci_low``, ``ci_high``, ``expected`` (the target, or the bound),
        ``verdict``, ``passed``, ``n_min``, ``n_max``, ``halving_fitted``,
        ``halving_expected``, ``seconds`` (wall time), and the objects ``fit`` and ``table``
        (the sweep's variances).
    """
    f, layout, warp = case.build()
    start = time.perf_counter()
    fit, table, _, _, _ = measure_convergence(
        f, layout, dim=case.dim, ns=case.ns, trials=case.trials, seed=case.seed, warp=warp,
        confidence=confidence, window=case.window,
    )
    target = case.target(f, layout)
    if case.bound is not None:
        passed = fit.ci_high < case.bound
        outcome = f"CI below {case.bound}" if passed else f"CI not below {case.bound}"
    else:
        outcome = verdict(fit, target)
        passed = outcome == "consistent"
    return {
        "case": case.label, "slope": fit.slope, "ci_low": fit.ci_low, "ci_high": fit.ci_high,
        "expected": target if case.bound is None else case.bound, "verdict": outcome,
        "passed": passed, "n_min": fit.n_min, "n_max": fit.n_max,
        "halving_fitted": halving_factor(fit.slope),
        "halving_expected": halving_factor(target) if target is not None else None,
        "seconds": time.perf_counter() - start, "fit": fit, "table": table,
    }


def markdown(rows: list[dict], seconds: float) -> str:
    """Render the self-check table as markdown.

    Parameters
    ----------
    rows : list of dict
        The rows of :func:`measure`, one per case.
    seconds : float
        The wall time of all cases, stated under the table.

    Returns
    -------
    str
        The table (fitted slope, interval, expected, verdict, N range, halving factors) and
        the wall-time line, ending in a newline.
    """
    table = pd.DataFrame([{
        "case": r["case"], "fitted slope": f"{r['slope']:.3f}",
        "99.99% CI": f"[{r['ci_low']:.3f}, {r['ci_high']:.3f}]",
        "expected": f"{r['expected']:.3f}", "verdict": r["verdict"],
        "N range": f"{r['n_min']}..{r['n_max']}",
        "halving fitted / theory": (f"{r['halving_fitted']:.3f}" if r["halving_fitted"] else "-")
        + " / " + (f"{r['halving_expected']:.2f}" if r["halving_expected"] else "-"),
    } for r in rows])
    return (frame_table(table) + f"\n\nWall time of all {len(rows)} cases: {seconds:.1f} s.\n")


def main(argv=None) -> int:
    """Run every case of :data:`CASES` and print the table (``python -m stratbench.selfcheck``).

    Parameters
    ----------
    argv : list of str, optional
        The arguments (default ``sys.argv[1:]``); a first argument names a markdown file to
        write the table to as well.

    Returns
    -------
    int
        The exit status: 0 when every case passed, 1 otherwise.
    """
    argv = sys.argv[1:] if argv is None else argv
    start = time.perf_counter()
    rows = [measure(case) for case in CASES]
    text = markdown(rows, time.perf_counter() - start)
    if argv:
        with open(argv[0], "w") as handle:
            handle.write(text)
    print(text)
    frame = pd.DataFrame([{k: v for k, v in r.items() if k not in ("fit", "table")} for r in rows])
    return 0 if bool(frame["passed"].all()) else 1


if __name__ == "__main__":
    raise SystemExit(main())
