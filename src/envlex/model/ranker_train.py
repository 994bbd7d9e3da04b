"""Training data and training of the sparse ranker (:mod:`envlex.model.ranker`).

A *list* is one training clause's candidates as inference generates them (the trained 16
weights choose the mappings and steer the search), each with its 16 features, its indicators
and its Jaccard with the demonstrated postcondition. Lists come from every training text:

* the fit texts, cross-fitted in ``folds`` folds (texts dealt in id order): a fold's lists are
  generated from a lexicon and statistics induced from the other folds, so their candidates
  look like a new text's (the lexicon has not seen the clause);
* the tuning texts, from the model's own lexicon and statistics.

The grounder stays the one fit on all fit texts, as for the CRF's cross-fitting.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from envlex.model.features import FeatureStats
from envlex.model.inference import Components, InferenceConfig, candidates, recent_objects
from envlex.model.ranker import (
    RankItem,
    SparseRanker,
    fit,
    indicators,
    item_score,
    rank_context,
    top1_quality,
)
from envlex.model.tuning import gold_form, progress_bar
from envlex.protocols import Lexicon
from envlex.workers import ordered_map
from envlex.world.veil import Example

#: What the workers of :func:`rank_lists` need (set before forking, inherited).
_LISTS: dict[str, Any] = {}


#: One group of texts with the lexicon and statistics its candidates come from.
Group = tuple[Sequence[Example], Lexicon, FeatureStats]


def _text_lists(task: tuple[int, int]) -> list[list[RankItem]]:
    """The lists of text ``k`` of group ``g`` (``task = (g, k)``)."""
    from envlex.semantics.lexicon import training_instances
    from envlex.world.outcome import jaccard

    g, k = task
    examples, lexicon, stats = _LISTS["groups"][g]
    ex = examples[k]
    weights, comp, cfg = _LISTS["weights"], _LISTS["comp"], _LISTS["cfg"]
    seq = [t for t in training_instances([ex]) if t.postcondition]
    out = []
    for i, t in enumerate(seq):
        prev = seq[i - 1] if i else None
        recent = recent_objects(ex.demo.actions[: ex.clauses[t.clause_index].start], cfg.recent)
        ranked, _, _ = candidates(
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
        ctx = rank_context(t.clause, prev.clause if prev else None, t.before.atoms)
        out.append(
            [
                RankItem(
                    c.feats,
                    tuple(indicators(ctx, c.form, c.source)),
                    jaccard(c.form.postcondition, t.postcondition),
                )
                for c in ranked
            ]
        )
    return out


def rank_lists(
    groups: Sequence[Group],
    weights: np.ndarray,
    comp: Components,
    cfg: InferenceConfig,
    jobs: int = 1,
    progress: bool = False,
) -> list[list[list[RankItem]]]:
    """The lists of each group's texts (in order; the same with any ``jobs``). All groups
    share one pool of processes, so none waits for another's slowest text."""
    tasks = [(g, k) for g, (examples, _, _) in enumerate(groups) for k in range(len(examples))]
    _LISTS.update(groups=groups, weights=weights, comp=comp, cfg=cfg)
    try:
        done = ordered_map(_text_lists, tasks, jobs)
        parts = list(progress_bar(done, len(tasks), progress, "ranker candidates"))
    finally:
        _LISTS.clear()
    out: list[list[list[RankItem]]] = [[] for _ in groups]
    for (g, _), part in zip(tasks, parts, strict=True):
        out[g].extend(part)
    return out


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
    jobs: int = 1,
    progress: bool = False,
) -> SparseRanker:
    """The ranker fit on the lists of every training text (see the module docstring).

    Its ``meta`` also says how it ranks lists it was not fit on: the first fold of the fit
    texts held out, the ranker fit on the other lists, the mean Jaccard of its first candidate
    against that of the 16 CRF weights on the same lists.
    """
    from envlex.semantics.lexicon import induce_lexicon, training_instances

    ordered = sorted(fit_examples, key=lambda ex: ex.id)
    k = max(1, folds)
    sources: list[Group] = []
    for j in range(k):
        held = [ex for n, ex in enumerate(ordered) if n % k == j]
        rest = [ex for n, ex in enumerate(ordered) if n % k != j] if k > 1 else ordered
        fold_lex = induce_lexicon(training_instances(rest))
        sources.append((held, fold_lex, FeatureStats.from_examples(rest)))
    sources.append((list(tune_examples), lexicon, stats))
    groups = rank_lists(sources, weights, comp, cfg, jobs, progress)
    lists = [items for g in groups for items in g]
    ranker = fit(lists, l2)
    meta = dict(ranker.meta, folds=folds)
    if k > 1 and groups[0]:
        # lists it was not fit on: the first fold of the fit texts, against the CRF's weights
        # (which were tuned on the tuning texts, not on these)
        held_fit = fit([items for g in groups[1:] for items in g], l2)
        meta.update(
            held_out_lists=len(groups[0]),
            held_out_top1_jaccard=round(top1_quality(groups[0], item_score(held_fit)), 4),
            held_out_top1_jaccard_crf=round(
                top1_quality(groups[0], lambda it: float(it.feats @ weights)), 4
            ),
        )
    return SparseRanker(ranker.dense, ranker.names, ranker.sparse, meta)
