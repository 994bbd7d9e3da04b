"""Verbs of the same kind: WordNet neighbours of a verb among the verbs seen in training.

A verb that no training clause has (``nuke``, ``snatch``, ``toss``) still has relatives that
do (``microwave``, ``grab``, ``throw``). The model's verb-conditioned statistics of an unseen
verb are taken from those relatives (:func:`neighbours`), weighted by how close they are.

Closeness is the Wu–Palmer similarity of the two verbs' synsets, over each verb's first
:data:`SENSES` senses (WordNet lists the most frequent first), each further sense discounted
by :data:`SENSE_DECAY`, and the best pair kept. WordNet's verb hierarchies are shallow, so
unrelated verbs still reach about 0.4; only similarities above :data:`FLOOR` count, rescaled
to (0, 1].
"""

from __future__ import annotations

from collections.abc import Iterable
from functools import lru_cache

from envlex.language.lexical import synsets, wup_similarity

#: Senses of each verb compared (WordNet orders them by frequency).
SENSES = 3
#: Discount per sense rank beyond the first, so rare senses count less.
SENSE_DECAY = 0.85
#: Similarities at or below this are noise (unrelated verbs reach about 0.4).
FLOOR = 0.5


@lru_cache(maxsize=1 << 14)
def verb_similarity(a: str, b: str) -> float:
    """Sense-discounted Wu–Palmer similarity of two verbs in [0, 1] (1 for the same verb)."""
    if a == b:
        return 1.0
    best = 0.0
    sa, sb = synsets(a, "v")[:SENSES], synsets(b, "v")[:SENSES]
    for i, x in enumerate(sa):
        for j, y in enumerate(sb):
            s = wup_similarity(x, y) * SENSE_DECAY ** (i + j)
            best = max(best, s)
    return best


def neighbours(verb: str, known: Iterable[str]) -> tuple[tuple[str, float], ...]:
    """The ``known`` verbs (other than ``verb``) similar to ``verb``, with weights in (0, 1],
    closest first (ties by name)."""
    out = []
    for u in sorted(set(known) - {verb}):
        s = verb_similarity(*sorted((verb, u)))
        if s > FLOOR:
            out.append((u, (s - FLOOR) / (1.0 - FLOOR)))
    return tuple(sorted(out, key=lambda kv: (-kv[1], kv[0])))
