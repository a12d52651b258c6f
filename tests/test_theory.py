"""Layouts own their theory: the table, the delegation and the documents that show it."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

import stratbench as sb
from stratbench.analysis.theory import native_layouts, theory_table
from stratbench.analysis.theory_doc import with_theory_table
from stratbench.core.errors import UnknownNameError

ROOT = Path(__file__).resolve().parents[1]
REGENERATE = "python -m stratbench.analysis.theory_doc docs/theory.md"


@pytest.mark.parametrize("document", ["docs/theory.md"])
def test_documents_show_the_table_the_layouts_declare(document):
    text = (ROOT / document).read_text(encoding="utf-8")
    assert with_theory_table(text) == text, f"{document} is out of date: run {REGENERATE}"


def test_list_theory_prints_the_table():
    out = subprocess.run([sys.executable, "-m", "stratbench", "list", "--theory"],
                         capture_output=True, text=True, check=True, cwd=ROOT).stdout
    assert out.strip() == theory_table().strip()
    native = native_layouts()
    assert all(f"| {name} |" in out for name in native)
    # another library's generators state their twin's theory: the twin's row is theirs
    assert {"scipy"} <= set(sb.samplers.names()) - set(native)


def test_expected_slope_delegates_to_the_layout_and_its_parameters():
    padded = sb.samplers.get("padded", block_size=1)
    assert sb.expected_slope(padded, "smooth", 4, additive=True) == -3.0
    assert padded.expected_slope("smooth", 4, additive=True) == -3.0
    assert sb.expected_slope("padded", "smooth", 4, additive=True, block_size=1) == -3.0
    assert sb.expected_slope("padded", "smooth", 4, additive=True) == -2.0
    assert sb.expected_slope("jittered", "smooth", dim=3) == pytest.approx(-(1 + 2 / 3))


def test_unknown_layout_name_suggests():
    with pytest.raises(UnknownNameError, match="did you mean 'jittered'"):
        sb.expected_slope("jitterd", "smooth", 2)


def test_bad_class_and_dim_are_errors():
    with pytest.raises(ValueError, match="smoothness"):
        sb.expected_slope("jittered", "smoth", 2)
    with pytest.raises(ValueError, match="dim"):
        sb.expected_slope("jittered", "smooth", 0)


@pytest.mark.parametrize("slope", [0.0, 0.5, float("nan"), None])
def test_halving_is_impossible_without_a_falling_variance(slope):
    assert sb.halving_factor(slope) is None


def test_halving_factor_of_falling_variance():
    assert sb.halving_factor(-2.0) == pytest.approx(2 ** 0.5)
    assert sb.halving_factor(-1.0) == pytest.approx(2.0)


def test_the_docs_layout_example_runs_and_passes_the_suite():
    """The "Writing your own layout" example of docs/layouts.md, run as a user would paste it."""
    text = (ROOT / "docs" / "layouts.md").read_text(encoding="utf-8")
    section = text[text.index("## Writing your own layout"):]
    code = section[section.index("```python") + len("```python"):section.index("```\n", section.index("```python") + 9)]
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr


def test_the_fits_take_the_theory_the_run_stored_and_never_guess_it_by_name():
    """``sobol`` with ``scramble: none`` is deterministic; its stored theory (not the default
    scramble's, which the name alone would give) is what the fit is judged against, and a
    table that stores no theory gets none."""
    from stratbench.analysis.group_fits import fit_table
    from stratbench.pipeline import run_experiment

    config = {"name": "stored-theory", "integrands": ["product_exp"], "dims": [2],
              "layouts": [{"name": "sobol", "scramble": "none", "label": "plain_sobol"}, "sobol"],
              "ns": [16, 64, 256], "trials": 8}
    cells = run_experiment(config).cells
    fits = fit_table(cells).set_index("layout_label")
    for label, group in cells.groupby("layout_label"):
        stored = group["expected_slope"].iloc[0]
        assert (pd.isna(stored) and pd.isna(fits.loc[label, "expected"])) or \
            fits.loc[label, "expected"] == stored
    guessed = sb.samplers.get("sobol").theory("smooth", 2)
    assert cells.set_index("layout_label").loc["plain_sobol", "expected_slope"].iloc[0] != guessed
    bare = fit_table(cells.drop(columns=["expected_slope", "log_power"]))
    assert bare["expected"].isna().all()
    assert not set(bare["verdict"]) & {"consistent", "faster", "slower"}
