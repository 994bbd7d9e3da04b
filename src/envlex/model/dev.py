"""Development evaluation on training texts only (``envlex predict --dev``).

The training ids are split as for training (``tuning_split(train_ids, seed)`` → fit, tune);
the fit ids are split again (``tuning_split(fit, seed + 1, DEV_FRACTION)``) into a smaller fit
part and a *dev* part. Lexicon, statistics and grounder come from the smaller fit part, the CRF
weights from the usual tuning texts, and the model is scored on the dev texts. No test text is
read. The dev model is cached like the real one (under its own key).

With ``folds`` K > 1 (:func:`dev_folds`) the fit part is dealt into K dev parts instead, each
scored by a model trained on the other K − 1 (same tuning texts): every fit text is scored
once, about 6.7 times as many texts as the single split's, so two configurations compare with
a standard error about 2.6 times smaller.

Besides IED/END the report gives per-clause diagnostics: whether the demonstrated
postcondition is among the candidates (generated in the demonstrated environment before the
clause), the rank of the closest candidate under the trained weights, planner failures, and the
predicted vs demonstrated number of actions per clause.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from envlex.language.grounding import Grounder
from envlex.model.systems import ModelSystem
from envlex.model.train import ComponentsFactory, Model
from envlex.protocols import TextCorpus
from envlex.world.instruction import TextPrediction
from envlex.world.veil import Example

DEV_FRACTION = 0.15


def dev_split(
    train_ids: Sequence[int], seed: int
) -> tuple[tuple[int, ...], tuple[int, ...], tuple[int, ...]]:
    """``(fit, dev, tune)`` ids: dev is held out of the fit part, disjoint from tune."""
    from envlex.world.veil import tuning_split

    fit, tune = tuning_split(train_ids, seed)
    fit2, dev = tuning_split(fit, seed + 1, DEV_FRACTION)
    return fit2, dev, tune


def dev_folds(
    train_ids: Sequence[int], seed: int, folds: int = 1
) -> list[tuple[tuple[int, ...], tuple[int, ...], tuple[int, ...]]]:
    """``(fit, dev, tune)`` ids per fold. One fold is :func:`dev_split`; with more, the fit
    part of ``tuning_split(train_ids, seed)`` is shuffled (seed + 1) and dealt into ``folds``
    dev parts, each fold fitting on the rest; the tuning texts are the same in every fold."""
    import random

    from envlex.world.veil import tuning_split

    if folds < 1:
        raise ValueError(f"folds must be at least 1, not {folds}")
    if folds == 1:
        return [dev_split(train_ids, seed)]
    fit, tune = tuning_split(train_ids, seed)
    order = list(fit)
    random.Random(seed + 1).shuffle(order)
    parts = [frozenset(order[j::folds]) for j in range(folds)]
    return [(tuple(i for i in fit if i not in p), tuple(sorted(p)), tune) for p in parts]


def load_or_train_dev(
    corpus: TextCorpus,
    config: dict[str, Any],
    comp_factory: ComponentsFactory,
    cache_dir: str | None,
    progress: bool,
    split: tuple[tuple[int, ...], tuple[int, ...], tuple[int, ...]] | None = None,
) -> tuple[Model, Grounder, tuple[int, ...]]:
    """The dev model (trained on the reduced fit part), its grounder and the dev ids;
    ``split``: one of :func:`dev_folds`'s ``(fit, dev, tune)`` (default :func:`dev_split`)."""
    from envlex.model.train import corpus_split, model_key, train_cached

    seed = int(config.get("seed", 13))
    fit, dev, tune = split or dev_split(corpus.train_ids, seed)
    parts = corpus_split(fit, tune, getattr(corpus, "test_ids", ()))
    key = model_key(config, seed, grounder_name=f"dev{DEV_FRACTION}", split=parts)
    path = Path(cache_dir) / f"dev-{key}.json" if cache_dir else None
    model, grounder = train_cached(corpus, fit, tune, config, comp_factory, path, progress)
    return model, grounder, dev


