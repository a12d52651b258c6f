"""A corpus of broken configs: each exits 2, names its key, and writes nothing."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from stratbench.cli import main

CORPUS = sorted((Path(__file__).parent / "bad_configs").glob("*.yaml"))


def expected(path: Path) -> str:
    first = path.read_text().splitlines()[0]
    assert first.startswith("# expect: "), f"{path.name} must start with '# expect: <text>'"
    return first.removeprefix("# expect: ")


def test_the_corpus_covers_every_kind_of_mistake():
    names = {p.stem for p in CORPUS}
    kinds = ["unknown_top_key", "misspelt_layout", "misspelt_integrand", "wrong_type_trials",
             "negative_n", "zero_trials", "inadmissible_n", "dtype_typo", "yaml_syntax",
             "duplicate_key", "power_alpha_no_density", "zero_dimension", "warp_wrong_domain"]
    assert set(kinds) <= names


@pytest.mark.parametrize("command", ["run", "validate"])
@pytest.mark.parametrize("path", CORPUS, ids=[p.stem for p in CORPUS])
def test_broken_config_exits_2_naming_its_key_and_writes_nothing(path, command, tmp_path, capsys):
    out = tmp_path / "out"
    argv = [command, str(path)] + (["--out", str(out)] if command == "run" else [])
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert expected(path) in err
    assert "Traceback" not in err
    assert not out.exists()


def test_a_broken_config_through_the_real_command(tmp_path):
    path = next(p for p in CORPUS if p.stem == "misspelt_layout")
    out = tmp_path / "out"
    proc = subprocess.run([sys.executable, "-m", "stratbench", "run", str(path), "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert "layouts[0].name" in proc.stderr and "did you mean 'jittered'" in proc.stderr
    assert not out.exists()
