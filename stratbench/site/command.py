"""``stratbench site [RESULTS_DIR ...] --out DIR``: the static results site of results folders."""

from __future__ import annotations

import argparse
from pathlib import Path

#: what ``stratbench site`` reads without folders, and where ``regenerate`` writes the site
DEFAULT_RESULTS = Path("results")
COMMITTED_SITE = DEFAULT_RESULTS / "site"
HELP = "write a static HTML site of results folders (works offline, from file://)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the arguments of ``stratbench site`` to a parser.

    Parameters
    ----------
    parser : argparse.ArgumentParser
        The subcommand's parser: results folders and ``--out`` are added.
    """
    parser.add_argument("results", nargs="*", metavar="RESULTS_DIR",
                        help=f"results folders, or folders of them (default: {DEFAULT_RESULTS}/)")
    parser.add_argument("--out", metavar="DIR", required=True,
                        help="the site's folder: new, empty, or a site written before (rebuilt)")


def run(args: argparse.Namespace) -> int:
    """Handle ``stratbench site``.

    Parameters
    ----------
    args : argparse.Namespace
        The parsed arguments of :func:`add_arguments`.

    Returns
    -------
    int
        0; a bad folder raises :class:`~stratbench.core.errors.UsageError`, which the
        command line turns into exit status 2.
    """
    from .builder import build_site

    pages = build_site([Path(p) for p in args.results] or [DEFAULT_RESULTS], Path(args.out))
    print(f"site: {len(pages) - 1} experiment pages -> {pages[0]}")
    return 0
