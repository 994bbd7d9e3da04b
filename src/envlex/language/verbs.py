"""Verb relatedness over WordNet 3.0: the known verbs nearest to a verb the lexicon lacks.

A verb the training texts never use ("snatch", "nuke", "toss") often has a near-synonym or a
close relative among the verbs they do use ("grab", "microwave", "throw").
:class:`VerbRelatedness` ranks the *known* verbs (the lexicon's verb keys) by how closely
WordNet links them to a new one, with a score in [0, 1] and the relation for people.

How a score is made. Both verbs are read as their WordNet verb senses, each weighted by its
rank (WordNet lists senses most frequent first: weight ``sense_decay ** rank``) and by its
lexicographer file (senses outside physical action — communication, cognition, emotion, … —
weigh ``other_domain``). A particle verb is read as its compound lemma when WordNet has it
("switch on" → ``switch_on``, whose synset also holds ``turn_on``); a known verb key also
stands for its compounds (``turn`` for ``turn_on``, ``put`` for ``put_away``), at
``phrasal`` weight unless the clause carries that very particle. A pair of senses is linked by

* the same synset (``synonym``: ``nuke`` and ``microwave`` share ``microwave.v.01``);
* one lateral pointer first, optionally (it counts as a step): ``verb group`` and ``also
  see`` (to another sense of the same word), ``similar to``, ``entailment``, ``cause`` and
  the derivational detour verb → noun → verb (``derivation``), each with its factor in
  :data:`LATERAL`;
* then the hypernym tree, up to ``max_steps`` steps in all: the known sense above the new one
  (``hypernym``), below it (``hyponym``), or both below one common hypernym (``sister``:
  ``snatch.v.01`` and ``catch.v.04`` = *grab* under ``seize.v.01``); each step multiplies the
  score by ``step``, a step down by ``down`` as well.

The score of a known verb is the best over its pairs of senses of the product of the two
sense weights, the relation's factors and the phrasal weight. A verb WordNet does not know as
a verb is read through its noun senses' derivational verbs ("microwave" the noun →
"microwave" the verb), and failing that by spelling (``difflib`` ratio ≥ 0.8 against a known
verb, for typos such as "grabb"). Slang WordNet lacks gets nothing: the search still covers
it. Results are cached per (verb, particles); everything is ordered deterministically (ties
by the known verb's count, then its name).
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from functools import lru_cache
from typing import Any

from envlex.language.lexical import verb_key, wordnet, words
from envlex.world.instruction import Clause

#: Particles a WordNet compound verb may end in ("turn_on", "put_away", "pick_up").
VERB_PARTICLES: tuple[str, ...] = (
    "on", "off", "up", "down", "out", "in", "into", "away", "over", "back", "around", "about",
    "aside", "together", "through",
)  # fmt: skip

#: Lexicographer files of senses that can be a household action.
PHYSICAL_LEXNAMES = frozenset(
    {
        "verb.contact",
        "verb.motion",
        "verb.change",
        "verb.creation",
        "verb.possession",
        "verb.consumption",
    }
)

#: Factor of each lateral pointer taken before the hypernym tree (at most one per path).
LATERAL: Mapping[str, float] = {
    "verb group": 0.9,
    "also see": 0.85,
    "similar to": 0.85,
    "derivation": 0.8,
    "entailment": 0.7,
    "cause": 0.7,
}


@dataclass(frozen=True)
class VerbParams:
    """The knobs of :class:`VerbRelatedness` (chosen on the dev split, docs/language.md)."""

    max_steps: int = 3  # hypernym-tree steps between the two senses (sister: both sides)
    step: float = 0.8  # factor per step in the tree
    down: float = 0.6  # extra factor per step down (the known verb more specific)
    sense_decay: float = 0.85  # weight of a verb's sense of rank r: sense_decay ** r
    other_domain: float = 0.5  # weight of a sense outside PHYSICAL_LEXNAMES
    phrasal: float = 0.85  # a compound of the known verb whose particle the clause lacks
    root: float = 0.5  # a link through a root of the verb tree (change.v.01, move.v.02)
    spelling: float = 0.5  # factor of a spelling match (times the difflib ratio)
    min_score: float = 0.05  # relations weaker than this are dropped


@dataclass(frozen=True)
class VerbRelation:
    """A known verb related to a new one: score in [0, 1], relation and the synsets linking them."""

    verb: str  # the known verb key
    score: float
    relation: str  # "synonym", "hypernym", "hyponym", "sister", a LATERAL name, "spelling"
    via: str = ""  # e.g. "snatch.v.01 > seize.v.01 < catch.v.04"

    def origin(self, new_verb: str = "") -> str:
        """For people: ``verb 'nuke' backed off to 'microwave' (WordNet: synonym)``."""
        src = "spelling" if self.relation == "spelling" else f"WordNet: {self.relation}"
        head = f"verb '{new_verb}' backed off" if new_verb else "backed off"
        return f"{head} to '{self.verb}' ({src})"


@dataclass(frozen=True)
class _Sense:
    synset: Any
    weight: float
    form: str  # the lemma it was read from ("turn_on")


#: The particles that say whether something is to run ("turn *off* the stove", "turn it on").
SWITCH_PARTICLES: frozenset[str] = frozenset({"on", "off"})


def clause_particles(clause: Clause) -> tuple[str, ...]:
    """The clause's verb particles: ``Clause.particles``, else read from its sentence.

    The corpus parse keeps no particles ("Turn on the burner" is ``turn(burner)``); then
    the word right after the verb in the clause's sentence counts when it is a particle
    (:data:`VERB_PARTICLES`). A wrong guess costs little: a compound WordNet lacks is ignored.
    """
    if clause.particles:
        return tuple(clause.particles)
    ws = words(clause.sentence)
    key = verb_key(clause.verb)
    for i, w in enumerate(ws[:-1]):
        if w == clause.verb.lower() or verb_key(w) == key:
            nxt = ws[i + 1]
            return (nxt,) if nxt in VERB_PARTICLES else ()
    return ()


@lru_cache(maxsize=8192)
def _verb_synsets(form: str) -> tuple[Any, ...]:
    return tuple(wordnet().synsets(form, pos="v")) if form else ()


@lru_cache(maxsize=65536)
def _ancestors(synset: Any, max_steps: int) -> Mapping[Any, int]:
    """Hypernyms of ``synset`` within ``max_steps`` with their least distance (itself at 0)."""
    out = {synset: 0}
    frontier = [synset]
    for d in range(1, max_steps + 1):
        nxt = []
        for s in frontier:
            for h in s.hypernyms():
                if h not in out:
                    out[h] = d
                    nxt.append(h)
        frontier = sorted(nxt, key=lambda s: s.name())
    return out


def _derived_verbs(synset: Any, form: str) -> list[Any]:
    """Verb synsets reached from ``synset``'s lemma ``form`` through a derivational noun."""
    out: list[Any] = []
    for lem in synset.lemmas():
        if lem.name() != form:
            continue
        for rel in lem.derivationally_related_forms():
            if rel.synset().pos() == "v":
                out.append(rel.synset())
                continue
            for back in rel.derivationally_related_forms():
                if back.synset().pos() == "v":
                    out.append(back.synset())
    # Other senses of the same word ("switch" → the noun → switch.v.04) are its own senses,
    # weighed by rank already, not a relation.
    return [s for s in dict.fromkeys(out) if form not in s.lemma_names()]


