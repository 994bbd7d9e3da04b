"""Training data and training of the sparse ranker (:mod:`envlex.model.ranker`).

A *list* is one training clause's candidates as inference generates them (the trained 16
weights choose the mappings and steer the search), each with its 16 features, its indicators
and its Jaccard with the demonstrated postcondition. Lists come from every training text:

* the fit texts, cross-fitted in ``folds`` folds (texts dealt in id order): a fold's lists are
  generated from a lexicon and statistics induced from the other folds, so their candidates
  look like a new text's (the lexicon has not seen the clause);
* the tuning texts, from the model's own lexicon and statistics.

The grounder stays the one fit on all fit texts, as for the CRF's cross-fitting.

The *unseen-verb ranker* (``SparseRanker.unseen``) orders the candidates of a verb the main
ranker knows nothing about. Its lists are the fit texts' clauses again, cross-fitted in the
same folds, each generated as if its verb were new (:func:`hidden_lists`): no lexicon entry of
the verb, the statistics of the other folds recounted without its clauses (as the new-verb
protocol hides a verb), so the candidates are the search's, as a new verb's are. Its
indicators name no verb (:data:`~envlex.model.indicators.ANY_VERB`): it learns what the search's
forms that match demonstrations look like whatever the verb (which literals over which
categories, no-op literals, "only walks up to things", description head × category).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace
from typing import TYPE_CHECKING, Any

import numpy as np

from envlex.model.components import Components, InferenceConfig
from envlex.model.features import FeatureStats, objects_described
from envlex.model.indicators import ANY_VERB, indicators, rank_context
from envlex.model.inference import candidates, recent_objects
from envlex.model.ranker import RankItem, SparseRanker, fit, item_score, top1_quality
from envlex.model.ranker_families import DEFAULT_FAMILIES, Families, dropped
from envlex.model.stats import PostInstance, hide_verb, instances_from_examples
from envlex.model.tuning import gold_form, progress_bar
from envlex.protocols import Lexicon
from envlex.semantics.backoff import BackoffEntries, VerbBackoff
from envlex.workers import ordered_map
from envlex.world.veil import Example

if TYPE_CHECKING:
    from envlex.model.train import Model, TrainConfig

#: What the workers of :func:`rank_lists` need (set before forking, inherited).
_LISTS: dict[str, Any] = {}


#: One group of texts with the lexicon and statistics its candidates come from, and, for
#: lists made as if each clause's verb were new, the texts those were induced from (else
#: ``None``).
Group = tuple[Sequence[Example], Lexicon, FeatureStats, Sequence[Example] | None]

#: A verb key and one clause's list of candidates.
VerbList = tuple[str, list[RankItem]]

#: Per worker process: (group, verb) → the group's lexicon and statistics without the verb,
#: and the components its lists are generated with.
_HIDDEN: dict[tuple[int, str], tuple[Lexicon, FeatureStats, Components]] = {}

#: Per worker process: group → its source texts' demonstrated postconditions, derived once
#: for every verb hidden in the group.
_INSTANCES: dict[int, list[list[PostInstance]]] = {}


def _without(g: int, verb: str) -> tuple[Lexicon, FeatureStats, Components]:
    """Group ``g``'s lexicon and statistics as if ``verb`` had never been seen, and the
    components to generate with: with ``backoff``, the verb borrows the entries of its
    nearest known verbs in that lexicon, as the envlex system's back-off does (memoized)."""
    key = (g, verb)
    if key not in _HIDDEN:
        _, lexicon, stats, sources = _LISTS["groups"][g]
        if g not in _INSTANCES:
            _INSTANCES[g] = instances_from_examples(sources)
        lex, st = hide_verb(lexicon, stats, sources, verb, _INSTANCES[g])
        comp = _LISTS["comp"]
        if _LISTS.get("backoff"):
            comp = replace(comp, extra_entries=BackoffEntries(VerbBackoff(lex)))
        _HIDDEN[key] = (lex, st, comp)
    return _HIDDEN[key]


