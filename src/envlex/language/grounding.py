"""Grounding: the correlation ρ(ω, o) ∈ [0, 1] between an object description and an object.

Five sources of evidence, each a score in [0, 1] (Section 5 of the paper):

``category``
    the description's words against the object's name split into words
    (``BagOfChips_1`` -> bag of chips, ``StoveFire_2`` -> stove fire), on lemmas;
``state``
    metonymy: "coffee" names an object whose state has ``Coffee``, "water" one with ``Water``;
``wordnet``
    WordNet 3.0 synonymy and hyponymy (couch ~ loveseat, pot ~ kettle), Wu-Palmer otherwise;
``alignment``
    ``P(category | head word)`` from an IBM model trained on the training texts against
    the objects their aligned segments touch (:mod:`envlex.language.alignment`);
``recency``
    the last position of the object among the objects touched so far, divided by their
    number: for anaphors (it, them) and, with its own weight, for nouns; and for anaphors
    also whether the robot holds the object (``(Grasping Robot o)``), the last one grasped.

They are combined by a noisy-or, ``ρ = 1 - Π_k (1 - w_k f_k)`` with ``w_k ∈ [0, 1]``, so ρ
stays in [0, 1] and rises with each piece of evidence. The weights are tuned on training
texts only: features of every training argument are computed with alignments trained on
the other folds (5-fold cross-validation by text, seeded), and a deterministic coordinate
ascent over a 0.05 grid maximizes top-1 + ½ top-3 accuracy against the touched objects.
"""

from __future__ import annotations

import random
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import Any

import numpy as np

from envlex.errors import InputError
from envlex.language.alignment import (
    WordAlignment,
    alignment_pairs,
    touched_objects,
    train_alignment,
)
from envlex.language.grounding_context import GroundingContext
from envlex.language.name_match import (
    DescWords,
    category_score,
    desc_words,
    name_words,
    split_camel,
    state_score,
    wordnet_score,
    wordnet_similarity,
)
from envlex.world.environment import Environment, category_of
from envlex.world.instruction import Description
from envlex.world.veil import Example

#: The grounding sources, in the order ablations list them.
SOURCES: tuple[str, ...] = ("category", "state", "wordnet", "alignment", "recency")

#: The combined features and the source each belongs to.
FEATURES: tuple[str, ...] = (
    "category",
    "state",
    "wordnet",
    "alignment",
    "recency_anaphor",
    "recency_noun",
    "held_anaphor",
)
FEATURE_SOURCE: Mapping[str, str] = {
    "category": "category",
    "state": "state",
    "wordnet": "wordnet",
    "alignment": "alignment",
    "recency_anaphor": "recency",
    "recency_noun": "recency",
    "held_anaphor": "recency",
}

_NO_EVIDENCE = (0.0,) * len(FEATURES)
# positions in a feature tuple that the absence test reads
_WORDNET, _ALIGNMENT = FEATURES.index("wordnet"), FEATURES.index("alignment")

#: Weights of :meth:`Grounder.untrained`: hand-set, a category match above a state match.
DEFAULT_WEIGHTS: Mapping[str, float] = {
    "category": 0.85,
    "state": 0.6,
    "wordnet": 0.3,
    "alignment": 0.85,
    "recency_anaphor": 0.5,
    "recency_noun": 0.15,
    "held_anaphor": 0.5,
}

#: A score below this counts as "no evidence" (``best`` returns ``None``).
EPSILON = 1e-6
#: Weights tried by the coordinate ascent, and the folds of the cross-fitted features.
_GRID = tuple(round(0.05 * i, 2) for i in range(21))
_FOLDS = 5


#: What the weights are tuned to rank first (:class:`GroundingTrainer`): any object the
#: argument's demonstrated segment touches ("counter" in "put the mug on the counter" is
#: then right when it grounds to the mug), or only those the corpus's argument mapping also
#: names, over the arguments that have one.
GOLDS: tuple[str, ...] = ("touched", "mapped")


