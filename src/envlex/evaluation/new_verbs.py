"""The new-verb protocol: how well are verbs the lexicon never saw mapped? (training texts only)

VEIL-500's test texts hold only three clauses whose verb never occurs in training, too few to
measure the paper's claim that the environment-driven search maps new verbs (48 %). This
protocol makes new verbs out of known ones, on the development split of
:mod:`envlex.model.dev` (``fit'`` / ``dev`` / ``tune``, all training texts; no test text is
read):

* the model is the dev model: lexicon, feature statistics and grounder from ``fit'``, CRF
  weights from ``tune`` (cached like the dev model of ``envlex predict --dev``);
* every verb with at least ``min_clauses`` (8) aligned clauses in ``fit'`` is *hidden* in
  turn: its lexicon entries are removed and the feature statistics are recounted without its
  clauses (so its verb-conditioned tables and count are gone, and the verb-independent
  counts do not see its postconditions either): for the model the verb is new;
* each development clause of that verb (aligned, its segment changes something) is predicted
  on its own, from its recorded start environment, with the previous clause's demonstrated
  postcondition as z_{i-1} and the objects of the demonstrated actions so far as the
  anaphora context (as tuning clauses are built in training): candidates, ranking, the
  planner in rank order, the same plan shaping as the model rows, the simulator;
* the **control** predicts the same clauses with the verb known (the whole dev model).

The statistics are recounted without the hidden verb's clauses (see :func:`hide_verb`).

Reported per verb and overall (pooled over clauses): the share *mapped* (Jaccard of the chosen
ground postcondition with the demonstrated one ≥ 0.5, the paper's sense) and *exact*, the mean
Jaccard, and the clause's END after planning and simulating (Jaccard of the atoms the
predicted plan changes and those the demonstrated segment changes, both simulated from the
recorded start environment), each hidden and known. Everything is sorted and seeded: two runs
give the same report.
"""

from __future__ import annotations

import math
import sys
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, replace
from typing import Any

from envlex.evaluation.metrics import jaccard
from envlex.evaluation.protocol_setup import (
    bar,
    dev_setup,
    protocol_config,
    protocol_meta,
    protocol_reranker,
    synonym_score,
)
from envlex.language.compounds import compound_descriptions
from envlex.language.lexical import verb_key
from envlex.model.components import Components, InferenceConfig
from envlex.model.envlex_parts import EnvlexParts
from envlex.model.execute import first_satisfiable
from envlex.model.features import FeatureStats
from envlex.model.inference import candidates, recent_objects
from envlex.model.ranker import Reranker, SparseRanker
from envlex.model.ranker_train import unseen_rankers
from envlex.model.stats import hide_verb, instances_from_examples
from envlex.semantics.lexicon import Lexicon, training_instances
from envlex.semantics.logical_form import LogicalForm, changed_postcondition, format_postcondition
from envlex.workers import ordered_map
from envlex.world.action import Action
from envlex.world.environment import Environment, Literal
from envlex.world.instruction import Clause

#: A verb is hidden when it has at least this many aligned clauses in the fit part.
MIN_CLAUSES = 8

#: The paper's sense of "mapped": Jaccard with the demonstrated postcondition at least this.
MAPPED_JACCARD = 0.5


# --------------------------------------------------------------------------- hiding a verb


def protocol_verbs(fit_examples: Sequence[Any], min_clauses: int = MIN_CLAUSES) -> tuple[str, ...]:
    """The verb keys with at least ``min_clauses`` aligned clauses in ``fit_examples``, sorted."""
    counts = Counter(t.verb for t in training_instances(list(fit_examples)))
    return tuple(sorted(v for v, n in counts.items() if n >= min_clauses))


# --------------------------------------------------------------------------- clauses


@dataclass(frozen=True)
class VerbCase:
    """One development clause to predict, with what the demonstration tells about it."""

    example: int
    index: int
    verb: str
    clause: Clause
    prev_clause: Clause | None
    before: Environment
    actions: tuple[Action, ...]
    gold: frozenset[Literal]
    prev_form: LogicalForm | None
    recent: tuple[str, ...]


