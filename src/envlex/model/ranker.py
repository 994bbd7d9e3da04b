"""A ranker beyond the 16 features (the envlex system's ``sparse_ranker``).

The paper's CRF weighs 16 real-valued features, tuned on the 92 or so clauses of the 10 %
tuning split. This ranker re-scores the same candidates with those 16 features *and* sparse
indicators of what the candidate does, conditioned on the words of the clause
(:mod:`envlex.model.indicators`: verb × literal, description head × category, relation and
other words × literal, roles of the described objects, ...).

The weights are fit (:func:`fit`) to put first the candidates closest to the demonstration
(Jaccard), over the candidate lists of every training text: the fit texts cross-fitted (each
fold's candidates come from a lexicon and statistics of the other folds, as a test text's come
from texts other than itself) and the tuning texts (:mod:`envlex.model.ranker_train`). The
objective is the log-likelihood of the closest candidates under a softmax over each list,
with an L2 penalty, maximised by L-BFGS from 0 (deterministic).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property
from typing import Any

import numpy as np

from envlex.language.verbs import VerbRelatedness, clause_particles
from envlex.model.choice import (
    against_particle_last,
    by_expected_jaccard,
    held_described,
    number_agreement,
    relation_first,
    singular_roles,
    target_first,
    undone_last,
    verb_named_first,
)
from envlex.model.envlex_parts import EnvlexParts
from envlex.model.features import N_FEATURES
from envlex.model.indicators import (
    ANY_VERB,
    OPTIONAL_FAMILIES,
    RankContext,
    indicators,
    rank_context,
)
from envlex.model.scored import Scored, rank_order
from envlex.semantics.logical_form import LogicalForm
from envlex.world.environment import Environment, category_of
from envlex.world.instruction import Clause

#: How many of a new verb's nearest known verbs :meth:`Reranker.relative_scores` reads.
RELATIVES = 3

#: What :func:`fit` puts first: the closest candidates, all ∝ Jaccard² ("soft"), the
#: candidates of best F2 with the demonstration ("f2": recall counts four times precision),
#: the most expected Jaccard under the softmax ("risk": what the choice maximizes), or the
#: closest by what they change ("changes": literals that hold already left out).
TARGETS: tuple[str, ...] = ("closest", "soft", "f2", "risk", "changes")


@dataclass(frozen=True)
class RankItem:
    """One candidate of a training list: its 16 features, indicators and closeness to the
    demonstration (Jaccard of its postcondition with the demonstrated one)."""

    feats: np.ndarray
    names: tuple[str, ...]
    quality: float
    f2: float = 0.0  # F2 of the postcondition against the demonstrated one (target "f2")
    # Jaccard of the literals that do not hold yet with the demonstrated change ("changes")
    changes: float = 0.0


@dataclass(frozen=True)
class SparseRanker:
    """Weights of the 16 features (``dense``) and of the indicators ``names`` (``sparse``).

    ``unseen``: the ranker of the candidates of a verb this one has no indicator of, fit on
    training clauses whose verb was hidden (indicators over :data:`ANY_VERB`;
    :func:`envlex.model.ranker_train.hidden_lists`), or ``None``."""

    dense: np.ndarray
    names: tuple[str, ...]
    sparse: np.ndarray
    meta: Mapping[str, Any] = field(default_factory=dict)
    unseen: SparseRanker | None = None

    @cached_property
    def index(self) -> dict[str, int]:
        return {n: i for i, n in enumerate(self.names)}

    def prepare(self) -> None:
        """Build now what its first score builds (the index of its names, the families it
        lacks, the verbs it knows; the unseen-verb ranker's too), e.g. before it is pickled."""
        for ranker in (self, self.unseen):
            if ranker is not None:
                _ = (ranker.index, ranker.skipped, ranker.verbs)

    @cached_property
    def skipped(self) -> frozenset[str]:
        """The optional families this ranker has no indicator of (fit without them): not
        made when it scores."""
        present = {n.split("|", 1)[0] for n in self.names}
        return OPTIONAL_FAMILIES - present

    @cached_property
    def verbs(self) -> frozenset[str]:
        """The verbs some verb × literal indicator with a weight names (the verbs it knows)."""
        return frozenset(
            n.split("|")[1]
            for n, w in zip(self.names, self.sparse, strict=True)
            if n.startswith("va|") and w != 0.0
        )

    @property
    def search_expand(self) -> bool:
        """Whether its lists were made with the expanded search for a verb the lexicon lacks
        (the envlex system then searches so)."""
        return bool(self.meta.get("search_expand", False))

    @property
    def follow_burners(self) -> bool:
        """Whether its lists' burner states followed the pot (``[model] ranker_burners``)."""
        return bool(self.meta.get("burners", False))

    @property
    def derived_roles(self) -> bool:
        """Whether its role family names undescribed objects by their tie to described ones."""
        return bool(self.meta.get("derived_roles", False))

    def score(self, ctx: RankContext, form: LogicalForm, source: str, feats: np.ndarray) -> float:
        """The score of a candidate (:meth:`score_names` of its indicators)."""
        return self.score_names(indicators(ctx, form, source, self.skipped), feats)

    def score_names(self, names: Iterable[str], feats: np.ndarray) -> float:
        """φ·θ_dense + Σ θ_sparse over the indicators ``names`` (unknown ones weigh 0)."""
        idx = self.index
        # fsum: exact, so two candidates with the same indicators in another order (they
        # come from sets, whose order varies between runs) tie exactly, and the tie is broken
        # by the postcondition's text, not by rounding
        ks = [k for k in map(idx.get, names) if k is not None]
        return float(feats @ self.dense) + math.fsum(float(self.sparse[k]) for k in ks)

    def verb_part(self, names: Iterable[str], verb: str) -> float:
        """Σ θ over the indicators ``names`` that name ``verb`` as the clause's verb."""
        idx = self.index
        ks = [idx[n] for n in names if n in idx and _names_verb(n, verb)]
        return math.fsum(float(self.sparse[k]) for k in ks)

    def without_verb(self, verb: str) -> SparseRanker:
        """The ranker with every indicator that names ``verb`` as a verb set to 0 (for a
        protocol that hides the verb)."""
        keep = np.array([not _names_verb(n, verb) for n in self.names], dtype=float)
        return replace(self, sparse=self.sparse * keep)

    def to_json(self) -> dict[str, Any]:
        return {
            "dense": [float(x) for x in self.dense],
            "names": list(self.names),
            "sparse": [float(x) for x in self.sparse],
            "meta": dict(self.meta),
            "unseen": self.unseen.to_json() if self.unseen is not None else None,
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> SparseRanker:
        """Inverse of :meth:`to_json`; ``ValueError`` for lengths that do not match."""
        dense = np.asarray(data["dense"], dtype=float)
        names = tuple(str(n) for n in data["names"])
        sparse = np.asarray(data["sparse"], dtype=float)
        if dense.shape != (N_FEATURES,) or sparse.shape != (len(names),):
            raise ValueError("ranker weights do not match its features")
        if not (np.all(np.isfinite(dense)) and np.all(np.isfinite(sparse))):
            raise ValueError("ranker weights must be finite")
        unseen = cls.from_json(data["unseen"]) if data.get("unseen") else None
        return cls(dense, names, sparse, dict(data.get("meta", {})), unseen)


def _names_verb(name: str, verb: str) -> bool:
    parts = name.split("|")
    if parts[0] in ("hc", "dk"):  # a head word or a category, never a verb
        return False
    if parts[0] == "pv":
        return verb in (parts[1], parts[2])
    return len(parts) > 1 and parts[1] == verb


# --------------------------------------------------------------------------- fitting


def _design(
    lists: Sequence[Sequence[RankItem]], vocab: Mapping[str, int]
) -> tuple[Any, np.ndarray, np.ndarray]:
    """(candidates × (16 + |vocab|)) sparse matrix, qualities and list offsets."""
    import scipy.sparse as sp

    data: list[float] = []
    cols: list[int] = []
    ptr = [0]
    dense: list[np.ndarray] = []
    quality: list[float] = []
    offsets = [0]
    for items in lists:
        for it in items:
            # columns in vocabulary order: a row's sums then do not depend on the order of
            # its names (from sets, whose order varies between runs), nor the fit on it
            for name, n in sorted(Counter(it.names).items()):
                k = vocab.get(name)
                if k is not None:
                    cols.append(k)
                    data.append(float(n))
            ptr.append(len(cols))
            dense.append(it.feats)
            quality.append(it.quality)
        offsets.append(len(quality))
    n = len(quality)
    sparse = sp.csr_matrix((data, cols, ptr), shape=(n, len(vocab)))
    d = sp.csr_matrix(np.vstack(dense)) if dense else sp.csr_matrix((0, N_FEATURES))
    return sp.hstack([d, sparse]).tocsr(), np.asarray(quality), np.asarray(offsets)


def vocabulary(lists: Iterable[Sequence[RankItem]], drop: Iterable[str] = ()) -> dict[str, int]:
    """Every indicator of the lists but those of the families ``drop``, numbered in sorted
    order (deterministic)."""
    gone = set(drop)
    names = sorted(
        {n for items in lists for it in items for n in it.names if n.split("|", 1)[0] not in gone}
    )
    return {n: i for i, n in enumerate(names)}


def fit(
    lists: Sequence[Sequence[RankItem]],
    l2: float,
    max_iter: int = 400,
    drop: Sequence[str] = (),
    target: str = "closest",
) -> SparseRanker:
    """Weights maximizing the mean log-probability of each list's closest candidates
    (uniform over ties; lists whose best Jaccard is 0 are left out) minus ``l2``·|θ|²; the
    indicator families ``drop`` get no weight (they then count 0 when scoring).
    ``target = "soft"``: each list's target is spread over its candidates ∝ Jaccard²
    instead (a near miss counts too); ``"f2"``: the candidates of best F2 are the target
    (a candidate that holds more of the demonstrated change beats a shorter, tighter one);
    ``"risk"``: from the ``closest`` weights θ₀, the mean expected Jaccard Σ p(c)·J(c) of
    each list under its softmax minus ``l2``·|θ − θ₀|² is maximized (minimum-risk training,
    the counterpart of the expected-Jaccard choice, :mod:`envlex.model.choice`);
    ``"changes"``: the closest candidates by the Jaccard of what they change (their
    literals that do not hold yet in e_i) with the demonstrated change, so a form and the
    same form with a literal that holds already, whose plans are the same, are one target."""
    if target not in TARGETS:
        raise ValueError(f"unknown ranker target {target!r} (one of {', '.join(TARGETS)})")
    import scipy.optimize

    useful = [items for items in lists if items and max(it.quality for it in items) > 0.0]
    if not useful:
        return SparseRanker(np.zeros(N_FEATURES), (), np.zeros(0), {"lists": 0})
    vocab = vocabulary(useful, drop)
    x, quality, offsets = _design(useful, vocab)
    sizes = np.diff(offsets)
    starts = offsets[:-1]
    best = np.maximum.reduceat(quality, starts)
    if target == "soft":
        goal = quality**2
    elif target == "f2":
        f2 = np.asarray([it.f2 for items in useful for it in items])
        goal = (f2 == np.repeat(np.maximum.reduceat(f2, starts), sizes)).astype(float)
    elif target == "changes":
        ch = np.asarray([it.changes for items in useful for it in items])
        goal = (ch == np.repeat(np.maximum.reduceat(ch, starts), sizes)).astype(float)
    else:
        goal = (quality == np.repeat(best, sizes)).astype(float)
    goal /= np.repeat(np.add.reduceat(goal, starts), sizes)
    n_lists = len(useful)

    def objective(w: np.ndarray) -> tuple[float, np.ndarray]:
        s = x @ w
        top = np.maximum.reduceat(s, starts)
        e = np.exp(s - np.repeat(top, sizes))
        z = np.add.reduceat(e, starts)
        p = e / np.repeat(z, sizes)
        ll = float(goal @ s) - float(np.sum(top + np.log(z)))
        grad = x.T @ (goal - p)
        return -ll / n_lists + l2 * float(w @ w), -grad / n_lists + 2 * l2 * w

    def probabilities(w: np.ndarray) -> np.ndarray:
        s = x @ w
        e = np.exp(s - np.repeat(np.maximum.reduceat(s, starts), sizes))
        return e / np.repeat(np.add.reduceat(e, starts), sizes)

    def risk(w: np.ndarray, anchor: np.ndarray) -> tuple[float, np.ndarray]:
        # d/dw Σ p·J = Σ p·(J − E_p[J])·x within each list; the penalty pulls towards anchor
        p = probabilities(w)
        gain = p * quality
        expected = np.add.reduceat(gain, starts)
        grad = x.T @ (gain - p * np.repeat(expected, sizes))
        d = w - anchor
        return -float(expected.sum()) / n_lists + l2 * float(d @ d), -grad / n_lists + 2 * l2 * d

    options = {"maxiter": max_iter}
    zero = np.zeros(x.shape[1])
    res = scipy.optimize.minimize(objective, zero, jac=True, method="L-BFGS-B", options=options)
    if target == "risk":
        # non-convex, and its gradient fades where the softmax saturates: refined from the
        # convex closest-target optimum, the penalty on the distance from it
        start = np.asarray(res.x, dtype=float)
        res = scipy.optimize.minimize(
            risk, start, args=(start,), jac=True, method="L-BFGS-B", options=options
        )
    w = np.asarray(res.x, dtype=float)
    names = tuple(sorted(vocab, key=vocab.__getitem__))
    meta: dict[str, Any] = {"lists": len(useful), "candidates": int(len(quality)), "l2": l2}
    if target != "closest":
        meta["target"] = target
    return SparseRanker(w[:N_FEATURES], names, w[N_FEATURES:], meta)


def top1_quality(lists: Sequence[Sequence[RankItem]], score: Callable[[RankItem], float]) -> float:
    """Mean quality of the best-scored candidate of each list (``score(item) -> float``)."""
    vals = [max(items, key=score).quality for items in lists if items]
    return float(np.mean(vals)) if vals else 0.0


def item_score(ranker: SparseRanker) -> Callable[[RankItem], float]:
    """``score(item)`` of a training item under ``ranker`` (for :func:`top1_quality`)."""
    return lambda it: ranker.score_names(it.names, it.feats)


@dataclass(frozen=True)
class Reranker:
    """``Components.rerank``: the candidates of a clause ordered by a :class:`SparseRanker`
    (each keeps its 16 features; its score becomes the ranker's).

    A verb the ranker knows nothing about (no indicator of it) whose candidates hold no
    lexicon entry (a new verb: they are the search's) is ranked by the unseen-verb ranker,
    over :data:`ANY_VERB`, which was fit on such lists; the main ranker was hardly fit on them
    (ranking them with its verb-free weights reached less END than the CRF on the new-verb
    protocol). Any other verb it knows nothing about keeps the CRF's order (the unseen-verb
    ranker never saw a lexicon entry's candidate).

    ``mbr``: the rescored candidates are then ordered by their expected Jaccard under the
    ranker's softmax at ``temperature`` (:func:`envlex.model.choice.by_expected_jaccard`),
    not by score. ``relation_first``: then those that do what the clause's on/in words say
    come first (:func:`envlex.model.choice.relation_first`), whichever ranker ordered them;
    ``agree_number``: before that, those that involve more objects of a described kind than
    the text names go last (:func:`envlex.model.choice.number_agreement`); ``hold_described``:
    before that, those that end holding a graspable object no description names
    (:func:`envlex.model.choice.held_described`). ``singular_roles``: after number
    agreement, those that do to another object what they do to a singularly described one
    go last (:func:`envlex.model.choice.singular_roles`). ``verb_objects``: those that put
    the object in or on the place the verb names come first, for a known verb too
    (:func:`envlex.model.choice.verb_named_first`). ``by_kind``: the expected Jaccard counts
    objects of one category as interchangeable (:func:`envlex.model.choice.kind_keys`);
    ``open_kinds``: only those of a category no description of the clause names.
    ``changes_only``: the expected Jaccard compares what the candidates change in e_i (a
    literal that holds already left out). ``undone_last``: after number agreement, those
    that undo what an on/in word asks go last (:func:`envlex.model.choice.undone_last`);
    ``particle_last``: then those that switch an appliance the other way than "on" or "off"
    says (:func:`envlex.model.choice.against_particle_last`).
    ``target_first``: after number agreement, those that change something about what the
    on/in words name come first (:func:`envlex.model.choice.target_first`). ``hypotheses``:
    K > 0, only the K of highest score are the expected-Jaccard choice's choices.
    ``relatives``: β > 0, a new verb's candidates also score what the main ranker learned of
    its WordNet relatives among the verbs it knows (:meth:`relative_scores`), β times."""

    ranker: SparseRanker
    mbr: bool = False
    temperature: float = 1.0
    relation_first: bool = False
    agree_number: bool = False
    hold_described: bool = False
    verb_objects: bool = False
    by_kind: bool = False
    target_first: bool = False
    hypotheses: int = 0
    relatives: float = 0.0
    open_kinds: bool = False
    changes_only: bool = False
    undone_last: bool = False
    particle_last: bool = False
    singular_roles: bool = False

    @cached_property
    def relatedness(self) -> VerbRelatedness:
        """WordNet relatedness to the verbs the main ranker knows (built at first use)."""
        return VerbRelatedness(sorted(self.ranker.verbs))

    def relative_scores(
        self, ctx: RankContext, clause: Clause, ranked: Sequence[Scored]
    ) -> list[float]:
        """For each candidate of a new verb's clause: Σ over its ``RELATIVES`` nearest known
        verbs r of relatedness(r) × the weights of the main ranker's indicators that name r
        (``va|r|...``: what r does), as if the clause had said r. The candidates stay the
        search's, which the unseen-verb ranker was fit on; only what the relatives' clauses
        taught is borrowed (their entries are not: verb back-off)."""
        near = self.relatedness.nearest(clause.verb, clause_particles(clause), RELATIVES)
        out = [0.0] * len(ranked)
        for rel in near:
            as_r = replace(ctx, verb=rel.verb)
            for i, c in enumerate(ranked):
                names = indicators(as_r, c.form, c.source, self.ranker.skipped)
                out[i] += rel.score * self.ranker.verb_part(names, rel.verb)
        return out

    def __call__(
        self,
        clause: Clause,
        prev_clause: Clause | None,
        env: Environment,
        ranked: list[Scored],
        described: Mapping[str, str] | None = None,
    ) -> list[Scored]:
        ctx = rank_context(clause, prev_clause, env.atoms, described, self.ranker.derived_roles)
        ranker: SparseRanker | None = self.ranker
        if ctx.verb not in self.ranker.verbs:
            new_verb = not any(c.source == "lexicon" for c in ranked)
            ranker = self.ranker.unseen if new_verb else None
            ctx = replace(ctx, verb=ANY_VERB)
        if ranker is None:
            ordered = ranked
        else:
            rescored = [
                replace(c, score=ranker.score(ctx, c.form, c.source, c.feats)) for c in ranked
            ]
            if ranker is self.ranker.unseen and self.relatives > 0:
                extra = self.relative_scores(ctx, clause, rescored)
                rescored = [
                    replace(c, score=c.score + self.relatives * x)
                    for c, x in zip(rescored, extra, strict=True)
                ]
            ordered = sorted(rescored, key=rank_order)
            if self.mbr:
                named = frozenset(category_of(o) for o in (described or {}))
                ordered = by_expected_jaccard(
                    ordered,
                    self.temperature,
                    self.by_kind or self.open_kinds,
                    self.hypotheses,
                    named if self.open_kinds and not self.by_kind else frozenset(),
                    env.atoms if self.changes_only else None,
                )
        if self.verb_objects:
            ordered = verb_named_first(ordered, clause, env, described or {})
        if self.hold_described:
            ordered = held_described(ordered, env, described or {})
        if self.agree_number:
            ordered = number_agreement(ordered, clause, described or {})
        if self.singular_roles:
            ordered = singular_roles(ordered, clause, env, described or {})
        if self.undone_last:
            ordered = undone_last(ordered, clause, described or {})
        if self.particle_last:
            ordered = against_particle_last(ordered, clause)
        if self.target_first:
            ordered = target_first(ordered, clause, described or {})
        if self.relation_first:
            ordered = relation_first(ordered, clause, env, described or {})
        return ordered


def reranker_of(ranker: SparseRanker, parts: EnvlexParts, protocol: bool = False) -> Reranker:
    """The envlex system's ranking and choice over ``ranker`` as ``parts`` set them; with
    ``protocol``, as the new-verb protocols apply them: without ``verb_objects``' ordering,
    ``relation_target`` and ``mbr_hypotheses``."""
    return Reranker(
        ranker,
        mbr=parts.mbr,
        temperature=parts.mbr_temperature,
        relation_first=parts.relation_first,
        agree_number=parts.number_agreement,
        hold_described=parts.hold_described,
        verb_objects=parts.verb_objects and not protocol,
        by_kind=parts.mbr_by_kind,
        target_first=parts.relation_target and not protocol,
        hypotheses=0 if protocol else parts.mbr_hypotheses,
        relatives=parts.relative_ranking,
        open_kinds=parts.mbr_open_kinds,
        changes_only=parts.mbr_changes,
        undone_last=parts.undone_last,
        particle_last=parts.particle_last,
        singular_roles=parts.singular_roles,
    )
