"""One object named by two descriptions: "the bag of chips", "the door of the fridge".

The parser (like the corpus's own parse) splits a noun phrase at "of" into two descriptions
joined by an ``of`` relation: *take the bag of chips* has ``bag`` and ``chips``. Grounded one
by one, "bag" is the garbage bag as often as the bag of chips, and a clause then acts on two
objects where the text names one ("throw the bag of chips in the garbage" threw the garbage
bag too). When an object of the home is named by both words (``BagOfChips``,
``FridgeLeftDoor``), the two descriptions are that one object's: they become one description
whose head is the word the name ends in ("chips" with modifier "bag"; "door" with modifier
"fridge"), and the relations follow.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

from envlex.language.name_match import NameWords, desc_words, name_words
from envlex.world.environment import Environment
from envlex.world.instruction import Clause, Description, Relation


def compound_descriptions(clause: Clause, env: Environment) -> Clause:
    """``clause`` with each pair of descriptions joined by "of" that one object of ``env``
    is named by (both heads among its name's words) merged into one description."""
    names = [name_words(o.name) for o in env.objects]
    while True:
        found = _compound(clause, names)
        if found is None:
            return clause
        clause = merge(clause, *found)


def _compound(clause: Clause, names: Sequence[NameWords]) -> tuple[int, int, bool] | None:
    # (first, second, whether the second's head is the object's): the merged description's
    # head is the word the object's name ends in, as in "bag of chips" (BagOfChips), "door
    # of the fridge" (FridgeLeftDoor)
    n = len(clause.descriptions)
    for r in clause.relations:
        if r.word != "of" or r.left == r.right or not (0 <= r.left < n and 0 <= r.right < n):
            continue
        a, b = clause.descriptions[r.left], clause.descriptions[r.right]
        if a.anaphor or b.anaphor or not a.head or not b.head:
            continue
        ha, hb = desc_words(a).head, desc_words(b).head
        if ha == hb:
            continue
        lasts = {w.words[-1] for w in names if ha in w.content and hb in w.content}
        if lasts:  # an object named by both ("IceCream" before "IceCreamScoop")
            return r.left, r.right, hb in lasts and ha not in lasts
    return None


def merge(clause: Clause, keep: int, drop: int, second_head: bool = False) -> Clause:
    """``clause`` with description ``drop`` folded into ``keep``: "bag" of "chips" → "bag of
    chips", the first one's head with the second's words as modifiers, or (``second_head``)
    the second's head with the first's words before it; relations to ``drop`` now hold of
    ``keep``."""
    a, b = clause.descriptions[keep], clause.descriptions[drop]
    # as the text says it: "bag of chips", or "ice cream" where a parse split the words
    text = f"{a.text} of {b.text}"
    if text.lower() not in clause.sentence.lower() and f"{a.text} {b.text}".lower() in (
        clause.sentence.lower()
    ):
        text = f"{a.text} {b.text}"
    if second_head:
        merged = Description(text, b.head, (a.text, *b.modifiers), a.relative or b.relative)
    else:
        merged = Description(text, a.head, (*a.modifiers, b.text), a.relative or b.relative)
    descs = list(clause.descriptions)
    descs[keep] = merged
    del descs[drop]

    def index(k: int) -> int:
        k = keep if k == drop else k
        return k - 1 if k > drop else k

    relations: list[Relation] = []
    for r in clause.relations:
        moved = Relation(index(r.left), index(r.right), r.word)
        if moved.left != moved.right and moved not in relations:
            relations.append(moved)
    return replace(clause, descriptions=tuple(descs), relations=tuple(relations))