def verb_cases(examples: Iterable[Any], verbs: Iterable[str], recent: int = 40) -> list[VerbCase]:
    """The aligned clauses with a change of ``examples`` whose verb is one of ``verbs``, in
    (verb, example, clause) order."""
    from envlex.model.tuning import gold_form

    wanted = set(verbs)
    out = []
    for ex in examples:
        prev_form = None
        for i, cc in enumerate(ex.clauses):
            before, actions, after = ex.segment(i)
            gold = changed_postcondition(before.atoms, after.atoms)
            if not actions or not gold:
                continue
            verb = verb_key(cc.clause.verb)
            if verb in wanted:
                out.append(
                    VerbCase(
                        ex.id,
                        i,
                        verb,
                        cc.clause,
                        ex.clauses[i - 1].clause if i else None,
                        before,
                        tuple(actions),
                        gold,
                        prev_form,
                        recent_objects(ex.demo.actions[: cc.start], recent),
                    )
                )
            prev_form = gold_form(verb, gold)
    return sorted(out, key=lambda c: (c.verb, c.example, c.index))


# --------------------------------------------------------------------------- predicting


@dataclass(frozen=True)
class Outcome:
    """The prediction of one clause, with its scores."""

    postcondition: str
    source: str
    jaccard: float
    exact: bool
    end: float
    actions: int
    best_jaccard: float = 0.0  # the closest candidate's: what a perfect ranking could pick
    candidates: int = 0

    @property
    def mapped(self) -> bool:
        return self.jaccard >= MAPPED_JACCARD


def predict_case(
    case: VerbCase,
    lexicon: Any,
    stats: FeatureStats,
    weights: Any,
    comp: Components,
    cfg: InferenceConfig,
) -> Outcome:
    """Rank the clause's candidates, plan the first satisfiable one and score it."""
    ranked, *_ = candidates(
        case.clause,
        case.prev_clause,
        case.before,
        case.prev_form,
        lexicon,
        stats,
        weights,
        comp,
        cfg,
        case.recent,
    )
    chosen, done = first_satisfiable(ranked, case.before, comp, cfg)
    best = max((jaccard(c.form.postcondition, case.gold) for c in ranked), default=0.0)
    post = chosen.form.postcondition if chosen is not None else frozenset()
    demo_after = comp.simulator.run(case.before, case.actions).env
    end = jaccard(case.before.changed(done.env), case.before.changed(demo_after))
    return Outcome(
        format_postcondition(post) if chosen is not None else "",
        chosen.source if chosen is not None else "",
        jaccard(post, case.gold),
        post == case.gold,
        end,
        len(done.actions),
        best,
        len(ranked),
    )


# --------------------------------------------------------------------------- report


@dataclass(frozen=True)
class CaseResult:
    """One clause: predicted with its verb hidden and with it known."""

    case: VerbCase
    hidden: Outcome
    known: Outcome


