"""How well ρ grounds the corpus' clause arguments on the test texts (``envlex ground-eval``).

For every description of every test clause whose demonstrated segment touches objects,
all objects of the environment before the segment are ranked by ρ; top-1 counts the
arguments whose best object is one of the touched objects, top-3 those with a touched
object among the first three. The grounder is fitted on the training texts only.
"""

from __future__ import annotations

import sys
from typing import Any

import numpy as np

from envlex.errors import InputError
from envlex.language.grounding import (
    FEATURE_SOURCE,
    FEATURES,
    SOURCES,
    Grounder,
    GroundingTrainer,
    grounding_items,
    item_table,
)
from envlex.world.veil import load_corpus


def _weights(g: Grounder) -> np.ndarray:
    return np.array(
        [g.weights.get(f, 0.0) if FEATURE_SOURCE[f] in g.sources else 0.0 for f in FEATURES]
    )


def evaluate(
    corpus_dir: str | None = None,
    *,
    seed: int = 13,
    model: str = "ibm1",
    iterations: int = 10,
    quiet: bool = True,
    gold: str = "touched",
) -> tuple[dict[str, Any], Grounder]:
    """The ground-eval figures and the fitted full grounder (its weights tuned against the
    ``gold`` objects of the training arguments, :data:`~envlex.language.grounding.GOLDS`)."""
    if iterations < 1:
        raise InputError("--iterations must be at least 1")

    def say(msg: str) -> None:
        if not quiet:
            print(f"ground-eval: {msg}", file=sys.stderr, flush=True)

    corpus = load_corpus(corpus_dir)
    say(f"fitting on {len(corpus.train_ids)} training texts")
    trainer = GroundingTrainer(
        corpus.examples(corpus.train_ids), seed=seed, model=model, iterations=iterations, gold=gold
    )
    full = trainer.grounder()
    items = grounding_items(corpus.examples(corpus.test_ids))
    say(f"grounding {len(items)} test arguments")
    table = item_table(full, items)
    mapped = [it for it in items if it.touched & it.mapped]
    mapped_table = item_table(full, mapped, gold="mapped")
    out: dict[str, Any] = table.scores(_weights(full)).to_json()
    out["chance_top1"] = round(
        float(np.mean([len(it.touched) / len(it.env.names) for it in items])) if items else 0.0, 4
    )
    ablation, fixed = {}, {}
    for s in SOURCES:
        say(f"ablation -{s}")
        ablation[f"-{s}"] = table.scores(_weights(trainer.grounder(set(SOURCES) - {s}))).to_json()
        fixed[f"-{s}"] = table.scores(_weights(full.without(s))).to_json()
        for d in (ablation[f"-{s}"], fixed[f"-{s}"]):
            d.pop("arguments")
    out["ablation"] = ablation
    out["ablation_fixed_weights"] = fixed
    alone = {}
    for s in SOURCES:
        say(f"{s} alone")
        alone[s] = table.scores(_weights(trainer.grounder({s}))).to_json()
        alone[s].pop("arguments")
    out["alone"] = alone
    out["mapped_gold"] = mapped_table.scores(_weights(full)).to_json()
    # the training arguments (features cross-fitted by fold, the weights fit on all of them):
    # what the choice of gold is made on
    w = _weights(full)
    out["training_folds"] = {g: t.scores(w).to_json() for g, t in trainer.tables.items()}
    out["gold"] = gold
    out["test_texts"] = len(corpus.test_ids)
    out["train_texts"] = len(corpus.train_ids)
    out["weights"] = {k: v for k, v in full.weights.items()}
    out["alignment"] = {"model": model, "iterations": iterations, "seed": seed}
    return out, full
