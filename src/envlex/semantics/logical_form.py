"""Postconditions, lexical entries and logical forms (the paper's Section 4).

A lexical entry ``[verb ⇒ (λv.S, ξ)]`` holds a conjunction S of possibly negated atoms over
variables (``?v0``, ``?v1``, …; state names and the robot stay concrete) and its anchoring ξ,
the objects the variables stood for where the entry was learned (empty for entries born at
test time). A logical form pairs an entry with a mapping ξi of its variables to objects of
the current environment; grounding it gives the postcondition the planner must achieve.
"""

from __future__ import annotations

import itertools
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field

from envlex.world.environment import ROBOT, Atom, Literal

#: A ground postcondition: a conjunction of literals.
Postcondition = frozenset[Literal]

#: Objects never replaced by variables.
CONSTANTS: frozenset[str] = frozenset({ROBOT})

_MAX_PERMUTED_VARS = 6


def is_var(arg: str) -> bool:
    return arg.startswith("?")


def _object_positions(a: Atom) -> range:
    # The second argument of a state atom is a state name, never generalized.
    return range(1) if a.pred == "state" else range(len(a.args))


def substitute(lits: Iterable[Literal], mapping: Mapping[str, str]) -> frozenset[Literal]:
    """Replace arguments by ``mapping`` (variables by objects, or objects by variables)."""
    out = set()
    for lit in lits:
        args = list(lit.atom.args)
        for i in _object_positions(lit.atom):
            args[i] = mapping.get(args[i], args[i])
        out.add(Literal(Atom(lit.atom.pred, tuple(args)), lit.positive))
    return frozenset(out)


def objects_of(lits: Iterable[Literal]) -> tuple[str, ...]:
    """The objects (or variables) a conjunction mentions, sorted, constants left out."""
    seen = {
        lit.atom.args[i]
        for lit in lits
        for i in _object_positions(lit.atom)
        if lit.atom.args[i] not in CONSTANTS
    }
    return tuple(sorted(seen))


def _shape_key(lits: frozenset[Literal]) -> tuple[str, ...]:
    return tuple(sorted(str(lit) for lit in lits))


def generalize(lits: Iterable[Literal]) -> tuple[frozenset[Literal], tuple[tuple[str, str], ...]]:
    """Replace every object by a variable: ``(body, anchoring)``.

    Variables are numbered canonically, so the same structure over other objects gives the
    same body: all numberings are tried when there are at most six objects, otherwise
    objects are numbered by their first appearance in the sorted conjunction.
    """
    lits = frozenset(lits)
    objs = objects_of(lits)
    if not objs:
        return lits, ()
    names = [f"?v{i}" for i in range(len(objs))]
    if len(objs) <= _MAX_PERMUTED_VARS:
        best = None
        for perm in itertools.permutations(names):
            mapping = dict(zip(objs, perm, strict=True))
            body = substitute(lits, mapping)
            key = _shape_key(body)
            if best is None or key < best[0]:
                best = (key, body, mapping)
        assert best is not None
        _, body, mapping = best
    else:
        order: list[str] = []
        for lit in sorted(lits):
            for i in _object_positions(lit.atom):
                a = lit.atom.args[i]
                if a not in CONSTANTS and a not in order:
                    order.append(a)
        mapping = {o: names[k] for k, o in enumerate(order)}
        body = substitute(lits, mapping)
    anchoring = tuple(sorted((v, o) for o, v in mapping.items()))
    return body, anchoring


@dataclass(frozen=True)
class LexicalEntry:
    """``[verb ⇒ (λv.S, ξ)]``; equal entries (same verb, body, anchoring) merge.

    ``source`` says where the entry came from (``train`` or ``search``) and ``origin``
    names it for people (for example ``train 12#3``); neither takes part in equality.
    """

    verb: str
    body: frozenset[Literal]
    anchoring: tuple[tuple[str, str], ...] = ()
    source: str = field(default="train", compare=False)
    origin: str = field(default="", compare=False)

    @classmethod
    def from_postcondition(
        cls,
        verb: str,
        post: Iterable[Literal],
        *,
        anchored: bool = True,
        source: str = "train",
        origin: str = "",
    ) -> LexicalEntry:
        """Generalize a ground postcondition into an entry (anchored to its objects or not)."""
        body, anchoring = generalize(post)
        return cls(verb, body, anchoring if anchored else (), source, origin)

    @property
    def variables(self) -> tuple[str, ...]:
        return objects_of(self.body)

    @property
    def anchor(self) -> dict[str, str]:
        return dict(self.anchoring)

    def ground(self, mapping: Mapping[str, str]) -> Postcondition:
        """The postcondition for a mapping of every variable to an object."""
        missing = [v for v in self.variables if v not in mapping]
        if missing:
            raise ValueError(f"unmapped variables {missing} in entry for {self.verb!r}")
        return substitute(self.body, mapping)

    def __str__(self) -> str:
        anchor = ", ".join(f"{v}={o}" for v, o in self.anchoring)
        return f"[{self.verb} ⇒ {format_postcondition(self.body)}{'; ' + anchor if anchor else ''}]"


@dataclass(frozen=True)
class LogicalForm:
    """A lexical entry with a mapping ξi of its variables to objects of the environment."""

    entry: LexicalEntry
    mapping: tuple[tuple[str, str], ...]

    @classmethod
    def of(cls, entry: LexicalEntry, mapping: Mapping[str, str]) -> LogicalForm:
        return cls(entry, tuple(sorted(mapping.items())))

    @property
    def postcondition(self) -> Postcondition:
        return self.entry.ground(dict(self.mapping))

    @property
    def objects(self) -> tuple[str, ...]:
        return tuple(sorted({o for _, o in self.mapping}))

    def __str__(self) -> str:
        return f"{self.entry.verb}: {format_postcondition(self.postcondition)}"


def format_postcondition(lits: Iterable[Literal]) -> str:
    """``(On Kettle Sink) & !(Grasping Robot Kettle)``, literals sorted; ``true`` if empty."""
    ordered = sorted(lits, key=lambda lit: (not lit.positive, lit.atom))
    return " & ".join(str(lit) for lit in ordered) or "true"


_LIT_RE = re.compile(r"(!|not\s+)?\s*(\([^()]*\))")


def parse_postcondition(text: str) -> Postcondition:
    """Parse ``(On A B) & !(Grasping Robot A)``; raises ``ValueError`` on malformed text."""
    text = text.strip()
    if text in ("", "true"):
        return frozenset()
    out = set()
    for part in text.split("&"):
        m = _LIT_RE.fullmatch(part.strip())
        if not m:
            raise ValueError(f"not a literal: {part.strip()!r} (write (Pred a b) or !(Pred a b))")
        out.add(Literal(Atom.parse(m.group(2)), positive=not m.group(1)))
    return frozenset(out)


def changed_postcondition(before: frozenset[Atom], after: frozenset[Atom]) -> Postcondition:
    """Section 6: atoms false before and true after, and negations of those true before only."""
    return frozenset(
        [Literal(a, True) for a in after - before] + [Literal(a, False) for a in before - after]
    )
