"""A new verb read as a known synonym: "nuke the ramen" as "microwave the ramen".

A verb the lexicon lacks gets only the environment-driven search (and, with back-off, the
borrowed entries of related verbs, which the rankers were never trained to weigh). When
WordNet puts the new verb and a known verb in one synset, with enough of both verbs' sense
weight (:class:`~envlex.language.verbs.VerbRelatedness`, relation ``synonym``), the clause is
read with the known verb instead: its entries, its verb-conditioned statistics and the
ranker's indicators of that verb then apply as if the text had used it. Weaker relations
(hypernyms, sisters, lateral pointers) and synonyms through rare senses keep the clause as it
is: *take* and *use* share a synset, but not the senses a household instruction means.

:class:`SynonymReading` is a clause rewrite (``ModelSystem.rewrite``): it changes only the
verb, keeps the particles ("switch on" reads WordNet's ``switch_on``, a synonym of
``turn_on``, so the clause becomes ``turn`` with its particle ``on``) and remembers nothing
between calls but WordNet's answers.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

from envlex.language.lexical import verb_key
from envlex.language.verbs import VerbParams, VerbRelatedness, VerbRelation, clause_particles
from envlex.protocols import Lexicon
from envlex.semantics.backoff import known_verbs
from envlex.world.environment import Environment
from envlex.world.instruction import Clause

#: The relatedness score a synonym needs (chosen on the new-verb protocol, docs/model.md):
#: the two verbs' shared synset must be among the senses each verb mostly means.
MIN_SCORE = 0.7

#: Training occurrences a verb needs to be read for another (a verb seen once is as often a
#: parse error as a verb; as verb back-off's targets).
MIN_VERB_COUNT = 2


@dataclass(eq=False)
class SynonymReading:
    """Reads a clause whose verb has no lexicon entries with its best known synonym.

    The known verbs are read from ``lexicon`` when this is made; entries are read at every
    call, so a verb that gains entries of its own (the search's, across texts) is read as
    itself from then on.
    """

    lexicon: Lexicon
    min_score: float = MIN_SCORE
    verb_params: VerbParams | None = None
    relatedness: VerbRelatedness = field(init=False)

    def __post_init__(self) -> None:
        known = known_verbs(self.lexicon, MIN_VERB_COUNT)
        self.relatedness = VerbRelatedness(known, self.verb_params or VerbParams())

    def synonym(self, clause: Clause) -> VerbRelation | None:
        """The known synonym ``clause``'s verb is read as, or ``None`` (it has entries, or
        no known verb is a strong enough synonym)."""
        key = verb_key(clause.verb)
        if not key or self.lexicon.entries(key):
            return None
        for rel in self.relatedness.nearest(key, clause_particles(clause), None):
            if rel.score < self.min_score:
                return None  # best first: no later one is stronger
            if rel.relation == "synonym" and self.lexicon.entries(rel.verb):
                return rel
        return None

    def __call__(self, clause: Clause, env: Environment) -> Clause:
        """``clause`` with its verb replaced by :meth:`synonym`, or ``clause`` itself."""
        rel = self.synonym(clause)
        if rel is None:
            return clause
        particles = clause.particles or clause_particles(clause)
        return replace(clause, verb=rel.verb, particles=particles)


def read_as(original: Clause, read: Clause) -> str:
    """For people: ``verb 'nuke' read as its WordNet synonym 'microwave'``, or ``""`` when
    the verb was read as written."""
    if verb_key(original.verb) == verb_key(read.verb):
        return ""
    return f"verb '{original.verb}' read as its WordNet synonym '{read.verb}'"
