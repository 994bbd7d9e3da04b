"""The trained model on VEIL-500 texts, scored: one test text, all of them, or a dev split.

These are what ``envlex predict`` prints: :func:`predict_example` shows one text clause by
clause; :func:`predict_all` runs every test text in order (the lexicon grows across texts)
and averages, with how well new verbs were mapped; :func:`predict_dev` trains on a part of
the training texts only and scores a held-out dev part of them, with per-clause diagnostics
(it reads no test text), or every fit text over several folds; :func:`compare_dev` compares
two such runs text by text.
"""

from __future__ import annotations

import math
import time
from collections import Counter
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import asdict
from typing import Any

from envlex.config import cache_dir
from envlex.errors import InputError
from envlex.evaluation.metrics import end, ied, jaccard
from envlex.language.lexical import verb_key
from envlex.model.components import Components
from envlex.model.dev import (
    clause_diagnostics,
    dev_folds,
    load_or_train_dev,
    paired_difference,
    summarize,
)
from envlex.model.envlex_parts import ABLATIONS, EnvlexParts, parts_for, training_config
from envlex.model.store import StoredModel
from envlex.model.systems import ModelSystem
from envlex.pipeline.core import Pipeline
from envlex.pipeline.models import corpus_model
from envlex.protocols import Simulator
from envlex.semantics.logical_form import changed_postcondition, parse_postcondition
from envlex.world.instruction import TextInput, TextPrediction
from envlex.world.veil import Corpus, Example

#: Called after each text with ``(done, total, line)`` (a progress line for people).
Progress = Callable[[int, int, str], None]


def text_input(ex: Example) -> TextInput:
    """A corpus example as a system's input: its corpus clauses and start environment."""
    return TextInput(ex.id, ex.text, tuple(c.clause for c in ex.clauses), ex.demo.initial)


def scores(ex: Example, pred: TextPrediction, simulator: Simulator) -> dict[str, float]:
    """IED and END (×100) of a prediction against the example's demonstration, END as
    ``make eval`` scores it: against the *simulated* demonstration (the demonstrated actions
    run by the same simulator), not the recorded final state."""
    final = simulator.run(ex.demo.initial, pred.actions).env
    gold_final = simulator.run(ex.demo.initial, ex.demo.actions).env
    return {
        "ied": 100 * ied(pred.actions, ex.demo.actions),
        "end": 100 * end(ex.demo.initial, final, gold_final),
    }


def train_verbs(corpus: Corpus) -> frozenset[str]:
    """Verb keys of every clause of every training text (aligned or not)."""
    return frozenset(
        verb_key(c.clause.verb) for ex in corpus.examples(corpus.train_ids) for c in ex.clauses
    )


def new_verb_rows(ex: Example, pred: TextPrediction, known: frozenset[str]) -> list[dict[str, Any]]:
    """For clauses whose verb no training clause has: chosen vs demonstrated postcondition."""
    rows = []
    for i, cc in enumerate(ex.clauses):
        before, actions, after = ex.segment(i)
        gold = changed_postcondition(before.atoms, after.atoms)
        if not actions or not gold or verb_key(cc.clause.verb) in known:
            continue
        tr = pred.trace[i] if i < len(pred.trace) else None
        chosen = parse_postcondition(tr.postcondition) if tr and tr.postcondition else frozenset()
        rows.append(
            {
                "example": ex.id,
                "clause": i,
                "verb": cc.clause.verb,
                "exact": chosen == gold,
                "jaccard": jaccard(chosen, gold),
                "source": tr.source if tr else "",
            }
        )
    return rows


def corpus_pipeline(
    corpus: Corpus,
    config: dict[str, Any],
    planner: str | None = None,
    *,
    cache: bool = True,
    progress: bool = False,
) -> tuple[Pipeline, float]:
    """A pipeline around the model of the corpus' training texts, and the seconds it took."""
    start = time.perf_counter()
    pipe = Pipeline.from_config(config, planner=planner)
    stored = corpus_model(
        corpus, pipe.config, cache=cache, progress=progress, simulator=pipe.simulator
    )
    return pipe.with_model(stored, "VEIL-500 training texts"), time.perf_counter() - start


