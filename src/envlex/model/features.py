"""The 16 features φ(c_i, z_{i-1}, z_i, e_i) of the CRF (the paper's Section 5).

A candidate z_i is a logical form (a lexical entry with a mapping of its variables to objects
of e_i). Features are small real numbers, mostly in [0, 1]:

* ``source_search``: 1 when the candidate came from the environment-driven search, 0 when it
  came from the lexicon (a bias that lets the model trade the two sources).
* ``obj_precision`` / ``obj_recall``: how well the objects of z_i and the descriptions of c_i
  correspond, through the grounding score ρ (precision: mean over objects of the best ρ of any
  description; recall: mean over descriptions of the best ρ of any object).
* eight logical-form probabilities ``p_{atom,pair}[_abs][_verb]``: for single literals, the
  average probability that a training postcondition contains each literal of z_i; for pairs,
  the expected overlap (Jaccard) of z_i's pairs of literals with a training postcondition's
  (:mod:`envlex.model.overlap`); with objects reduced to their category (concrete) or to
  variables (abstract); over all training postconditions or only those of the clause's verb
  (an unseen verb borrows from its WordNet neighbours).
* ``anchor_similarity``: how alike the objects ξ_i maps the variables to are to the objects ξ
  anchored them to where the entry was learned (same category 1, else half the Jaccard
  similarity of the categories' affordances; 0 for unanchored entries).
* ``relation_consistency``: share of the clause's spatial relation words (on, in, near, …)
  matched by an ``On``/``In``/``Near`` literal between the objects the two descriptions ground to.
* ``transition``: the average probability, from consecutive training clauses, that each
  abstract literal of z_i follows each abstract literal of z_{i-1}.
* ``env_false_share``: share of z_i's literals that do not hold in e_i (0 means z_i is a no-op).
* ``env_object_change``: share of the objects the clause describes (argmax ρ per description)
  whose state or relations z_i changes in e_i (a literal over the object, other than the
  robot's ``Near``, that does not hold yet): walking up to the described objects changes none
  of them, doing to them what the verb asks changes them.

``ENV_FEATURES`` names the features that read the current environment's state; the "no-env"
system switches them off. The statistics come from the fit split only
(:class:`~envlex.model.stats.FeatureStats`).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache

import numpy as np

from envlex.language.grounding import GroundingContext
from envlex.model.stats import (
    FAMILIES,
    MAX_PAIR_LITERALS,
    FeatureStats,
    abstract_key,
    concrete_key,
    family_keys,
    post_categories,
)
from envlex.protocols import Grounder
from envlex.semantics.logical_form import CONSTANTS, LogicalForm, shared_literal
from envlex.world.environment import Environment, Literal, category_of
from envlex.world.instruction import Clause

FEATURE_NAMES: tuple[str, ...] = (
    "source_search",
    "obj_precision",
    "obj_recall",
    "p_atom",
    "p_atom_verb",
    "p_atom_abs",
    "p_atom_abs_verb",
    "p_pair",
    "p_pair_verb",
    "p_pair_abs",
    "p_pair_abs_verb",
    "anchor_similarity",
    "relation_consistency",
    "transition",
    "env_false_share",
    "env_object_change",
)

#: Features that look at the truth values of the current environment e_i.
ENV_FEATURES: tuple[str, ...] = ("env_false_share", "env_object_change")

N_FEATURES = len(FEATURE_NAMES)
INDEX: Mapping[str, int] = {n: i for i, n in enumerate(FEATURE_NAMES)}

#: Relation words of the corpus parse and the predicate each one asks for.
RELATION_PREDICATES: Mapping[str, str] = {
    "on": "On",
    "onto": "On",
    "upon": "On",
    "atop": "On",
    "over": "On",
    "top": "On",
    "in": "In",
    "into": "In",
    "inside": "In",
    "within": "In",
    "near": "Near",
    "beside": "Near",
    "by": "Near",
    "next": "Near",
    "to": "Near",
    "at": "Near",
}


def env_mask() -> np.ndarray:
    """A 0/1 vector that is 0 exactly at the environment features."""
    return np.array([0.0 if n in ENV_FEATURES else 1.0 for n in FEATURE_NAMES])


# --------------------------------------------------------------------------- per clause


#: A literal's or pair's probabilities: overall, given the verb, and of its abstract form.
ProbRow = tuple[float, float, float, float]
#: A memo key: a literal, or an ordered pair of literals.
ProbKey = Literal | tuple[Literal, Literal]


@dataclass
class ClauseContext:
    """Everything the features of one clause read, with a cache of ρ and best objects."""

    clause: Clause
    env: Environment
    grounder: Grounder
    gctx: GroundingContext | None = None
    verb: str = ""
    _rho: dict[tuple[int, str], float] = field(default_factory=dict, repr=False)
    _best: dict[int, str | None] = field(default_factory=dict, repr=False)
    _probs: dict[int, dict[ProbKey, ProbRow]] = field(default_factory=dict, repr=False)
    _cols: dict[str, tuple[float, ...]] = field(default_factory=dict, repr=False)
    _sims: dict[tuple[int, str, str], float] = field(default_factory=dict, repr=False)
    _targets: list[tuple[str, tuple[str, str]] | None] | None = field(default=None, repr=False)
    _trans: dict[tuple[int, int, frozenset[Literal]], float] = field(
        default_factory=dict, repr=False
    )
    _corr: dict[frozenset[str], tuple[float, float]] = field(default_factory=dict, repr=False)
    # the z_{i-1} forms _trans is keyed by (by identity: hashing a form costs more than the
    # lookup saves), kept alive so that their ids stay theirs while this context lives
    _prevs: dict[int, LogicalForm] = field(default_factory=dict, repr=False)

    def prob_memo(self, stats: FeatureStats) -> dict[ProbKey, ProbRow]:
        """This clause's memo of literal and pair probabilities under ``stats``."""
        return self._probs.setdefault(id(stats), {})

    def column(self, obj: str) -> tuple[float, ...]:
        """ρ of ``obj`` with each description of the clause, in description order."""
        col = self._cols.get(obj)
        if col is None:
            col = self._cols[obj] = tuple(
                self.rho(d, obj) for d in range(len(self.clause.descriptions))
            )
        return col

    def relation_targets(self) -> list[tuple[str, tuple[str, str]] | None]:
        """Per relation word with a predicate: the positive atom (predicate, arguments) that
        matches it between the two descriptions' best objects (``None`` when one is unknown)."""
        if self._targets is None:
            self._targets = relation_pairs(self.clause, self.best)
        return self._targets

    def rho(self, d: int, obj: str) -> float:
        key = (d, obj)
        if key not in self._rho:
            desc = self.clause.descriptions[d]
            self._rho[key] = float(self.grounder.rho(desc, obj, self.env, self.gctx))
        return self._rho[key]

    def best(self, d: int) -> str | None:
        if d not in self._best:
            self._best[d] = self.grounder.best(self.clause.descriptions[d], self.env, self.gctx)
        return self._best[d]


