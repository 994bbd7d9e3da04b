"""``envlex predict``: run the trained model on VEIL-500 test texts and show what it did.

``--example N`` shows, clause by clause, the chosen postcondition, whether it came from the
lexicon or the search (and which training clause the entry came from), how many logical
forms were explored, the planner calls and the plan, then IED and END against the
demonstration. ``--all`` runs every test text in order (the lexicon grows across texts) and
prints the averages, plus how well new verbs were mapped. ``--dev`` trains on training texts
only and scores a held-out dev part of them (``--folds K``: every fit text, each of K parts
scored by a model trained on the others). ``--compare BASE OTHER`` reads two saved ``--dev
--json`` outputs and prints the mean per-text difference of IED and END with its standard
error: the development split's texts differ a lot from each other, so a difference of means
alone says little.
"""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from envlex.config import load_config
from envlex.errors import InputError, read_json_file
from envlex.model.envlex_parts import ABLATIONS
from envlex.model.systems import VARIANTS
from envlex.pipeline.predict import (
    compare_dev,
    corpus_pipeline,
    format_example,
    predict_all,
    predict_dev,
    predict_example,
)
from envlex.world.veil import load_corpus


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "predict",
        help="run the model on a test text (or all of them) and show each clause's choice",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    which = p.add_mutually_exclusive_group(required=True)
    which.add_argument("--example", type=int, metavar="N", help="the VEIL-500 example id to run")
    which.add_argument(
        "--all", action="store_true", help="run all test texts in order and score them"
    )
    which.add_argument(
        "--dev",
        action="store_true",
        help="train on training texts only and score a held-out dev part of them "
        "(with per-clause diagnostics); reads no test text",
    )
    which.add_argument(
        "--compare",
        nargs=2,
        metavar=("BASE", "OTHER"),
        help="compare two saved `predict --dev --json` outputs text by text: the mean "
        "difference OTHER - BASE of IED and END over the texts both scored, with its "
        "standard error, and how many texts rose and fell",
    )
    p.add_argument(
        "--folds",
        type=int,
        default=1,
        metavar="K",
        help="with --dev: deal the fit texts into K dev parts, each scored by a model trained "
        "on the others, so that every fit text is scored (default 1: the single dev split)",
    )
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.add_argument("--planner", metavar="NAME", help="planner name (default: [planner] name)")
    p.add_argument(
        "--variant",
        default="full",
        choices=(*VARIANTS, *ABLATIONS),
        help="model variant of Table 3, or the envlex system, or envlex with one part "
        "([envlex] table) flipped (default: full)",
    )
    p.add_argument("--limit", type=int, metavar="K", help="with --all: only the first K test texts")
    p.add_argument(
        "--corpus", metavar="DIR", help="VEIL-500 directory (default: found automatically)"
    )
    p.add_argument(
        "--no-cache",
        action="store_true",
        help="retrain instead of reading the training cache ([cache] models)",
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _progress_line(done: int, total: int, line: str) -> None:
    print(f"[{done}/{total}] {line}", file=sys.stderr, flush=True)


def _print_summary(doc: dict[str, Any], as_json: bool) -> None:
    if as_json:
        print(json.dumps(doc, indent=2, default=str))
    else:
        for k, v in doc["summary"].items():
            print(f"{k}: {v}")


def _read_run(path: str) -> dict[str, Any]:
    doc = read_json_file(
        path,
        missing=f"no such file: {path}",
        invalid=lambda e: f"not JSON ({e.msg})",
    )
    if not isinstance(doc, dict):
        raise InputError(f"{path} is not the output of envlex predict --dev --json")
    return doc


def run(args: argparse.Namespace) -> int:
    if args.folds < 1:
        raise InputError(f"--folds must be at least 1, not {args.folds}")
    if args.folds > 1 and not args.dev:
        raise InputError("--folds goes with --dev")
    if args.compare:
        result = compare_dev(*(_read_run(f) for f in args.compare))
        if args.json:
            print(json.dumps(result, indent=2))
        else:
            for k, v in result["difference"].items():
                print(f"{k}: {v}")
        return 0
    config = load_config(getattr(args, "config", None))
    corpus = load_corpus(args.corpus)
    if args.limit is not None and args.limit < 1:
        raise InputError(f"--limit must be at least 1, not {args.limit}")
    lines = None if args.quiet else _progress_line
    if args.dev:
        doc = predict_dev(
            corpus,
            config,
            variant=args.variant,
            planner=args.planner,
            cache=not args.no_cache,
            limit=args.limit,
            folds=args.folds,
            progress=not args.quiet,
            on_text=lines,
        )
        _print_summary(doc, args.json)
        return 0
    if args.example is not None and args.example not in set(corpus.all_ids):
        raise InputError(f"no example {args.example} (ids 0..{max(corpus.all_ids)})")
    pipe, train_s = corpus_pipeline(
        corpus, config, args.planner, cache=not args.no_cache, progress=not args.quiet
    )
    system = pipe.system(args.variant)
    if args.example is not None:
        if args.example not in set(corpus.test_ids):
            print(
                f"envlex predict: note: example {args.example} is a training text", file=sys.stderr
            )
        result = predict_example(system, corpus, args.example, pipe.simulator)
        if args.json:
            result.pop("prediction")
            print(json.dumps(result, indent=2, default=str))
        else:
            print(format_example(result, len(corpus[args.example].demo.actions)))
        return 0
    ids = list(corpus.test_ids)[: args.limit] if args.limit else list(corpus.test_ids)
    doc = predict_all(pipe, system, corpus, ids, on_text=lines)
    doc["summary"]["train_seconds"] = round(train_s, 1)
    _print_summary(doc, args.json)
    return 0
