"""The 16 features φ(c_i, z_{i-1}, z_i, e_i) of the CRF (the paper's Section 5).

A candidate z_i is a logical form (a lexical entry with a mapping of its variables to objects
of e_i). Features are small real numbers, mostly in [0, 1]:

* ``source_search``: 1 when the candidate came from the environment-driven search, 0 when it
  came from the lexicon (a bias that lets the model trade the two sources).
* ``obj_precision`` / ``obj_recall``: how well the objects of z_i and the descriptions of c_i
  correspond, through the grounding score ρ (precision: mean over objects of the best ρ of any
  description; recall: mean over descriptions of the best ρ of any object).
* eight logical-form probabilities ``p_{atom,pair}[_abs][_verb]``: the average probability that
  a training postcondition contains each single literal / each pair of literals of z_i; with
  objects reduced to their category (concrete) or to variables (abstract); over all training
  postconditions or only those of the clause's verb.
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
system switches them off. The statistics come from the fit split only (:class:`FeatureStats`).
"""

from __future__ import annotations

import itertools
import math
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, Protocol

import numpy as np

from envlex.language.clause import Clause, Description
from envlex.model.overlap import OverlapIndex
from envlex.semantics.logical_form import (
    CONSTANTS,
    LogicalForm,
    format_postcondition,
    parse_postcondition,
)
from envlex.world.environment import Environment, Literal, category_of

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

# Pairs are counted only among this many literals of a (possibly long) training postcondition.
_MAX_PAIR_LITERALS = 24


class GroundingLike(Protocol):
    """What the features need of a grounder: ρ and the best object of a description."""

    def rho(self, desc: Description, obj: str, env: Environment, ctx: Any = None) -> float: ...

    def best(self, desc: Description, env: Environment, ctx: Any = None) -> str | None: ...


def env_mask() -> np.ndarray:
    """A 0/1 vector that is 0 exactly at the environment features."""
    return np.array([0.0 if n in ENV_FEATURES else 1.0 for n in FEATURE_NAMES])


# --------------------------------------------------------------------------- literal keys


def _args_to(lit: Literal, fn: Callable[[str], str]) -> tuple[str, ...]:
    a = lit.atom
    if a.pred == "state":
        return (fn(a.args[0]), *a.args[1:])
    return tuple(fn(x) for x in a.args)


@lru_cache(maxsize=1 << 16)
def _category(name: str) -> str:
    return name if name in CONSTANTS else category_of(name)


@lru_cache(maxsize=1 << 18)
def concrete_key(lit: Literal) -> str:
    """A literal with objects reduced to their category: ``(On Kettle Sink)``."""
    args = _args_to(lit, _category)
    return ("" if lit.positive else "!") + "(" + " ".join((lit.atom.pred, *args)) + ")"


def _abstract_args(lits: Sequence[Literal]) -> str:
    numbering: dict[str, str] = {}

    def var(x: str) -> str:
        if x in CONSTANTS or x.startswith("?"):
            return x if x in CONSTANTS else numbering.setdefault(x, f"?{len(numbering)}")
        return numbering.setdefault(x, f"?{len(numbering)}")

    parts = []
    for lit in lits:
        args = _args_to(lit, var)
        parts.append(("" if lit.positive else "!") + "(" + " ".join((lit.atom.pred, *args)) + ")")
    return " & ".join(parts)


@lru_cache(maxsize=1 << 18)
def abstract_key(lit: Literal) -> str:
    """A literal with objects replaced by variables: ``(On ?0 ?1)``, ``(state ?0 IsOn)``."""
    return _abstract_args((lit,))


@lru_cache(maxsize=1 << 18)
def concrete_pair_key(a: Literal, b: Literal) -> str:
    ka, kb = concrete_key(a), concrete_key(b)
    return f"{ka} & {kb}" if ka <= kb else f"{kb} & {ka}"


@lru_cache(maxsize=1 << 18)
def abstract_pair_key(a: Literal, b: Literal) -> str:
    """Two literals over shared variables, canonical in order: ``(On ?0 ?1) & (In ?1 ?2)``."""
    return min(_abstract_args((a, b)), _abstract_args((b, a)))


def _pairs(
    lits: Iterable[Literal], limit: int = _MAX_PAIR_LITERALS
) -> list[tuple[Literal, Literal]]:
    ordered = sorted(lits)[:limit]
    return list(itertools.combinations(ordered, 2))


