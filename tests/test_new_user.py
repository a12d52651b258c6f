"""What a new user trips on, fixed: a config's relative plugin path is the config folder's and
a missing one says where it was looked for; an unknown name hints at a plugin; the "give this
entry its own dims" advice appears only where the dim is the fix; worker processes leave
Ctrl-C to the command (one clean message, no traceback per worker)."""

from __future__ import annotations

import signal
import subprocess
import sys

import pytest
import yaml

import stratbench as sb
from stratbench.core.interrupts import children_ignore_interrupts
from stratbench.core.plugins import PluginError, load_plugin
from test_plugins import TOY

#: the toy plugin under a name of its own (a name registers once per process)
MINE = TOY.replace("toy_rows", "mine_rows")

SMALL = {"name": "mine", "seed": 1, "trials": 8, "dims": [2], "ns": [16, 64],
         "integrands": [{"name": "product_exp"}], "layouts": ["mine_rows"],
         "plugins": ["mine.py"]}


def test_a_relative_plugin_is_found_in_the_config_folder(tmp_path, monkeypatch):
    folder = tmp_path / "project"
    folder.mkdir()
    (folder / "mine.py").write_text(MINE)
    config = folder / "mine.yaml"
    config.write_text(yaml.safe_dump(SMALL))
    monkeypatch.chdir(tmp_path)  # not the config's folder
    experiment = sb.load_config(config)
    assert [layout.name for layout in experiment.layouts] == ["mine_rows"]


def test_a_missing_plugin_says_where_it_looked(tmp_path, monkeypatch):
    config = tmp_path / "mine.yaml"
    config.write_text(yaml.safe_dump({**SMALL, "plugins": ["missing.py"]}))
    monkeypatch.chdir("/")
    with pytest.raises(sb.ConfigError) as err:
        sb.load_config(config)
    message = str(err.value)
    assert "plugins[0]" in message and str(tmp_path / "missing.py") in message
    assert "config's folder" in message
    with pytest.raises(PluginError, match="looked on the Python path"):
        load_plugin("no_such_plugin_module")


def test_an_unknown_layout_hints_at_a_plugin():
    with pytest.raises(sb.UnknownNameError) as err:
        sb.samplers.get("mine_rowz")
    assert "--plugin" in str(err.value) and "plugins:" in str(err.value)


def problems(config: dict) -> dict[str, str]:
    try:
        sb.load_config(config)
    except sb.ConfigError as exc:
        return dict(exc.problems)
    return {}


BASE = {"name": "t", "seed": 1, "trials": 8, "ns": [16, 64], "layouts": ["independent"]}


def test_the_dims_advice_appears_only_where_the_dim_is_the_fix():
    # a wrong type fails in every dim alike: one message, no word about dims
    found = problems({**BASE, "dims": [2, 3], "integrands": [{"name": "ball", "radius": "x"}]})
    (path, message), = found.items()
    assert path == "integrands[0].radius" and "dims" not in message
    # a vector that fits one dim of the top-level dims but not the other: the advice
    found = problems({**BASE, "dims": [2, 3],
                      "integrands": [{"name": "genz_gaussian", "a": [1.0, 2.0]}]})
    assert any("in dim 3 of the top-level dims; give this entry its own dims" in m
               for m in found.values()), found


def test_children_started_in_the_block_ignore_ctrl_c():
    """A child started inside the block keeps SIGINT ignored (what the Dask workers of
    ``--workers`` are); one started outside gets Python's KeyboardInterrupt handler, so the
    check can fail."""
    probe = [sys.executable, "-c",
             "import signal; print(signal.getsignal(signal.SIGINT) is signal.SIG_IGN)"]
    # a terminal's process: pytest run as a background job inherits SIGINT ignored
    before = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        with children_ignore_interrupts() as ignored:
            inside = subprocess.run(probe, capture_output=True, text=True, check=True).stdout
        outside = subprocess.run(probe, capture_output=True, text=True, check=True).stdout
        restored = signal.getsignal(signal.SIGINT)
    finally:
        signal.signal(signal.SIGINT, before)
    assert ignored and inside.strip() == "True" and outside.strip() == "False"
    assert restored is signal.default_int_handler
