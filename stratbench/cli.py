"""The ``stratbench`` command: a thin layer over :func:`stratbench.run_experiment`.

Subcommands: ``run CONFIG [--out DIR] [--force | --resume] [--workers N | --scheduler ADDRESS]
[--quiet]``, ``validate CONFIG``, ``list``,
``report DIR``, ``points LAYOUT --out FILE``, ``site [RESULTS_DIR ...] --out DIR``
(:mod:`stratbench.site`), ``compare LAYOUT ... [--suite quick|standard]``
(:mod:`stratbench.compare`), ``regenerate`` and ``bench`` (:mod:`stratbench.bench`). Exit
status 0 on success, 2 for a bad config or bad arguments (the message
names the key), 1 for a failure while running, 130 when interrupted (Ctrl-C; finished cells
are kept, ``--resume`` completes the run).

At start-up the command (but for the quick ``list``) sets the C allocator for long runs
(:func:`stratbench.engine.allocator.return_large_blocks_to_the_os`: a process-wide setting the
library itself never makes).

Adding a subcommand is one entry in :data:`SUBCOMMANDS`: its name maps to
``(help, add_arguments(parser), handler(args) -> exit status)``.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib.util
import os
import sys
import traceback
from pathlib import Path
from typing import Callable

from .core.errors import ConfigError, ResultsError, UsageError
from .core.plugins import PluginError, load_plugins

EXIT_OK, EXIT_FAILURE, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
#: where ``run`` writes without ``--out``: untracked, so a run never dirties a checkout (the
#: shipped results under ``results/<name>/`` are written with ``--out`` on purpose)
LOCAL_RESULTS = Path("results") / "local"
#: subcommands that answer at once: no torch import, no allocator setting
QUICK_COMMANDS = ("list",)
#: set to print the traceback of a failure while running
DEBUG_ENV = "STRATBENCH_DEBUG"


def _say(message: str) -> None:
    print(message, file=sys.stderr)


def _usage_errors() -> tuple[type[Exception], ...]:
    """The errors that mean a bad config, directory, setting, plugin or argument (exit 2);
    an executor's own is among them once its module is loaded (only it raises one)."""
    errors = [ConfigError, ResultsError, UsageError, PluginError]
    executors = sys.modules.get("stratbench.experiment.shard_sizes")
    if executors is not None:
        errors.append(executors.ExecutorError)
    return tuple(errors)


def _add_run(parser: argparse.ArgumentParser) -> None:
    from .experiment.shard_sizes import DEFAULT_SHARD_SECONDS

    parser.add_argument("config", help="experiment config (YAML)")
    parser.add_argument("--out", metavar="DIR",
                        help=f"result directory (default: {LOCAL_RESULTS}/<experiment name>/, "
                             f"which git ignores)")
    again = parser.add_mutually_exclusive_group()
    again.add_argument("--force", action="store_true", help="overwrite existing results")
    again.add_argument("--resume", action="store_true",
                       help="complete an interrupted run in DIR (same config, same numbers)")
    parser.add_argument("--quiet", "--no-progress", dest="quiet", action="store_true",
                        help="no progress on stderr (default: a bar on a terminal, otherwise "
                             "a line every few seconds)")
    where = parser.add_mutually_exclusive_group()
    where.add_argument("--workers", type=int, metavar="N",
                       help="run shards on a local Dask cluster of N worker processes "
                            "(needs the dask extra)")
    where.add_argument("--scheduler", metavar="ADDRESS",
                       help="run shards on the Dask cluster at ADDRESS (without --workers or "
                            "--scheduler everything runs in this process, whatever the "
                            "environment says)")
    parser.add_argument("--threads-per-worker", type=int, metavar="T", default=None,
                        help="torch threads per Dask shard (default: the config's threads, "
                             "else 1)")
    parser.add_argument("--oversubscribe", action="store_true",
                        help="allow --workers x threads per worker above the core count")
    parser.add_argument("--shard-seconds", type=float, default=DEFAULT_SHARD_SECONDS,
                        metavar="S", help=f"target seconds of work per Dask shard "
                                          f"(default {DEFAULT_SHARD_SECONDS:g})")


