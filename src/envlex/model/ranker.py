"""A ranker beyond the 16 features (the envlex system's ``sparse_ranker``).

The paper's CRF weighs 16 real-valued features, tuned on the 92 or so clauses of the 10 %
tuning split. This ranker re-scores the same candidates with those 16 features *and* sparse
indicators of what the candidate does, conditioned on the words of the clause:

* ``va`` verb × abstract literal of the entry's body (``fill|+State(x,Water)``);
* ``vc`` verb × literal over the objects' categories (``fill|+In(Water,Kettle)``);
* ``vp`` verb × predicate × how many literals of it (``fill|+State|1``);
* ``vn`` verb × number of literals; ``vs`` verb × source (lexicon, search, back-off);
* ``near`` verb × "only walks up to things" (every literal a ``Near``);
* ``env`` verb × abstract literal × whether it already holds in e_i (a no-op literal);
* ``hc`` description head × category of a mapped object (``cup|Mug``);
* ``pv`` previous verb × verb × abstract literal;
* ``rg`` a literal of the postcondition over the objects' roles in the clause
  (``+In(d0,d1)``: the first description's object into the second's; ``-Grasping(R,o)``: let
  go of an object no description names; a state literal keeps no state name,
  ``+state(d0)``): what the verb does to what the text describes, whatever the verb (by
  default only the unseen-verb ranker weighs it: ``[model] ranker_roles`` and
  ``ranker_unseen_roles``);
* ``ws`` a word of the clause besides its verb (:func:`clause_words`) × a state literal's
  state name (``water|+Water``), and ``match|+`` when the state name holds one of those
  words (``TapIsOn`` and "on"): the words beside the verb say which state changes,
  whatever the verb (by default only the unseen-verb ranker weighs it: ``[model]
  ranker_words`` and ``ranker_unseen_words``);
* ``wp`` the same words × any other literal's signed predicate (``up|+Grasping``); off by
  default in both rankers (``[model] ranker_word_predicates``; docs/model.md);
* ``lx`` the verb's WordNet class (the lexicographer file of its most frequent sense,
  :func:`verb_classes`) × a role literal (``verb.contact|+Grasping(R,d0)``): what verbs of
  the verb's kind do to what the text describes, which a verb no training text uses shares
  with the known verbs of its kind (only the unseen-verb ranker can weigh it: ``[model]
  ranker_unseen_classes``).

The weights are fit (:func:`fit`) to put first the candidates closest to the demonstration
(Jaccard), over the candidate lists of every training text: the fit texts cross-fitted (each
fold's candidates come from a lexicon and statistics of the other folds, as a test text's come
from texts other than itself) and the tuning texts (:mod:`envlex.model.ranker_train`). The
objective is the log-likelihood of the closest candidates under a softmax over each list,
with an L2 penalty, maximised by L-BFGS from 0 (deterministic).
"""

from __future__ import annotations

import math
import re
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import cached_property, lru_cache
from typing import Any

import numpy as np

from envlex.language.lexical import synsets, verb_key
from envlex.model.features import N_FEATURES
from envlex.model.inference import Scored, rank_order
from envlex.semantics.logical_form import LogicalForm, is_var, substitute
from envlex.world.environment import ROBOT, Atom, Environment, Literal, category_of, part_of
from envlex.world.instruction import Clause

#: The indicator families (the prefixes of the indicator names).
FAMILIES: tuple[str, ...] = (
    "va", "vc", "vp", "vn", "vs", "near", "env", "hc", "pv", "rg", "ws", "wp", "lx"
)

#: What :func:`fit` puts first: the closest candidates, or all ∝ Jaccard² ("soft").
TARGETS: tuple[str, ...] = ("closest", "soft")

#: The verb the unseen-verb ranker's indicators name: any verb (it ranks new verbs' forms).
ANY_VERB = "*"


@dataclass(frozen=True)
class RankContext:
    """What the indicators read besides the candidate: the clause's words and e_i."""

    verb: str
    prev_verb: str
    heads: tuple[str, ...]
    atoms: frozenset[Atom]
    #: object → its role ``d<k>``: the best object of the clause's k-th description
    described: Mapping[str, str] = field(default_factory=dict)
    #: the clause's words besides the verb, lower case, sorted (:func:`clause_words`)
    words: tuple[str, ...] = ()
    #: roles of undescribed objects by their tie to a described one (:func:`_derived_role`)
    derived: bool = False
    #: the clause verb's WordNet classes (:func:`verb_classes`)
    classes: tuple[str, ...] = ()