# --------------------------------------------------------------------------- statistics


def _default_verb_key(verb: str) -> str:
    try:
        from envlex.semantics.lexicon import verb_key
    except ImportError:  # the lexicon module is optional for the features alone
        return verb.lower()
    return verb_key(verb)


@dataclass(frozen=True)
class PostInstance:
    """A demonstrated postcondition of one training clause (and its position in the text)."""

    verb: str
    post: frozenset[Literal]
    example: int | str = ""
    index: int = 0


def instances_from_examples(examples: Iterable[Any]) -> list[list[PostInstance]]:
    """Per example, the non-empty changed postconditions of its aligned clauses, in text order.

    Uses the lexicon's :func:`~envlex.semantics.lexicon.training_instances`, so the features
    count exactly the instances the lexicon was induced from.
    """
    from envlex.semantics.lexicon import training_instances

    by_example: dict[Any, list[PostInstance]] = {}
    order: list[Any] = []
    for ex in examples:
        by_example[ex.id] = []
        order.append(ex.id)
    for inst in training_instances(list(examples)):
        if inst.postcondition:
            by_example[inst.example_id].append(
                PostInstance(
                    inst.clause.verb, inst.postcondition, inst.example_id, inst.clause_index
                )
            )
    return [by_example[i] for i in order]


#: The counters of :class:`FeatureStats`, as they are saved and loaded.
_COUNT_TABLES: tuple[str, ...] = (
    "n_verb",
    "atom",
    "atom_abs",
    "pair",
    "pair_abs",
    "atom_v",
    "atom_abs_v",
    "pair_v",
    "pair_abs_v",
    "trans",
    "trans_prev",
)


