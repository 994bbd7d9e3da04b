"""``envlex predict``: run the trained model on VEIL-500 test texts and show what it did.

``--example N`` shows, clause by clause, the chosen postcondition, whether it came from the
lexicon or the search (and which training clause the entry came from), how many logical
forms were explored, the planner calls and the plan, then IED and END against the
demonstration. ``--all`` runs every test text in order (the lexicon grows across texts) and
prints the averages, plus how well new verbs were mapped.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
import time
from collections import Counter
from dataclasses import asdict
from typing import Any

from envlex.errors import InputError


def register(subparsers: Any) -> None:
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
    p.add_argument("--json", action="store_true", help="print JSON instead of text")
    p.add_argument("--planner", metavar="NAME", help="planner name (default: [planner] name)")
    p.add_argument(
        "--variant",
        default="full",
        choices=("full", "train-only", "test-only", "no-env"),
        help="model variant of Table 3 (default: full)",
    )
    p.add_argument("--limit", type=int, metavar="K", help="with --all: only the first K test texts")
    p.add_argument(
        "--corpus", metavar="DIR", help="VEIL-500 directory (default: found automatically)"
    )
    p.add_argument(
        "--no-cache", action="store_true", help="retrain instead of reading .cache/model"
    )
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _setup(args: argparse.Namespace) -> tuple[Any, Any, Any, Any, Any, dict[str, Any]]:
    from envlex.config import load_config
    from envlex.model.inference import Components
    from envlex.model.systems import make_model_system
    from envlex.model.train import load_or_train
    from envlex.planning.planners import make_planner
    from envlex.world.simulator import default_simulator
    from envlex.world.veil import load_corpus

    config = load_config(getattr(args, "config", None))
    corpus = load_corpus(args.corpus)
    if args.example is not None and args.example not in set(corpus.all_ids):
        raise InputError(f"no example {args.example} (ids 0..{max(corpus.all_ids)})")
    if args.limit is not None and args.limit < 1:
        raise InputError(f"--limit must be at least 1, not {args.limit}")
    planner = make_planner(args.planner, config)
    simulator = default_simulator()
    progress = not args.quiet
    start = time.perf_counter()
    model, grounder = load_or_train(
        corpus,
        config,
        lambda g: Components(g, planner, simulator),
        cache_dir=None if args.no_cache else ".cache/model",
        progress=progress,
    )
    train_s = time.perf_counter() - start
    system = make_model_system(
        args.variant, model, planner, simulator, grounder, config.get("model")
    )
    return corpus, model, system, simulator, planner, {"train_seconds": round(train_s, 1)}


def _text_input(ex: Any) -> Any:
    from envlex.evaluation.system import TextInput

    return TextInput(ex.id, ex.text, tuple(c.clause for c in ex.clauses), ex.demo.initial)


def _scores(ex: Any, pred: Any, simulator: Any) -> dict[str, float]:
    """IED and END as ``make eval`` scores them: END against the *simulated* demonstration
    (the demonstrated actions run by the same simulator), not the recorded final state."""
    from envlex.evaluation.metrics import end, ied

    final = simulator.run(ex.demo.initial, pred.actions).env
    gold_final = simulator.run(ex.demo.initial, ex.demo.actions).env
    return {
        "ied": 100 * ied(pred.actions, ex.demo.actions),
        "end": 100 * end(ex.demo.initial, final, gold_final),
    }


def _train_verbs(corpus: Any) -> frozenset[str]:
    """Verb keys of every clause of every training text (aligned or not)."""
    from envlex.semantics.lexicon import verb_key

    return frozenset(
        verb_key(c.clause.verb) for ex in corpus.examples(corpus.train_ids) for c in ex.clauses
    )


def _new_verb_rows(ex: Any, pred: Any, train_verbs: frozenset[str]) -> list[dict[str, Any]]:
    """For clauses whose verb no training clause has: chosen vs demonstrated postcondition."""
    from envlex.evaluation.metrics import jaccard
    from envlex.semantics.lexicon import verb_key
    from envlex.semantics.logical_form import changed_postcondition, parse_postcondition

    rows = []
    for i, cc in enumerate(ex.clauses):
        before, actions, after = ex.segment(i)
        gold = changed_postcondition(before.atoms, after.atoms)
        if not actions or not gold or verb_key(cc.clause.verb) in train_verbs:
            continue
        tr = pred.trace[i] if i < len(pred.trace) else None
        chosen = parse_postcondition(tr.postcondition) if tr and tr.postcondition else frozenset()
        j = jaccard(chosen, gold)
        rows.append(
            {
                "example": ex.id,
                "clause": i,
                "verb": cc.clause.verb,
                "exact": chosen == gold,
                "jaccard": j,
                "source": tr.source if tr else "",
            }
        )
    return rows


def _show(ex: Any, pred: Any, scores: dict[str, float], variant: str) -> str:
    lines = [f"example {ex.id} ({variant}): {ex.text}", ""]
    for i, tr in enumerate(pred.trace):
        lines.append(f"[{i}] {tr.clause}")
        if tr.postcondition:
            lines.append(f"    postcondition: {tr.postcondition}")
            lines.append(f"    source: {tr.source} (entry from {tr.origin})")
        else:
            lines.append("    no satisfiable candidate: no actions")
        lines.append(
            f"    explored: {tr.explored} forms, {tr.extra.get('candidates', 0)} candidates, "
            f"planner calls: {tr.planner_calls}"
        )
        for a in tr.plan:
            lines.append(f"      {a}")
    lines.append("")
    lines.append(
        f"predicted {len(pred.actions)} actions, demonstrated {len(ex.demo.actions)}; "
        f"IED {scores['ied']:.1f}, END {scores['end']:.1f}"
    )
    return "\n".join(lines)


def _run_dev(args: argparse.Namespace) -> int:
    from envlex.config import load_config
    from envlex.model.dev import clause_diagnostics, load_or_train_dev, summarize
    from envlex.model.inference import Components
    from envlex.model.systems import make_model_system
    from envlex.planning.planners import make_planner
    from envlex.world.simulator import default_simulator
    from envlex.world.veil import load_corpus

    config = load_config(getattr(args, "config", None))
    corpus = load_corpus(args.corpus)
    planner = make_planner(args.planner, config)
    simulator = default_simulator()
    t0 = time.perf_counter()
    model, grounder, dev = load_or_train_dev(
        corpus,
        config,
        lambda g: Components(g, planner, simulator),
        None if args.no_cache else ".cache/model",
        not args.quiet,
    )
    train_s = time.perf_counter() - t0
    system = make_model_system(
        args.variant, model, planner, simulator, grounder, config.get("model")
    )
    ids = list(dev)[: args.limit] if args.limit else list(dev)
    per_text, rows, seconds = [], [], []
    for eid in ids:
        ex = corpus[eid]
        t1 = time.perf_counter()
        pred = system.predict(_text_input(ex))
        seconds.append(time.perf_counter() - t1)
        per_text.append({"example": eid, **_scores(ex, pred, simulator)})
        rows.extend(clause_diagnostics(ex, pred, system))
        if not args.quiet:
            r = per_text[-1]
            print(
                f"[{len(per_text)}/{len(ids)}] dev {eid}: IED {r['ied']:.1f} END {r['end']:.1f}"
                f" ({seconds[-1]:.1f} s)",
                file=sys.stderr,
                flush=True,
            )
    summary = summarize(per_text, rows)
    seconds.sort()
    summary.update(
        variant=args.variant,
        seconds_median=round(seconds[len(seconds) // 2], 2) if seconds else 0.0,
        train_seconds=round(train_s, 1),
    )
    if args.json:
        print(json.dumps({"summary": summary, "texts": per_text, "clauses": rows}, indent=2))
    else:
        for k, v in summary.items():
            print(f"{k}: {v}")
    return 0


def run(args: argparse.Namespace) -> int:
    if args.dev:
        return _run_dev(args)
    corpus, model, system, simulator, planner, info = _setup(args)
    train_verbs = _train_verbs(corpus)
    if args.example is not None:
        ex = corpus[args.example]
        if args.example not in set(corpus.test_ids):
            print(f"envlex predict: note: example {ex.id} is a training text", file=sys.stderr)
        pred = system.predict(_text_input(ex))
        scores = _scores(ex, pred, simulator)
        if args.json:
            out = {
                "example": ex.id,
                "variant": args.variant,
                "text": ex.text,
                **scores,
                "actions": [str(a) for a in pred.actions],
                "demonstrated": [str(a) for a in ex.demo.actions],
                "clauses": [asdict(t) for t in pred.trace],
                "new_verb_clauses": _new_verb_rows(ex, pred, train_verbs),
            }
            print(json.dumps(out, indent=2, default=str))
        else:
            print(_show(ex, pred, scores, args.variant))
        return 0
    return _run_all(args, corpus, model, system, simulator, planner, info)


def _run_all(
    args: argparse.Namespace,
    corpus: Any,
    model: Any,
    system: Any,
    simulator: Any,
    planner: Any,
    info: dict[str, Any],
) -> int:
    ids = list(corpus.test_ids)[: args.limit] if args.limit else list(corpus.test_ids)
    items: Any = ids
    if not args.quiet and sys.stderr.isatty():
        from tqdm import tqdm

        items = tqdm(ids, desc=f"predict {args.variant}", file=sys.stderr)
    train_verbs = _train_verbs(corpus)
    per_text, nv, seconds, calls = [], [], [], []
    sources: Counter[str] = Counter()
    start = time.perf_counter()
    for eid in items:
        ex = corpus[eid]
        t0 = time.perf_counter()
        pred = system.predict(_text_input(ex))
        seconds.append(time.perf_counter() - t0)
        calls.extend(t.planner_calls for t in pred.trace)
        sources.update(t.source or "none" for t in pred.trace)
        per_text.append({"example": eid, **_scores(ex, pred, simulator)})
        nv.extend(_new_verb_rows(ex, pred, train_verbs))
        if not args.quiet and items is ids:  # no progress bar (not a terminal): one line a text
            r = per_text[-1]
            print(
                f"[{len(per_text)}/{len(ids)}] example {eid}: IED {r['ied']:.1f} "
                f"END {r['end']:.1f} ({seconds[-1]:.1f} s)",
                file=sys.stderr,
                flush=True,
            )
    n = len(per_text)
    seconds.sort()
    summary = {
        "variant": args.variant,
        "texts": n,
        "ied": round(math.fsum(r["ied"] for r in per_text) / n, 2) if n else 0.0,
        "end": round(math.fsum(r["end"] for r in per_text) / n, 2) if n else 0.0,
        "new_verb_clauses": len(nv),
        "new_verb_exact": round(100 * sum(r["exact"] for r in nv) / len(nv), 1) if nv else 0.0,
        "new_verb_jaccard_0.5": round(100 * sum(r["jaccard"] >= 0.5 for r in nv) / len(nv), 1)
        if nv
        else 0.0,
        "seconds_median": round(seconds[n // 2], 2) if n else 0.0,
        "seconds_p95": round(seconds[min(n - 1, int(0.95 * n))], 2) if n else 0.0,
        "planner_calls_per_clause": round(sum(calls) / len(calls), 2) if calls else 0.0,
        "lexicon_entries_end": len(system.lexicon),
        "clause_sources": dict(sorted(sources.items())),
        "seconds_total": round(time.perf_counter() - start, 1),
        **info,
    }
    stats = getattr(planner, "stats", None)
    if callable(stats):
        summary["planner"] = stats()
    if args.json:
        print(json.dumps({"summary": summary, "texts": per_text, "new_verbs": nv}, indent=2))
    else:
        for k, v in summary.items():
            print(f"{k}: {v}")
    return 0
