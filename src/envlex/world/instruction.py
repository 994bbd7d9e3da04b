"""What an instruction says, as data every layer shares: clauses, and a system's answer.

A clause is one frame node of the control-flow graph after reduction: a verb, the object
descriptions it governs, and the spatial relation words between those descriptions. The
corpus reader (:mod:`envlex.world.veil`), envlex's parser (:mod:`envlex.language.parse`) and
every system read and write these types, so they live in the lowest layer that can hold them
(they need only the environment and actions of :mod:`envlex.world`).

:class:`TextInput` is one instruction to carry out; :class:`TextPrediction` a system's answer,
with one :class:`ClauseTrace` per clause saying what it chose and why.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from envlex.world.action import Action
from envlex.world.environment import Environment

PRONOUNS: frozenset[str] = frozenset(
    {"it", "them", "this", "that", "these", "those", "its", "they", "one", "ones"}
)

#: Connectives that open a branching condition (the then-branch is taken when it holds).
BRANCHING: frozenset[str] = frozenset({"if", "when", "whenever", "once", "after", "unless", "soon"})
#: Connectives that open a temporal condition on the preceding frame ("pour until full").
TEMPORAL: frozenset[str] = frozenset({"until", "till", "til", "untill"})


@dataclass(frozen=True, slots=True)
class Description:
    """An object description ω: a main noun with modifiers, or an anaphor."""

    text: str
    head: str
    modifiers: tuple[str, ...] = ()
    relative: str = ""

    @property
    def anaphor(self) -> bool:
        return self.head.lower() in PRONOUNS

    @property
    def words(self) -> tuple[str, ...]:
        return (*self.modifiers, self.head)

    @classmethod
    def from_text(cls, text: str) -> Description:
        """A description from a word string: last word is the head, the rest modifiers."""
        words = text.split()
        if not words:
            return cls("", "")
        return cls(" ".join(words), words[-1].lower(), tuple(w.lower() for w in words[:-1]))


@dataclass(frozen=True, slots=True)
class Relation:
    """A spatial relation word between two descriptions (indexes into the clause's list)."""

    left: int
    right: int
    word: str


@dataclass(frozen=True, slots=True)
class Condition:
    """The condition of a conditional node, as a postcondition over one variable ``?x``.

    ``kind`` is the connective (``if``, ``when``, ``once``, ``after``, ``until``, ...);
    ``predicate`` the lemma of the state, adjective or verb word ("boil", "full", "on");
    ``relation`` a spatial word linking ``?x`` to ``obj`` ("in" for "is in the sink").
    Reading conditions from text is :mod:`envlex.language.conditions`' work.
    """

    kind: str
    text: str
    subject: Description | None = None
    predicate: str = ""
    obj: Description | None = None
    relation: str = ""
    negated: bool = False

    @property
    def temporal(self) -> bool:
        """Whether this is an *until* condition (repeat the frame until it holds)."""
        return self.kind in TEMPORAL

    @property
    def variables(self) -> tuple[str, ...]:
        """The existential variables: ``("?x",)`` when there is a subject, else ``()``."""
        return ("?x",) if self.subject is not None else ()

    def postcondition(self) -> str:
        """The condition as a readable formula, e.g. ``exists ?x:water. (boiling ?x)``."""
        arg = "?x" if self.subject is not None else ""
        if self.relation and self.obj is not None:
            body = f"({self.relation} {arg or '_'} {self.obj.head})"
        elif self.obj is not None:
            body = f"({self.predicate} {arg or '_'} {self.obj.head})".replace("  ", " ")
        else:
            body = f"({self.predicate} {arg})".replace(" )", ")")
        if self.negated:
            body = f"!{body}"
        if self.subject is None:
            return body
        return f"exists ?x:{self.subject.head}. {body}"


@dataclass(frozen=True, slots=True)
class Clause:
    """A frame node: verb lemma, object descriptions and the relations between them."""

    verb: str
    descriptions: tuple[Description, ...] = ()
    relations: tuple[Relation, ...] = ()
    sentence: str = ""
    #: The condition of the conditional node that governs this clause, if any: an *until*
    #: condition (repeat until it holds) or the *if/when* condition of its branch.
    condition: Condition | None = None
    #: Verb particles ("on" in "turn on the stove"), which the corpus parse does not keep.
    particles: tuple[str, ...] = ()
    #: Minutes of a "for N minutes" phrase, if any.
    duration: float | None = None
    #: The *if/when* conditions of every branch the clause lies in, outermost first, when
    #: the parse leaves them to be decided on the environment each branch is reached in
    #: (``parse(..., defer=True)``): the clause is carried out only if none is false.
    guards: tuple[Condition, ...] = ()
    #: How many of the innermost guards open their branch at this clause: they are decided
    #: here, once, and the branch's later clauses keep that decision ("if the TV is off, turn
    #: it on, then bring the remote" brings it although the TV is on by then).
    opens: int = 0
    #: The text says not to do it ("don't open the fridge"): it is not carried out.
    negated: bool = False

    def __str__(self) -> str:
        args = ", ".join(d.text for d in self.descriptions)
        return f"{self.verb}({args})"


# --------------------------------------------------------------------------- systems' I/O


@dataclass(frozen=True)
class TextInput:
    """One instruction to carry out: its clauses (from some parser) and the start environment."""

    id: int | str
    text: str
    clauses: tuple[Clause, ...]
    initial: Environment


@dataclass(frozen=True)
class ClauseTrace:
    """What a system did for one clause, for people and for ``examples.jsonl``."""

    clause: str
    postcondition: str = ""
    source: str = ""  # "lexicon", "search", "template", "chance", "veil", "" when none
    origin: str = ""  # e.g. the training verb/example a lexicon entry came from
    explored: int = 0  # logical forms considered
    planner_calls: int = 0
    plan: tuple[str, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class TextPrediction:
    """A system's answer for one text: the actions it would execute, with a per-clause trace."""

    actions: tuple[Action, ...]
    trace: tuple[ClauseTrace, ...] = ()
    #: The clauses as the system read them, when it read them otherwise than given (the
    #: envlex system's compound descriptions); empty: as given.
    read: tuple[Clause, ...] = ()
