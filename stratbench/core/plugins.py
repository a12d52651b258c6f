"""Plugins: a user's module that registers layouts, integrands or warps, loaded by name.

A plugin is an importable module name (``mypkg.samplers``) or a path to a ``.py`` file; it
registers its classes on import, e.g. ``stratbench.samplers.register("my_layout")(MyLayout)``.
Configs name plugins under ``plugins:``; the CLI takes ``--plugin`` (repeatable).
"""

from __future__ import annotations

import importlib
import importlib.util
import sys
from pathlib import Path
from types import ModuleType

from .errors import StratbenchValueError


class PluginError(StratbenchValueError):
    """A plugin module could not be found or raised while it was imported."""


def _from_file(path: Path) -> ModuleType:
    path = path.resolve()
    name = f"stratbench_plugin_{path.stem}_{abs(hash(str(path))):x}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise PluginError(f"plugin {str(path)!r} is not a Python file")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        spec.loader.exec_module(module)
    except BaseException:
        del sys.modules[name]
        raise
    return module


def _import(name: str) -> ModuleType:
    try:
        return importlib.import_module(name)
    except ModuleNotFoundError as exc:
        if exc.name != name.split(".")[0] or "" in sys.path:
            raise
    sys.path.insert(0, "")  # the console script has no current directory on sys.path
    try:
        return importlib.import_module(name)
    finally:
        sys.path.remove("")


def load_plugin(spec: str, base: Path | None = None) -> ModuleType:
    """Import a plugin once and return its module.

    Parameters
    ----------
    spec : str
        An importable module name (``"mypkg.samplers"``; the current directory is searched
        too) or a path to a ``.py`` file (any spec ending in ``.py`` or holding a path
        separator). A file is imported under a name derived from its resolved path, so
        loading it again returns the same module.
    base : pathlib.Path, optional
        The folder a relative ``.py`` path is found in (a config's own folder); default the
        current directory.

    Returns
    -------
    types.ModuleType
        The imported module (its classes are registered by then).

    Raises
    ------
    PluginError
        If ``spec`` is not a non-empty string, if the module or file cannot be found, or if
        importing it raised (the message says what it raised).
    """
    if not isinstance(spec, str) or not spec.strip():
        raise PluginError(f"a plugin is a module name or a .py path, got {spec!r}")
    try:
        if spec.endswith(".py") or "/" in spec or "\\" in spec:
            path = Path(spec).expanduser()
            where = "the config's folder" if base is not None else "the current directory"
            if not path.is_absolute():
                path = (Path(base) if base is not None else Path.cwd()) / path
            if not path.is_file():
                looked = (f" (looked for {str(path.resolve())!r}"
                          + ("" if Path(spec).is_absolute() else f", relative to {where}")
                          + ")")
                raise PluginError(f"plugin file {spec!r} does not exist{looked}")
            return _from_file(path)
        return _import(spec)
    except PluginError:
        raise
    except ModuleNotFoundError as exc:
        raise PluginError(f"cannot import plugin {spec!r}: {exc} (looked on the Python path "
                          f"and in the current directory {str(Path.cwd())!r}; a file is "
                          f"named by its path, e.g. 'mine.py')") from None
    except Exception as exc:
        raise PluginError(f"plugin {spec!r} raised while importing: "
                          f"{type(exc).__name__}: {exc}") from exc


def load_plugins(specs) -> list[ModuleType]:
    """Import several plugins in order (:func:`load_plugin` for each).

    Parameters
    ----------
    specs : iterable of str
        Module names or ``.py`` paths, as :func:`load_plugin` takes them.

    Returns
    -------
    list of types.ModuleType
        The imported modules, in the order of ``specs``.

    Raises
    ------
    PluginError
        As :func:`load_plugin`, for the first plugin that fails.
    """
    return [load_plugin(spec) for spec in specs]