#: Words that say nothing about what changes (left out of :func:`clause_words`).
_FUNCTION_WORDS = frozenset({"the", "a", "an", "and", "then", "also", "please", "now"})


def clause_words(clause: Clause) -> tuple[str, ...]:
    """The words of a clause besides its verb, lower case, once each, sorted: its
    descriptions' words, its relation words, its particles and the other words of its text
    (where a particle such as "on" survives when a parse drops it), function words left out."""
    words = {w for d in clause.descriptions for w in d.words}
    words.update(r.word for r in clause.relations)
    words.update(clause.particles)
    words.update(re.findall(r"[a-z]+", clause.sentence.lower()))
    verb = verb_key(clause.verb)
    return tuple(
        sorted(
            w
            for w in {w.lower() for w in words if w}
            if w not in _FUNCTION_WORDS and w != clause.verb.lower() and verb_key(w) != verb
        )
    )


@lru_cache(maxsize=4096)
def verb_classes(verb: str) -> tuple[str, ...]:
    """The lexicographer file of the verb's most frequent WordNet sense (``grab`` →
    ``verb.contact``), or none when WordNet lacks the verb."""
    found = synsets(verb, "v")
    return (found[0].lexname(),) if found else ()


@lru_cache(maxsize=1024)
def state_words(state: str) -> frozenset[str]:
    """The words of a state name, lower case (``TapIsOn`` → tap, on; "is" left out)."""
    return frozenset(w.lower() for w in re.findall(r"[A-Z][a-z]*|[a-z]+|\d+", state)) - {"is"}


def rank_context(
    clause: Clause,
    prev_clause: Clause | None,
    atoms: frozenset[Atom],
    described: Mapping[str, str] | None = None,
    derived: bool = False,
) -> RankContext:
    """The :class:`RankContext` of a clause in an environment whose true atoms are ``atoms``
    (``described``: :func:`envlex.model.inference.described_objects`; ``derived``: the role
    family names an undescribed object by its tie to a described one)."""
    return RankContext(
        verb_key(clause.verb),
        verb_key(prev_clause.verb) if prev_clause is not None else "",
        tuple(d.head.lower() for d in clause.descriptions),
        atoms,
        dict(described or {}),
        clause_words(clause),
        derived,
        verb_classes(verb_key(clause.verb)),
    )


def _shown(lit: Literal, show: Callable[[str], str]) -> str:
    """``+Pred(a,b)`` with ``show`` applied to the objects (a state's name stays)."""
    args = lit.atom.args
    n = 1 if lit.atom.pred == "state" else len(args)
    shown = [show(a) for a in args[:n]] + list(args[n:])
    return f"{'+' if lit.positive else '-'}{lit.atom.pred}({','.join(shown)})"


def _abstract(lit: Literal) -> str:
    return _shown(lit, lambda a: "x" if is_var(a) else a)


def _categorical(lit: Literal) -> str:
    return _shown(lit, category_of)


def _role(lit: Literal, ctx: RankContext) -> str:
    """``+Pred(roles)``: Robot as ``R``, a described object as its ``d<k>``, any other as
    ``o`` (or, with ``ctx.derived``, as :func:`_derived_role` names it); a state literal
    without its state name."""
    args = lit.atom.args
    n = 1 if lit.atom.pred == "state" else len(args)
    shown = [
        "R" if a == ROBOT else ctx.described.get(a) or _derived_role(a, ctx) for a in args[:n]
    ]
    return f"{'+' if lit.positive else '-'}{lit.atom.pred}({','.join(shown)})"