@dataclass
class FeatureStats:
    """Counts from the fit split behind the probability, transition and anchoring features."""

    n: int = 0
    n_verb: Counter[str] = field(default_factory=Counter)
    atom: Counter[str] = field(default_factory=Counter)
    atom_abs: Counter[str] = field(default_factory=Counter)
    pair: Counter[str] = field(default_factory=Counter)
    pair_abs: Counter[str] = field(default_factory=Counter)
    # verb-conditioned counts are keyed "verb\tkey"
    atom_v: Counter[str] = field(default_factory=Counter)
    atom_abs_v: Counter[str] = field(default_factory=Counter)
    pair_v: Counter[str] = field(default_factory=Counter)
    pair_abs_v: Counter[str] = field(default_factory=Counter)
    trans: Counter[str] = field(default_factory=Counter)  # "prev\tnext" abstract literals
    trans_prev: Counter[str] = field(default_factory=Counter)
    affordances: dict[str, frozenset[str]] = field(default_factory=dict)  # by category
    states: dict[str, frozenset[str]] = field(default_factory=dict)  # category -> state names
    # every counted postcondition with its verb key (behind the overlap estimates)
    posts: list[tuple[str, frozenset[Literal]]] = field(default_factory=list)
    _overlap: dict[str, OverlapIndex] | None = field(
        default=None, init=False, repr=False, compare=False
    )
    _memo: dict[Any, float] = field(default_factory=dict, init=False, repr=False, compare=False)
    _near: dict[str, tuple[tuple[str, float], ...]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    @classmethod
    def build(
        cls,
        sequences: Iterable[Sequence[PostInstance]],
        objects: Iterable[Any] = (),
        verb_key: Callable[[str], str] = _default_verb_key,
    ) -> FeatureStats:
        """Count literals, pairs and transitions over the training postconditions."""
        st = cls()
        for seq in sequences:
            prev_abs: set[str] | None = None
            for inst in seq:
                v = verb_key(inst.verb)
                st.n += 1
                st.n_verb[v] += 1
                st.posts.append((v, frozenset(inst.post)))
                atoms = {concrete_key(lit) for lit in inst.post}
                abss = {abstract_key(lit) for lit in inst.post}
                pairs = _pairs(inst.post)
                cp = {concrete_pair_key(a, b) for a, b in pairs}
                ap = {abstract_pair_key(a, b) for a, b in pairs}
                for keys, c, cv in (
                    (atoms, st.atom, st.atom_v),
                    (abss, st.atom_abs, st.atom_abs_v),
                    (cp, st.pair, st.pair_v),
                    (ap, st.pair_abs, st.pair_abs_v),
                ):
                    c.update(keys)
                    cv.update(f"{v}\t{k}" for k in keys)
                if prev_abs is not None:
                    st.trans_prev.update(prev_abs)
                    st.trans.update(f"{a}\t{b}" for a in prev_abs for b in abss)
                prev_abs = abss
        affs: dict[str, set[str]] = {}
        for o in objects:
            affs.setdefault(category_of(o.name), set()).update(o.affordances)
        st.affordances = {k: frozenset(v) for k, v in affs.items()}
        return st

    @classmethod
    def from_examples(
        cls, examples: Sequence[Any], verb_key: Callable[[str], str] = _default_verb_key
    ) -> FeatureStats:
        """Statistics of the given (fit-split) training examples (and their state names)."""
        from envlex.semantics.lexicon import (
            instance_environments,
            state_catalog,
            training_instances,
        )

        objs = [o for ex in examples for o in ex.demo.objects]
        st = cls.build(instances_from_examples(examples), objs, verb_key)
        st.states = state_catalog(instance_environments(training_instances(list(examples))))
        return st

    @classmethod
    def without_verb(
        cls,
        examples: Sequence[Any],
        verb: str,
        states: Mapping[str, frozenset[str]] | None = None,
        verb_key: Callable[[str], str] = _default_verb_key,
    ) -> FeatureStats:
        """The statistics of ``examples`` as if ``verb`` (a verb key) had never been seen:
        its clauses are left out of every count (a clause of it breaks the chain of
        transitions); ``states`` (the state catalog, read from environments) is kept."""
        seqs: list[list[PostInstance]] = []
        for seq in instances_from_examples(examples):
            part: list[PostInstance] = []
            for inst in seq:
                if verb_key(inst.verb) == verb:
                    if part:
                        seqs.append(part)
                    part = []
                else:
                    part.append(inst)
            if part:
                seqs.append(part)
        st = cls.build(seqs, [o for ex in examples for o in ex.demo.objects], verb_key)
        st.states = dict(states or {})
        return st

    # ------------------------------------------------------------------ probabilities

    def prob(self, table: str, key: str, verb: str | None = None) -> float:
        """Share of training postconditions (of ``verb`` if given) containing ``key``.

        An unseen verb borrows the shares of its WordNet neighbours (:meth:`neighbours`) and,
        with weight :data:`BACKOFF_WEIGHT`, the share over all verbs.
        """
        if verb is None:
            return getattr(self, table)[key] / self.n if self.n else 0.0
        nv = self.n_verb.get(verb, 0)
        if nv:
            return getattr(self, table + "_v")[f"{verb}\t{key}"] / nv
        total, weight = BACKOFF_WEIGHT * self.prob(table, key), BACKOFF_WEIGHT
        for u, w in self.neighbours(verb):
            total += w * self.prob(table, key, u)
            weight += w
        return total / weight

    def transition(self, prev: str, nxt: str) -> float:
        """P(abstract literal ``nxt`` in z_i | ``prev`` in z_{i-1}), add-one smoothed."""
        return (self.trans[f"{prev}\t{nxt}"]) / (self.trans_prev[prev] + 1.0)

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"n": self.n}
        for name in _COUNT_TABLES:
            out[name] = dict(getattr(self, name))
        out["affordances"] = {k: sorted(v) for k, v in self.affordances.items()}
        out["states"] = {k: sorted(v) for k, v in self.states.items()}
        out["posts"] = [[v, format_postcondition(p)] for v, p in self.posts]
        return out

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> FeatureStats:
        st = cls(n=int(data["n"]))
        for name in _COUNT_TABLES:
            setattr(st, name, Counter(data.get(name, {})))
        st.affordances = {k: frozenset(v) for k, v in data.get("affordances", {}).items()}
        st.states = {k: frozenset(v) for k, v in data.get("states", {}).items()}
        st.posts = [(str(v), parse_postcondition(p)) for v, p in data.get("posts", [])]
        return st

    # ------------------------------------------------------------------ overlap estimates

    def _indices(self) -> dict[str, OverlapIndex]:
        if self._overlap is None:
            verbs = [v for v, _ in self.posts]
            cats = [_categories(p) for _, p in self.posts]
            self._overlap = {
                fam: OverlapIndex([_family_keys(fam, p) for _, p in self.posts], verbs, cats)
                for fam in _FAMILIES
            }
        return self._overlap

    def neighbours(self, verb: str) -> tuple[tuple[str, float], ...]:
        """Known verbs of the same kind as the unseen ``verb`` (WordNet), with weights."""
        if verb not in self._near:
            from envlex.language.verbs import neighbours

            known = [v for v, n in self.n_verb.items() if n > 0]
            self._near[verb] = neighbours(verb, known) if verb else ()
        return self._near[verb]

    def overlap(self, family: str, keys: frozenset[str], cats: frozenset[str], verb: str | None
                ) -> float:
        """Expected Jaccard of ``keys`` with the training postconditions of ``verb`` (all when
        ``None``); concrete families count only postconditions sharing a category with
        ``cats`` when unconditioned. An unseen verb borrows from its WordNet neighbours and,
        with weight :data:`BACKOFF_WEIGHT`, from all verbs."""
        memo_key = (family, verb, keys, cats if verb is None else None)
        found = self._memo.get(memo_key)
        if found is not None:
            return found
        index = self._indices()[family]
        restrict = cats if family.startswith("c") else None
        if verb is None:
            val = index.expected_jaccard(keys, index.rows(None, restrict))
        elif self.n_verb.get(verb, 0) > 0:
            val = index.expected_jaccard(keys, index.rows(verb))
        else:
            total = BACKOFF_WEIGHT * self.overlap(family, keys, cats, None)
            weight = BACKOFF_WEIGHT
            for u, w in self.neighbours(verb):
                total += w * self.overlap(family, keys, cats, u)
                weight += w
            val = total / weight
        self._memo[memo_key] = val
        return val


