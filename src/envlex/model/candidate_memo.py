"""A clause's ranked candidates kept by everything they depend on, for systems of one model.

The envlex rows of Table 3 share a model and differ only in what happens after a clause's
candidates are made: how they are ordered (the sparse ranker, the expected-Jaccard choice),
how the chosen one is carried out (planned, shaped, realized). In the same clause, after the
same history, they make the same candidates, which is most of a row's time. A
:class:`CandidateMemo` given to several systems (``Components.candidate_memo``) lets the
second one read what the first computed.

The key holds every input of the computation: the clause and the one before, e_i, z_{i-1},
the recent objects, the verb's lexicon entries as they are now (lexicons grow), the
statistics, the weights, the inference configuration and the collaborators (grounder,
instantiation, search, the back-off entries when the verb has none). Objects compared by
identity are held in the key (:class:`Ident`), so an id is never reused while its entry
lives. A hit gives what computing would, so a system's answers do not depend on which
other systems share its memo, or in which order they run.
"""

from __future__ import annotations

from collections import OrderedDict
from collections.abc import Hashable
from typing import Generic, TypeVar

V = TypeVar("V")


class Ident:
    """An object as a key part compared by identity (it need not be hashable); the
    reference keeps it alive, so its id cannot be another object's while the key exists."""

    __slots__ = ("obj",)

    def __init__(self, obj: object) -> None:
        self.obj = obj

    def __hash__(self) -> int:
        return id(self.obj)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Ident) and other.obj is self.obj


class CandidateMemo(Generic[V]):
    """At most ``size`` values by key, the oldest dropped first; counts hits and misses."""

    def __init__(self, size: int = 4096) -> None:
        if size < 1:
            raise ValueError("a candidate memo holds at least one entry")
        self.size = size
        self.hits = 0
        self.misses = 0
        self._store: OrderedDict[Hashable, V] = OrderedDict()

    def __len__(self) -> int:
        return len(self._store)

    def get(self, key: Hashable) -> V | None:
        """The value kept for ``key``, or ``None`` (counted as a miss)."""
        found = self._store.get(key)
        if found is None:
            self.misses += 1
        else:
            self.hits += 1
        return found

    def put(self, key: Hashable, value: V) -> None:
        """Keep ``value`` for ``key``, dropping the oldest entry when full."""
        self._store[key] = value
        while len(self._store) > self.size:
            self._store.popitem(last=False)