def _lateral(synset: Any, form: str) -> list[tuple[str, Any]]:
    """The synsets one lateral pointer away, with the pointer's name, deterministic order."""
    out: list[tuple[str, Any]] = []
    # Verb groups and "also see" link senses of one word (catch.v.04 ~ catch.v.27): followed
    # only to a sense of the word itself, they never make "grab" a relative of "play".
    same = [s for s in (*synset.verb_groups(), *synset.also_sees()) if form in s.lemma_names()]
    for name, found in (
        ("verb group", [s for s in synset.verb_groups() if s in same]),
        ("also see", [s for s in synset.also_sees() if s in same]),
        ("similar to", synset.similar_tos()),
        ("entailment", synset.entailments()),
        ("cause", synset.causes()),
        ("derivation", _derived_verbs(synset, form)),
    ):
        out.extend((name, s) for s in sorted(found, key=lambda s: s.name()))
    return out


class VerbRelatedness:
    """Ranks the known verbs by WordNet relatedness to a new verb (see the module docstring).

    ``known`` is the lexicon's verb keys, optionally with counts (a mapping), which break
    ties. Nothing about the known verbs is computed until the first :meth:`nearest`.
    """

    def __init__(
        self, known: Iterable[str] | Mapping[str, int], params: VerbParams = VerbParams()
    ) -> None:
        counts = dict(known) if isinstance(known, Mapping) else dict.fromkeys(known, 0)
        self.counts: dict[str, int] = {verb_key(k): int(n) for k, n in sorted(counts.items())}
        self.params = params
        self._cache: dict[tuple[str, tuple[str, ...]], tuple[VerbRelation, ...]] = {}
        self._index: dict[Any, list[tuple[Any, int, str, float, str]]] | None = None

    # ---------------------------------------------------------------- senses

    def _weight(self, synset: Any, rank: int) -> float:
        p = self.params
        w = p.sense_decay**rank
        return w if synset.lexname() in PHYSICAL_LEXNAMES else w * p.other_domain

    def _senses(self, form: str) -> list[_Sense]:
        return [_Sense(s, self._weight(s, r), form) for r, s in enumerate(_verb_synsets(form))]

    def _known_index(self) -> dict[Any, list[tuple[Any, int, str, float, str]]]:
        """Synset → the known senses at or below it within ``max_steps``: (known synset, steps
        down, known verb, sense weight, particle of the compound or "") for every sense of
        every known verb and of its particle compounds."""
        if self._index is None:
            index: dict[Any, list[tuple[Any, int, str, float, str]]] = {}
            for verb in self.counts:
                form = verb.replace(" ", "_")
                forms = [(form, "")] + [(f"{form}_{p}", p) for p in VERB_PARTICLES]
                for f, particle in forms:
                    for sense in self._senses(f):
                        up = _ancestors(sense.synset, self.params.max_steps)
                        for anc, d in up.items():
                            row = (sense.synset, d, verb, sense.weight, particle)
                            index.setdefault(anc, []).append(row)
            for rows in index.values():
                rows.sort(key=lambda r: (r[1], r[2], r[0].name(), r[4]))
            self._index = index
        return self._index

    def _source_senses(self, verb: str, particles: Sequence[str]) -> list[_Sense]:
        """The new verb's senses: its compounds with the particles first, then the verb; when
        WordNet has it only as a noun, the verbs derived from that noun."""
        key = verb_key(verb).replace(" ", "_")
        out: list[_Sense] = []
        for p in particles:
            out.extend(self._senses(f"{key}_{p}"))
        out.extend(self._senses(key))
        if not out:
            for r, noun in enumerate(wordnet().synsets(key, pos="n")):
                w = self.params.sense_decay**r * LATERAL["derivation"]
                for s in _derived_verbs(noun, key):
                    out.append(_Sense(s, w, key))
        return out

    # ---------------------------------------------------------------- relatedness

    def nearest(
        self, verb: str, particles: Sequence[str] = (), k: int | None = 3
    ) -> tuple[VerbRelation, ...]:
        """The ``k`` known verbs most related to ``verb`` (all when ``k`` is ``None``), best
        first; ``verb`` itself is never among them. Cached per (verb, particles)."""
        key = (verb_key(verb), tuple(p.lower() for p in particles))
        found = self._cache.get(key)
        if found is None:
            found = self._cache[key] = self._rank(*key)
        return found if k is None else found[:k]

    def relatedness(self, verb: str, known: str, particles: Sequence[str] = ()) -> float:
        """The score of known verb ``known`` for ``verb`` (0 when unrelated or unknown)."""
        target = verb_key(known)
        return next((r.score for r in self.nearest(verb, particles, None) if r.verb == target), 0.0)

    def _rank(self, verb: str, particles: tuple[str, ...]) -> tuple[VerbRelation, ...]:
        best: dict[str, VerbRelation] = {}

        def offer(rel: VerbRelation) -> None:
            if rel.verb == verb or rel.score < self.params.min_score:
                return
            old = best.get(rel.verb)
            if old is None or (rel.score, old.via) > (old.score, rel.via):
                best[rel.verb] = rel

        for sense in self._source_senses(verb, particles):
            self._relate(sense, particles, offer)
        if not best and not _verb_synsets(verb.replace(" ", "_")):
            for rel in self._by_spelling(verb):
                offer(rel)
        order = sorted(best.values(), key=lambda r: (-r.score, -self.counts.get(r.verb, 0), r.verb))
        return tuple(order)

    def _relate(self, sense: _Sense, particles: Sequence[str], offer: Any) -> None:
        p = self.params
        index = self._known_index()
        starts: list[tuple[Any, float, str, str]] = [(sense.synset, 1.0, "", sense.synset.name())]
        for name, s in _lateral(sense.synset, sense.form):
            starts.append((s, LATERAL[name], name, f"{sense.synset.name()} ~ {s.name()}"))
        for start, factor, lateral, via in starts:
            steps = p.max_steps - (1 if lateral else 0)  # a lateral pointer is a step too
            for anc, d_up in _ancestors(start, steps).items():
                # A root of the verb tree ("change", "move") is above too much to say much.
                root = p.root if d_up and not anc.hypernyms() else 1.0
                for below, d_down, verb, weight, particle in index.get(anc, ()):
                    if d_up + d_down > steps:
                        continue
                    phr = 1.0 if not particle or particle in particles else p.phrasal
                    score = sense.weight * weight * factor * phr * root
                    score *= p.step ** (d_up + d_down) * p.down**d_down
                    rel = lateral or _tree_relation(d_up, d_down)
                    path = _path(via, anc, below, d_up, d_down)
                    offer(VerbRelation(verb, round(min(1.0, score), 6), rel, path))

    def _by_spelling(self, verb: str) -> list[VerbRelation]:
        out = []
        for known in self.counts:
            if len(verb) < 4 or len(known) < 3:
                continue
            ratio = difflib.SequenceMatcher(None, verb, known).ratio()
            if ratio >= 0.8:
                out.append(VerbRelation(known, round(self.params.spelling * ratio, 6), "spelling"))
        return out