def relation_pairs(
    clause: Clause, best: Callable[[int], str | None]
) -> list[tuple[str, tuple[str, str]] | None]:
    """Per relation word of ``clause`` with a predicate (:data:`RELATION_PREDICATES`): the
    predicate and the objects ``best`` gives the two descriptions it links, ``None`` when
    either has none."""
    nd = len(clause.descriptions)
    out: list[tuple[str, tuple[str, str]] | None] = []
    for r in clause.relations:
        if r.word not in RELATION_PREDICATES:
            continue
        a = best(r.left) if r.left < nd and r.right < nd else None
        b = best(r.right) if a is not None else None
        pair = (a, b) if a is not None and b is not None else None
        out.append(None if pair is None else (RELATION_PREDICATES[r.word], pair))
    return out


def described_objects(cc: ClauseContext) -> dict[str, str]:
    """Object → ``"d<k>"`` for the best object of each description k of the clause (argmax
    ρ; the first description wins an object two of them name)."""
    return objects_described(grounding(cc))


def grounding(cc: ClauseContext) -> tuple[str | None, ...]:
    """Each description's best object (argmax ρ), None when no object has any evidence."""
    return tuple(cc.best(d) for d in range(len(cc.clause.descriptions)))


def objects_described(ground: Sequence[str | None]) -> dict[str, str]:
    """:func:`described_objects` from a clause's :func:`grounding`."""
    out: dict[str, str] = {}
    for d, best in enumerate(ground):
        if best is not None and best not in out:
            out[best] = f"d{d}"
    return out