def predict_example(
    system: ModelSystem, corpus: Corpus, example_id: int, simulator: Simulator
) -> dict[str, Any]:
    """One text: the prediction, its scores, the demonstration and new-verb rows."""
    ex = corpus[example_id]
    pred = system.predict(text_input(ex))
    return {
        "example": ex.id,
        "variant": system.name,
        "text": ex.text,
        **scores(ex, pred, simulator),
        "actions": [str(a) for a in pred.actions],
        "demonstrated": [str(a) for a in ex.demo.actions],
        "clauses": [asdict(t) for t in pred.trace],
        "new_verb_clauses": new_verb_rows(ex, pred, train_verbs(corpus)),
        "prediction": pred,
    }


def format_example(result: dict[str, Any], demo_actions: int) -> str:
    """:func:`predict_example`'s result for people."""
    pred: TextPrediction = result["prediction"]
    lines = [f"example {result['example']} ({result['variant']}): {result['text']}", ""]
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
        lines.extend(f"      {a}" for a in tr.plan)
    lines.append("")
    lines.append(
        f"predicted {len(pred.actions)} actions, demonstrated {demo_actions}; "
        f"IED {result['ied']:.1f}, END {result['end']:.1f}"
    )
    return "\n".join(lines)


def _predict_texts(
    system: ModelSystem,
    corpus: Corpus,
    ids: Sequence[int],
    simulator: Simulator,
    label: str,
    on_text: Progress | None,
) -> Iterator[tuple[Example, TextPrediction, dict[str, Any], float]]:
    """Each text of ``ids`` in order with ``system``: (example, prediction, scores, seconds)."""
    for k, eid in enumerate(ids, start=1):
        ex = corpus[eid]
        t0 = time.perf_counter()
        pred = system.predict(text_input(ex))
        secs = time.perf_counter() - t0
        row = {"example": eid, **scores(ex, pred, simulator)}
        if on_text:
            line = f"{label} {eid}: IED {row['ied']:.1f} END {row['end']:.1f} ({secs:.1f} s)"
            on_text(k, len(ids), line)
        yield ex, pred, row, secs


def _mean(xs: Iterable[float]) -> float:
    xs = list(xs)
    return round(math.fsum(xs) / len(xs), 2) if xs else 0.0


def predict_all(
    pipe: Pipeline,
    system: ModelSystem,
    corpus: Corpus,
    ids: Sequence[int],
    on_text: Progress | None = None,
) -> dict[str, Any]:
    """Every text of ``ids`` in order with one system: averages, new-verb figures, timing."""
    known = train_verbs(corpus)
    per_text: list[dict[str, Any]] = []
    nv: list[dict[str, Any]] = []
    seconds: list[float] = []
    calls: list[int] = []
    sources: Counter[str] = Counter()
    start = time.perf_counter()
    for ex, pred, row, secs in _predict_texts(
        system, corpus, ids, pipe.simulator, "example", on_text
    ):
        seconds.append(secs)
        calls.extend(t.planner_calls for t in pred.trace)
        sources.update(t.source or "none" for t in pred.trace)
        per_text.append(row)
        nv.extend(new_verb_rows(ex, pred, known))
    n = len(per_text)
    seconds.sort()
    summary: dict[str, Any] = {
        "variant": system.name,
        "texts": n,
        "ied": _mean(r["ied"] for r in per_text),
        "end": _mean(r["end"] for r in per_text),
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
    }
    stats = getattr(pipe.planner, "stats", None)
    if callable(stats):
        summary["planner"] = stats()
    return {"summary": summary, "texts": per_text, "new_verbs": nv}