# --------------------------------------------------------------------------- per clause


#: A literal's or pair's probabilities: overall, given the verb, and of its abstract form.
ProbRow = tuple[float, float, float, float]


@dataclass
class ClauseContext:
    """Everything the features of one clause read, with a cache of ρ and best objects."""

    clause: Clause
    env: Environment
    grounder: GroundingLike
    gctx: Any = None
    verb: str = ""
    _rho: dict[tuple[int, str], float] = field(default_factory=dict, repr=False)
    _best: dict[int, str | None] = field(default_factory=dict, repr=False)
    _probs: dict[int, dict[Any, ProbRow]] = field(
        default_factory=dict, repr=False
    )

    def prob_memo(self, stats: FeatureStats) -> dict[Any, ProbRow]:
        """This clause's memo of literal and pair probabilities under ``stats``."""
        return self._probs.setdefault(id(stats), {})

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


def _mean(xs: Sequence[float]) -> float:
    return sum(xs) / len(xs) if xs else 0.0


def _correlation(lf: LogicalForm, cc: ClauseContext) -> tuple[float, float]:
    objs = [o for o in lf.objects if o not in CONSTANTS]
    nd = len(cc.clause.descriptions)
    if not objs or not nd:
        return 0.0, 0.0
    table = [[cc.rho(d, o) for o in objs] for d in range(nd)]
    precision = _mean([max(table[d][j] for d in range(nd)) for j in range(len(objs))])
    recall = _mean([max(row) for row in table])
    return precision, recall


def _categories(post: frozenset[Literal]) -> frozenset[str]:
    return frozenset(
        _category(x)
        for lit in post
        for x in (lit.atom.args[:1] if lit.atom.pred == "state" else lit.atom.args)
        if x not in CONSTANTS
    )


def _family_keys(family: str, post: frozenset[Literal]) -> frozenset[str]:
    """The keys of one family: ``c1``/``a1`` concrete/abstract literals, ``c2``/``a2`` pairs."""
    if family == "c1":
        return frozenset(concrete_key(x) for x in post)
    if family == "a1":
        return frozenset(abstract_key(x) for x in post)
    # the pair keys are canonical in order, so unsorted pairs give the same set
    pairs = (
        itertools.combinations(post, 2) if len(post) <= _MAX_PAIR_LITERALS else _pairs(post)
    )
    if family == "c2":
        return frozenset(concrete_pair_key(a, b) for a, b in pairs)
    return frozenset(abstract_pair_key(a, b) for a, b in pairs)


