"""Counts from the training postconditions behind the CRF's probability features.

A literal is counted under two keys: *concrete*, with objects reduced to their category
(``(On Kettle Sink)``), and *abstract*, with objects replaced by variables (``(On ?0 ?1)``);
pairs of literals of one postcondition likewise. Counts are kept over all training
postconditions and per verb, and consecutive clauses give the transition counts.
:class:`FeatureStats` holds them (from the fit split only) and saves itself as JSON.
"""

from __future__ import annotations

import itertools
from collections import Counter
from collections.abc import Callable, Hashable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING, Any, TypeVar

from envlex.language.lexical import verb_key
from envlex.model.overlap import OverlapIndex
from envlex.semantics.logical_form import (
    CONSTANTS,
    format_postcondition,
    parse_postcondition,
)
from envlex.world.environment import Literal, ObjectInfo, category_of
from envlex.world.veil import Example

if TYPE_CHECKING:
    from envlex.semantics.lexicon import Lexicon

T = TypeVar("T")

# Pairs are counted only among this many literals of a (possibly long) training postcondition.
MAX_PAIR_LITERALS = 24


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
    # The key is a function of the pair's shape (predicates, signs, state names, constants
    # and which object arguments are equal): made once per shape (a few hundred).
    seen: dict[str, int] = {}
    shape = (_shape(a, seen), _shape(b, seen))
    found = _PAIR_SHAPES.get(shape)
    if found is None:
        found = _PAIR_SHAPES[shape] = min(_abstract_args((a, b)), _abstract_args((b, a)))
    return found


_PAIR_SHAPES: dict[tuple[tuple[object, ...], tuple[object, ...]], str] = {}


def _shape(lit: Literal, seen: dict[str, int]) -> tuple[object, ...]:
    # a literal with each object argument but a constant replaced by the number of its first
    # occurrence in the pair (what _abstract_args's numbering depends on)
    args = lit.atom.args
    n = 1 if lit.atom.pred == "state" else len(args)
    out: list[object] = [lit.atom.pred, lit.positive]
    for i, x in enumerate(args):
        if i >= n or x in CONSTANTS:
            out.append(x)
        else:
            k = seen.get(x)
            if k is None:
                k = seen[x] = len(seen)
            out.append(k)
    return tuple(out)


def _pairs(
    lits: Iterable[Literal], limit: int = MAX_PAIR_LITERALS
) -> list[tuple[Literal, Literal]]:
    ordered = sorted(lits)[:limit]
    return list(itertools.combinations(ordered, 2))


# --------------------------------------------------------------------------- statistics


@dataclass(frozen=True)
class PostInstance:
    """A demonstrated postcondition of one training clause (and its position in the text)."""

    verb: str
    post: frozenset[Literal]
    example: int | str = ""
    index: int = 0