#: How many of a verb's WordNet senses :func:`place_words` reads (most frequent first:
#: *nuke* means "cook in a microwave oven" third, after two senses of bombing).
PLACE_SENSES = 4


#: Leading letters a derived noun shares with the verb itself for its hyponyms to count
#: ("refrigerat-": the fridge is a refrigerator; "lug" and "luggage" share three).
PLACE_STEM = 5


@lru_cache(maxsize=4096)
def place_words(verb: str) -> frozenset[str]:
    """The words of the places a verb names: the verb itself ("bin the chips") and the
    artifact nouns WordNet derives from a lemma of one of its first :data:`PLACE_SENSES`
    physical senses, with their synonyms: "nuke" and "zap" share ``microwave.v.01`` with
    "microwave", whose noun is the oven. A noun made from the verb itself (its first
    :data:`PLACE_STEM` letters) brings its direct hyponyms too: "refrigerate" gives
    "refrigerator", below which is "fridge"; "lug" gives "luggage" but not the bags below
    it. Lower case, ``_`` for spaces."""
    key = verb_key(verb).replace(" ", "_")
    out = {key} if key else set()
    for sense in _verb_synsets(key)[:PLACE_SENSES]:
        if sense.lexname() not in PHYSICAL_LEXNAMES:
            continue
        for lem in sense.lemmas():
            for noun in lem.derivationally_related_forms():
                syn = noun.synset()
                if syn.pos() != "n" or syn.lexname() != "noun.artifact":
                    continue
                own = (
                    len(key) >= PLACE_STEM and noun.name().lower()[:PLACE_STEM] == key[:PLACE_STEM]
                )
                for s in (syn, *syn.hyponyms()) if own else (syn,):
                    out.update(n.lower() for n in s.lemma_names())
    return frozenset(out)


def _tree_relation(d_up: int, d_down: int) -> str:
    if d_up == 0 and d_down == 0:
        return "synonym"
    if d_down == 0:
        return "hypernym"
    if d_up == 0:
        return "hyponym"
    return "sister"


def _path(via: str, anc: Any, below: Any, d_up: int, d_down: int) -> str:
    parts = [via]
    if d_up:
        parts.append(f"> {anc.name()}")
    if d_down:
        parts.append(f"< {below.name()}")
    return " ".join(parts)
