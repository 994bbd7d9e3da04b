"""Atoms, objects and immutable environments.

An environment is a frozenset of true fluent atoms plus a table of the objects present
(name, category, static affordances). Everything is frozen, so a candidate plan can be tried
on an environment without copying or undoing anything.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import Any

#: The fluent predicates: the only atoms that change, are compared and appear in goals.
FLUENTS: tuple[str, ...] = ("state", "Near", "Grasping", "On", "In")

#: Static affordances seen in VEIL-500 (``IsPlacable`` is the corpus' own spelling).
AFFORDANCES: tuple[str, ...] = (
    "IsAddable",
    "IsGraspable",
    "IsPlacable",
    "IsPlaceableIn",
    "IsPlaceableOn",
    "IsPourable",
    "IsScoopable",
    "IsSqueezeable",
    "IsTurnable",
    "Openable",
    "Pressable",
    "Turnable",
)

ROBOT = "Robot"

_ATOM_RE = re.compile(r"^\(\s*([A-Za-z][\w-]*)((?:\s+[\w.-]+)*)\s*\)$")


@dataclass(frozen=True, order=True, slots=True)
class Atom:
    """A ground atom such as ``(On Kettle Sink)`` or ``(state Tv_1 IsOn)``."""

    pred: str
    args: tuple[str, ...]
    # Atoms live in large sets and dict keys during search: hash them once.
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash((self.pred, self.args)))

    def __hash__(self) -> int:
        return self._hash

    def __eq__(self, other: object) -> bool:
        if self is other:
            return True
        if other.__class__ is not Atom:
            return NotImplemented
        return self._hash == other._hash and self.pred == other.pred and self.args == other.args

    def __reduce__(self) -> tuple[Any, ...]:
        # String hashes differ between processes: rebuild rather than copy ``_hash``.
        return (Atom, (self.pred, self.args))

    def __str__(self) -> str:
        return "(" + " ".join((self.pred, *self.args)) + ")"

    @property
    def objects(self) -> tuple[str, ...]:
        """The objects the atom is about (a state atom's state name is not an object)."""
        return self.args[:1] if self.pred == "state" else self.args

    @classmethod
    def parse(cls, text: str) -> Atom:
        """Parse ``(Pred a b)``; raises ``ValueError`` on anything else."""
        m = _ATOM_RE.match(text.strip())
        if not m:
            raise ValueError(f"not an atom: {text.strip()!r}")
        return cls(m.group(1), tuple(m.group(2).split()))


def atom(pred: str, *args: str) -> Atom:
    """Shorthand: ``atom("On", "Cup", "Table")``."""
    return Atom(pred, tuple(args))


@dataclass(frozen=True, order=True, slots=True)
class Literal:
    """An atom or its negation: one conjunct of a postcondition."""

    atom: Atom
    positive: bool = True
    _hash: int = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_hash", hash((self.atom, self.positive)))

    def __hash__(self) -> int:
        return self._hash

    def __eq__(self, other: object) -> bool:
        if self is other:
            return True
        if other.__class__ is not Literal:
            return NotImplemented
        return (
            self._hash == other._hash
            and self.positive == other.positive
            and self.atom == other.atom
        )

    def __reduce__(self) -> tuple[Any, ...]:
        return (Literal, (self.atom, self.positive))

    def __str__(self) -> str:
        return str(self.atom) if self.positive else f"!{self.atom}"

    def negate(self) -> Literal:
        return Literal(self.atom, not self.positive)

    def holds(self, atoms: frozenset[Atom]) -> bool:
        return (self.atom in atoms) == self.positive


@lru_cache(maxsize=1 << 16)
def category_of(name: str) -> str:
    """Category of a name: ``Mug_1`` → ``Mug``, ``Tv_1PowerButton`` → ``TvPowerButton``."""
    return re.sub(r"_\d+", "", name)


def part_of(part: str, host: str) -> bool:
    """Whether ``part`` names a part of ``host`` by VEIL's naming: ``Tv_1PowerButton`` and
    ``SinkKnob`` are parts of ``Tv_1`` and ``Sink``; ``Box_10`` is not one of ``Box_1``."""
    return len(part) > len(host) and part.startswith(host) and part[len(host)].isupper()


@dataclass(frozen=True, slots=True)
class ObjectInfo:
    """A physical object (or object part) with its static affordances."""

    name: str
    affordances: frozenset[str] = frozenset()

    @property
    def category(self) -> str:
        return category_of(self.name)


@dataclass(frozen=True)
class Environment:
    """An immutable world state: the objects present and the fluent atoms that are true."""

    objects: tuple[ObjectInfo, ...]
    atoms: frozenset[Atom] = field(default_factory=frozenset)

    @classmethod
    def make(cls, objects: Iterable[ObjectInfo], atoms: Iterable[Atom]) -> Environment:
        """Build an environment, keeping only fluent atoms and sorting objects by name."""
        objs = tuple(sorted(objects, key=lambda o: o.name))
        return cls(objs, frozenset(a for a in atoms if a.pred in FLUENTS))

    @cached_property
    def by_name(self) -> Mapping[str, ObjectInfo]:
        return {o.name: o for o in self.objects}

    @cached_property
    def names(self) -> tuple[str, ...]:
        return tuple(o.name for o in self.objects)

    @cached_property
    def by_category(self) -> Mapping[str, tuple[ObjectInfo, ...]]:
        """The objects of each category, in name order (an index: households grow large)."""
        out: dict[str, list[ObjectInfo]] = {}
        for o in self.objects:
            out.setdefault(category_of(o.name), []).append(o)
        return {k: tuple(v) for k, v in out.items()}

    @cached_property
    def _states(self) -> Mapping[str, frozenset[str]]:
        out: dict[str, set[str]] = {}
        for a in self.atoms:
            if a.pred == "state" and len(a.args) == 2:
                out.setdefault(a.args[0], set()).add(a.args[1])
        return {k: frozenset(v) for k, v in out.items()}

    @cached_property
    def held(self) -> frozenset[str]:
        """What the robot holds: the objects of the ``(Grasping Robot X)`` atoms."""
        return frozenset(a.args[1] for a in self.atoms if a.pred == "Grasping" and len(a.args) == 2)

    @cached_property
    def _hash(self) -> int:
        return hash((self.names, self.atoms))

    def __contains__(self, item: object) -> bool:
        return item in self.atoms

    def __hash__(self) -> int:
        return self._hash

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Environment):
            return NotImplemented
        return self.atoms == other.atoms and self.names == other.names

    def has(self, obj: str, affordance: str) -> bool:
        """Whether ``obj`` has the static ``affordance``."""
        info = self.by_name.get(obj)
        return info is not None and affordance in info.affordances

    def holds(self, literals: Iterable[Literal]) -> bool:
        """Whether every literal of a conjunction holds here."""
        return all(lit.holds(self.atoms) for lit in literals)

    def states(self, obj: str) -> frozenset[str]:
        """The boolean states that are true of ``obj``."""
        return self._states.get(obj, frozenset())

    def diff(self, other: Environment) -> tuple[frozenset[Atom], frozenset[Atom]]:
        """``(added, removed)``: atoms true in ``other`` but not here, and the reverse."""
        return other.atoms - self.atoms, self.atoms - other.atoms

    def changed(self, other: Environment) -> frozenset[Atom]:
        """Atoms whose truth value differs between the two environments."""
        return self.atoms ^ other.atoms

    def apply(self, added: Iterable[Atom] = (), removed: Iterable[Atom] = ()) -> Environment:
        """A new environment with ``removed`` made false, then ``added`` made true."""
        atoms = (self.atoms - frozenset(removed)) | frozenset(added)
        return Environment(self.objects, atoms)

    def with_atoms(self, atoms: Iterable[Atom]) -> Environment:
        return Environment(self.objects, frozenset(atoms))
