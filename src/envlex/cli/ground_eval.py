"""``envlex ground-eval``: how well ρ grounds the corpus' clause arguments on the test texts
(:mod:`envlex.evaluation.grounding_eval`)."""

from __future__ import annotations

import argparse
import json
import sys

from envlex.errors import InputError
from envlex.evaluation.grounding_eval import evaluate
from envlex.language.grounding import GOLDS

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


def register(subparsers: argparse._SubParsersAction) -> None:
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
    p.add_argument(
        "--gold",
        choices=GOLDS,
        default="touched",
        help="what the weights are tuned to rank first on the training arguments: any object "
        "the demonstrated segment touches, or only those the corpus arg mapping also names "
        "([model] grounding_gold; default touched)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress messages on stderr")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    """Run the evaluation and print the figures."""
    quiet = args.quiet or not sys.stderr.isatty()
    res, full = evaluate(
        args.corpus,
        seed=args.seed,
        model=args.model,
        iterations=args.iterations,
        quiet=quiet,
        gold=args.gold,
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
    print(f"training arguments (cross-fitted features; weights tuned on gold {res['gold']!r}):")
    for g, t in res["training_folds"].items():
        print(f"  {g:<8} {t['arguments']:>5} arguments  top1 {t['top1']:.3f}  top3 {t['top3']:.3f}")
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