@dataclass
class NewVerbReport:
    """Per-verb and overall figures of the protocol."""

    verbs: tuple[str, ...]
    results: list[CaseResult] = field(default_factory=list)
    meta: dict[str, Any] = field(default_factory=dict)

    def _figures(self, rows: Sequence[CaseResult]) -> dict[str, Any]:
        n = len(rows)

        def mean(xs: Iterable[float]) -> float:
            return round(math.fsum(xs) / n, 3) if n else 0.0

        out: dict[str, Any] = {"clauses": n}
        for side in ("hidden", "known"):
            outs = [getattr(r, side) for r in rows]
            out[side] = {
                "mapped": mean(float(o.mapped) for o in outs),
                "exact": mean(float(o.exact) for o in outs),
                "jaccard": mean(o.jaccard for o in outs),
                "end": mean(o.end for o in outs),
                # the ceiling of ranking: a candidate with Jaccard >= 0.5 was in the list
                "pool_mapped": mean(float(o.best_jaccard >= MAPPED_JACCARD) for o in outs),
                "sources": dict(sorted(Counter(o.source or "none" for o in outs).items())),
            }
        return out

    def per_verb(self) -> dict[str, dict[str, Any]]:
        return {v: self._figures([r for r in self.results if r.case.verb == v]) for v in self.verbs}

    def overall(self) -> dict[str, Any]:
        out = self._figures(self.results)
        known_end = out["known"]["end"]
        out["end_ratio"] = round(out["hidden"]["end"] / known_end, 3) if known_end else 0.0
        return out

    def to_json(self) -> dict[str, Any]:
        return {
            "overall": self.overall(),
            "per_verb": self.per_verb(),
            "clauses": [
                {
                    "example": r.case.example,
                    "clause": r.case.index,
                    "verb": r.case.verb,
                    "text": str(r.case.clause),
                    "demonstrated": format_postcondition(r.case.gold),
                    "hidden": asdict(r.hidden),
                    "known": asdict(r.known),
                }
                for r in self.results
            ],
            "meta": self.meta,
        }


def run_protocol(
    cases: Sequence[VerbCase],
    verbs: Sequence[str],
    lexicon: Lexicon,
    stats: FeatureStats,
    weights: Any,
    comp: Components,
    cfg: InferenceConfig,
    fit_examples: Sequence[Any],
    progress: Callable[[Iterable[Any], int], Iterable[Any]] | None = None,
    backoff: bool = False,
    backoff_penalty: float = 0.0,
    jobs: int = 1,
    rerank: Reranker | None = None,
    unseen: Mapping[str, SparseRanker] | None = None,
    synonyms: float | None = None,
) -> NewVerbReport:
    """Predict every case with its verb hidden and known (``progress(results, n)`` wraps the
    results as they come).

    ``backoff``: the hidden verb also gets the entries of its nearest known verbs (the envlex
    system's verb back-off, :class:`~envlex.semantics.backoff.VerbBackoff` over the lexicon
    without it). ``rerank``: candidates are ordered by the envlex system's sparse ranker and
    choice (:class:`~envlex.model.ranker.Reranker`), on the hidden side with every indicator
    naming the hidden verb set to 0 (:meth:`SparseRanker.without_verb`) and the unseen-verb
    ranker ``unseen[verb]`` when given (one fit without the verb's clauses,
    :func:`unseen_rankers`). ``synonyms``: the hidden verb is read as its known WordNet
    synonym of at least that score, if any (:class:`~envlex.semantics.synonyms.SynonymReading`).
    ``jobs > 1`` shares the cases among that many forked processes; the report is the same
    as with one (cases are independent: the lexicon does not grow here)."""
    from envlex.semantics.backoff import BackoffEntries, VerbBackoff
    from envlex.semantics.synonyms import SynonymReading

    cfg = replace(cfg, grow=False)
    posts = instances_from_examples(fit_examples)  # once, for every hidden verb
    hidden = {v: hide_verb(lexicon, stats, fit_examples, v, posts) for v in verbs}
    comps = {
        v: replace(comp, extra_entries=BackoffEntries(VerbBackoff(lex), backoff_penalty))
        if backoff
        else comp
        for v, (lex, _) in hidden.items()
    }
    if rerank is not None:
        proto = rerank

        def hiding(v: str) -> Reranker:
            out = proto.ranker.without_verb(v)
            out = replace(out, unseen=unseen[v]) if unseen is not None else out
            return replace(proto, ranker=out)

        comps = {v: replace(c, rerank=hiding(v)) for v, c in comps.items()}
        comp = replace(comp, rerank=proto)
    report = NewVerbReport(tuple(verbs))
    readings = (
        {v: SynonymReading(lex, synonyms) for v, (lex, _) in hidden.items()}
        if synonyms is not None
        else {}
    )
    _WORK.update(
        readings=readings,
        cases=cases,
        hidden=hidden,
        comps=comps,
        lexicon=lexicon,
        stats=stats,
        weights=weights,
        comp=comp,
        cfg=cfg,
    )
    try:
        # answers come in case order, so the report does not depend on jobs
        done: Iterable[CaseResult] = ordered_map(_predict_both, range(len(cases)), jobs)
        report.results.extend(progress(done, len(cases)) if progress else done)
    finally:
        _WORK.clear()
    return report


