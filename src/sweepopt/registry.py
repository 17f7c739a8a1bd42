"""Named choices instead of if/elif chains: the :class:`Registry` type and the package's registries.

The registries start empty; :mod:`sweepopt._assemble` fills them once, when the package is imported
(no module registers itself as a side effect of being imported):

* :data:`COVER_METHODS`: coverage methods, ``fn(instance, *, progress, **options) -> Plan`` (unchecked);
* :data:`SWEEP_METHODS`: security-sweep methods, ``fn(instance, **options) -> Plan``;
* :data:`INSTANCE_LOADERS`: instance file formats by file-name ending, ``fn(path) -> Instance``.

:func:`methods` lists a kind of method with a one-line description each.
"""

from __future__ import annotations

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

    def __init__(self, what: str) -> None:
        self.what = what
        self._items: dict[str, T] = {}
        self._about: dict[str, str] = {}

    def register(self, name: str, description: str | None = None) -> Callable[[T], T]:
        def deco(obj: T) -> T:
            if name in self._items:
                raise RegistrationError(f"{self.what} {name!r} registered twice")
            self._items[name] = obj
            self._about[name] = description if description is not None else _first_line(obj)
            return obj

        return deco

    def add(self, name: str, obj: T, description: str | None = None) -> None:
        """Register ``obj`` as ``name``; ``description`` defaults to the first line of its docstring."""
        self.register(name, description)(obj)

    def __getitem__(self, name: str) -> T:
        try:
            return self._items[name]
        except KeyError:
            raise UnknownOptionError(
                f"unknown {self.what} {name!r}; valid: {', '.join(sorted(self._items))}"
            ) from None

    def check(self, name: str) -> str:
        """Return ``name`` if registered, else raise :class:`UnknownOptionError`."""
        self[name]
        return name

    def describe(self) -> dict[str, str]:
        """``{name: one-line description}``, in name order."""
        return {k: self._about[k] for k in sorted(self._items)}

    def __contains__(self, name: object) -> bool:
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(sorted(self._items))

    def __len__(self) -> int:
        return len(self._items)

    def keys(self) -> list[str]:
        return sorted(self._items)


COVER_METHODS: Registry[Callable[..., Any]] = Registry("coverage method")
SWEEP_METHODS: Registry[Callable[..., Any]] = Registry("sweep method")
INSTANCE_LOADERS: Registry[Callable[..., Any]] = Registry("instance format")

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
