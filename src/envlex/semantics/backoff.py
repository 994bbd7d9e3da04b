"""Verb back-off: lexicon entries of the nearest known verbs for a verb the lexicon lacks.

A clause whose verb has no lexicon entries gets only the environment-driven search, which
often settles for "walk up to the object". :class:`VerbBackoff` offers, in addition, the
entries of the ``k`` known verbs most related to it (:class:`~envlex.language.verbs.
VerbRelatedness`), each verb's ``max_entries`` most frequent entries, tagged with the verb
backed off to, the relation and its score. The model instantiates them like the clause's own
entries (:func:`~envlex.semantics.instantiate.instantiate`) and can learn how far to trust
them from :attr:`BackoffEntry.score` (see :func:`backoff_feature`).

Only verbs with at least ``min_verb_count`` training occurrences are back-off targets: a verb
seen once is as often a parse error ("and", "bowl") as a verb. The defaults were chosen on the
dev split of the training texts (``python -m envlex.evaluation.backoff_eval``, see
docs/semantics.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace

from envlex.language.lexical import verb_key
from envlex.language.verbs import VerbParams, VerbRelatedness, VerbRelation, clause_particles
from envlex.protocols import Lexicon
from envlex.semantics.logical_form import LexicalEntry
from envlex.world.instruction import Clause

#: The ``source`` of a back-off entry (a lexicon entry is "train", a search form "search").
SOURCE = "backoff"


@dataclass(frozen=True)
class BackoffParams:
    """How many verbs and entries back-off proposes (chosen on the dev split)."""

    k: int = 3  # nearest known verbs
    max_entries: int = 20  # most frequent entries per back-off verb
    min_score: float = 0.2  # weaker relations propose nothing
    min_verb_count: int = 2  # training occurrences a verb needs to be a back-off target


@dataclass(frozen=True)
class BackoffEntry:
    """A known verb's lexicon entry offered for a new verb."""

    entry: LexicalEntry  # as the lexicon holds it (its verb is the known verb)
    new_verb: str  # the clause's verb key
    relation: VerbRelation
    rank: int  # the entry's frequency rank among its verb's entries (0: most frequent)

    @property
    def verb(self) -> str:
        """The known verb backed off to."""
        return self.relation.verb

    @property
    def score(self) -> float:
        """The relatedness of the two verbs, in [0, 1]."""
        return self.relation.score

    @property
    def origin(self) -> str:
        """For people: ``verb 'nuke' backed off to 'microwave' (WordNet: synonym), train 3#1``."""
        text = self.relation.origin(self.new_verb)
        return f"{text}, {self.entry.origin}" if self.entry.origin else text

    def tagged(self) -> LexicalEntry:
        """The entry with ``source="backoff"`` and :attr:`origin` (equal to :attr:`entry`:
        source and origin take no part in an entry's equality)."""
        return replace(self.entry, source=SOURCE, origin=self.origin)


def backoff_feature(entry: BackoffEntry | None) -> float:
    """The ranker's feature value: the relatedness for a back-off candidate, else 0."""
    return entry.score if entry is not None else 0.0


class VerbBackoff:
    """Back-off candidates from ``lexicon`` (see the module docstring).

    The known verbs are read from ``lexicon`` when this is made; entries are read from it at
    every call, so entries the lexicon gains later are offered too, and a verb that gains
    entries of its own gets no back-off.
    """

    def __init__(
        self,
        lexicon: Lexicon,
        params: BackoffParams = BackoffParams(),
        verb_params: VerbParams | None = None,
        relatedness: VerbRelatedness | None = None,
    ) -> None:
        self.lexicon = lexicon
        self.params = params
        if relatedness is None:
            known = known_verbs(lexicon, params.min_verb_count)
            relatedness = VerbRelatedness(known, verb_params or VerbParams())
        self.relatedness = relatedness

    def verbs(self, verb: str, particles: Sequence[str] = ()) -> tuple[VerbRelation, ...]:
        """The known verbs ``verb`` backs off to, best first (``()`` when it has entries)."""
        if self.lexicon.entries(verb):
            return ()
        near = self.relatedness.nearest(verb, particles, None)
        strong = (r for r in near if r.score >= self.params.min_score)
        kept = [r for r in strong if self.lexicon.entries(r.verb)]
        return tuple(kept[: self.params.k])

    def entries_for(self, verb: str, particles: Sequence[str] = ()) -> list[BackoffEntry]:
        """The back-off entries of ``verb``: for each of :meth:`verbs`, its ``max_entries``
        most frequent entries, in that order (an entry two verbs share is offered once, by
        the nearer verb)."""
        key = verb_key(verb)
        out: list[BackoffEntry] = []
        seen: set[tuple[frozenset, tuple]] = set()
        for rel in self.verbs(key, particles):
            for rank, entry in enumerate(self.lexicon.entries(rel.verb)[: self.params.max_entries]):
                body = (entry.body, entry.anchoring)
                if body in seen:
                    continue
                seen.add(body)
                out.append(BackoffEntry(entry, key, rel, rank))
        return out

    def entries(self, clause: Clause) -> list[BackoffEntry]:
        """:meth:`entries_for` the clause's verb with its particles (read from its sentence
        when the parse kept none, :func:`~envlex.language.verbs.clause_particles`)."""
        return self.entries_for(clause.verb, clause_particles(clause))


def known_verbs(lexicon: Lexicon, min_count: int) -> dict[str, int]:
    """The lexicon's verb keys with at least ``min_count`` training occurrences, and those
    counts: the verbs a new verb may be related to (a verb seen once is as often a parse
    error as a verb)."""
    counts = {v: _verb_count(lexicon, v) for v in sorted({verb_key(e.verb) for e in lexicon})}
    return {v: n for v, n in counts.items() if n >= min_count}


def _verb_count(lexicon: Lexicon, verb: str) -> int:
    # ``verb_count`` is not part of the Lexicon protocol; fall back to the number of entries.
    count = getattr(lexicon, "verb_count", None)
    return int(count(verb)) if callable(count) else len(lexicon.entries(verb))


@dataclass(frozen=True)
class BackoffEntries:
    """``Components.extra_entries``: the back-off entries of a clause, tagged with their
    origin; a form from one scores ``penalty × (1 − relatedness)`` less (the CRF never saw a
    borrowed entry in training, so a weak relation must not rank like the verb's own)."""

    backoff: VerbBackoff
    penalty: float = 0.0

    def __call__(self, clause: Clause) -> Sequence[tuple[LexicalEntry, float]]:
        return [(b.tagged(), -self.penalty * (1.0 - b.score)) for b in self.backoff.entries(clause)]
