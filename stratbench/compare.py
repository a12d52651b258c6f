"""``stratbench compare MY_LAYOUT [...] --plugin mypkg [--suite quick|standard|FILE]
[--out DIR]``: run a shipped comparison suite with the user's layouts beside the baselines the
field compares against, then write the leaderboard (:mod:`stratbench.report.leaderboard`)
into the results folder beside the usual tables and report.

A suite is an experiment config (``configs/compare_standard.yaml``, ``compare_quick.yaml``);
``compare`` adds the user's layouts to its ``layouts`` and the ``--plugin`` modules to its
``plugins`` (files by absolute path, so the stored config runs again from anywhere), and runs
it through :func:`stratbench.run_experiment`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .core.errors import UsageError
from .core.strict_yaml import read_yaml

#: suite name -> its config (a checkout's ``configs/``)
SUITES = {name: Path(__file__).resolve().parents[1] / "configs" / f"compare_{name}.yaml"
          for name in ("standard", "quick")}
#: where ``compare`` writes without ``--out`` (git ignores it)
LOCAL_RESULTS = Path("results") / "local"


def suite_config(suite: str, layouts, plugins=()) -> dict:
    """The config of a comparison: a suite with the user's layouts and plugins added.

    Parameters
    ----------
    suite : str
        ``"standard"``, ``"quick"`` or the path of a suite's YAML file.
    layouts : sequence of str
        The user's layouts, each a registered name or ``name:key=value,...`` (YAML values).
    plugins : sequence of str, optional
        Plugin modules or ``.py`` paths (relative paths: of the current directory).

    Returns
    -------
    dict
        The config, named ``compare_<suite>_<layouts>``.

    Raises
    ------
    UsageError
        For an unknown suite, no layout, or a layout already among the baselines.
    """
    path = SUITES.get(suite, Path(suite))
    if not path.is_file():
        raise UsageError(f"--suite {suite!r}: not a suite ({', '.join(SUITES)}) nor a YAML "
                         f"file (looked for {str(path.resolve())!r})")
    if not layouts:
        raise UsageError("compare needs at least one layout (a registered name, e.g. from "
                         "--plugin my_layouts.py)")
    config = dict(read_yaml(path))
    entries = [_entry(spec) for spec in layouts]
    labels = {_label(e) for e in config.get("layouts", [])}
    for entry in entries:
        if _label(entry) in labels:
            raise UsageError(f"layout {_label(entry)!r} is a baseline of the suite already; "
                             f"give yours a label: {entry['name']}:label=mine")
    config["layouts"] = list(config.get("layouts", [])) + entries
    config["plugins"] = list(config.get("plugins", [])) + [_plugin(p) for p in plugins]
    config["name"] = "_".join([config.get("name", "compare")] + [_label(e) for e in entries])
    return config


def _label(entry) -> str:
    if isinstance(entry, str):
        return entry
    return entry.get("label") or entry["name"]


def _entry(spec: str) -> dict:
    """``name`` or ``name:key=value,key=value`` (values read as YAML) -> a layout entry."""
    import yaml

    name, _, rest = spec.partition(":")
    entry = {"name": name}
    for item in filter(None, rest.split(",")):
        key, sep, value = item.partition("=")
        if not sep:
            raise UsageError(f"layout {spec!r}: expected key=value after ':', got {item!r}")
        entry[key.strip()] = yaml.safe_load(value)
    return entry


def _plugin(spec: str) -> str:
    if spec.endswith(".py") or "/" in spec or "\\" in spec:
        return str(Path(spec).expanduser().resolve())
    return spec


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the ``compare`` options to ``parser``.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser.
    """
    parser.add_argument("layouts", nargs="+", metavar="LAYOUT",
                        help="your layouts: registered names (load yours with --plugin), each "
                             "optionally with parameters, e.g. mine:strata=4,label=mine4")
    parser.add_argument("--suite", default="standard",
                        help="standard (dims 2, 4, 8; minutes), quick (dims 2, 4; seconds) or "
                             "a suite's YAML file (default: standard)")
    parser.add_argument("--out", metavar="DIR",
                        help=f"result directory (default: {LOCAL_RESULTS}/<suite>_<layouts>/)")
    parser.add_argument("--force", action="store_true", help="overwrite existing results")
    parser.add_argument("--quiet", action="store_true", help="no progress on stderr")


def run(args: argparse.Namespace) -> int:
    """Run the comparison ``args`` asks for and write its leaderboard.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed ``compare`` arguments (``layouts``, ``suite``, ``out``, ``force``,
        ``quiet``, ``plugin``).

    Returns
    -------
    int
        0: the run, its report and ``leaderboard.csv`` / ``leaderboard.md`` are written.
    """
    from .pipeline import run_experiment
    from .report.leaderboard import leaderboard, write_leaderboard

    config = suite_config(args.suite, args.layouts, args.plugin)
    out = Path(args.out) if args.out else LOCAL_RESULTS / config["name"]
    result = run_experiment(config, out, force=args.force, progress=not args.quiet)
    yours = [_label(_entry(spec)) for spec in args.layouts]
    board = leaderboard(result.cells, result.fits, yours)
    csv, markdown = write_leaderboard(out, board)
    mine = board[board["yours"]]
    print(f"{config['name']}: {len(result.cells)} cells; your layouts' ranks: "
          + ", ".join(f"{r.layout} {r.rank} ({r.smoothness}, dim {r.dim})"
                      for r in mine.itertuples()))
    print(f"leaderboard: {markdown} and {csv}")
    return 0
