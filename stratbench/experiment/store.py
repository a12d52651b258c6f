"""The result directory of a run: the manifest, per-cell files, resume and the tidy tables.

A result directory ``results/<experiment>/`` holds::

    manifest.json      the resolved config, the config file's path and hash, seed, versions,
                       threads, git commit, machine, executor, times; "status" is "incomplete"
                       (with a note such as "incomplete, 15 of 192 cells; use --resume") until
                       the last cell is written
    run.lock           while a run writes here: its pid and host (see :class:`RunLock`)
    cells/<id>.json    one file per finished cell (its key, position, row and the shards that
                       computed it: trials, seconds, threads, worker, host), written as it
                       finishes
    cells.csv          every cell, one row each (assembled from cells/; floats round-trip)
    cells.parquet      the same table, when pyarrow is importable
    fits.csv           one row per integrand x dim x layout x warp: fitted and expected slopes
    pixels.json        the dots-into-pixels picture of the config's layouts (points, counts)
    report.md, plots/  recomputed from the tables by ``stratbench report DIR``

Every file is written atomically (:mod:`stratbench.core.files`), so an interrupted run leaves
only whole files behind; clearing leftovers never removes the temporary file of a writer that
is still alive.
"""

from __future__ import annotations

import importlib.util
import io
import json
import time
from pathlib import Path
from typing import Any

import pandas as pd
import torch

from ..core.errors import ResultsError
from ..core.files import (TEMPORARY_NAME, atomic_write_bytes, host_tag, read_table, write_json,
                          write_table)
from ..core.processes import process_alive
from ..core.provenance import command_line, git_state, machine, now, package_versions
from .run_lock import RunLock

MANIFEST, CELLS_DIR, CELLS_CSV, CELLS_PARQUET, FITS_CSV, LOCK = (
    "manifest.json", "cells", "cells.csv", "cells.parquet", "fits.csv", "run.lock")
REPORT, PLOTS_DIR = "report.md", "plots"
PIXELS_JSON = "pixels.json"
#: folder of the error images of a run with ``image``, one JSON file per cell
ERROR_IMAGES_DIR = "error_images"
INCOMPLETE, COMPLETE = "incomplete", "complete"


def incomplete_note(done: int, total: int) -> str:
    """Word the manifest's and the report's note for a run that has not finished.

    Parameters
    ----------
    done : int
        Cells finished.
    total : int
        Cells of the run.

    Returns
    -------
    str
        E.g. ``"incomplete, 15 of 192 cells; use --resume to complete the run"``.
    """
    return f"incomplete, {done} of {total} cells; use --resume to complete the run"


def new_manifest(config: dict, cells_total: int, resolved_ns: dict) -> dict[str, Any]:
    """Start the manifest of a run that begins now.

    Parameters
    ----------
    config : dict
        The resolved config as plain data (``Experiment.to_dict`` round-tripped through
        JSON); its ``name`` and ``seed`` are copied to the top level.
    cells_total : int
        Cells of the run.
    resolved_ns : dict
        Layout label -> dim -> the n used (:func:`~stratbench.experiment.cells.resolved_ns`).

    Returns
    -------
    dict
        Status ``"incomplete"`` with no cells done, the start time, torch's thread count, the
        package versions, the git state, the machine and the command line; ``config_file``
        and ``finished`` are None until set.
    """
    return {
        "experiment": config["name"], "status": INCOMPLETE,
        "note": incomplete_note(0, cells_total), "config": config, "config_file": None,
        "seed": config["seed"], "resolved_ns": resolved_ns, "cells_total": cells_total,
        "cells_done": 0, "started": now(), "finished": None, "resumed": [],
        "torch_threads": torch.get_num_threads(), "versions": package_versions(),
        "git": git_state(), "machine": machine(), "argv": command_line(),
    }