def _text_lists(task: tuple[int, int]) -> list[VerbList]:
    """The lists of text ``k`` of group ``g`` (``task = (g, k)``), each with its verb."""
    from envlex.language.lexical import verb_key
    from envlex.semantics.lexicon import training_instances
    from envlex.world.outcome import changes, f_beta, jaccard

    g, k = task
    examples, lexicon, stats, sources = _LISTS["groups"][g]
    ex = examples[k]
    weights, cfg = _LISTS["weights"], _LISTS["cfg"]
    seq = [t for t in training_instances([ex]) if t.postcondition]
    out: list[VerbList] = []
    for i, t in enumerate(seq):
        verb = verb_key(t.verb)
        comp = _LISTS["comp"]
        if sources is not None:
            lexicon, stats, comp = _without(g, verb)
        prev = seq[i - 1] if i else None
        recent = recent_objects(ex.demo.actions[: ex.clauses[t.clause_index].start], cfg.recent)
        ranked, _, _, ground = candidates(
            t.clause,
            prev.clause if prev else None,
            t.before,
            gold_form(prev.verb, prev.postcondition) if prev else None,
            lexicon,
            stats,
            weights,
            comp,
            cfg,
            recent,
        )
        described = objects_described(ground)
        derived = bool(_LISTS.get("derived", False))
        ctx = rank_context(
            t.clause, prev.clause if prev else None, t.before.atoms, described, derived
        )
        if sources is not None:
            ctx = replace(ctx, verb=ANY_VERB)
        items = [
            RankItem(
                c.feats,
                tuple(indicators(ctx, c.form, c.source)),
                jaccard(c.form.postcondition, t.postcondition),
                f_beta(c.form.postcondition, t.postcondition, 2.0),
                jaccard(changes(c.form.postcondition, t.before.atoms), t.postcondition),
            )
            for c in ranked
        ]
        out.append((verb, items))
    return out


def rank_lists(
    groups: Sequence[Group],
    weights: np.ndarray,
    comp: Components,
    cfg: InferenceConfig,
    jobs: int = 1,
    progress: bool = False,
    derived: bool = False,
    backoff: bool = False,
) -> list[list[VerbList]]:
    """The lists of each group's texts (in order; the same with any ``jobs``). All groups
    share one pool of processes, so none waits for another's slowest text. ``derived``: the
    role family's derived roles (:func:`envlex.model.indicators.rank_context`); ``backoff``: in
    the lists made as if the verb were new, it also gets verb back-off's entries."""
    tasks = [(g, k) for g, group in enumerate(groups) for k in range(len(group[0]))]
    _LISTS.update(
        groups=groups, weights=weights, comp=comp, cfg=cfg, derived=derived, backoff=backoff
    )
    try:
        done = ordered_map(_text_lists, tasks, jobs)
        parts = list(progress_bar(done, len(tasks), progress, "ranker candidates"))
    finally:
        _LISTS.clear()
        _HIDDEN.clear()
        _INSTANCES.clear()
    out: list[list[VerbList]] = [[] for _ in groups]
    for (g, _), part in zip(tasks, parts, strict=True):
        out[g].extend(part)
    return out


def fold_groups(fit_examples: Sequence[Example], folds: int, hidden: bool = False) -> list[Group]:
    """The fit texts dealt in id order into ``folds`` folds, each with the lexicon and
    statistics of the other folds; ``hidden``: for lists made as if each verb were new."""
    from envlex.semantics.lexicon import induce_lexicon, training_instances

    ordered = sorted(fit_examples, key=lambda ex: ex.id)
    k = max(1, folds)
    out: list[Group] = []
    for j in range(k):
        held = [ex for n, ex in enumerate(ordered) if n % k == j]
        rest = [ex for n, ex in enumerate(ordered) if n % k != j] if k > 1 else ordered
        fold_lex = induce_lexicon(training_instances(rest))
        out.append((held, fold_lex, FeatureStats.from_examples(rest), rest if hidden else None))
    return out


