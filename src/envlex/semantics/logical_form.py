"""Postconditions, lexical entries and logical forms (the paper's Section 4).

A lexical entry ``[verb ⇒ (λv.S, ξ)]`` holds a conjunction S of possibly negated atoms over
variables (``?v0``, ``?v1``, …; state names and the robot stay concrete) and its anchoring ξ,
the objects the variables stood for where the entry was learned (empty for entries born at
test time). A logical form pairs an entry with a mapping ξi of its variables to objects of
the current environment; grounding it gives the postcondition the planner must achieve.
"""

from __future__ import annotations

import itertools
import math
import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from functools import cached_property, lru_cache

from envlex.world.environment import ROBOT, Atom, Literal

#: A ground postcondition: a conjunction of literals.
Postcondition = frozenset[Literal]

#: Objects never replaced by variables.
CONSTANTS: frozenset[str] = frozenset({ROBOT})

_ALL_ORDERS_VARS = 4
_MAX_ORDERS = 720


def is_var(arg: str) -> bool:
    return arg.startswith("?")


def object_positions(a: Atom) -> range:
    """The argument positions of ``a`` that hold objects (or variables for them): all of
    them, but for a state atom only the first (its second is a state name, never
    generalized)."""
    return range(1) if a.pred == "state" else range(len(a.args))


@lru_cache(maxsize=1 << 18)
def shared_literal(pred: str, args: tuple[str, ...], positive: bool = True) -> Literal:
    """The literal ``(pred args)`` (negated unless ``positive``), one object per distinct
    literal: instantiation and the search build the same literals thousands of times, and
    the feature memos' lookups are cheap when equal keys are the same object (no ``__eq__``)."""
    return Literal(Atom(pred, args), positive)


def substitute(lits: Iterable[Literal], mapping: Mapping[str, str]) -> frozenset[Literal]:
    """Replace arguments by ``mapping`` (variables by objects, or objects by variables)."""
    out = set()
    for lit in lits:
        a = lit.atom
        if a.pred == "state":  # a state atom's second argument is a state name, kept
            args = (mapping.get(a.args[0], a.args[0]), *a.args[1:])
        else:
            args = tuple([mapping.get(x, x) for x in a.args])
        out.add(shared_literal(a.pred, args, lit.positive))
    return frozenset(out)


def objects_of(lits: Iterable[Literal]) -> tuple[str, ...]:
    """The objects (or variables) a conjunction mentions, sorted, constants left out."""
    seen = {
        lit.atom.args[i]
        for lit in lits
        for i in object_positions(lit.atom)
        if lit.atom.args[i] not in CONSTANTS
    }
    return tuple(sorted(seen))


def _shape_key(lits: frozenset[Literal]) -> tuple[str, ...]:
    return tuple(sorted(str(lit) for lit in lits))


def _signature(obj: str, lits: Iterable[Literal], colour: Mapping[str, object]) -> tuple:
    # How ``obj`` occurs in the conjunction, with every other object replaced by its colour:
    # independent of object names, so isomorphic conjunctions give equal signatures.
    sig = []
    for lit in lits:
        pos = object_positions(lit.atom)
        if not any(lit.atom.args[i] == obj for i in pos):
            continue
        args = tuple(
            "*" if a == obj else (repr(colour[a]) if i in pos and a in colour else a)
            for i, a in enumerate(lit.atom.args)
        )
        sig.append((lit.positive, lit.atom.pred, args))
    return tuple(sorted(sig))


def _candidate_orders(lits: frozenset[Literal], objs: tuple[str, ...]) -> list[tuple[str, ...]]:
    """Object orders among which the canonical numbering is chosen.

    Up to ``_ALL_ORDERS_VARS`` objects every order is tried. Beyond, objects are sorted by a
    name-independent signature (refined once by their neighbours' signatures) and only orders
    within groups of equal signature are tried, when they are at most ``_MAX_ORDERS``;
    otherwise each group is ordered by name (not canonical, but deterministic).
    """
    if len(objs) <= _ALL_ORDERS_VARS:
        return list(itertools.permutations(objs))
    colour: dict[str, object] = {o: "" for o in objs}
    colour = {o: _signature(o, lits, colour) for o in objs}
    colour = {o: (colour[o], _signature(o, lits, colour)) for o in objs}
    groups: dict[str, list[str]] = {}
    for o in sorted(objs, key=lambda o: (repr(colour[o]), o)):
        groups.setdefault(repr(colour[o]), []).append(o)
    ordered = [groups[k] for k in sorted(groups)]
    n = 1
    for g in ordered:
        n *= math.factorial(len(g))
    if n > _MAX_ORDERS:
        return [tuple(o for g in ordered for o in g)]
    return [
        tuple(o for part in combo for o in part)
        for combo in itertools.product(*(itertools.permutations(g) for g in ordered))
    ]


def _templates(lits: frozenset[Literal]) -> list[tuple[str, str, tuple[str, ...], frozenset[int]]]:
    return [
        (
            "" if lit.positive else "!",
            lit.atom.pred,
            lit.atom.args,
            frozenset(object_positions(lit.atom)),
        )
        for lit in lits
    ]