class ResultDir:
    """The files of one experiment's results (see the module docstring for the layout).

    Parameters
    ----------
    root : str or pathlib.Path
        The result directory (it need not exist yet).
    """

    def __init__(self, root: str | Path):
        self.root = Path(root)

    def path(self, name: str) -> Path:
        """Give the path of one of the directory's files.

        Parameters
        ----------
        name : str
            The file's name in the directory (``MANIFEST``, ``CELLS_CSV``, ...).

        Returns
        -------
        pathlib.Path
            ``root / name``.
        """
        return self.root / name

    def has_results(self) -> bool:
        """Tell whether the directory already holds results.

        Returns
        -------
        bool
            Whether there is a manifest, a cells table or a cell file.
        """
        cells = self.path(CELLS_DIR)
        return (self.path(MANIFEST).exists() or self.path(CELLS_CSV).exists()
                or (cells.is_dir() and any(cells.glob("*.json"))))

    def clear(self) -> None:
        """Remove this directory's result files (only those stratbench writes)."""
        for name in (MANIFEST, CELLS_CSV, CELLS_PARQUET, FITS_CSV, REPORT, PIXELS_JSON,
                     "quality.json", "quality_fits.csv"):
            self.path(name).unlink(missing_ok=True)
        for folder, pattern in ((CELLS_DIR, "*.json"), (PLOTS_DIR, "*.png")):
            for file in self.path(folder).glob(pattern):
                file.unlink()
        self.remove_temporaries()

    def temporaries(self) -> list[Path]:
        """List the temporary files of atomic writes, finished or not.

        Returns
        -------
        list of pathlib.Path
            Hidden ``*.tmp`` files in this directory and its cells folder.
        """
        return [*self.root.glob(".*.tmp"), *self.path(CELLS_DIR).glob(".*.tmp")]

    def remove_temporaries(self) -> int:
        """Delete the temporary files that killed writers left behind.

        A temporary file whose name says its writer is alive on this host, or ran on another
        host, is kept: only a file of a dead writer (or of unknown origin) is removed.

        Returns
        -------
        int
            How many files were removed.
        """
        removed = 0
        here = host_tag()
        for file in self.temporaries():
            match = TEMPORARY_NAME.search(file.name)
            if match and (match.group(2) != here or process_alive(int(match.group(1)))):
                continue
            file.unlink(missing_ok=True)
            removed += 1
        return removed

    def read_manifest(self) -> dict[str, Any] | None:
        """Read the stored manifest.

        Returns
        -------
        dict or None
            The manifest, or None if there is none.
        """
        path = self.path(MANIFEST)
        return json.loads(path.read_text(encoding="utf-8")) if path.exists() else None

    def write_manifest(self, manifest: dict[str, Any]) -> None:
        """Write the manifest atomically, replacing the stored one.

        Parameters
        ----------
        manifest : dict
            The whole manifest (JSON-able).
        """
        write_json(self.path(MANIFEST), manifest)

    def write_cell(self, cell_id: str, key: dict[str, Any], row: dict[str, Any], *,
                   position: int | None = None, shards: list[dict] | None = None) -> None:
        """Write one finished cell atomically, as ``cells/<cell_id>.json``.

        Parameters
        ----------
        cell_id : str
            The cell's id (:attr:`~stratbench.experiment.cells.Cell.id`).
        key : dict
            What names the cell (:attr:`~stratbench.experiment.cells.Cell.key`).
        row : dict
            Its table row.
        position : int, optional
            Its position in the config's cell order.
        shards : list of dict, optional
            The shards that computed it (:meth:`~stratbench.experiment.shards.ShardResult.record`:
            trial ranges, seconds, worker); default none.
        """
        write_json(self.path(CELLS_DIR) / f"{cell_id}.json",
                   {"key": key, "position": position, "row": row, "shards": shards or []})

    def read_cells(self) -> dict[str, dict[str, Any]]:
        """Read every finished cell.

        Returns
        -------
        dict of str to dict
            Cell id -> ``{"key": ..., "position": ..., "row": ..., "shards": ...}``, in the
            order of the ids.
        """
        return {path.stem: json.loads(path.read_text(encoding="utf-8"))
                for path in sorted(self.path(CELLS_DIR).glob("*.json"))}

    def write_tables(self, cells: pd.DataFrame, fits: pd.DataFrame) -> None:
        """Write the finished tables atomically.

        Parameters
        ----------
        cells : pandas.DataFrame
            The cells table, written as ``cells.csv`` (and ``cells.parquet`` if pyarrow is
            importable).
        fits : pandas.DataFrame
            The fits table, written as ``fits.csv``.
        """
        write_table(self.path(CELLS_CSV), cells)
        write_table(self.path(FITS_CSV), fits)
        if importlib.util.find_spec("pyarrow") is None:
            return
        buffer = io.BytesIO()
        cells.to_parquet(buffer, index=False)
        atomic_write_bytes(self.path(CELLS_PARQUET), buffer.getvalue())

    def is_complete(self) -> bool:
        """Tell whether a finished run's tables are here.

        Returns
        -------
        bool
            Whether ``cells.csv`` exists.
        """
        return self.path(CELLS_CSV).exists()

    def read_cells_table(self) -> pd.DataFrame:
        """Read the stored cells table, or the finished cells of an interrupted run.

        Returns
        -------
        pandas.DataFrame
            ``cells.csv``; for an interrupted run (no ``cells.csv`` yet) the finished cells'
            rows in config order.

        Raises
        ------
        FileNotFoundError
            Naming the directory, when it holds neither ``cells.csv`` nor a finished cell.
        """
        path = self.path(CELLS_CSV)
        if path.exists():
            return read_table(path)
        stored = sorted(self.read_cells().values(),
                        key=lambda data: (data.get("position") is None, data.get("position") or 0))
        if not stored:
            raise FileNotFoundError(f"no {CELLS_CSV} and no finished cells in {self.root}: is "
                                    f"it a stratbench result directory?")
        return pd.DataFrame([data["row"] for data in stored])




