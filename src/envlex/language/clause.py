"""The clause: what the model reads of a text, whichever parser produced it.

A clause is one frame node of the control-flow graph after reduction: a verb, the object
descriptions it governs, and the spatial relation words between those descriptions.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

if TYPE_CHECKING:  # conditions.py imports Description from here
    from envlex.language.conditions import Condition

PRONOUNS: frozenset[str] = frozenset(
    {"it", "them", "this", "that", "these", "those", "its", "they", "one", "ones"}
)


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

    def __str__(self) -> str:
        args = ", ".join(d.text for d in self.descriptions)
        return f"{self.verb}({args})"