def _derived_role(obj: str, ctx: RankContext) -> str:
    """An undescribed object by its tie to the first described object ``d<k>`` it has one
    with: ``p<k>`` a part of it (the stove's burner), ``h<k>`` its host (the sink of a knob),
    ``s<k>`` what it stands on or is in now, ``m<k>`` another of its category (the other
    pillows); else (or without ``ctx.derived``) ``o``."""
    if not ctx.derived:
        return "o"
    for o, role in sorted(ctx.described.items(), key=lambda kv: (kv[1], kv[0])):
        k = role[1:]
        if part_of(obj, o):
            return f"p{k}"
        if part_of(o, obj):
            return f"h{k}"
        if Atom("On", (o, obj)) in ctx.atoms or Atom("In", (o, obj)) in ctx.atoms:
            return f"s{k}"
        if category_of(obj) == category_of(o):
            return f"m{k}"
    return "o"


#: The families a ranker may be fit without (``[model]`` switches): only they are skipped
#: when scoring with a ranker that has none of their names.
OPTIONAL_FAMILIES: frozenset[str] = frozenset({"rg", "ws", "wp", "lx"})


def indicators(
    ctx: RankContext, form: LogicalForm, source: str, skip: frozenset[str] = frozenset()
) -> list[str]:
    """The indicator names of one candidate (a name may repeat: it then counts twice), but
    those of the optional families ``skip`` (a ranker without them would weigh them 0)."""
    v = ctx.verb
    body, post = form.entry.body, form.postcondition
    out = [f"vn|{v}|{min(len(post), 5)}", f"vs|{v}|{source}"]
    mapping = dict(form.mapping)
    preds: Counter[str] = Counter()
    for lit in body:
        a = _abstract(lit)
        out.append(f"va|{v}|{a}")
        out.append(f"pv|{ctx.prev_verb}|{v}|{a}")
        preds[f"{'+' if lit.positive else '-'}{lit.atom.pred}"] += 1
        (ground,) = substitute((lit,), mapping)
        holds = (ground.atom in ctx.atoms) == ground.positive  # already true: a no-op literal
        out.append(f"env|{v}|{a}|{int(holds)}")
    out.extend(f"vp|{v}|{p}|{min(n, 3)}" for p, n in preds.items())
    out.extend(f"vc|{v}|{_categorical(lit)}" for lit in post)
    if post and all(lit.atom.pred == "Near" for lit in post):
        out.append(f"near|{v}")
    for o in form.objects:
        cat = category_of(o)
        out.extend(f"hc|{h}|{cat}" for h in ctx.heads)
    if "rg" not in skip:
        out.extend(f"rg|{_role(lit, ctx)}" for lit in post)
    if "lx" not in skip and ctx.classes:
        roles = [_role(lit, ctx) for lit in post]
        out.extend(f"lx|{c}|{r}" for c in ctx.classes for r in roles)
    if not {"ws", "wp"} <= skip:
        out.extend(_word_indicators(ctx, post, skip))
    return out


def _word_indicators(ctx: RankContext, post: Iterable[Literal], skip: frozenset[str]) -> list[str]:
    """The ``ws`` and ``wp`` indicators of a postcondition (those not in ``skip``)."""
    out: list[str] = []
    for lit in post:
        sign = "+" if lit.positive else "-"
        if lit.atom.pred != "state":
            if "wp" not in skip:
                out.extend(f"wp|{w}|{sign}{lit.atom.pred}" for w in ctx.words)
        elif "ws" not in skip:
            state = f"{sign}{lit.atom.args[1]}"
            out.extend(f"ws|{w}|{state}" for w in ctx.words)
            if state_words(lit.atom.args[1]).intersection(ctx.words):
                out.append(f"ws|match|{sign}")
    return out


@dataclass(frozen=True)
class RankItem:
    """One candidate of a training list: its 16 features, indicators and closeness to the
    demonstration (Jaccard of its postcondition with the demonstrated one)."""

    feats: np.ndarray
    names: tuple[str, ...]
    quality: float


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
    if parts[0] == "hc":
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
    instead (a near miss counts too)."""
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

    res = scipy.optimize.minimize(
        objective, np.zeros(x.shape[1]), jac=True, method="L-BFGS-B", options={"maxiter": max_iter}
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
    ranker never saw a lexicon entry's candidate)."""

    ranker: SparseRanker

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
            return ranked
        rescored = [replace(c, score=ranker.score(ctx, c.form, c.source, c.feats)) for c in ranked]
        return sorted(rescored, key=rank_order)
