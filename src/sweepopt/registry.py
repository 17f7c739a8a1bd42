"""A small registry: named choices instead of if/elif chains."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from typing import Generic, TypeVar

from .errors import UnknownOptionError

__all__ = ["Registry"]

T = TypeVar("T")


class Registry(Generic[T]):
    """A mapping from option names to implementations.

    >>> methods = Registry("method")
    >>> @methods.register("fast")
    ... def fast(x):
    ...     return x
    >>> methods["fast"](3)
    3
    >>> methods["slow"]
    Traceback (most recent call last):
    ...
    sweepopt.errors.UnknownOptionError: unknown method 'slow'; valid: fast
    """

    def __init__(self, what: str) -> None:
        self.what = what
        self._items: dict[str, T] = {}

    def register(self, name: str) -> Callable[[T], T]:
        def deco(obj: T) -> T:
            if name in self._items:
                raise ValueError(f"{self.what} {name!r} registered twice")
            self._items[name] = obj
            return obj

        return deco

    def add(self, name: str, obj: T) -> None:
        self.register(name)(obj)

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

    def __contains__(self, name: object) -> bool:
        return name in self._items

    def __iter__(self) -> Iterator[str]:
        return iter(sorted(self._items))

    def keys(self) -> list[str]:
        return sorted(self._items)