def _mean(xs: Sequence[float]) -> float:
    # fsum: exact, so the mean does not depend on the order of a set the values came from
    return math.fsum(xs) / len(xs) if xs else 0.0


def _correlation(lf: LogicalForm, cc: ClauseContext) -> tuple[float, float]:
    # A function of the form's set of objects: many entries map their variables to the same
    # objects, so it is kept per set for the clause.
    key = frozenset(o for _, o in lf.mapping)
    found = cc._corr.get(key)
    if found is None:
        found = cc._corr[key] = _object_correlation(sorted(key), cc)
    return found


def _object_correlation(objects: Sequence[str], cc: ClauseContext) -> tuple[float, float]:
    objs = [o for o in objects if o not in CONSTANTS]
    nd = len(cc.clause.descriptions)
    if not objs or not nd:
        return 0.0, 0.0
    cols = [cc.column(o) for o in objs]
    precision = _mean([max(col) for col in cols])
    recall = _mean([max(col[d] for col in cols) for d in range(nd)])
    return precision, recall


def _literal_probs(lit: Literal, verb: str, st: FeatureStats) -> ProbRow:
    """P(literal), P(literal | verb), and the same for its abstract form."""
    ck, ak = concrete_key(lit), abstract_key(lit)
    return (
        st.prob("atom", ck),
        st.prob("atom", ck, verb),
        st.prob("atom_abs", ak),
        st.prob("atom_abs", ak, verb),
    )


@lru_cache(maxsize=1 << 16)
def _body_keys(family: str, body: frozenset[Literal]) -> frozenset[str]:
    # Abstract keys number objects and variables alike, so an entry body (over ?v0, ?v1, ...)
    # has the keys of every injective grounding of it: computed once per body.
    return family_keys(family, body)


def _prob_features(
    post: frozenset[Literal],
    verb: str,
    st: FeatureStats,
    memo: dict[ProbKey, ProbRow] | None = None,
    body: frozenset[Literal] | None = None,
) -> list[float]:
    """Features 4–11: the logical form's probabilities under the training postconditions.

    Single literals (4–7): the mean over the form's literals of P(literal ∈ S), a precision.
    Pairs (8–11): the expected overlap of the form's pairs of literals with those of a
    training postcondition (:mod:`envlex.model.overlap`), which also counts what the form
    lacks: a lone ``(Near Robot ?v0)`` has no pair and overlaps only with one-literal
    postconditions, whereas the mean of pair probabilities it replaced scored a single
    literal like the pair of it with itself, so the search's best form was always the most
    frequent literal alone. ``memo`` (one per clause) keeps each literal's row; ``body``
    (the form's entry body, when ``post`` is an injective grounding of it) gives the abstract
    keys without grounding them again. The means use ``math.fsum``, exact and so
    independent of the set's iteration order.
    """
    if not post:
        return [0.0] * 8
    memo = {} if memo is None else memo
    singles = []
    for lit in post:
        found = memo.get(lit)
        if found is None:
            found = memo[lit] = _literal_probs(lit, verb, st)
        singles.append(found)
    n = len(singles)
    out = [math.fsum(col) / n for col in zip(*singles, strict=True)]
    cats = post_categories(post)
    for fam in FAMILIES:
        abstract = fam.startswith("a") and body is not None
        keys = _body_keys(fam, body) if abstract and body is not None else family_keys(fam, post)
        out.append(st.overlap(fam, keys, cats, None))
        out.append(st.overlap(fam, keys, cats, verb))
    return out