# --------------------------------------------------------------------------- the grounder


@lru_cache(maxsize=512)
def _object_states(env: Environment) -> Mapping[str, frozenset[str]]:
    out: dict[str, set[str]] = {}
    for a in env.atoms:
        if a.pred == "state":
            out.setdefault(a.args[0], set()).add(a.args[1])
    return {k: frozenset(v) for k, v in out.items()}


@dataclass(frozen=True, eq=False)  # identity equality and hashing: usable as a cache key
class Grounder:
    """ρ(ω, o) with fitted weights and word alignments (see the module docstring)."""

    weights: Mapping[str, float]
    alignment: WordAlignment
    sources: frozenset[str] = frozenset(SOURCES)
    seed: int = 13
    _static: dict[tuple[DescWords, str], tuple[float, float, float]] = field(
        default_factory=dict, compare=False, repr=False
    )

    # ---------------------------------------------------------------- fitting

    @classmethod
    def fit(
        cls,
        examples: Sequence[Example],
        *,
        seed: int = 13,
        sources: Iterable[str] | None = None,
        model: str = "ibm1",
        iterations: int = 10,
        gold: str = "touched",
    ) -> Grounder:
        """Fit on training examples: alignments on all of them, weights by cross-validation
        against the ``gold`` objects of each argument (:data:`GOLDS`)."""
        srcs = _check_sources(sources)
        trainer = GroundingTrainer(
            examples, seed=seed, model=model, iterations=iterations, gold=gold
        )
        return trainer.grounder(srcs)

    @classmethod
    def untrained(
        cls, weights: Mapping[str, float] | None = None, sources: Iterable[str] | None = None
    ) -> Grounder:
        """A grounder without learned alignments, with :data:`DEFAULT_WEIGHTS` (or ``weights``):
        for demos and tests when no training texts are at hand."""
        return cls(dict(weights or DEFAULT_WEIGHTS), WordAlignment({}), _check_sources(sources))

    def without(self, source: str) -> Grounder:
        """The same fitted model with ``source`` switched off (for ablations)."""
        _check_sources([source])
        return Grounder(
            self.weights, self.alignment, self.sources - {source}, self.seed, self._static
        )

    # ---------------------------------------------------------------- scoring

    def features(
        self, desc: Description, obj: str, env: Environment, ctx: GroundingContext | None = None
    ) -> tuple[float, ...]:
        """The feature values of :data:`FEATURES` for ``(desc, obj)``, all sources on (none
        for an anaphor's object that ``ctx.anaphor_objects`` leaves out)."""
        d = desc_words(desc)
        if d.anaphor and ctx is not None and ctx.anaphor_objects:
            if obj not in ctx.anaphor_objects:
                return _NO_EVIDENCE
        static = self._static.get((d, obj))
        if static is None:
            n = name_words(obj)
            al = 0.0 if d.anaphor else self.alignment.normalized(d.head, category_of(obj))
            static = self._static[(d, obj)] = (category_score(d, n), wordnet_score(d, n), al)
        st = state_score(d, _object_states(env).get(obj, frozenset()))
        rec = ctx.recency.get(obj, 0.0) if ctx is not None and ctx.recent else 0.0
        if d.anaphor:
            held = 1.0 if obj in env.held else 0.0  # the last thing grasped: "it" often means it
            return (static[0], st, static[1], static[2], rec, 0.0, held)
        return (static[0], st, static[1], static[2], 0.0, rec, 0.0)

    @cached_property
    def _active(self) -> tuple[float, ...]:
        return tuple(
            float(self.weights.get(f, 0.0)) if FEATURE_SOURCE[f] in self.sources else 0.0
            for f in FEATURES
        )

    def rho(
        self, desc: Description, obj: str, env: Environment, ctx: GroundingContext | None = None
    ) -> float:
        """ρ(desc, obj) ∈ [0, 1] in environment ``env`` after the actions of ``ctx``."""
        miss = 1.0
        for w, f in zip(self._active, self.features(desc, obj, env, ctx), strict=True):
            if w and f:
                miss *= 1.0 - w * f
        return 1.0 - miss

    def rank(
        self, desc: Description, env: Environment, ctx: GroundingContext | None = None
    ) -> list[tuple[str, float]]:
        """Every object of ``env`` with its ρ, best first, ties by name."""
        scored = [(o.name, self.rho(desc, o.name, env, ctx)) for o in env.objects]
        return sorted(scored, key=lambda kv: (-kv[1], kv[0]))

    def best(
        self, desc: Description, env: Environment, ctx: GroundingContext | None = None
    ) -> str | None:
        """The object of highest ρ, or ``None`` when no object has any evidence."""
        ranked = self.rank(desc, env, ctx)
        return ranked[0][0] if ranked and ranked[0][1] > EPSILON else None

    @cached_property
    def known_categories(self) -> tuple[str, ...]:
        """The object categories of the training homes (those the alignment has seen)."""
        return tuple(sorted({c for row in self.alignment.table.values() for c in row}))

    def absent(self, desc: Description, env: Environment) -> str | None:
        """The category of the training homes that ``desc`` names when no object of ``env``
        matches it by name, state, WordNet synonymy or hyponymy, or the word alignment ("the
        remote" in a home without one), else ``None``. A word no category's name holds
        ("movie", "food") is not absent: the alignment may still know what it means (a movie
        is a CD)."""
        if desc.anaphor:
            return None
        d = desc_words(desc)
        named = next(
            (c for c in self.known_categories if category_score(d, name_words(c)) >= 0.8), None
        )
        if named is None:
            return None
        states = _object_states(env)
        # names and states first: WordNet is asked only when none of them matches
        for o in env.objects:
            if category_score(d, name_words(o.name)) > 0:
                return None
            if state_score(d, states.get(o.name, frozenset())) > 0:
                return None
        for o in env.objects:  # a WordNet kinship below 0.5 is only Wu-Palmer relatedness
            f = self.features(desc, o.name, env)
            # or the training texts' word for this kind of thing too (a glass, told "cup"):
            # at least half as likely as the category the word names best
            if f[_WORDNET] >= 0.5 or f[_ALIGNMENT] >= 0.5:
                return None
        held = {w for names in states.values() for s in names for w in split_camel(s)}
        if any(wordnet_similarity(d.head, w) >= 0.5 for w in held):
            return None  # "a drink" where a mug holds coffee
        return named

    # ---------------------------------------------------------------- saving

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict holding everything :meth:`from_json` needs."""
        return {
            "version": 1,
            "sources": sorted(self.sources),
            "seed": self.seed,
            "weights": {f: self.weights.get(f, 0.0) for f in FEATURES},
            "alignment": self.alignment.to_json(),
        }

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> Grounder:
        """Inverse of :meth:`to_json`; raises :class:`InputError` on a malformed dict."""
        try:
            weights = {str(k): float(v) for k, v in d["weights"].items()}
            srcs = _check_sources(d.get("sources", SOURCES))
            return cls(
                weights, WordAlignment.from_json(d["alignment"]), srcs, int(d.get("seed", 13))
            )
        except (KeyError, AttributeError, TypeError, ValueError) as exc:
            raise InputError(f"malformed grounder: {exc}") from None


def grounding_gold(config: Mapping[str, Any] | None) -> str:
    """The ``[model] grounding_gold`` of a configuration (:data:`GOLDS`; default
    ``touched``), checked."""
    gold = ((config or {}).get("model") or {}).get("grounding_gold", "touched")
    if gold not in GOLDS:
        raise InputError(f"[model] grounding_gold must be one of {', '.join(GOLDS)}, not {gold!r}")
    return str(gold)


def _check_sources(sources: Iterable[str] | None) -> frozenset[str]:
    if sources is None:
        return frozenset(SOURCES)
    srcs = frozenset(sources)
    unknown = sorted(srcs - set(SOURCES))
    if unknown:
        raise InputError(
            f"unknown grounding source(s) {', '.join(unknown)} (known: {', '.join(SOURCES)})"
        )
    return srcs


# --------------------------------------------------------------------------- training data


@dataclass(frozen=True)
class GroundingItem:
    """One argument to ground: a description in its clause's environment and context, with
    the objects its demonstrated segment touches (the evaluation's targets)."""

    example_id: int
    clause: int
    desc: Description
    env: Environment
    ctx: GroundingContext
    touched: frozenset[str]
    mapped: frozenset[str] = frozenset()  # corpus ``arg mapping`` candidates (noisy)


def grounding_items(examples: Iterable[Example]) -> list[GroundingItem]:
    """Every description of every clause whose aligned segment touches an object.

    The environment is the one before the segment; the context holds the objects of all
    demonstrated actions before it; "touched" are the objects named by the segment's
    actions, the Robot left out.
    """
    out = []
    for ex in examples:
        for i, cc in enumerate(ex.clauses):
            touched = frozenset(touched_objects(ex, i))
            if not touched:
                continue
            before, _, _ = ex.segment(i)
            start = min(cc.start, len(ex.demo.environments) - 1)
            ctx = GroundingContext.from_actions(ex.demo.actions[:start])
            for d in cc.clause.descriptions:
                if not d.head:
                    continue
                mapped = frozenset(o for t, o in cc.arg_mapping if t == d.text)
                out.append(GroundingItem(ex.id, i, d, before, ctx, touched, mapped))
    return out


@dataclass(frozen=True)
class Scores:
    """Top-1 / top-3 accuracy of a scorer over grounding items."""

    arguments: int
    top1: float
    top3: float

    def to_json(self) -> dict[str, float | int]:
        return {
            "arguments": self.arguments,
            "top1": round(self.top1, 4),
            "top3": round(self.top3, 4),
        }


class FeatureTable:
    """Features of grounding items as padded arrays, for fast evaluation of weight vectors."""

    def __init__(self, feats: list[np.ndarray], gold: list[np.ndarray]) -> None:
        m = max((len(f) for f in feats), default=1)
        n = len(feats)
        self.x = np.zeros((n, m, len(FEATURES)))
        self.valid = np.zeros((n, m), dtype=bool)
        self.gold = np.zeros((n, m), dtype=bool)
        for i, (f, g) in enumerate(zip(feats, gold, strict=True)):
            self.x[i, : len(f)] = f
            self.valid[i, : len(f)] = True
            self.gold[i, : len(g)] = g

    def __len__(self) -> int:
        return len(self.x)

    def scores(self, weights: np.ndarray) -> Scores:
        """Top-1 and top-3 accuracy of the noisy-or with ``weights`` (objects in name order)."""
        if not len(self):
            return Scores(0, 0.0, 0.0)
        s = 1.0 - np.prod(1.0 - self.x * weights, axis=2)
        s = np.where(self.valid, s, -1.0)
        rows = np.arange(len(self))
        top = np.argmax(s, axis=1)  # first maximum: ties go to the earlier name
        top1 = self.gold[rows, top] & (s[rows, top] > EPSILON)
        sg = np.where(self.gold, s, -2.0)
        jg = np.argmax(sg, axis=1)  # the best-ranked gold object
        vg = sg[rows, jg][:, None]
        idx = np.arange(s.shape[1])[None, :]
        rank = ((s > vg) | ((s == vg) & (idx < jg[:, None]))).sum(axis=1)
        top3 = (rank < 3) & (vg[:, 0] > EPSILON)
        return Scores(len(self), float(top1.mean()), float(top3.mean()))


def item_table(
    grounder: Grounder, items: Sequence[GroundingItem], gold: str = "touched"
) -> FeatureTable:
    """Features of ``items`` under ``grounder`` (objects in name order); ``gold`` is
    ``touched`` or ``mapped`` (touched objects that the corpus arg mapping also names)."""
    feats, golds = [], []
    for it in items:
        names = sorted(it.env.names)
        feats.append(np.array([grounder.features(it.desc, o, it.env, it.ctx) for o in names]))
        target = it.touched if gold == "touched" else it.touched & it.mapped
        golds.append(np.array([o in target for o in names]))
    return FeatureTable(feats, golds)


def tune_weights(
    table: FeatureTable, sources: Iterable[str], start: float = 0.5
) -> dict[str, float]:
    """Coordinate ascent over a 0.05 grid maximizing top-1 + ½ top-3 (deterministic).

    Features of switched-off sources keep weight 0. A move is taken only when it improves
    the objective, and on ties the smaller weight is kept, so the result is reproducible.
    """
    active = [k for k, f in enumerate(FEATURES) if FEATURE_SOURCE[f] in set(sources)]
    w = np.zeros(len(FEATURES))
    w[active] = start

    def objective(v: np.ndarray) -> float:
        sc = table.scores(v)
        return sc.top1 + 0.5 * sc.top3

    best = objective(w)
    for _ in range(8):
        improved = False
        for k in active:
            for g in _GRID:
                if g == w[k]:
                    continue
                v = w.copy()
                v[k] = g
                val = objective(v)
                if val > best + 1e-12:
                    best, w, improved = val, v, True
        if not improved:
            break
    return {f: float(w[k]) for k, f in enumerate(FEATURES)}


class GroundingTrainer:
    """Fits grounders on training examples, sharing the cross-validated features between
    source subsets (so the ablations re-tune the weights without recomputing features)."""

    def __init__(
        self,
        examples: Sequence[Example],
        *,
        seed: int = 13,
        model: str = "ibm1",
        iterations: int = 10,
        gold: str = "touched",
    ) -> None:
        if gold not in GOLDS:
            raise InputError(f"grounding gold must be one of {', '.join(GOLDS)}, not {gold!r}")
        self.seed = seed
        self.examples = list(examples)
        self.alignment = train_alignment(
            alignment_pairs(self.examples), model=model, iterations=iterations
        )
        ids = sorted({ex.id for ex in self.examples})
        random.Random(seed).shuffle(ids)
        fold_of = {i: k % _FOLDS for k, i in enumerate(ids)}
        feats: dict[str, list[np.ndarray]] = {g: [] for g in GOLDS}
        golds: dict[str, list[np.ndarray]] = {g: [] for g in GOLDS}
        for k in range(_FOLDS if len(ids) > 1 else 1):
            held = [ex for ex in self.examples if fold_of[ex.id] == k]
            rest = [ex for ex in self.examples if fold_of[ex.id] != k] if len(ids) > 1 else held
            fold_al = train_alignment(alignment_pairs(rest), model=model, iterations=iterations)
            items = grounding_items(held)
            fold = Grounder({}, fold_al, seed=seed)  # one per fold: both golds share its cache
            for g in GOLDS:
                t = item_table(fold, items, g)
                rows = [i for i in range(len(t)) if g == "touched" or t.gold[i].any()]
                feats[g] += [t.x[i, t.valid[i]] for i in rows]
                golds[g] += [t.gold[i, t.valid[i]] for i in rows]
        #: the cross-fitted features of the training arguments, per gold (:data:`GOLDS`)
        self.tables = {g: FeatureTable(feats[g], golds[g]) for g in GOLDS}
        self.table = self.tables[gold]

    def grounder(self, sources: Iterable[str] | None = None) -> Grounder:
        """A grounder using ``sources`` only, with weights tuned for that subset."""
        srcs = _check_sources(sources)
        return Grounder(tune_weights(self.table, srcs), self.alignment, srcs, self.seed)