def instances_from_examples(examples: Iterable[Example]) -> list[list[PostInstance]]:
    """Per example, the non-empty changed postconditions of its aligned clauses, in text order.

    Uses the lexicon's :func:`~envlex.semantics.lexicon.training_instances`, so the features
    count exactly the instances the lexicon was induced from.
    """
    from envlex.semantics.lexicon import training_instances

    by_example: dict[int, list[PostInstance]] = {}
    order: list[int] = []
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
    # overlap estimates and whatever :meth:`remember` is asked to keep
    _memo: dict[Hashable, Any] = field(default_factory=dict, init=False, repr=False, compare=False)
    _near: dict[str, tuple[tuple[str, float], ...]] = field(
        default_factory=dict, init=False, repr=False, compare=False
    )

    @classmethod
    def build(
        cls,
        sequences: Iterable[Sequence[PostInstance]],
        objects: Iterable[ObjectInfo] = (),
        verb_key: Callable[[str], str] = verb_key,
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
        cls, examples: Sequence[Example], verb_key: Callable[[str], str] = verb_key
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
        examples: Sequence[Example],
        verb: str,
        states: Mapping[str, frozenset[str]] | None = None,
        verb_key: Callable[[str], str] = verb_key,
        instances: Sequence[Sequence[PostInstance]] | None = None,
    ) -> FeatureStats:
        """The statistics of ``examples`` as if ``verb`` (a verb key) had never been seen:
        its clauses are left out of every count (a clause of it breaks the chain of
        transitions); ``states`` (the state catalog, read from environments) is kept.
        ``instances``: :func:`instances_from_examples` of ``examples``, for a caller that
        hides verb after verb of the same texts (deriving them is most of the cost)."""
        seqs: list[list[PostInstance]] = []
        for seq in instances_from_examples(examples) if instances is None else instances:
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
        """Inverse of :meth:`to_json`; ``TypeError`` names a table of the wrong shape."""
        st = cls(n=int(data["n"]))
        for name in _COUNT_TABLES:
            table = data.get(name, {})
            if not isinstance(table, dict) or not all(
                isinstance(v, int) and not isinstance(v, bool) and v >= 0 for v in table.values()
            ):
                raise TypeError(f"statistics table {name!r} must map keys to counts")
            setattr(st, name, Counter({str(k): v for k, v in table.items()}))
        for name in ("affordances", "states"):
            table = data.get(name, {})
            if not isinstance(table, dict) or not all(isinstance(v, list) for v in table.values()):
                raise TypeError(f"statistics table {name!r} must map categories to lists")
        st.affordances = {k: frozenset(v) for k, v in data.get("affordances", {}).items()}
        st.states = {k: frozenset(v) for k, v in data.get("states", {}).items()}
        posts = data.get("posts", [])
        if not isinstance(posts, list) or not all(
            isinstance(p, list) and len(p) == 2 and all(isinstance(x, str) for x in p)
            for p in posts
        ):
            raise TypeError("statistics table 'posts' must list [verb, postcondition] pairs")
        st.posts = [(v, parse_postcondition(p)) for v, p in posts]
        return st

    def prepare(self) -> None:
        """Build now what the first overlap estimate builds (the index of the training
        postconditions), e.g. before the statistics are pickled."""
        self._indices()

    def remember(self, key: Hashable, compute: Callable[[], T]) -> T:
        """``compute()``, once per ``key``: for values that depend only on these statistics
        and the key (the counts do not change once built)."""
        if key in self._memo:
            return self._memo[key]
        value = self._memo[key] = compute()
        return value

    # ------------------------------------------------------------------ overlap estimates

    def _indices(self) -> dict[str, OverlapIndex]:
        if self._overlap is None:
            verbs = [v for v, _ in self.posts]
            cats = [post_categories(p) for _, p in self.posts]
            self._overlap = {
                fam: OverlapIndex([family_keys(fam, p) for _, p in self.posts], verbs, cats)
                for fam in FAMILIES
            }
        return self._overlap

    def neighbours(self, verb: str) -> tuple[tuple[str, float], ...]:
        """Known verbs of the same kind as the unseen ``verb`` (WordNet), with weights."""
        if verb not in self._near:
            from envlex.language.verb_neighbours import neighbours

            known = [v for v, n in self.n_verb.items() if n > 0]
            self._near[verb] = neighbours(verb, known) if verb else ()
        return self._near[verb]

    def overlap(
        self, family: str, keys: frozenset[str], cats: frozenset[str], verb: str | None
    ) -> float:
        """Expected Jaccard of ``keys`` with the training postconditions of ``verb`` (all when
        ``None``); concrete families count only postconditions sharing a category with
        ``cats`` when unconditioned. An unseen verb borrows from its WordNet neighbours and,
        with weight :data:`BACKOFF_WEIGHT`, from all verbs."""
        # the categories count for a concrete family unconditioned, and so for an unseen verb
        # (which borrows from all verbs): then they are part of the key, else the first
        # caller's would stick; elsewhere they are not, so that the estimate is reused
        restrict = cats if family.startswith("c") else None
        unconditioned = verb is None or self.n_verb.get(verb, 0) == 0
        memo_key = (family, verb, keys, restrict if unconditioned else None)
        found = self._memo.get(memo_key)
        if found is not None:
            return found
        index = self._indices()[family]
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


# --------------------------------------------------------------------------- overlap keys


def post_categories(post: frozenset[Literal]) -> frozenset[str]:
    """The categories of the objects a postcondition is about (a state's object only)."""
    return frozenset(
        _category(x)
        for lit in post
        for x in (lit.atom.args[:1] if lit.atom.pred == "state" else lit.atom.args)
        if x not in CONSTANTS
    )


def family_keys(family: str, post: frozenset[Literal]) -> frozenset[str]:
    """The keys of one family: ``c1``/``a1`` concrete/abstract literals, ``c2``/``a2`` pairs."""
    if family == "c1":
        return frozenset(concrete_key(x) for x in post)
    if family == "a1":
        return frozenset(abstract_key(x) for x in post)
    # the pair keys are canonical in order, so unsorted pairs give the same set
    pairs = itertools.combinations(post, 2) if len(post) <= MAX_PAIR_LITERALS else _pairs(post)
    if family == "c2":
        return frozenset(concrete_pair_key(a, b) for a, b in pairs)
    return frozenset(abstract_pair_key(a, b) for a, b in pairs)


#: Key families of the overlap estimates: concrete/abstract pairs of literals.
FAMILIES: tuple[str, ...] = ("c2", "a2")

#: Weight of the all-verb estimate when an unseen verb borrows from its neighbours.
BACKOFF_WEIGHT = 1.0


def hide_verb(
    lexicon: Lexicon,
    stats: FeatureStats,
    fit_examples: Sequence[Example],
    verb: str,
    instances: Sequence[Sequence[PostInstance]] | None = None,
) -> tuple[Lexicon, FeatureStats]:
    """``lexicon`` and ``stats`` as if ``verb`` (any inflection) had never been seen (the
    new-verb protocol, and the unseen-verb ranker's training lists).

    The lexicon loses the verb's entries. The statistics are recounted from ``fit_examples``
    without the verb's clauses at all, which is stricter than dropping the tables keyed by the
    verb: the verb-independent counts (literal, pair and transition tables, the overlap
    estimates) do not see its postconditions either (a clause of the verb breaks the chain of
    transitions). The state catalog and the affordances, read from the environments, stay.
    ``instances``: as for :meth:`FeatureStats.without_verb`.
    """
    from envlex.semantics.lexicon import Lexicon as Entries

    key = verb_key(verb)
    lex = Entries()
    for entry in lexicon:
        if entry.verb != key:
            lex.add(entry, lexicon.count(entry))
    return lex, FeatureStats.without_verb(fit_examples, key, stats.states, instances=instances)
