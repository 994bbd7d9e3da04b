"""Development evaluation on training texts only (``envlex predict --dev``).

The training ids are split as for training (``tuning_split(train_ids, seed)`` → fit, tune);
the fit ids are split again (``tuning_split(fit, seed + 1, DEV_FRACTION)``) into a smaller fit
part and a *dev* part. Lexicon, statistics and grounder come from the smaller fit part, the CRF
weights from the usual tuning texts, and the model is scored on the dev texts. No test text is
read. The dev model is cached like the real one (under its own key).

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


def load_or_train_dev(
    corpus: TextCorpus,
    config: dict[str, Any],
    comp_factory: ComponentsFactory,
    cache_dir: str | None,
    progress: bool,
) -> tuple[Model, Grounder, tuple[int, ...]]:
    """The dev model (trained on the reduced fit part), its grounder and the dev ids."""
    from envlex.model.train import corpus_split, model_key, train_cached

    seed = int(config.get("seed", 13))
    fit, dev, tune = dev_split(corpus.train_ids, seed)
    split = corpus_split(fit, tune, getattr(corpus, "test_ids", ()))
    key = model_key(config, seed, grounder_name=f"dev{DEV_FRACTION}", split=split)
    path = Path(cache_dir) / f"dev-{key}.json" if cache_dir else None
    model, grounder = train_cached(corpus, fit, tune, config, comp_factory, path, progress)
    return model, grounder, dev


def clause_diagnostics(
    ex: Example, pred: TextPrediction, system: ModelSystem
) -> list[dict[str, Any]]:
    """Per aligned clause: candidate recall/rank (in the demonstrated environment), the chosen
    form's Jaccard with the demonstration, planner failure, predicted vs demonstrated actions."""
    from envlex.model.inference import candidates, recent_objects
    from envlex.semantics.logical_form import changed_postcondition, parse_postcondition
    from envlex.world.outcome import jaccard

    rows = []
    prev_clause = None
    for i, cc in enumerate(ex.clauses):
        before, actions, after = ex.segment(i)
        gold = changed_postcondition(before.atoms, after.atoms)
        tr = pred.trace[i] if i < len(pred.trace) else None
        if actions and gold:
            recent = recent_objects(ex.demo.actions[: cc.start], system.config.recent)
            ranked, _, _ = candidates(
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
                }
            )
        prev_clause = cc.clause
    return rows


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