def clause_diagnostics(
    ex: Example, pred: TextPrediction, system: ModelSystem
) -> list[dict[str, Any]]:
    """Per aligned clause: candidate recall/rank (in the demonstrated environment), the chosen
    form's Jaccard with the demonstration, planner failure, predicted vs demonstrated actions,
    and the chosen and the demonstrated postconditions themselves."""
    from envlex.model.inference import candidates, recent_objects
    from envlex.semantics.logical_form import (
        changed_postcondition,
        format_postcondition,
        parse_postcondition,
    )
    from envlex.world.outcome import jaccard

    rows = []
    prev_clause = None
    for i, cc in enumerate(ex.clauses):
        before, actions, after = ex.segment(i)
        gold = changed_postcondition(before.atoms, after.atoms)
        tr = pred.trace[i] if i < len(pred.trace) else None
        if actions and gold:
            recent = recent_objects(ex.demo.actions[: cc.start], system.config.recent)
            ranked, *_ = candidates(
                cc.clause,
                prev_clause,
                before,
                None,
                system.lexicon,
                system.stats,
                system.weights,
                system.comp,
                system.config,
                recent,
            )
            qual = [jaccard(c.form.postcondition, gold) for c in ranked]
            best = max(qual, default=0.0)
            chosen = (
                parse_postcondition(tr.postcondition) if tr and tr.postcondition else frozenset()
            )
            rows.append(
                {
                    "example": ex.id,
                    "clause": i,
                    "verb": cc.clause.verb,
                    "n_cands": len(ranked),
                    "gold_in_cands": best == 1.0,
                    "oracle_jaccard": best,
                    "rank_closest": qual.index(best) if qual else -1,
                    "top1_jaccard": qual[0] if qual else 0.0,
                    "chosen_jaccard": jaccard(chosen, gold),
                    "failed": not (tr and tr.postcondition),
                    "pred_actions": len(tr.plan) if tr else 0,
                    "demo_actions": len(actions),
                    "gold_size": len(gold),
                    "chosen_size": len(chosen),
                    "source": tr.source if tr else "",
                    "chosen": format_postcondition(chosen),
                    "demonstrated": format_postcondition(gold),
                }
            )
        prev_clause = cc.clause
    return rows


def standard_error(xs: Sequence[float]) -> float:
    """The standard error of the mean of ``xs`` (sample standard deviation / √n; 0 for
    fewer than two values)."""
    import statistics

    return statistics.stdev(xs) / math.sqrt(len(xs)) if len(xs) > 1 else 0.0


def paired_difference(
    base: Sequence[dict[str, Any]], other: Sequence[dict[str, Any]]
) -> dict[str, Any]:
    """``other`` − ``base`` per text (rows ``{"example", "ied", "end"}`` of two dev runs):
    the texts both scored, the mean differences of IED and END with their standard errors,
    and how many texts rose and fell. ``ValueError`` when the runs share no text."""
    b = {int(r["example"]): r for r in base}
    o = {int(r["example"]): r for r in other}
    common = sorted(b.keys() & o.keys())
    if not common:
        raise ValueError("the two runs scored no text in common")
    out: dict[str, Any] = {"texts": len(common)}
    for m in ("ied", "end"):
        d = [float(o[i][m]) - float(b[i][m]) for i in common]
        out[m] = round(math.fsum(d) / len(d), 2)
        out[f"{m}_se"] = round(standard_error(d), 2)
        out[f"{m}_up"] = sum(x > 1e-9 for x in d)
        out[f"{m}_down"] = sum(x < -1e-9 for x in d)
    return out


def summarize(per_text: list[dict[str, float]], rows: list[dict[str, Any]]) -> dict[str, Any]:
    """Averages of the dev run."""
    n, m = len(per_text), len(rows)

    def mean(xs: list[float]) -> float:
        return round(math.fsum(xs) / len(xs), 3) if xs else 0.0

    ranks = Counter(
        "0" if r["rank_closest"] == 0 else "1-2" if r["rank_closest"] < 3 else "3+" for r in rows
    )
    return {
        "texts": n,
        "ied": round(math.fsum(r["ied"] for r in per_text) / n, 2) if n else 0.0,
        "end": round(math.fsum(r["end"] for r in per_text) / n, 2) if n else 0.0,
        "ied_se": round(standard_error([r["ied"] for r in per_text]), 2),
        "end_se": round(standard_error([r["end"] for r in per_text]), 2),
        "clauses": m,
        "gold_in_candidates": mean([float(r["gold_in_cands"]) for r in rows]),
        "oracle_jaccard": mean([r["oracle_jaccard"] for r in rows]),
        "top1_jaccard_demo_env": mean([r["top1_jaccard"] for r in rows]),
        "chosen_jaccard": mean([r["chosen_jaccard"] for r in rows]),
        "rank_of_closest": dict(sorted(ranks.items())),
        "planner_failures": sum(r["failed"] for r in rows),
        "pred_actions_per_clause": mean([float(r["pred_actions"]) for r in rows]),
        "demo_actions_per_clause": mean([float(r["demo_actions"]) for r in rows]),
        "extra_actions": sum(max(0, r["pred_actions"] - r["demo_actions"]) for r in rows),
        "missing_actions": sum(max(0, r["demo_actions"] - r["pred_actions"]) for r in rows),
        "candidates_per_clause": mean([float(r["n_cands"]) for r in rows]),
    }