def _anchor_similarity(lf: LogicalForm, st: FeatureStats, cc: ClauseContext) -> float:
    """How well ξ_i fits the entry's anchoring ξ, per anchored variable, averaged.

    A variable scores 1 when its object has the anchored object's category, otherwise the
    larger of ½ × the Jaccard of the two categories' affordances and the text's support for
    the object (its best ρ over the clause's descriptions): an object the text names is as
    good a filler as the one the entry was learned with. Without that second term the anchor
    outweighed the descriptions (development split: IED/END 15.37/20.76 → 16.19/22.43 with it).
    0 for unanchored (search) entries.
    """
    anchor = lf.entry.anchor
    if not anchor:
        return 0.0
    sims = []
    for v, o in lf.mapping:
        a = anchor.get(v)
        if a is None:
            continue
        key = (id(st), a, o)
        sim = cc._sims.get(key)
        if sim is None:
            sim = cc._sims[key] = _anchor_fit(a, o, st, cc)
        sims.append(sim)
    return _mean(sims)


def _anchor_fit(a: str, o: str, st: FeatureStats, cc: ClauseContext) -> float:
    ca, co = category_of(a), category_of(o)
    if ca == co:
        return 1.0
    fa, fo = st.affordances.get(ca, frozenset()), st.affordances.get(co, frozenset())
    union = fa | fo
    shared = 0.5 * len(fa & fo) / len(union) if union else 0.0
    return max(shared, max(cc.column(o), default=0.0))


def _relation_consistency(post: frozenset[Literal], cc: ClauseContext) -> float:
    targets = cc.relation_targets()
    if not targets:
        return 0.0
    # a lookup per target in the postcondition, not a set of its positive atoms per form
    hits = sum(1 for t in targets if t is not None and shared_literal(t[0], t[1], True) in post)
    return hits / len(targets)


def _env_features(post: frozenset[Literal], cc: ClauseContext) -> tuple[float, float]:
    """``env_false_share`` and ``env_object_change``: the share of ``post``'s literals that do
    not hold in e_i, and the share of the described objects (argmax ρ per description) that
    such a literal (not a ``Near`` atom) is about."""
    if not post:
        return 0.0, 0.0
    atoms = cc.env.atoms
    n_unsat = 0
    changed: set[str] = set()
    for lit in post:
        a = lit.atom
        if (a in atoms) == lit.positive:
            continue
        n_unsat += 1
        if a.pred != "Near":
            changed.update(a.args[:1] if a.pred == "state" else a.args)
    described = {cc.best(d) for d in range(len(cc.clause.descriptions))} - {None}
    change = len(described & changed) / len(described) if described else 0.0
    return n_unsat / len(post), change


def _transition(post: frozenset[Literal], prev: LogicalForm | None, st: FeatureStats) -> float:
    if prev is None:
        return 0.0
    pk = {abstract_key(x) for x in prev.postcondition}
    nk = {abstract_key(x) for x in post}
    if not pk or not nk:
        return 0.0
    # fsum: exact, so the value does not depend on the sets' iteration order
    return math.fsum(st.transition(a, b) for a in pk for b in nk) / (len(pk) * len(nk))


@lru_cache(maxsize=1 << 14)
def _fully_abstract(body: frozenset[Literal]) -> bool:
    # Every object argument a variable or a constant: then an injective grounding keeps the
    # body's abstract keys, and its concrete keys depend only on the objects' categories.
    return len(body) <= MAX_PAIR_LITERALS and all(
        x.startswith("?") or x in CONSTANTS
        for lit in body
        for x in (lit.atom.args[:1] if lit.atom.pred == "state" else lit.atom.args)
    )


