"""Verbs the demonstrators never carried out with a change: "wait".

Every clause of "wait" in the training texts is aligned to no action, or to actions that
change nothing, so lexicon induction learns no entry for it, and inference would leave it to
the test-time search. The search proposes changes to what the clause or the one before it
names: "put the kettle on the stove, turn it on, wait, ..." then picked the kettle up again
for "wait". A verb whose training clauses, at least :data:`IDLE_MIN` of them, all changed
nothing is carried out as nothing instead (the envlex system's ``[envlex] idle_verbs``).

A verb the training texts use fewer times is left to the search: four unaligned clauses of
"squeeze" say more about the alignment than about squeezing.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Mapping

from envlex.language.lexical import verb_key
from envlex.semantics.lexicon import changed_postcondition
from envlex.world.veil import Example

#: The fewest training clauses, none of them changing anything, that make a verb idle.
IDLE_MIN = 5


def idle_counts(examples: Iterable[Example]) -> dict[str, int]:
    """Per verb key none of whose clauses in ``examples`` changed the world (aligned to no
    action, or to actions that change no atom), how many clauses it has; sorted by verb."""
    idle: Counter[str] = Counter()
    busy: set[str] = set()
    for ex in examples:
        for i, cc in enumerate(ex.clauses):
            before, actions, after = ex.segment(i)
            verb = verb_key(cc.clause.verb)
            if actions and changed_postcondition(before.atoms, after.atoms):
                busy.add(verb)
            else:
                idle[verb] += 1
    return {v: n for v, n in sorted(idle.items()) if v not in busy}


def idle_reason(verb: str, counts: Mapping[str, int], least: int = IDLE_MIN) -> str:
    """Why a clause of ``verb`` is carried out as nothing, or ``""`` when it is not idle:
    ``counts`` is :func:`idle_counts` of the training texts."""
    n = counts.get(verb_key(verb), 0)
    if n < least:
        return ""
    return f'the {n} training clauses of "{verb_key(verb)}" were never demonstrated with a change'
