"""The README and the docs say what the code does: the README stays an introduction, its
commands are CI's, its example runs, its config validates, its links and the docs' navigation
point at pages that exist, and the docs' examples run as pasted."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text(encoding="utf-8")
#: the README is an introduction; the rest lives in docs/
README_LINES = 200
TEST_COMMAND = ("python3 -m venv .venv && .venv/bin/pip install -q torch==2.13.0 -e "
                "'.[test,plot]' && .venv/bin/python -m pytest -q -n auto --maxprocesses 4 "
                "--dist worksteal --durations=25")


def blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"```{language}\n(.*?)```", text, re.S)


def test_the_readme_is_short_and_its_test_command_is_what_ci_runs():
    assert len(README.splitlines()) <= README_LINES
    assert TEST_COMMAND in blocks(README, "bash")[1]
    assert TEST_COMMAND in (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert "stratbench run configs/mitchell.yaml --force" in blocks(README, "bash")[0]
    assert "mkdocs build --strict" in README


def test_the_readme_config_validates(tmp_path):
    from stratbench import load_config

    path = tmp_path / "example.yaml"
    path.write_text(blocks(README, "yaml")[0], encoding="utf-8")
    assert load_config(path).name == "example"


def test_the_readme_and_docs_examples_run():
    """Each example in a fresh namespace of one new process, as a user would paste it."""
    examples = blocks(README, "python")[:1] + \
        blocks((ROOT / "docs" / "integrands.md").read_text(encoding="utf-8"), "python")
    script = "import sys\nfor code in sys.argv[1:]:\n    exec(compile(code, 'example', 'exec'), {})\n"
    done = subprocess.run([sys.executable, "-c", script, *examples], capture_output=True,
                          text=True, cwd=ROOT)
    assert done.returncode == 0, done.stderr


def _nav_pages(entries) -> list[str]:
    pages = []
    for entry in entries:
        value = next(iter(entry.values())) if isinstance(entry, dict) else entry
        pages += _nav_pages(value) if isinstance(value, list) else [value]
    return pages


def test_every_docs_page_is_in_the_nav_and_every_link_exists():
    config = yaml.safe_load((ROOT / "mkdocs.yml").read_text(encoding="utf-8"))
    nav = _nav_pages(config["nav"])
    pages = sorted(p.relative_to(ROOT / "docs").as_posix() for p in (ROOT / "docs").rglob("*.md"))
    assert sorted(nav) == pages
    linked = re.findall(r"\]\(((?:docs/)[^)#]+)", README)
    assert linked and all((ROOT / link).is_file() for link in linked), linked