#: What :func:`_predict_both` reads (set before forking, inherited by the workers).
_WORK: dict[str, Any] = {}


def _predict_both(k: int) -> CaseResult:
    """Case ``k`` predicted with its verb hidden and with it known."""
    w = _WORK
    case: VerbCase = w["cases"][k]
    lex_h, st_h = w["hidden"][case.verb]
    reading = w["readings"].get(case.verb)
    seen = replace(case, clause=reading(case.clause, case.before)) if reading else case
    return CaseResult(
        case,
        predict_case(seen, lex_h, st_h, w["weights"], w["comps"][case.verb], w["cfg"]),
        predict_case(case, w["lexicon"], w["stats"], w["weights"], w["comp"], w["cfg"]),
    )


def new_verb_report(
    corpus: Any,
    config: dict[str, Any],
    comp_factory: Callable[[Any], Components],
    *,
    cache_dir: str | None = None,
    min_clauses: int = MIN_CLAUSES,
    variant_weights: str = "full",
    progress: bool = False,
    backoff: bool = False,
    backoff_penalty: float = 0.0,
    jobs: int = 1,
    ranker: bool = False,
    parts: EnvlexParts | None = None,
) -> NewVerbReport:
    """The protocol on ``corpus``'s dev split (training texts only), with the dev model;
    with ``ranker``, the envlex system's ranking, choice (:func:`protocol_reranker`), reading
    of "the bag of chips" as one description and of a new verb as its synonym, as ``parts``
    (default: ``config``'s ``[envlex]`` table) switch them."""
    if parts is None:
        parts = EnvlexParts.from_config(config.get("envlex"))
    d = dev_setup(corpus, config, comp_factory, cache_dir, progress, ranker, variant_weights)
    model, comp, cfg, seed, fit, dev, weights = d
    fit_examples = corpus.examples(fit)
    verbs = protocol_verbs(fit_examples, min_clauses)
    cases = verb_cases(corpus.examples(dev), verbs, cfg.recent)
    if ranker and parts.compounds:
        cases = [compounded(c) for c in cases]
    unseen = None
    if ranker and model.ranker is not None and model.ranker.unseen is not None:
        unseen = unseen_rankers(model, fit_examples, verbs, comp, cfg, jobs, progress)
    rerank = protocol_reranker(model.ranker, parts) if ranker and model.ranker else None
    cfg = protocol_config(cfg, parts, ranker)  # as the system
    report = run_protocol(
        cases,
        verbs,
        model.lexicon,
        model.stats,
        weights,
        comp,
        cfg,
        fit_examples,
        bar if progress and sys.stderr.isatty() else None,
        backoff=backoff,
        backoff_penalty=backoff_penalty,
        jobs=jobs,
        rerank=rerank,
        unseen=unseen,
        synonyms=synonym_score(parts, ranker),
    )
    report.meta.update(
        min_clauses=min_clauses,
        backoff_penalty=backoff_penalty,
        unseen_ranker=unseen is not None,
        **protocol_meta(
            seed=seed, fit=fit, dev=dev, weights=variant_weights, backoff=backoff,
            ranker=ranker, rerank=rerank, parts=parts, verbs=verbs,
            clause_verbs=(c.verb for c in cases),
        ),
    )  # fmt: skip
    return report


def compounded(case: VerbCase) -> VerbCase:
    """``case`` with "the bag of chips" read as one description (the envlex part)."""
    prev = case.prev_clause
    return replace(
        case,
        clause=compound_descriptions(case.clause, case.before),
        prev_clause=compound_descriptions(prev, case.before) if prev is not None else None,
    )