def predict_dev(
    corpus: Corpus,
    config: dict[str, Any],
    *,
    variant: str = "full",
    planner: str | None = None,
    cache: bool = True,
    limit: int | None = None,
    folds: int = 1,
    progress: bool = False,
    on_text: Progress | None = None,
) -> dict[str, Any]:
    """Train on the dev split's fit part, score its dev texts (see :mod:`envlex.model.dev`);
    with ``folds`` > 1, each of :func:`~envlex.model.dev.dev_folds`'s dev parts is scored by
    its own model (``limit``: the first texts of each part)."""
    pipe = Pipeline.from_config(config, planner=planner)
    train_config = pipe.config
    if variant in ABLATIONS:  # the envlex systems' model: trained as their parts say
        parts = parts_for(variant, EnvlexParts.from_config(pipe.config.get("envlex")))
        train_config = training_config(pipe.config, parts)
    seed = int(pipe.config.get("seed", 13))
    per_text: list[dict[str, Any]] = []
    rows: list[dict[str, Any]] = []
    seconds: list[float] = []
    per_fold: list[dict[str, Any]] = []
    for split in dev_folds(corpus.train_ids, seed, folds):
        t0 = time.perf_counter()
        model, grounder, dev = load_or_train_dev(
            corpus,
            train_config,
            lambda g: Components(g, pipe.planner, pipe.simulator),
            str(cache_dir(pipe.config, "models")) if cache else None,
            progress,
            split if folds > 1 else None,
        )
        train_s = time.perf_counter() - t0
        fold = pipe.with_model(StoredModel(model, grounder, {"corpus": "veil500-dev"}), "dev split")
        system = fold.system(variant)
        ids = list(dev)[:limit] if limit else list(dev)
        texts: list[dict[str, Any]] = []
        for ex, pred, row, secs in _predict_texts(system, corpus, ids, fold.simulator, "dev",
                                                  on_text):  # fmt: skip
            seconds.append(secs)
            texts.append(row)
            rows.extend(clause_diagnostics(ex, pred, system))
        per_text.extend(texts)
        tuning = model.meta.get("tuning", {})
        per_fold.append(
            dict(
                texts=len(texts),
                ied=_mean(r["ied"] for r in texts),
                end=_mean(r["end"] for r in texts),
                train_seconds=round(train_s, 1),
                lexicon_entries=len(model.lexicon),
                tuning_clauses=tuning.get("clauses", 0),
                tuning_gold_in_candidates=tuning.get("gold_in_candidates", 0),
                ranker=model.meta.get("ranker", {}),
            )
        )
    summary = summarize(per_text, rows)
    seconds.sort()
    summary.update(variant=variant, folds=folds)
    summary["seconds_median"] = round(seconds[len(seconds) // 2], 2) if seconds else 0.0
    if folds == 1:  # the single split's model, as before folds existed
        summary.update({k: v for k, v in per_fold[0].items() if k not in ("texts", "ied", "end")})
    doc: dict[str, Any] = {"summary": summary, "texts": per_text, "clauses": rows}
    if folds > 1:
        doc["folds"] = per_fold
    return doc


def compare_dev(base: Mapping[str, Any], other: Mapping[str, Any]) -> dict[str, Any]:
    """Two ``predict_dev`` documents (``--json`` outputs) compared text by text: the paired
    differences ``other`` − ``base`` (:func:`~envlex.model.dev.paired_difference`); an
    :class:`~envlex.errors.InputError` for a document that is not one."""

    def number(x: object) -> bool:
        return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)

    for name, doc in (("first", base), ("second", other)):
        texts = doc.get("texts") if isinstance(doc, Mapping) else None
        if not isinstance(texts, list) or not all(
            isinstance(r, Mapping) and all(number(r.get(k)) for k in ("example", "ied", "end"))
            for r in texts
        ):
            raise InputError(f"the {name} file is not the output of envlex predict --dev --json")
    try:
        diff = paired_difference(base["texts"], other["texts"])
    except ValueError as e:
        raise InputError(str(e)) from None
    return {"difference": diff, "base": base.get("summary", {}), "other": other.get("summary", {})}
