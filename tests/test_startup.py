"""Start-up stays light: ``import stratbench`` loads nothing heavy (the public names load where
first used), ``stratbench --help`` and ``stratbench list`` import no torch (``list`` reads a
static index, checked here against the live registries), and the quantiles the suite computes
without scipy.stats equal scipy.stats' bit for bit. Tests count modules loaded, not seconds
(the bench's ``startup`` part measures the times)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest
from scipy import stats

import stratbench as sb
from stratbench import catalog
from stratbench.core.stats import normal_isf, student_t_isf

ROOT = Path(__file__).resolve().parents[1]
#: modules that cost a second or more per process (scipy.stats, matplotlib, numba, dask) or
#: load the table stack (pandas, pydantic)
HEAVY = ("scipy.stats", "matplotlib", "numba", "dask", "distributed", "pandas", "pydantic")
#: what the command line's quick paths must not load either
TORCH_STACK = HEAVY + ("torch", "numpy", "scipy", "yaml")


def loaded(code: str, watch=TORCH_STACK) -> list[str]:
    """The modules of ``watch`` that a fresh interpreter has loaded after running ``code``."""
    probe = (f"import sys\n{code}\n"
             f"print('\\n' + ' '.join(m for m in {tuple(watch)!r} if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", probe], capture_output=True, text=True,
                         check=True, cwd=ROOT, env={"PYTHONPATH": str(ROOT), "PATH": ""})
    return out.stdout.splitlines()[-1].split()


def test_import_loads_nothing_heavy():
    assert loaded("import stratbench") == []


def test_the_layouts_load_torch_but_nothing_else_heavy():
    found = loaded("import stratbench as sb\nsb.samplers.get('sobol'); sb.integrands; sb.warps"
                   "\nsb.run_trials")
    assert "torch" in found and set(found).isdisjoint(HEAVY), found


@pytest.mark.parametrize("argv", [["--help"], ["list"]])
def test_help_and_list_import_no_torch(argv):
    code = ("import contextlib, io\nfrom stratbench.cli import main\n"
            "with contextlib.redirect_stdout(io.StringIO()):\n"
            f"    try:\n        main({argv!r})\n    except SystemExit:\n        pass")
    assert loaded(code) == []


def test_the_probe_can_fail():
    """The same probe sees torch where a command needs it (``validate`` builds layouts)."""
    assert "torch" in loaded("import stratbench.samplers")


def test_public_names_resolve_and_are_listed():
    for name in sb.__all__:
        assert getattr(sb, name) is not None, name
    assert set(sb.__all__) <= set(dir(sb))
    assert callable(sb.samplers.get) and sb.fit_convergence.__module__.startswith("stratbench")
    with pytest.raises(AttributeError, match="no attribute 'nonexistent'"):
        sb.nonexistent  # noqa: B018


def test_the_static_index_matches_the_live_registries():
    """Regenerate with ``python -m stratbench.catalog`` after adding or documenting a layout,
    integrand or warp."""
    live, static = catalog.live_catalog(), catalog.static_catalog()
    assert json.dumps(static) == json.dumps(live), "stale stratbench/catalog_index.py"


def test_list_shows_whole_first_sentences():
    """A summary wrapped over docstring lines is joined, and cut only at a sentence's end."""
    from stratbench.core.registry import Registry

    registry = Registry("widget")

    @registry.register("wrapped")
    class Wrapped:
        """Rows along the first axis, e.g. Latin rows, and independent uniforms
        along the others. A second sentence.

        Details.
        """

    assert registry.summary("wrapped") == ("Rows along the first axis, e.g. Latin rows, and "
                                           "independent uniforms along the others.")
    for entries in catalog.static_catalog().values():
        for name, _, summary in entries:
            assert summary.endswith((".", "?", "!", ")")), (name, summary)


@pytest.mark.parametrize("q", [0.3, 0.025, 5e-5, 5e-6, 1e-12])
def test_quantiles_equal_scipy_stats(q):
    assert normal_isf(q) == float(stats.norm.isf(q))
    for dof in (1, 2, 3, 7, 30, 1000):
        assert student_t_isf(q, dof) == float(stats.t(dof).isf(q))
