"""Name-to-class registries: the YAML names of samplers, integrands and warps."""

from __future__ import annotations

import difflib
import inspect
import re
from typing import Any, Callable, Generic, TypeVar

from .errors import StratbenchTypeError, StratbenchValueError, UnknownNameError

T = TypeVar("T")


def did_you_mean(word: str, choices: list[str]) -> str:
    """Suggest the closest of ``choices`` to a misspelt word, for an error message.

    Parameters
    ----------
    word : str
        The unknown name (anything else is compared as its ``str``).
    choices : list of str
        The valid names.

    Returns
    -------
    str
        ``" (did you mean 'x'?)"`` for the closest choice ``x`` (a :mod:`difflib` similarity
        ratio of at least 0.5), or ``""`` if none is that close.

    Examples
    --------
    >>> did_you_mean("sobl", ["sobol", "halton"])
    " (did you mean 'sobol'?)"
    """
    close = difflib.get_close_matches(str(word), choices, n=1, cutoff=0.5)
    return f" (did you mean {close[0]!r}?)" if close else ""


#: words whose full stop ends no sentence
_ABBREVIATIONS = ("e.g", "i.e", "et al", "cf", "vs", "approx", "resp", "Fig", "Eq", "No")


def first_sentence(doc: str) -> str:
    r"""The first sentence of a docstring: its first paragraph's lines joined, cut after the
    first full stop (or ! or ?) that ends a sentence.

    Parameters
    ----------
    doc : str
        A (cleaned) docstring.

    Returns
    -------
    str
        The sentence, or the whole first paragraph where no stop ends one; ``""`` for an
        empty docstring.

    Examples
    --------
    >>> first_sentence("Rows along the first axis, e.g. Latin rows, and\nuniform elsewhere. More.")
    'Rows along the first axis, e.g. Latin rows, and uniform elsewhere.'
    """
    paragraph = " ".join(line.strip() for line in doc.strip().split("\n\n", 1)[0].splitlines())
    for match in re.finditer(r"[.!?](?=\s|$)", paragraph):
        before = paragraph[: match.start()]
        if not before.endswith(_ABBREVIATIONS):
            return paragraph[: match.end()]
    return paragraph