def _category_key(lf: LogicalForm) -> tuple[tuple[str, str], ...] | None:
    """The mapping with objects reduced to their categories, when the form's probability
    features are a function of it and of the body (see :func:`_fully_abstract`); else None."""
    entry = lf.entry
    if not _fully_abstract(entry.body) or len(lf.mapping) != len(entry.variables):
        return None
    objs = {o for _, o in lf.mapping}
    if len(objs) != len(lf.mapping) or not objs.isdisjoint(CONSTANTS):
        return None
    return tuple([(v, category_of(o)) for v, o in lf.mapping])


def _form_probs(
    lf: LogicalForm, key: tuple[tuple[str, str], ...] | None, cc: ClauseContext, st: FeatureStats
) -> Sequence[float]:
    """Features 4–11 of ``lf``, shared by every form of the same body whose objects have the
    same categories (``key``, :func:`_category_key`), across clauses too: they depend on the
    verb and the statistics only."""
    post, body = lf.postcondition, lf.entry.body
    if key is None:
        return _prob_features(post, cc.verb, st, cc.prob_memo(st), body)
    return st.remember(
        ("probs", cc.verb, body, key),
        lambda: tuple(_prob_features(post, cc.verb, st, cc.prob_memo(st), body)),
    )


def _form_transition(
    lf: LogicalForm, abstract: bool, prev: LogicalForm | None, st: FeatureStats, cc: ClauseContext
) -> float:
    if prev is None:
        return 0.0
    # an injective grounding of a fully abstract body has the body's abstract keys
    body = lf.entry.body if abstract else lf.postcondition
    cc._prevs.setdefault(id(prev), prev)
    key = (id(st), id(prev), body)
    found = cc._trans.get(key)
    if found is None:
        found = cc._trans[key] = _transition(lf.postcondition, prev, st)
    return found


def features(
    lf: LogicalForm,
    cc: ClauseContext,
    stats: FeatureStats,
    prev: LogicalForm | None = None,
    source: str = "lexicon",
    with_env: bool = True,
) -> np.ndarray:
    """φ for candidate ``lf`` of clause ``cc`` following ``prev`` (z_{i-1}); order FEATURE_NAMES.

    ``with_env=False`` leaves the environment features (:data:`ENV_FEATURES`) at 0, for a
    score whose weights mask them anyway (choosing mappings): the product is the same."""
    post = lf.postcondition
    precision, recall = _correlation(lf, cc)
    false_share, object_change = _env_features(post, cc) if with_env else (0.0, 0.0)
    key = _category_key(lf)
    vec = [
        1.0 if source == "search" else 0.0,
        precision,
        recall,
        *_form_probs(lf, key, cc, stats),
        _anchor_similarity(lf, stats, cc),
        _relation_consistency(post, cc),
        _form_transition(lf, key is not None, prev, stats, cc),
        false_share,
        object_change,
    ]
    out = np.asarray(vec, dtype=float)
    assert out.shape == (N_FEATURES,)
    return out


def reanchored(
    vec: np.ndarray, lf: LogicalForm, cc: ClauseContext, stats: FeatureStats
) -> np.ndarray:
    """``vec``, φ of a form with ``lf``'s body and mapping from another entry, made ``lf``'s:
    of the features, only ``anchor_similarity`` depends on the entry beyond those two."""
    out = vec.copy()
    out[INDEX["anchor_similarity"]] = _anchor_similarity(lf, stats, cc)
    return out


def describe(vec: np.ndarray, weights: np.ndarray | None = None) -> dict[str, float]:
    """Feature values (or their contributions φ_k θ_k when ``weights`` is given) by name."""
    vals = vec * weights if weights is not None else vec
    return {
        n: round(float(v), 4)
        for n, v in zip(FEATURE_NAMES, vals, strict=True)
        if not math.isclose(v, 0.0)
    }