def known_groups(groups: Sequence[Group]) -> list[Group]:
    """The same folds for lists of the clauses' own verbs (no texts to hide a verb from)."""
    return [(held, lex, stats, None) for held, lex, stats, _ in groups]


def hidden_lists(
    fit_examples: Sequence[Example],
    weights: np.ndarray,
    comp: Components,
    cfg: InferenceConfig,
    *,
    folds: int = 3,
    jobs: int = 1,
    progress: bool = False,
    derived: bool = False,
    backoff: bool = False,
) -> list[VerbList]:
    """The unseen-verb ranker's lists: every fit clause's candidates as if its verb were new
    (see the module docstring), with its verb, in text order (``backoff``: with verb
    back-off's entries among them)."""
    groups = rank_lists(fold_groups(fit_examples, folds, hidden=True), weights, comp, cfg, jobs,
                        progress, derived, backoff)  # fmt: skip
    return [vl for g in groups for vl in g]


def fit_unseen(
    lists: Sequence[VerbList],
    l2: float,
    exclude: str = "",
    keep: frozenset[str] = DEFAULT_FAMILIES.unseen,
    target: str = "closest",
) -> SparseRanker:
    """The unseen-verb ranker fit on ``lists``, leaving out those of verb ``exclude`` (a
    protocol that hides that verb must not learn from its clauses), weighing the optional
    families ``keep`` (:mod:`envlex.model.ranker_families`)."""
    kept = [items for verb, items in lists if verb != exclude]
    ranker = fit(kept, l2, drop=dropped(keep), target=target)
    return replace(ranker, meta=dict(ranker.meta, excluded=exclude) if exclude else ranker.meta)


def _held_out(
    groups: Sequence[Sequence[list[RankItem]]],
    l2: float,
    drop: Sequence[str],
    weights: np.ndarray,
    prefix: str,
    target: str = "closest",
) -> dict[str, Any]:
    """How a ranker ranks lists it was not fit on: fit on every group but the first (the
    first fold of the fit texts), the mean Jaccard of its first candidate there against the
    CRF weights' (tuned on the tuning texts, not on these)."""
    held = fit([items for g in groups[1:] for items in g], l2, drop=drop, target=target)
    return {
        f"{prefix}_lists": len(groups[0]),
        f"{prefix}_top1_jaccard": round(top1_quality(groups[0], item_score(held)), 4),
        f"{prefix}_top1_jaccard_crf": round(
            top1_quality(groups[0], lambda it: float(it.feats @ weights)), 4
        ),
    }


def ranker_options(tcfg: TrainConfig) -> dict[str, Any]:
    """:func:`train_ranker`'s keyword options from a :class:`~envlex.model.train.TrainConfig`
    (its ``ranker_*`` keys)."""
    return dict(
        folds=tcfg.ranker_folds,
        l2=tcfg.ranker_l2,
        unseen_l2=tcfg.ranker_unseen_l2 if tcfg.ranker_unseen else None,
        families=Families.from_config(tcfg),
        search_expand=tcfg.ranker_search_expand,
        derived_roles=tcfg.ranker_derived_roles,
        unseen_backoff=tcfg.ranker_unseen_backoff,
        target=tcfg.ranker_target,
        burners=tcfg.ranker_burners,
    )