class Registry(Generic[T]):
    """Map YAML names to classes; a class's constructor keywords are its YAML parameters.

    Parameters
    ----------
    kind : str
        What the registry holds ("sampler", "integrand", "warp"), used in messages.

    Examples
    --------
    >>> reg = Registry("widget")
    >>> @reg.register("round")
    ... class Round:
    ...     def __init__(self, radius: float = 1.0):
    ...         self.radius = radius
    >>> reg.get("round", radius=2.0).radius
    2.0
    """

    def __init__(self, kind: str):
        self.kind = kind
        self._classes: dict[str, type[T]] = {}

    def register(self, name: str) -> Callable[[type[T]], type[T]]:
        """Make a class decorator that registers a class under ``name``.

        Parameters
        ----------
        name : str
            The YAML name; the decorator also sets it as the class's ``name`` attribute.

        Returns
        -------
        callable
            The decorator: it registers the class and returns it unchanged otherwise. It
            raises :class:`StratbenchValueError` if ``name`` is already registered.
        """

        def decorate(cls: type[T]) -> type[T]:
            if name in self._classes:
                raise StratbenchValueError(f"{self.kind} {name!r} is already registered")
            cls.name = name  # type: ignore[attr-defined]
            self._classes[name] = cls
            return cls

        return decorate

    def names(self) -> list[str]:
        """List the registered names.

        Returns
        -------
        list of str
            The names, sorted.
        """
        return sorted(self._classes)

    def buildable(self) -> list[str]:
        """List the names whose class builds with no parameters.

        Returns
        -------
        list of str
            The sorted names whose every constructor parameter has a default (``from_file``,
            which needs its ``path``, is not one).
        """
        return [name for name in self.names()
                if all(p.default is not inspect.Parameter.empty
                       for p in self.parameters(name).values())]

    def registered(self) -> list[str]:
        """List the registered names in the order they were registered.

        Returns
        -------
        list of str
            The names, built-ins first, then those of plugins as they were loaded.
        """
        return list(self._classes)

    def __contains__(self, name: object) -> bool:
        return name in self._classes

    def lookup(self, name: str) -> type[T]:
        """Return the class registered under a name.

        Parameters
        ----------
        name : str
            A registered YAML name.

        Returns
        -------
        type
            The registered class.

        Raises
        ------
        StratbenchTypeError
            If ``name`` is not a string.
        UnknownNameError
            If ``name`` is not registered; the message suggests the closest name, lists
            the registered ones and says how a plugin's names are loaded.
        """
        if not isinstance(name, str):
            raise StratbenchTypeError(f"{self.kind} name must be a string, got {type(name).__name__}")
        try:
            return self._classes[name]
        except KeyError:
            hint = did_you_mean(name, self.names())
            raise UnknownNameError(
                f"unknown {self.kind} {name!r}{hint}; registered: {', '.join(self.names())} "
                f"(a {self.kind} of a plugin is known once the plugin is loaded: name it "
                f"under the config's 'plugins:' or with --plugin MODULE_OR_FILE.py)"
            ) from None

    def parameters(self, name: str) -> dict[str, inspect.Parameter]:
        """Return the constructor parameters of a registered class (its YAML parameters).

        Parameters
        ----------
        name : str
            A registered YAML name.

        Returns
        -------
        dict of str to inspect.Parameter
            The constructor's parameters that can be passed by keyword, by name, in
            signature order (``self``, ``*args`` and ``**kwargs`` left out).

        Raises
        ------
        StratbenchTypeError, UnknownNameError
            As :meth:`lookup`.
        """
        sig = inspect.signature(self.lookup(name).__init__)
        return {
            p.name: p
            for p in sig.parameters.values()
            if p.name != "self" and p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)
        }

    def check_parameters(self, name: str, params: dict[str, Any]) -> None:
        """Check keyword parameters against a registered class's constructor.

        Parameters
        ----------
        name : str
            A registered YAML name.
        params : dict of str to object
            The keyword parameters to be passed (``dim`` need not be among them: the caller
            passes it).

        Raises
        ------
        StratbenchTypeError
            If a key of ``params`` is not a parameter of the class (the message suggests
            the closest; a class whose constructor takes ``**options`` checks their names
            itself), or a parameter without a default other than ``dim`` is missing.
        UnknownNameError
            If ``name`` is not registered.
        """
        accepted = self.parameters(name)
        open_ended = any(p.kind is p.VAR_KEYWORD for p in
                         inspect.signature(self.lookup(name).__init__).parameters.values())
        for key in params:
            if key not in accepted and not open_ended:
                hint = did_you_mean(key, list(accepted))
                valid = ", ".join(accepted) or "none"
                raise StratbenchTypeError(
                    f"{self.kind} {name!r} has no parameter {key!r}{hint}; valid: {valid}"
                )
        missing = [key for key, p in accepted.items()
                   if p.default is inspect.Parameter.empty and key not in params and key != "dim"]
        if missing:
            raise StratbenchTypeError(
                f"{self.kind} {name!r} needs parameter {', '.join(map(repr, missing))}")

    def get(self, name: str, **params: Any) -> T:
        """Build the class registered under a name.

        Parameters
        ----------
        name : str
            A registered YAML name.
        **params
            The constructor's keyword parameters; their names are checked by
            :meth:`check_parameters`, their values by the class.

        Returns
        -------
        object
            The new instance.

        Raises
        ------
        StratbenchTypeError
            If a parameter is unknown or a required one is missing, or the class rejects a
            value's kind.
        StratbenchValueError
            If the class rejects a value (:class:`UnknownNameError`, a subclass, if ``name``
            is not registered).
        """
        cls = self.lookup(name)
        self.check_parameters(name, params)
        return cls(**params)

    def summary(self, name: str) -> str:
        """Return the first sentence of a registered class's docstring, whole.

        Parameters
        ----------
        name : str
            A registered YAML name.

        Returns
        -------
        str
            The first sentence of the (possibly inherited) class docstring's first
            paragraph, its lines joined (:func:`first_sentence`), or ``""`` if it has none.
        """
        return first_sentence(inspect.getdoc(self.lookup(name)) or "")