def write_pixels(root: str | Path, picture: dict[str, Any]) -> Path:
    """Write the dots-into-pixels picture into a result directory, atomically.

    Parameters
    ----------
    root : str or pathlib.Path
        The result directory.
    picture : dict
        The picture (:func:`stratbench.experiment.pictures.pixel_coverage`).

    Returns
    -------
    pathlib.Path
        The file written, ``root / "pixels.json"``.
    """
    path = Path(root) / PIXELS_JSON
    write_json(path, picture)
    return path


def read_pixels(root: str | Path) -> dict[str, Any] | None:
    """Read the stored dots-into-pixels picture of a result directory.

    Parameters
    ----------
    root : str or pathlib.Path
        The result directory.

    Returns
    -------
    dict or None
        The picture, or None when there is no ``pixels.json`` (a directory written before
        the picture was stored, or by a run without it).
    """
    path = Path(root) / PIXELS_JSON
    return json.loads(path.read_text(encoding="utf-8")) if path.exists() else None


def write_error_image(root: str | Path, cell_id: str, picture: dict[str, Any]) -> Path:
    """Write one cell's error image and spectrum into a result directory, atomically.

    Parameters
    ----------
    root : str or pathlib.Path
        The result directory.
    cell_id : str
        The cell's id.
    picture : dict
        ``key`` (the cell's), ``image``, ``error`` (rows of per-pixel errors),
        ``spectrum_radius`` and ``spectrum_power``.

    Returns
    -------
    pathlib.Path
        The file written, ``root / "error_images" / "<cell_id>.json"``.
    """
    path = Path(root) / ERROR_IMAGES_DIR / f"{cell_id}.json"
    path.parent.mkdir(parents=True, exist_ok=True)
    write_json(path, picture)
    return path


def read_error_images(root: str | Path) -> dict[str, dict[str, Any]]:
    """Read the stored error images of a result directory.

    Parameters
    ----------
    root : str or pathlib.Path
        The result directory.

    Returns
    -------
    dict of str to dict
        Cell id -> what :func:`write_error_image` wrote, by id; empty for a run without
        ``image``.
    """
    folder = Path(root) / ERROR_IMAGES_DIR
    if not folder.is_dir():
        return {}
    return {path.stem: json.loads(path.read_text(encoding="utf-8"))
            for path in sorted(folder.glob("*.json"))}