def train_ranker(
    fit_examples: Sequence[Example],
    tune_examples: Sequence[Example],
    lexicon: Lexicon,
    stats: FeatureStats,
    weights: np.ndarray,
    comp: Components,
    cfg: InferenceConfig,
    *,
    folds: int = 3,
    l2: float = 3e-3,
    unseen_l2: float | None = 1e-3,
    families: Families = DEFAULT_FAMILIES,
    search_expand: bool = True,
    derived_roles: bool = False,
    unseen_backoff: bool = False,
    target: str = "closest",
    burners: bool = False,
    jobs: int = 1,
    progress: bool = False,
) -> SparseRanker:
    """The ranker fit on the lists of every training text (see the module docstring), with
    its unseen-verb ranker fit with ``unseen_l2`` (``None``: none); each weighs the optional
    indicator families ``families`` gives it (:mod:`envlex.model.ranker_families`).
    ``search_expand``: the lists are made with the expanded search for a verb the lexicon
    lacks (``InferenceConfig``'s ``search_expand``), as the envlex system then searches;
    ``derived_roles``: the role family names an undescribed object by its tie to a described
    one; the meta records both; ``unseen_backoff``: its lists hold verb back-off's entries
    beside the search's forms, as a new verb's candidates do when the envlex system backs
    off; ``target``: what every fit puts first (:data:`~envlex.model.ranker.TARGETS`);
    ``burners``: the lists' burner states follow the pot (``InferenceConfig.follow_burners``,
    the envlex system's ``[envlex] follow_burners``), so the fit sees the forms of "turn off
    the stove" that, grounded as learned, would change nothing.

    Its ``meta`` also says how it ranks lists it was not fit on: the first fold of the fit
    texts held out, the ranker fit on the other lists, the mean Jaccard of its first candidate
    against that of the 16 CRF weights on the same lists (``unseen_*``: the same for the
    unseen-verb ranker on that fold's lists with the verbs hidden).
    """
    k = max(1, folds)
    cfg = replace(cfg, search_expand=search_expand, follow_burners=burners)
    folded = fold_groups(fit_examples, k, hidden=True)  # each fold's lexicon counted once
    sources = known_groups(folded)
    sources.append((list(tune_examples), lexicon, stats, None))
    n_known = len(sources)
    if unseen_l2 is not None:
        sources.extend(folded)
    made = rank_lists(sources, weights, comp, cfg, jobs, progress, derived_roles, unseen_backoff)
    groups = [[items for _, items in g] for g in made]
    known = groups[:n_known]
    drop = families.dropped()
    ranker = fit([items for g in known for items in g], l2, drop=drop, target=target)
    meta = dict(
        ranker.meta, folds=folds, search_expand=search_expand, derived_roles=derived_roles,
        target=target, burners=burners, **families.meta(unseen=False),
    )  # fmt: skip
    if k > 1 and known[0]:
        meta.update(_held_out(known, l2, drop, weights, "held_out", target))
    unseen = None
    if unseen_l2 is not None:
        hidden = groups[n_known:]
        drop = families.dropped(unseen=True)
        unseen = fit([items for g in hidden for items in g], unseen_l2, drop=drop, target=target)
        meta.update(
            unseen_lists=unseen.meta["lists"],
            unseen_l2=unseen_l2,
            unseen_backoff=unseen_backoff,
            **families.meta(),
        )
        if k > 1 and hidden[0]:
            meta.update(_held_out(hidden, unseen_l2, drop, weights, "unseen_held_out", target))
    return SparseRanker(ranker.dense, ranker.names, ranker.sparse, meta, unseen)


def unseen_rankers(
    model: Model,
    fit_examples: Sequence[Example],
    verbs: Sequence[str],
    comp: Components,
    cfg: InferenceConfig,
    jobs: int = 1,
    progress: bool = False,
) -> dict[str, SparseRanker]:
    """Per hidden verb, the dev model's unseen-verb ranker fit again without that verb's
    clauses (and with every indicator naming it as the previous verb at 0): its lists are the
    ones training made (:func:`~envlex.model.ranker_train.hidden_lists`, same folds, same
    weights), so only the verb's own clauses are missing."""
    if model.ranker is None:
        raise ValueError("the model has no sparse ranker")
    meta = model.ranker.meta
    lists = hidden_lists(
        fit_examples, model.weights, comp, cfg,
        folds=int(meta.get("folds", 3)), jobs=jobs, progress=progress,
        derived=model.ranker.derived_roles, backoff=bool(meta.get("unseen_backoff", False)),
    )  # fmt: skip
    l2, keep = float(meta["unseen_l2"]), Families.from_switches(meta).unseen
    target = str(meta.get("target", "closest"))
    return {
        v: fit_unseen(lists, l2, exclude=v, keep=keep, target=target).without_verb(v)
        for v in verbs
    }
