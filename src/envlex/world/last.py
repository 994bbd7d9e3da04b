"""A memo of one value: the one made for the last key, the key's parts compared by identity.

For values asked for thousands of times in a row with the same objects (an environment, its
tuple of objects), where hashing the objects costs more than the value saves. The slot is
read once and written once per call, so that threads (``envlex serve``) never take one
key's value for another's.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Generic, TypeVar

V = TypeVar("V")


class LastByIdentity(Generic[V]):
    """``memo.get(key, make)``: ``make()`` unless ``key`` is, part by part, the last key."""

    __slots__ = ("_slot",)

    def __init__(self) -> None:
        self._slot: tuple[tuple[object, ...], V] | None = None

    def get(self, key: tuple[object, ...], make: Callable[[], V]) -> V:
        """The value for ``key``: the last one when every part of ``key`` is the last key's."""
        last = self._slot
        if last is not None and len(last[0]) == len(key):
            if all(a is b for a, b in zip(last[0], key, strict=True)):
                return last[1]
        value = make()
        self._slot = (key, value)
        return value