#: Key families of the overlap estimates: concrete/abstract pairs of literals.
_FAMILIES: tuple[str, ...] = ("c2", "a2")

#: Weight of the all-verb estimate when an unseen verb borrows from its neighbours.
BACKOFF_WEIGHT = 1.0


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
    return _family_keys(family, body)


def _prob_features(
    post: frozenset[Literal],
    verb: str,
    st: FeatureStats,
    memo: dict[Any, ProbRow] | None = None,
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
    keys without grounding them again.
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
    cats = _categories(post)
    for fam in _FAMILIES:
        abstract = fam.startswith("a") and body is not None
        keys = _body_keys(fam, body) if abstract else _family_keys(fam, post)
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
    nd = len(cc.clause.descriptions)
    sims = []
    for v, o in lf.mapping:
        a = anchor.get(v)
        if a is None:
            continue
        ca, co = category_of(a), category_of(o)
        if ca == co:
            sims.append(1.0)
            continue
        fa, fo = st.affordances.get(ca, frozenset()), st.affordances.get(co, frozenset())
        union = fa | fo
        shared = 0.5 * len(fa & fo) / len(union) if union else 0.0
        sims.append(max(shared, max((cc.rho(d, o) for d in range(nd)), default=0.0)))
    return _mean(sims)


def _relation_consistency(post: frozenset[Literal], cc: ClauseContext) -> float:
    rels = [r for r in cc.clause.relations if r.word in RELATION_PREDICATES]
    if not rels:
        return 0.0
    positive = {(lit.atom.pred, lit.atom.args) for lit in post if lit.positive}
    hits = 0
    for r in rels:
        if r.left >= len(cc.clause.descriptions) or r.right >= len(cc.clause.descriptions):
            continue
        a, b = cc.best(r.left), cc.best(r.right)
        if a is not None and b is not None and (RELATION_PREDICATES[r.word], (a, b)) in positive:
            hits += 1
    return hits / len(rels)


def _object_change(post: frozenset[Literal], cc: ClauseContext) -> float:
    """Share of the described objects that a literal of ``post`` (not a ``Near`` atom, not
    holding in e_i) is about."""
    described = {cc.best(d) for d in range(len(cc.clause.descriptions))} - {None}
    if not described:
        return 0.0
    atoms = cc.env.atoms
    changed: set[str] = set()
    for lit in post:
        a = lit.atom
        if a.pred == "Near" or (a in atoms) == lit.positive:
            continue
        changed.update(a.args[:1] if a.pred == "state" else a.args)
    return len(described & changed) / len(described)


def _transition(post: frozenset[Literal], prev: LogicalForm | None, st: FeatureStats) -> float:
    if prev is None:
        return 0.0
    pk = {abstract_key(x) for x in prev.postcondition}
    nk = {abstract_key(x) for x in post}
    if not pk or not nk:
        return 0.0
    return _mean([st.transition(a, b) for a in pk for b in nk])


def features(
    lf: LogicalForm,
    cc: ClauseContext,
    stats: FeatureStats,
    prev: LogicalForm | None = None,
    source: str = "lexicon",
) -> np.ndarray:
    """φ for candidate ``lf`` of clause ``cc`` following ``prev`` (z_{i-1}); order FEATURE_NAMES."""
    post = lf.postcondition
    precision, recall = _correlation(lf, cc)
    atoms = cc.env.atoms
    n_unsat = sum(1 for lit in post if (lit.atom in atoms) != lit.positive)
    vec = [
        1.0 if source == "search" else 0.0,
        precision,
        recall,
        *_prob_features(post, cc.verb, stats, cc.prob_memo(stats), lf.entry.body),
        _anchor_similarity(lf, stats, cc),
        _relation_consistency(post, cc),
        _transition(post, prev, stats),
        n_unsat / len(post) if post else 0.0,
        _object_change(post, cc),
    ]
    out = np.asarray(vec, dtype=float)
    assert out.shape == (N_FEATURES,)
    return out


def describe(vec: np.ndarray, weights: np.ndarray | None = None) -> dict[str, float]:
    """Feature values (or their contributions φ_k θ_k when ``weights`` is given) by name."""
    vals = vec * weights if weights is not None else vec
    return {
        n: round(float(v), 4)
        for n, v in zip(FEATURE_NAMES, vals, strict=True)
        if not math.isclose(v, 0.0)
    }