class ResultStore:
    """One run's hold on a result directory: opening it (fresh, ``force`` or ``resume``), the
    lock, each finished cell, the manifest, and the finished tables.

    Use :meth:`open`, then :meth:`write_cell` as cells finish, :meth:`finish` at the end and
    :meth:`close` always (it releases the lock; a ``with`` block does so).

    Parameters
    ----------
    root : str or pathlib.Path
        The result directory. The constructor touches no file: :meth:`open` does.

    Attributes
    ----------
    dir : ResultDir
        The directory's files.
    root : pathlib.Path
        The result directory.
    lock : RunLock
        Its ``run.lock``.
    manifest : dict
        The manifest as this run last wrote it.
    done : dict of str to dict
        Finished cells by id, as stored (kept from earlier runs when resuming).
    """

    def __init__(self, root: str | Path):
        self.dir = ResultDir(root)
        self.root = self.dir.root
        self.lock = RunLock(self.dir.path(LOCK))
        self.manifest: dict[str, Any] = {}
        self.done: dict[str, dict] = {}

    @classmethod
    def open(cls, root: str | Path, *, config: dict, cells: list[tuple[str, dict]],
             resolved_ns: dict, force: bool = False, resume: bool = False,
             config_file: dict | None = None, executor: dict | None = None) -> "ResultStore":
        """Lock a result directory and prepare it for a run.

        A fresh run (or ``force``) clears the old results and writes a new manifest; a
        ``resume`` keeps the stored cells whose key still matches, clears dead writers'
        temporary files and records the resumption in the manifest.

        Parameters
        ----------
        root : str or pathlib.Path
            The result directory (made if missing).
        config : dict
            The resolved config as plain data, as stored in the manifest.
        cells : list of (str, dict)
            ``(id, key)`` of every cell of the run, in config order.
        resolved_ns : dict
            Layout label -> dim -> the n used, for the manifest.
        force : bool
            Overwrite results already there (default False).
        resume : bool
            Complete the interrupted run there (default False); its config must equal
            ``config``.
        config_file : dict, optional
            The config file's identity (:func:`stratbench.core.provenance.file_identity`).
        executor : dict, optional
            What runs the shards (an executor's ``describe()``).

        Returns
        -------
        ResultStore
            The store, holding the lock; the manifest says ``"incomplete"``.

        Raises
        ------
        ResultsError
            If both ``force`` and ``resume`` are given; ``root`` or a parent is a file or
            cannot be made; ``resume`` finds no directory, results or manifest there, or a
            stored config that differs; results exist and neither ``force`` nor ``resume``
            was given; or another run holds the lock.
        """
        if force and resume:
            raise ResultsError("choose one of force (start again) and resume (complete a run)")
        store = cls(root)
        store._check_place(resume)
        store.lock.acquire()
        try:
            store._prepare(config, cells, resolved_ns, force, resume, config_file, executor)
        except BaseException:
            store.close()
            raise
        return store

    def _check_place(self, resume: bool) -> None:
        root = self.root
        blocker = next((p for p in (root, *root.parents) if p.exists() and not p.is_dir()), None)
        if blocker is not None:
            raise ResultsError(f"cannot write results to {root}: {blocker} is a file, not a "
                               f"directory; choose a directory for --out")
        if resume and not root.is_dir():
            raise ResultsError(f"cannot resume {root}: no such directory; run without "
                               f"--resume to start a new run there")
        if resume and not self.dir.has_results():
            raise ResultsError(f"cannot resume {root}: it holds no results; run without "
                               f"--resume to start a new run there")
        try:
            root.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise ResultsError(f"cannot create the result directory {root}: "
                               f"{exc.strerror or exc}") from None

    def _prepare(self, config, cells, resolved_ns, force, resume, config_file, executor):
        history = {"at": now(), "git": git_state(), "versions": package_versions(),
                   "config_file": config_file, "executor": executor}
        if self.lock.took_over:
            history["took_over_lock_of"] = self.lock.took_over
        if resume:
            stored = self.dir.read_manifest()
            if stored is None:
                raise ResultsError(f"cannot resume {self.root}: it has no manifest.json")
            if stored.get("config") != config:
                old = stored.get("config", {})
                changed = sorted(k for k in set(config) | set(old) if config.get(k) != old.get(k))
                raise ResultsError(
                    f"cannot resume {self.root}: its config differs from this one in "
                    f"{', '.join(changed)}; run with --force to start again, or --out elsewhere")
            self.dir.remove_temporaries()
            stored["resumed"] = [*stored.get("resumed", []), history]
            keys = dict(cells)
            self.done = {cid: data for cid, data in self.dir.read_cells().items()
                         if keys.get(cid) == data.get("key")}
            self.manifest = stored
        else:
            if self.dir.has_results() and not force:
                raise ResultsError(
                    f"{self.root} already holds results; pass --force to overwrite them, or "
                    f"--resume to complete an interrupted run")
            self.dir.clear()
            self.manifest = new_manifest(config, len(cells), resolved_ns)
            self.manifest.update(config_file=config_file, executor=executor,
                                 took_over_lock_of=self.lock.took_over)
        self._seconds_before = float(self.manifest.get("run_seconds") or 0.0)
        self._started = time.perf_counter()
        self.manifest.update(status=INCOMPLETE, cells_done=len(self.done),
                             note=incomplete_note(len(self.done), self.manifest["cells_total"]))
        self.dir.write_manifest(self.manifest)

    def _run_seconds(self) -> float:
        """Wall time of this directory's runs so far (the earlier runs' and this one's)."""
        return round(self._seconds_before + time.perf_counter() - self._started, 3)

    def write_cell(self, cell_id: str, key: dict, row: dict, *, position: int,
                   shards: list[dict]) -> None:
        """Write one finished cell atomically, then the manifest's count of finished cells.

        Parameters
        ----------
        cell_id : str
            The cell's id.
        key : dict
            What names the cell.
        row : dict
            Its table row.
        position : int
            Its position in the config's cell order.
        shards : list of dict
            The records of the shards that computed it.
        """
        self.dir.write_cell(cell_id, key, row, position=position, shards=shards)
        self.done[cell_id] = {"key": key, "position": position, "row": row, "shards": shards}
        total = self.manifest["cells_total"]
        self.manifest.update(cells_done=len(self.done), note=incomplete_note(len(self.done), total),
                             run_seconds=self._run_seconds())
        self.dir.write_manifest(self.manifest)

    def record_stop(self, exc: BaseException) -> None:
        """Record in the manifest why the run stopped before finishing.

        The finished cells stay, and the entry stays in the manifest's ``stops`` after a
        ``--resume`` completes the run.

        Parameters
        ----------
        exc : BaseException
            What stopped it: an interrupt (:class:`KeyboardInterrupt`), an allocation
            failure, any other error.
        """
        interrupted = isinstance(exc, KeyboardInterrupt)
        reason = "interrupted" if interrupted else f"{type(exc).__name__}: {exc}"
        total = self.manifest["cells_total"]
        stops = self.manifest.get("stops") or []
        self.manifest.update(
            stops=[*stops, {"at": now(), "error": type(exc).__name__, "message": reason,
                            "cells_done": len(self.done)}],
            note=f"stopped ({reason}); {incomplete_note(len(self.done), total)}",
            run_seconds=self._run_seconds())
        self.dir.write_manifest(self.manifest)

    def worker_seconds(self) -> float:
        """Sum the time the shards of the finished cells took.

        Returns
        -------
        float
            Seconds summed over the shards of every finished cell (those of earlier runs of a
            resumed directory included).
        """
        return sum(float(shard.get("seconds", 0.0)) for data in self.done.values()
                   for shard in data.get("shards", []))

    def finish(self, cells: pd.DataFrame, fits: pd.DataFrame, **details: Any) -> None:
        """Write the tables and mark the run complete in the manifest.

        Parameters
        ----------
        cells : pandas.DataFrame
            The cells table.
        fits : pandas.DataFrame
            The fits table.
        **details
            More manifest entries (e.g. ``executor``, ``torch_threads``), written as given.
        """
        self.dir.write_tables(cells, fits)
        self.manifest.update(
            status=COMPLETE, note=None, cells_done=len(cells), finished=now(),
            run_seconds=self._run_seconds(), worker_seconds=round(self.worker_seconds(), 3),
            **details)
        self.dir.write_manifest(self.manifest)

    def close(self) -> None:
        """Release the lock; calling it again does nothing."""
        self.lock.release()

    def __enter__(self) -> "ResultStore":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
