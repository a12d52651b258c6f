"""Build the static results site: an index page, a page per results folder, the files they
show copied beside them, and the site's own stylesheet and script.

The output needs nothing but a browser: no server, no network (``file://`` works). A folder
the builder made before (it holds :data:`MARKER`) is rebuilt from scratch; any other folder
that is not empty is refused.
"""

from __future__ import annotations

import re
import shutil
from importlib import resources
from pathlib import Path

from ..core.errors import UsageError
from .experiment_page import experiment_page, relative
from .index_page import index_page
from .page import SCRIPT, STYLESHEET
from .result_folder import ResultFolder, is_result_folder, read_folder

#: the file that marks a folder as a site this builder wrote (so that it may rebuild it)
MARKER = ".stratbench-site"
#: page folder names the site itself uses
RESERVED = {"assets", "index.html"}


def result_folders(paths: list[Path], out: Path | None = None) -> list[Path]:
    """Expand the command line's folders into results folders.

    Parameters
    ----------
    paths : list of pathlib.Path
        Results folders, or folders holding results folders one level down (such as
        ``results/``).
    out : pathlib.Path, optional
        The site's folder, skipped if it lies among them.

    Returns
    -------
    list of pathlib.Path
        The results folders, in the order given (a parent's children by name), each once.

    Raises
    ------
    UsageError
        A path is not a folder, or holds no results folder.
    """
    found: list[Path] = []
    skip = out.resolve() if out is not None else None
    for path in map(Path, paths):
        if not path.is_dir():
            raise UsageError(f"results folder {str(path)!r} is not a folder")
        if is_result_folder(path):
            children = [path]
        else:
            children = [p for p in sorted(path.iterdir()) if is_result_folder(p)]
            if not children:
                raise UsageError(f"{str(path)!r} holds no results (a folder with one of "
                                 f"manifest.json, cells.csv, fits.csv or report.md, or "
                                 f"folders of them)")
        found += [p for p in children if p.resolve() != skip and
                  p.resolve() not in {f.resolve() for f in found}]
    return found


def page_folder(name: str, taken: set[str]) -> str:
    """Choose the site folder of an experiment's page: its name made safe, and unique.

    Parameters
    ----------
    name : str
        The experiment's name.
    taken : set of str
        Folder names already used (the new one is added).

    Returns
    -------
    str
        Letters, digits, ``_ . -`` only; ``name-2``, ``name-3``, ... when taken.

    Examples
    --------
    >>> taken = set()
    >>> page_folder("quick", taken), page_folder("quick", taken), page_folder("a/b", taken)
    ('quick', 'quick-2', 'a_b')
    """
    base = re.sub(r"[^A-Za-z0-9_.-]", "_", name).strip(".") or "experiment"
    if base in RESERVED:
        base += "-results"
    candidate, number = base, 1
    while candidate in taken:
        number += 1
        candidate = f"{base}-{number}"
    taken.add(candidate)
    return candidate


def _prepare(out: Path) -> None:
    if out.exists() and not out.is_dir():
        raise UsageError(f"--out {str(out)!r} is a file, not a folder")
    if out.is_dir() and any(out.iterdir()):
        if not (out / MARKER).is_file():
            raise UsageError(f"--out {str(out)!r} is a folder that is not empty and holds no "
                             f"stratbench site; give an empty or new folder")
        shutil.rmtree(out)
    out.mkdir(parents=True, exist_ok=True)


def _copy_shown_files(folder: ResultFolder, target: Path) -> None:
    shown = [p for pictures in folder.pictures.values() for p in pictures] + folder.files
    for path in shown:
        destination = target / relative(folder, path)
        destination.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(path, destination)


def build_site(paths: list[Path], out: Path) -> list[Path]:
    """Write the results site of some results folders.

    Parameters
    ----------
    paths : list of pathlib.Path
        Results folders, or folders of them (:func:`result_folders`).
    out : pathlib.Path
        The site's folder: new, empty, or a site this function wrote before (rebuilt).

    Returns
    -------
    list of pathlib.Path
        The pages written, the index first.

    Raises
    ------
    UsageError
        A path holds no results, or ``out`` is a file or a foreign folder that is not empty.
    """
    out = Path(out)
    folders = [read_folder(p) for p in result_folders(paths, out)]
    _prepare(out)
    (out / MARKER).write_text("written by stratbench site; rebuilt from scratch by it\n",
                              encoding="utf-8")
    assets = resources.files(__package__) / "static"
    for name in (STYLESHEET, SCRIPT):
        (out / name).parent.mkdir(parents=True, exist_ok=True)
        (out / name).write_bytes((assets / Path(name).name).read_bytes())
    taken: set[str] = set()
    pages, linked = [], []
    for folder in folders:
        where = page_folder(folder.name, taken)
        _copy_shown_files(folder, out / where)
        (out / where / "index.html").write_text(experiment_page(folder), encoding="utf-8")
        pages.append(out / where / "index.html")
        linked.append((folder, f"{where}/index.html"))
    (out / "index.html").write_text(index_page(linked), encoding="utf-8")
    return [out / "index.html", *pages]
