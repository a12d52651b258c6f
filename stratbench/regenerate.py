"""``stratbench regenerate``: every committed result, computed again from a clean tree.

Each experiment folder ``results/<name>/`` (a ``cells.csv`` beside it) is the run of
``configs/<name>.yaml``; ``results/bench/`` is ``stratbench bench``; ``results/selfcheck/``
is :mod:`stratbench.selfcheck`; ``results/compare_example/`` is ``stratbench compare`` of the
example plugin layout (``examples/my_layouts.py``); ``results/site/`` is ``stratbench site``, the static site of
all of them, rebuilt last whatever else ran. Each runs in a fresh process, one after another, from the
checkout's root, and records the commit it ran on (a tree with changes outside ``results/``
is refused first, so that every manifest names a commit that holds the code that made it).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

from .core.errors import StratbenchValueError
from .core.provenance import git_state

#: results folders that are not experiment runs, and the command that writes each
SPECIAL = {
    "bench": ["-m", "stratbench", "bench", "--config", "configs/bench.yaml", "--out",
              "results/bench", "--quiet"],
    "selfcheck": ["-m", "stratbench.selfcheck", "results/selfcheck/report.md"],
    "compare_example": ["-m", "stratbench", "compare", "latin_rows", "--plugin",
                        "examples/my_layouts.py", "--suite", "quick", "--out",
                        "results/compare_example", "--force", "--quiet"],
    "site": ["-m", "stratbench", "site", "results", "--out", "results/site"],
}
#: the result that is made from the others, so it comes last in every regeneration
LAST = "site"
#: the folder of ``results/`` that ``stratbench run`` writes to by default and git ignores
UNTRACKED = "local"


class RegenerateError(StratbenchValueError):
    """A tree that is not clean, or a result without the config that makes it."""


def root_of(where: Path | None = None) -> Path:
    """Find the root of the stratbench checkout that holds a folder.

    Parameters
    ----------
    where : pathlib.Path, optional
        A folder inside the checkout (default: the working directory).

    Returns
    -------
    pathlib.Path
        The nearest folder, ``where`` or a parent, holding ``pyproject.toml``, ``configs/``
        and ``results/``.

    Raises
    ------
    RegenerateError
        If there is none.
    """
    here = (where or Path.cwd()).resolve()
    for folder in (here, *here.parents):
        if (folder / "configs").is_dir() and (folder / "results").is_dir() and \
                (folder / "pyproject.toml").is_file():
            return folder
    raise RegenerateError(f"{here} is not inside a stratbench checkout (configs/, results/, "
                          f"pyproject.toml)")


def commands(root: Path, only: list[str] | None = None, bench: bool = True) -> dict[str, list[str]]:
    """Give the command that writes each committed result.

    Parameters
    ----------
    root : pathlib.Path
        The checkout's root (:func:`root_of`).
    only : list of str, optional
        The result folders to regenerate (default: every folder of ``results/``).
    bench : bool
        Include ``results/bench`` (default True; its run is long).

    Returns
    -------
    dict of str to list of str
        Result name -> the command's arguments after the Python executable, in name order
        (or the order of ``only``): ``stratbench run configs/<name>.yaml --out
        results/<name> --force --quiet`` for an experiment, :data:`SPECIAL`'s for the others;
        the site (:data:`LAST`) always comes last, so that it shows what the others wrote.

    Raises
    ------
    RegenerateError
        If a name of ``only`` is no folder of ``results/``, or an experiment folder has no
        ``configs/<name>.yaml``.
    """
    names = sorted({p.name for p in (root / "results").iterdir() if p.is_dir()} - {UNTRACKED}
                   | {LAST})
    wanted = [name for name in (names if not only else list(only)) if name != LAST] + [LAST]
    unknown = [name for name in wanted if name not in names]
    if unknown:
        raise RegenerateError(f"no committed results named {', '.join(unknown)}; there are "
                              f"{', '.join(names)}")
    out = {}
    for name in wanted:
        if name in SPECIAL:
            if name != "bench" or bench:
                out[name] = SPECIAL[name]
            continue
        config = root / "configs" / f"{name}.yaml"
        if not config.is_file():
            raise RegenerateError(f"results/{name} has no config configs/{name}.yaml")
        out[name] = ["-m", "stratbench", "run", f"configs/{name}.yaml", "--out",
                     f"results/{name}", "--force", "--quiet"]
    return out


def regenerate(root: Path, only: list[str] | None = None, bench: bool = True,
               say=print) -> int:
    """Run the command of every committed result, one after another, each in a new process.

    The tree must be a git checkout without changes outside ``results/``, so that every
    manifest names a commit that holds the code that made it.

    Parameters
    ----------
    root : pathlib.Path
        The checkout's root; the commands run there.
    only : list of str, optional
        The result folders to regenerate (default: all).
    bench : bool
        Include ``results/bench`` (default True).
    say : callable
        Where progress lines go (default :func:`print`).

    Returns
    -------
    int
        0 when every command succeeded; 1 at the first that failed (the rest do not run).

    Raises
    ------
    RegenerateError
        If ``root`` is not a git checkout, its tree has changes outside ``results/``, or
        :func:`commands` refuses the names.
    """
    state = git_state(root)
    if state["commit"] is None:
        raise RegenerateError(f"{root} is not a git checkout: a result must name its commit")
    if state["dirty"]:
        changed = subprocess.run(["git", "status", "--porcelain", "--", ":(top)",
                                  ":(exclude,top)results"], cwd=root, capture_output=True,
                                 text=True).stdout.strip().splitlines()
        raise RegenerateError(
            "the tree has changes outside results/ (commit them first, so that every "
            f"manifest names the code that made it): {'; '.join(changed[:10])}")
    for name, command in commands(root, only, bench).items():
        start = time.perf_counter()
        say(f"regenerate {name}: {' '.join(command[1:] if command[0] == '-m' else command)}")
        done = subprocess.run([sys.executable, *command], cwd=root)
        if done.returncode:
            say(f"regenerate {name}: failed (exit {done.returncode})")
            return 1
        say(f"regenerate {name}: {time.perf_counter() - start:.0f} s")
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``stratbench regenerate`` to a parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser: result names and ``--no-bench`` are added.
    """
    parser.add_argument("names", nargs="*", metavar="NAME",
                        help="results to regenerate (default: every folder of results/)")
    parser.add_argument("--no-bench", action="store_true",
                        help="leave results/bench as it is (its committed run took about 33 minutes)")


def run(args: argparse.Namespace) -> int:
    """Handle ``stratbench regenerate`` from the checkout holding the working directory.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of :func:`add_arguments`.

    Returns
    -------
    int
        The exit status: 0 on success, 1 when a command failed, 2 (with the reason on
        stderr) when the tree or the names are refused.
    """
    try:
        return regenerate(root_of(), args.names or None, bench=not args.no_bench)
    except RegenerateError as exc:
        print(f"stratbench regenerate: {exc}", file=sys.stderr)
        return 2


