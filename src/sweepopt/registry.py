"""Named choices instead of if/elif chains: the :class:`Registry` type and the package's registries.

The registries start empty; :mod:`sweepopt._assemble` fills them once, the first time one of them is
read (no module registers itself as a side effect of being imported).  An entry may name its
implementation as ``"module:attribute"``, imported when it is first looked up, so that listing the
methods, or loading a map, does not import every planner (``sweepopt check`` starts in half the time):

* :data:`COVER_METHODS`: coverage methods, ``fn(instance, *, progress, **options) -> Plan`` (unchecked);
* :data:`SWEEP_METHODS`: security-sweep methods, ``fn(instance, **options) -> Plan``;
* :data:`INSTANCE_LOADERS`: instance file formats by file-name ending, ``fn(path) -> Instance``.

:func:`methods` lists a kind of method with a one-line description each.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator
from typing import Any, Generic, TypeVar

from .errors import RegistrationError, UnknownOptionError

__all__ = ["Registry", "COVER_METHODS", "SWEEP_METHODS", "INSTANCE_LOADERS", "methods"]

T = TypeVar("T")


def _first_line(obj: Any) -> str:
    doc = (getattr(obj, "__doc__", None) or "").strip()
    return doc.splitlines()[0].strip() if doc else ""


class Registry(Generic[T]):
    """A mapping from option names to implementations, each with a one-line description.

    >>> methods = Registry("method")
    >>> @methods.register("fast", "the quick one")
    ... def fast(x):
    ...     return x
    >>> methods["fast"](3)
    3
    >>> methods.describe()
    {'fast': 'the quick one'}
    >>> methods["slow"]
    Traceback (most recent call last):
    ...
    sweepopt.errors.UnknownOptionError: unknown method 'slow'; valid: fast
    """

    def __init__(self, what: str, fill: Callable[[], None] | None = None) -> None:
        self.what = what
        self._items: dict[str, T] = {}
        self._about: dict[str, str] = {}
        self._fill = fill  # called once, before the first read

    def _filled(self) -> dict[str, T]:
        if self._fill is not None:
            fill, self._fill = self._fill, None
            fill()
        return self._items

    def register(self, name: str, description: str | None = None) -> Callable[[T], T]:
        def deco(obj: T) -> T:
            if name in self._filled():  # the package's own entries first, so a clash is caught here
                raise RegistrationError(f"{self.what} {name!r} registered twice")
            self._items[name] = obj
            self._about[name] = description if description is not None else _first_line(obj)
            return obj

        return deco

    def add(self, name: str, obj: T, description: str | None = None) -> None:
        """Register ``obj`` as ``name``; ``description`` defaults to the first line of its docstring."""
        self.register(name, description)(obj)

    def add_lazy(self, name: str, target: str, description: str) -> None:
        """Register ``target``, ``"package.module:attribute"``, as ``name``: imported when first looked up.

        >>> r = Registry("function")
        >>> r.add_lazy("join", "os.path:join", "join path parts")
        >>> r["join"]("a", "b")
        'a/b'
        """
        if ":" not in target:
            raise RegistrationError(f"{self.what} {name!r}: target {target!r} is not 'module:attribute'")
        self.register(name, description)(_Lazy(target))  # type: ignore[arg-type]

    def __getitem__(self, name: str) -> T:
        items = self._filled()
        try:
            obj = items[name]
        except KeyError:
            raise UnknownOptionError(
                f"unknown {self.what} {name!r}; valid: {', '.join(sorted(items))}"
            ) from None
        if isinstance(obj, _Lazy):
            obj = items[name] = obj.load()
        return obj

    def check(self, name: str) -> str:
        """Return ``name`` if registered, else raise :class:`UnknownOptionError`."""
        self[name]
        return name

    def describe(self) -> dict[str, str]:
        """``{name: one-line description}``, in name order."""
        return {k: self._about[k] for k in sorted(self._filled())}

    def __contains__(self, name: object) -> bool:
        return name in self._filled()

    def __iter__(self) -> Iterator[str]:
        return iter(sorted(self._filled()))

    def __len__(self) -> int:
        return len(self._filled())

    def keys(self) -> list[str]:
        return sorted(self._filled())


class _Lazy:
    """An entry named by ``"module:attribute"``, imported on first use."""

    def __init__(self, target: str) -> None:
        self.target = target

    def load(self) -> Any:
        module, attr = self.target.split(":")
        return getattr(importlib.import_module(module), attr)


def _assemble() -> None:
    from ._assemble import assemble

    assemble()


SWEEP_DEFAULT = "milp"
"""The sweep method used when none is named (the solver layer)."""

COVER_METHODS: Registry[Callable[..., Any]] = Registry("coverage method", fill=_assemble)
SWEEP_METHODS: Registry[Callable[..., Any]] = Registry("sweep method", fill=_assemble)
INSTANCE_LOADERS: Registry[Callable[..., Any]] = Registry("instance format", fill=_assemble)

_KINDS = {"cover": COVER_METHODS, "sweep": SWEEP_METHODS}


def methods(kind: str = "cover") -> dict[str, str]:
    """The registered methods of ``kind`` (``"cover"`` or ``"sweep"``), name -> one-line description.

    >>> import sweepopt
    >>> "milp" in sweepopt.methods("cover") and "heuristic" in sweepopt.methods("sweep")
    True
    """
    try:
        reg = _KINDS[kind]
    except KeyError:
        raise UnknownOptionError(f"unknown kind of method {kind!r}; valid: {', '.join(sorted(_KINDS))}") from None
    return reg.describe()