def _key(
    templates: list[tuple[str, str, tuple[str, ...], frozenset[int]]], mapping: Mapping[str, str]
) -> list[str]:
    # str(Literal) of the substituted literal, without building it.
    out = []
    for neg, pred, args, pos in templates:
        mapped = [mapping.get(a, a) if i in pos else a for i, a in enumerate(args)]
        out.append(f"{neg}({' '.join((pred, *mapped))})")
    out.sort()
    return out


def generalize(lits: Iterable[Literal]) -> tuple[frozenset[Literal], tuple[tuple[str, str], ...]]:
    """Replace every object by a variable: ``(body, anchoring)``.

    Variables are numbered canonically, so the same structure over other objects gives the
    same body: the numbering whose sorted literal texts come first is chosen among all
    numberings (up to four objects) or among those that respect a name-independent
    signature of each object (see :func:`_candidate_orders`).
    """
    lits = frozenset(lits)
    objs = objects_of(lits)
    if not objs:
        return lits, ()
    names = [f"?v{i}" for i in range(len(objs))]
    templates = _templates(lits)
    best: tuple[list[str], dict[str, str]] | None = None
    for order in _candidate_orders(lits, objs):
        mapping = dict(zip(order, names, strict=True))
        key = _key(templates, mapping)
        if best is None or key < best[0]:
            best = (key, mapping)
    assert best is not None
    mapping = best[1]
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

    @cached_property  # asked for at every grounding of the entry: computed once
    def variables(self) -> tuple[str, ...]:
        return objects_of(self.body)

    @cached_property  # read for every mapping the features score: made once
    def anchor(self) -> Mapping[str, str]:
        """ξ as a mapping (read-only)."""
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

    @classmethod
    def from_postcondition(
        cls,
        verb: str,
        post: Iterable[Literal],
        *,
        anchored: bool = False,
        source: str = "search",
        origin: str = "",
    ) -> LogicalForm:
        """The form whose ground postcondition is ``post``: its generalization mapped back.

        With ``anchored=False`` (the default, as for entries born at test time) the entry has
        an empty anchoring ξ while the mapping ξi still names the objects of ``post``.
        """
        body, anchoring = generalize(post)
        entry = LexicalEntry(verb, body, anchoring if anchored else (), source, origin)
        return cls(entry, anchoring)

    @cached_property
    def postcondition(self) -> Postcondition:
        # Cached: features read it many times per candidate (not a field: no effect on ==).
        return self.entry.ground(dict(self.mapping))

    @property
    def objects(self) -> tuple[str, ...]:
        return tuple(sorted({o for _, o in self.mapping}))

    def __str__(self) -> str:
        return f"{self.entry.verb}: {format_postcondition(self.postcondition)}"


def format_postcondition(lits: Iterable[Literal]) -> str:
    """``(On Kettle Sink) & !(Grasping Robot Kettle)``, literals sorted; ``true`` if empty."""
    if isinstance(lits, frozenset):  # a postcondition: ranking formats each one many times
        return _formatted(lits)
    return _format(lits)


@lru_cache(maxsize=1 << 16)
def _formatted(post: frozenset[Literal]) -> str:
    return _format(post)


def _format(lits: Iterable[Literal]) -> str:
    ordered = sorted(lits, key=lambda lit: (not lit.positive, lit.atom))
    return " & ".join(str(lit) for lit in ordered) or "true"


_LIT_RE = re.compile(r"(!|not\s+)?\s*(\([^()]*\))")


def parse_postcondition(text: str) -> Postcondition:
    """Parse ``(On A B) & !(Grasping Robot ?v0)``; raises ``ValueError`` on malformed text.

    Arguments may be objects or variables, so entry bodies parse as well.
    """
    text = text.strip()
    if text in ("", "true"):
        return frozenset()
    out = set()
    for part in text.split("&"):
        m = _LIT_RE.fullmatch(part.strip())
        if not m:
            raise ValueError(f"not a literal: {part.strip()!r} (write (Pred a b) or !(Pred a b))")
        a = _parse_atom(m.group(2))
        # one object per distinct literal, as instantiation builds them: a model's thousands
        # of bodies and postconditions then meet the feature memos without ``__eq__`` calls
        out.add(shared_literal(a.pred, a.args, not m.group(1)))
    return frozenset(out)


# Like Atom.parse, but arguments may also be variables (``?v0``), so entry bodies parse too.
_ATOM_VAR_RE = re.compile(r"^\(\s*([A-Za-z][\w-]*)((?:\s+\??[\w.-]+)*)\s*\)$")


def _parse_atom(text: str) -> Atom:
    m = _ATOM_VAR_RE.match(text.strip())
    if not m:
        raise ValueError(f"not an atom: {text.strip()!r}")
    return Atom(m.group(1), tuple(m.group(2).split()))


def changed_postcondition(before: frozenset[Atom], after: frozenset[Atom]) -> Postcondition:
    """Section 6: atoms false before and true after, and negations of those true before only."""
    return frozenset(
        [shared_literal(a.pred, a.args, True) for a in after - before]
        + [shared_literal(a.pred, a.args, False) for a in before - after]
    )