@contextlib.contextmanager
def _dask_client(args: argparse.Namespace, experiment):
    """The Dask client the run arguments ask for, or None for an in-process run (Dask is then
    not imported)."""
    address = args.scheduler
    if not args.workers and not address:
        yield None
        return
    try:
        from .experiment import dask_executor
    except ImportError as exc:
        raise UsageError(f"--workers and --scheduler need Dask ({exc}); install the extra: "
                         f"pip install 'stratbench[dask]'") from None
    if args.workers:
        from .engine.allocator import return_large_blocks_to_the_os

        threads = args.threads_per_worker or experiment.threads or 1
        with dask_executor.local_cluster(args.workers, threads,
                                         oversubscribe=args.oversubscribe) as client:
            client.run(return_large_blocks_to_the_os)  # the workers are this command's own
            yield client
        return
    client = dask_executor.connect(address)
    if args.threads_per_worker:
        client.stratbench_threads = args.threads_per_worker
    try:
        yield client
    finally:
        client.close()


def _run(args: argparse.Namespace) -> int:
    from .experiment.run import load_config
    from .pipeline import run_experiment

    experiment = load_config(args.config)
    out = Path(args.out) if args.out else LOCAL_RESULTS / experiment.name
    with _dask_client(args, experiment) as client:
        result = run_experiment(args.config, out, force=args.force, resume=args.resume,
                                progress=not args.quiet, client=client,
                                shard_seconds=args.shard_seconds)
    verdicts = result.fits["verdict"].value_counts()
    summary = ", ".join(f"{count} {verdict}" for verdict, count in verdicts.items())
    print(f"{experiment.name}: {len(result.cells)} cells, {len(result.fits)} fits ({summary}) "
          f"-> {out}/")
    print(f"report: {out / 'report.md'}")
    return EXIT_OK


