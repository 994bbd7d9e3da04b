"""``envlex ground-eval``: how well ρ grounds the corpus' clause arguments on the test texts.

For every description of every test clause whose demonstrated segment touches objects,
all objects of the environment before the segment are ranked by ρ; top-1 counts the
arguments whose best object is one of the touched objects, top-3 those with a touched
object among the first three. The grounder is fitted on the training texts only.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

import numpy as np

from envlex.errors import InputError

DESCRIPTION = (
    "Fit the grounding model rho on the 378 training texts (word alignments, and weights "
    "tuned by 5-fold cross-validation on training texts) and measure it on the 91 test "
    "texts: for each corpus clause argument whose demonstrated segment touches objects, is "
    "the best-ranked object of the environment one of the touched objects (top1), or is one "
    "among the first three (top3)? Each grounding source is also switched off in turn, with "
    "the weights re-tuned without it ('ablation') and with the full model's weights kept "
    "('ablation_fixed_weights'); each source is also measured alone ('alone'). The "
    "'mapped_gold' figures count only arguments whose corpus arg mapping names a touched "
    "object, and only those objects as correct."
)


def register(subparsers: Any) -> None:
    """Add the ``ground-eval`` subcommand."""
    p = subparsers.add_parser(
        "ground-eval",
        help="measure object grounding (rho) on the test texts, with ablations",
        description=DESCRIPTION,
    )
    p.add_argument("--corpus", metavar="DIR", help="VEIL-500 directory (default: looked up)")
    p.add_argument("--json", action="store_true", help="print the figures as one JSON object")
    p.add_argument(
        "--seed", type=int, default=13, help="seed of the cross-validation folds (default 13)"
    )
    p.add_argument(
        "--model",
        choices=("ibm1", "ibm2"),
        default="ibm1",
        help="IBM alignment model (default ibm1)",
    )
    p.add_argument(
        "--iterations", type=int, default=10, help="EM iterations of the IBM model (default 10)"
    )
    p.add_argument(
        "--save", metavar="FILE", help="also write the fitted full grounder as JSON to FILE"
    )
    p.add_argument("--quiet", action="store_true", help="no progress messages on stderr")
    p.set_defaults(func=run)


def _weights(g: Any) -> np.ndarray:
    from envlex.language.grounding import FEATURE_SOURCE, FEATURES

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
) -> tuple[dict[str, Any], Any]:
    """The ground-eval figures and the fitted full grounder."""
    from envlex.language.grounding import SOURCES, GroundingTrainer, grounding_items, item_table
    from envlex.world.veil import load_corpus

    if iterations < 1:
        raise InputError("--iterations must be at least 1")

    def say(msg: str) -> None:
        if not quiet:
            print(f"ground-eval: {msg}", file=sys.stderr, flush=True)

    corpus = load_corpus(corpus_dir)
    say(f"fitting on {len(corpus.train_ids)} training texts")
    trainer = GroundingTrainer(
        corpus.examples(corpus.train_ids), seed=seed, model=model, iterations=iterations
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
    out["test_texts"] = len(corpus.test_ids)
    out["train_texts"] = len(corpus.train_ids)
    out["weights"] = {k: v for k, v in full.weights.items()}
    out["alignment"] = {"model": model, "iterations": iterations, "seed": seed}
    return out, full


def run(args: argparse.Namespace) -> int:
    """Run the evaluation and print the figures."""
    quiet = args.quiet or not sys.stderr.isatty()
    res, full = evaluate(
        args.corpus, seed=args.seed, model=args.model, iterations=args.iterations, quiet=quiet
    )
    if args.save:
        try:
            with open(args.save, "w", encoding="utf-8") as fh:
                json.dump(full.to_json(), fh, indent=1, sort_keys=True)
        except OSError as exc:
            raise InputError(f"{args.save}: cannot write: {exc.strerror}") from None
    if args.json:
        print(json.dumps(res, sort_keys=False))
        return 0
    print(f"test arguments whose segment touches objects: {res['arguments']}")
    print(
        f"  top1 {res['top1']:.3f}  top3 {res['top3']:.3f}  (chance top1 {res['chance_top1']:.3f})"
    )
    m = res["mapped_gold"]
    print(f"arguments whose corpus arg mapping names a touched object: {m['arguments']}")
    print(f"  top1 {m['top1']:.3f}  top3 {m['top3']:.3f}")
    print("ablation           re-tuned top1/top3   fixed-weights top1/top3")
    for k, v in res["ablation"].items():
        f = res["ablation_fixed_weights"][k]
        print(
            f"  {k:<16} {v['top1']:.3f} / {v['top3']:.3f}        {f['top1']:.3f} / {f['top3']:.3f}"
        )
    print(
        "each source alone: "
        + ", ".join(f"{k} {v['top1']:.3f}/{v['top3']:.3f}" for k, v in res["alone"].items())
    )
    print("weights: " + ", ".join(f"{k} {v:.2f}" for k, v in res["weights"].items()))
    return 0
