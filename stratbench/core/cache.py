"""The user cache directory for constructions worth keeping between runs (never the repository).

``$STRATBENCH_CACHE`` if set, else ``$XDG_CACHE_HOME/stratbench``, else ``~/.cache/stratbench``.
Files are written atomically (a temporary file renamed into place), so concurrent runs that
build the same object both succeed and read a complete file.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

import numpy as np

#: environment variable that overrides the cache directory
ENV = "STRATBENCH_CACHE"

_UMASK = os.umask(0)
os.umask(_UMASK)
#: the permissions ``open()`` gives a new file under this process's umask (``mkstemp`` gives
#: 0600, which would keep a shared cache's files from its other users)
FILE_MODE = 0o666 & ~_UMASK


def cache_dir() -> Path:
    """The cache directory (not created)."""
    if os.environ.get(ENV):
        return Path(os.environ[ENV]).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base).expanduser() / "stratbench"


def load_array(name: str) -> np.ndarray | None:
    """The cached array ``name`` (a file name ending in .npy), or None if absent or unreadable."""
    path = cache_dir() / name
    try:
        return np.load(path, allow_pickle=False)
    except (OSError, ValueError):
        return None


def save_array(name: str, array: np.ndarray) -> Path | None:
    """Store ``array`` as ``name``; returns the path, or None if the directory is not writable
    (a cache is an optimisation: failing to write it never fails a run)."""
    return _save(name, lambda out: np.save(out, array, allow_pickle=False))


def save_text(name: str, text: str, mode: int | None = None) -> Path | None:
    """Store ``text`` (UTF-8) as ``name``; returns the path, or None as :func:`save_array`.
    ``mode``: the file's permissions (default :data:`FILE_MODE`)."""
    return _save(name, lambda out: out.write(text.encode()), mode)


#: permissions of cached code: writable by its owner only, whatever the umask
CODE_MODE = 0o644 & ~_UMASK


def trusted_code(path: Path, source: str) -> bool:
    """Whether the cached file ``path`` may be run as the code ``source``: it holds exactly
    that text, it is a regular file owned by this user (or root), and neither it nor its
    folder can be written by other users (a folder with the sticky bit, like /tmp, only by
    their owners). A file planted in a shared cache fails one of these and is never run."""
    try:
        info = path.lstat()
        folder = path.parent.stat()
        held = path.read_bytes()
    except OSError:
        return False
    others = stat.S_IWGRP | stat.S_IWOTH
    owners = {os.getuid(), 0}
    if not stat.S_ISREG(info.st_mode) or info.st_uid not in owners or info.st_mode & others:
        return False
    if folder.st_mode & others and not folder.st_mode & stat.S_ISVTX:
        return False
    return held == source.encode()


def _save(name: str, write, mode: int | None = None) -> Path | None:
    """Write a file of the cache atomically: ``write(handle)`` into a temporary, renamed."""
    path = cache_dir() / name
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, temporary = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
        with os.fdopen(handle, "wb") as out:
            write(out)
        os.chmod(temporary, FILE_MODE if mode is None else mode)
        os.replace(temporary, path)
    except OSError:
        return None
    return path