def _add_validate(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("config", help="experiment config (YAML)")


def _validate(args: argparse.Namespace) -> int:
    from .engine.budget import format_bytes
    from .engine.work_units import format_seconds
    from .experiment.preflight import estimate_cells
    from .experiment.run import expand_cells, load_config

    experiment = load_config(args.config)  # refuses cells that cannot fit (experiment.preflight)
    cells = expand_cells(experiment)
    estimates = estimate_cells(experiment, cells)
    peak = max(e.peak_bytes for e in estimates)
    seconds = sum(e.seconds for e in estimates)
    print(f"{args.config}: valid; experiment {experiment.name!r}, {len(cells)} cells of "
          f"{experiment.trials} trials; estimated peak {format_bytes(peak)} per cell, about "
          f"{format_seconds(seconds)} in all (a rough figure)")
    return EXIT_OK


def _add_list(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--theory", action="store_true",
                        help="print the theory table: each layout's expected variance slopes, "
                             "declared by the layout itself, with its sources")


def _list(args: argparse.Namespace) -> int:
    """Built-ins from the static index (no torch import); with plugins, the live registries."""
    from . import catalog

    if args.theory:
        from .analysis.theory import theory_table

        print(theory_table())
        return EXIT_OK
    print(catalog.format_catalog(catalog.live_catalog() if args.plugin
                                 else catalog.static_catalog()))
    return EXIT_OK


def _add_report(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("dir", help="result directory of a finished run")


def _report(args: argparse.Namespace) -> int:
    from .report.markdown import write_report

    try:
        path = write_report(args.dir)
    except FileNotFoundError as exc:
        raise UsageError(str(exc)) from None
    print(f"report: {path}")
    return EXIT_OK


Handler = Callable[[argparse.Namespace], int]
#: name -> (help, add_arguments, handler); extend to add a subcommand
SUBCOMMANDS: dict[str, tuple[str, Callable[[argparse.ArgumentParser], None], Handler]] = {
    "run": ("run an experiment config and write its results", _add_run, _run),
    "validate": ("check a config in full without running it", _add_validate, _validate),
    "list": ("list layouts, integrands and warps with their parameters", _add_list, _list),
    "report": ("recompute report.md and plots from stored tables", _add_report, _report),
    "points": ("draw a layout's point set (.png) or write sets to .dat/.csv/.npy files",
               lambda parser: _points().add_arguments(parser), lambda args: _points().run(args)),
}


def _points():
    from . import points

    return points


def _bench_module():
    from . import bench

    return bench


if importlib.util.find_spec("stratbench.bench") is not None:  # where that package is present
    SUBCOMMANDS["bench"] = (
        "measure engine speed against the RNG bound, peer libraries and error",
        lambda parser: _bench_module().add_arguments(parser),
        lambda args: _bench_module().run(args))


def _compare():
    from . import compare

    return compare


SUBCOMMANDS["compare"] = (
    "run a comparison suite with your layouts beside the baselines; write a leaderboard",
    lambda parser: _compare().add_arguments(parser), lambda args: _compare().run(args))


def _regenerate():
    from . import regenerate

    return regenerate


def _site():
    from .site import command

    return command


SUBCOMMANDS["site"] = (
    "write a static HTML site of results folders (works offline, from file://)",
    lambda parser: _site().add_arguments(parser), lambda args: _site().run(args))

SUBCOMMANDS["regenerate"] = (
    "run every committed result again from a clean, committed tree",
    lambda parser: _regenerate().add_arguments(parser), lambda args: _regenerate().run(args))


def command_of(argv: list[str]) -> str | None:
    """The subcommand an argument list names: its first word that is one, else None.

    Parameters
    ----------
    argv : list of str
        The arguments after the program name.

    Returns
    -------
    str or None
        A name of :data:`SUBCOMMANDS`, or None (``stratbench --help``, a typo).
    """
    for word in argv:
        if word in SUBCOMMANDS:
            return word
        if not word.startswith("-"):
            return None
    return None


def build_parser(only: str | None = "") -> argparse.ArgumentParser:
    """Build the argument parser of the ``stratbench`` command.

    Parameters
    ----------
    only : str or None, default ""
        ``""``: every subcommand with all its options; a subcommand's name: that one with its
        options, the others by name and help only; None: every one by name and help only.
        A subcommand's options may import heavy modules (torch, the layouts), so ``main``
        builds those of the command it runs alone and ``stratbench --help`` none.

    Returns
    -------
    argparse.ArgumentParser
        A parser with every subcommand of :data:`SUBCOMMANDS`, each with a repeatable
        ``--plugin MODULE`` and its handler as the ``handler`` default.
    """
    parser = argparse.ArgumentParser(
        prog="stratbench",
        description="Measure how stratified layouts reduce Monte Carlo variance.")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name, (help_text, add_arguments, handler) in SUBCOMMANDS.items():
        sub = commands.add_parser(name, help=help_text, description=help_text)
        if only == "" or only == name:
            add_arguments(sub)
        sub.add_argument("--plugin", action="append", default=[], metavar="MODULE",
                         help="import MODULE (a module name or a .py path) first, so that the "
                              "layouts, integrands and warps it registers can be used; repeatable")
        sub.set_defaults(handler=handler)
    return parser


def main(argv: list[str] | None = None) -> int:
    """Run the ``stratbench`` command: parse the arguments, load plugins, run the handler.

    Errors become messages on stderr and exit statuses, not tracebacks (set
    ``STRATBENCH_DEBUG`` to see the traceback of a failure while running).

    Parameters
    ----------
    argv : list of str, optional
        The arguments after the program name (default ``sys.argv[1:]``).

    Returns
    -------
    int
        The exit status: 0 on success, 2 for a bad config, result directory, executor
        setting, plugin or argument, 1 for a failure while running, 130 when interrupted.
        Bad arguments make argparse exit with status 2 itself.
    """
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser(command_of(argv)).parse_args(argv)  # exits 2 on bad arguments
    if args.command not in QUICK_COMMANDS:
        from .engine.allocator import return_large_blocks_to_the_os  # imports torch

        return_large_blocks_to_the_os()
    try:
        load_plugins(args.plugin)
        return args.handler(args)
    except _usage_errors() as exc:
        _say(f"stratbench {args.command}: {exc}")
        return EXIT_USAGE
    except KeyboardInterrupt:
        _say(f"stratbench {args.command}: interrupted; finished cells are kept "
             f"(complete the run with --resume)")
        return EXIT_INTERRUPTED
    except Exception as exc:  # a failure while running: message, not traceback
        if os.environ.get(DEBUG_ENV):
            traceback.print_exc()
        _say(f"stratbench {args.command}: {type(exc).__name__}: {exc}")
        return EXIT_FAILURE


if __name__ == "__main__":
    sys.exit(main())
