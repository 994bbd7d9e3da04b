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

import sys
from collections.abc import Iterable, Sequence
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
from envlex.protocols import Lexicon
from envlex.world.veil import Example

#: What the workers of :func:`rank_lists` need (set before forking, inherited).
_LISTS: dict[str, Any] = {}


def _text_lists(ex: Example) -> list[list[RankItem]]:
    from envlex.model.tuning import gold_form
    from envlex.semantics.lexicon import training_instances
    from envlex.world.outcome import jaccard

    lexicon, stats, weights = _LISTS["lexicon"], _LISTS["stats"], _LISTS["weights"]
    comp, cfg = _LISTS["comp"], _LISTS["cfg"]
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
    examples: Sequence[Example],
    lexicon: Lexicon,
    stats: FeatureStats,
    weights: np.ndarray,
    comp: Components,
    cfg: InferenceConfig,
    jobs: int = 1,
    progress: bool = False,
) -> list[list[RankItem]]:
    """The lists of ``examples`` (texts in order; the same with any ``jobs``)."""
    _LISTS.update(lexicon=lexicon, stats=stats, weights=weights, comp=comp, cfg=cfg)
    try:
        if jobs > 1 and len(examples) > 1:
            import multiprocessing as mp

            from envlex.workers import pool_worker_init

            ctx = mp.get_context("fork")
            with ctx.Pool(min(jobs, len(examples)), initializer=pool_worker_init) as pool:
                parts = list(_bar(pool.imap(_text_lists, examples), len(examples), progress))
        else:
            parts = [_text_lists(ex) for ex in _bar(examples, len(examples), progress)]
    finally:
        _LISTS.clear()
    return [items for part in parts for items in part]


def _bar(items: Iterable[Any], total: int, enabled: bool) -> Iterable[Any]:
    if not enabled or not sys.stderr.isatty():
        return items
    from tqdm import tqdm

    return tqdm(items, total=total, desc="ranker candidates", file=sys.stderr, leave=False)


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
    l2: float = 1e-3,
    jobs: int = 1,
    progress: bool = False,
) -> SparseRanker:
    """The ranker fit on the lists of every training text (see the module docstring).

    Its ``meta`` also says how it ranks lists it was not fit on: each group (a fold of the fit
    texts, and the tuning texts) held out in turn, the ranker fit on the others, the mean
    Jaccard of its first candidate against that of the 16 CRF weights on the same lists.
    """
    from envlex.semantics.lexicon import induce_lexicon, training_instances

    ordered = sorted(fit_examples, key=lambda ex: ex.id)
    groups: list[list[list[RankItem]]] = []
    for j in range(max(1, folds)):
        held = [ex for n, ex in enumerate(ordered) if n % folds == j]
        rest = [ex for n, ex in enumerate(ordered) if n % folds != j] if folds > 1 else ordered
        fold_lex = induce_lexicon(training_instances(rest))
        fold_stats = FeatureStats.from_examples(rest)
        groups.append(rank_lists(held, fold_lex, fold_stats, weights, comp, cfg, jobs, progress))
    groups.append(rank_lists(tune_examples, lexicon, stats, weights, comp, cfg, jobs, progress))
    lists = [items for g in groups for items in g]
    ranker = fit(lists, l2)
    held_ranker, held_crf, n = 0.0, 0.0, 0
    for k, g in enumerate(groups):
        if not g:
            continue
        others = [items for j, h in enumerate(groups) if j != k for items in h]
        r = fit(others, l2)
        held_ranker += top1_quality(g, item_score(r)) * len(g)
        held_crf += top1_quality(g, lambda it: float(it.feats @ weights)) * len(g)
        n += len(g)
    meta = dict(ranker.meta)
    meta.update(
        folds=folds,
        held_out_top1_jaccard=round(held_ranker / n, 4) if n else 0.0,
        held_out_top1_jaccard_crf=round(held_crf / n, 4) if n else 0.0,
    )
    return SparseRanker(ranker.dense, ranker.names, ranker.sparse, meta)
