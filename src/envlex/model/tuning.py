"""Tuning data for the CRF: candidates of each tuning clause, the gold ones marked.

Gold z for a tuning clause is extracted from its demonstration: the changed postcondition
of its aligned segment, generalized into an entry whose mapping names the demonstrated
objects. Its candidates are those inference would see (lexicon instantiations and search
forms) generated with a fixed *candidate-generation prior* (``PRIOR_WEIGHTS``, since θ is
still 0 then); every candidate grounding to the demonstrated postcondition counts as gold, and
when none does the gold form itself joins the candidates (:func:`build_instances`).
"""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from envlex.language.grounding import GroundingContext
from envlex.model import crf
from envlex.model.components import Components, InferenceConfig
from envlex.model.features import INDEX, N_FEATURES, ClauseContext, FeatureStats, features
from envlex.model.inference import candidates, recent_objects
from envlex.model.scored import Scored
from envlex.protocols import Lexicon
from envlex.semantics.logical_form import LogicalForm
from envlex.workers import ordered_map
from envlex.world.environment import Literal
from envlex.world.veil import Example

#: Exponent of the Jaccard index in the soft target of ``gold = "soft"``.
SOFT_POWER = 2.0


#: Weights used to rank candidates while θ is not learned yet (only for the tuning split).
PRIOR_WEIGHTS: dict[str, float] = {
    "obj_precision": 1.0,
    "obj_recall": 1.0,
    "p_atom_abs_verb": 1.0,
    "p_pair_abs_verb": 1.0,
    "anchor_similarity": 1.0,
    "relation_consistency": 1.0,
}


def prior_weights() -> np.ndarray:
    w = np.zeros(N_FEATURES)
    for k, v in PRIOR_WEIGHTS.items():
        w[INDEX[k]] = v
    return w


# --------------------------------------------------------------------------- tuning data


def gold_form(verb: str, post: frozenset[Literal]) -> LogicalForm:
    """The gold logical form of a demonstrated postcondition (unanchored, mapped to its objects)."""
    return LogicalForm.from_postcondition(verb, post, anchored=False, source="search")


@dataclass(frozen=True)
class TuningClause:
    """One tuning clause with its candidates (the gold ones marked) before featurization."""

    example_id: int
    index: int
    cands: tuple[Scored, ...]
    gold: tuple[bool, ...]
    gold_added: bool


def build_instances(
    tune_examples: Sequence[Example],
    lexicon: Lexicon,
    stats: FeatureStats,
    comp: Components,
    cfg: InferenceConfig,
    progress: bool = False,
    gold: str = "exact",
    jobs: int = 1,
    hidden_stats: Callable[[str], FeatureStats] | None = None,
) -> tuple[list[crf.PLInstance], dict[str, Any]]:
    """Pseudolikelihood instances of the tuning split, and counts describing them.

    ``gold="exact"``: the gold z is the demonstrated postcondition (joining the candidates
    when none of them grounds to it). ``gold="closest"``: when no candidate is exact, the
    candidates with the highest Jaccard index against the demonstration (if above 0) are gold.
    ``gold="outcome"``: the closest candidates are planned and the one whose simulated
    outcome is closest to the demonstrated segment's is gold (:func:`outcome_gold`).

    With ``jobs > 1`` the texts are shared among that many forked processes; the result is
    the same as with one (texts are merged in their order).

    ``hidden_stats(verb) -> FeatureStats`` (statistics counted without ``verb``), when given,
    adds for every clause whose verb has lexicon entries a second instance as if the verb
    were new: no entry of it, those statistics (so the CRF also learns to rank the search's
    forms for unseen verbs, which it otherwise sees little of).
    """
    examples = list(tune_examples)
    info: dict[str, Any] = {k: 0 for k in _COUNTS}
    info["groups"] = []
    _BUILD.update(
        lexicon=lexicon, stats=stats, comp=comp, cfg=cfg, gold=gold, hidden_stats=hidden_stats
    )
    try:
        done = ordered_map(_text_instances, examples, jobs)
        parts = list(progress_bar(done, len(examples), progress))
    finally:
        _BUILD.clear()
    out: list[crf.PLInstance] = []
    for ex, (insts, counts) in zip(examples, parts, strict=True):
        out.extend(insts)
        for k, v in counts.items():
            info[k] += v
        info["groups"].extend([ex.id] * len(insts))
    return out, info


def train_jobs() -> int:
    """Processes that build the tuning instances: two when the machine has two CPUs (training
    runs before any system, so the second CPU is idle), else one."""
    from envlex.workers import default_jobs

    return default_jobs()


#: What the workers of :func:`build_instances` need (set before forking, inherited).
_BUILD: dict[str, Any] = {}


def progress_bar(
    items: Iterator[Any], total: int, enabled: bool, desc: str = "tuning candidates"
) -> Iterable[Any]:
    """``items`` with a progress bar on a terminal's standard error when ``enabled``."""
    if not enabled or not sys.stderr.isatty():
        return items
    from tqdm import tqdm

    return tqdm(items, total=total, desc=desc, file=sys.stderr, leave=False)


def _text_instances(ex: Example) -> tuple[list[crf.PLInstance], dict[str, float]]:
    """The instances of one tuning text and its counts (see :func:`build_instances`)."""
    from envlex.language.lexical import verb_key
    from envlex.semantics.lexicon import Lexicon as CountedLexicon
    from envlex.semantics.lexicon import training_instances

    lexicon, stats, comp = _BUILD["lexicon"], _BUILD["stats"], _BUILD["comp"]
    cfg, gold = _BUILD["cfg"], _BUILD["gold"]
    out: list[crf.PLInstance] = []
    info: dict[str, float] = {k: 0 for k in _COUNTS}
    seq = [t for t in training_instances([ex]) if t.postcondition]
    golds = [gold_form(t.verb, t.postcondition) for t in seq]
    recents = [
        recent_objects(ex.demo.actions[: ex.clauses[t.clause_index].start], cfg.recent) for t in seq
    ]
    ctxs = [
        ClauseContext(t.clause, t.before, comp.grounder, _gctx(comp, r), verb_key(t.clause.verb))
        for t, r in zip(seq, recents, strict=True)
    ]
    hidden_stats = _BUILD.get("hidden_stats")
    for i, t in enumerate(seq):
        versions = [(lexicon, stats, False)]
        if hidden_stats is not None and lexicon.entries(t.verb):
            # the same clause as if its verb were new: no entry of it (inference only reads
            # the entries of the clause's verb), statistics counted without it
            versions.append((CountedLexicon(), hidden_stats(t.verb), True))
        for lex, st, unseen in versions:
            out.append(
                _clause_instance(i, seq, golds, ctxs, recents, lex, st, comp, cfg, gold, info)
            )
            info["clauses"] += 1
            info["unseen_verb_clauses"] += unseen
    return out, info


#: The counts :func:`build_instances` reports.
_COUNTS: tuple[str, ...] = (
    "clauses",
    "gold_in_candidates",
    "candidates",
    "best_jaccard_sum",
    "outcome_gold",
    "unseen_verb_clauses",
)


def _clause_instance(
    i: int,
    seq: Sequence[Any],
    golds: Sequence[Any],
    ctxs: Sequence[ClauseContext],
    recents: Sequence[tuple[str, ...]],
    lexicon: Lexicon,
    stats: FeatureStats,
    comp: Components,
    cfg: InferenceConfig,
    gold: str,
    info: dict[str, float],
) -> crf.PLInstance:
    """The instance of tuning clause ``i`` of a text, given lexicon and statistics."""
    from envlex.world.outcome import jaccard

    t = seq[i]
    prev_gold = golds[i - 1] if i else None
    prev_clause = seq[i - 1].clause if i else None
    ranked, *_ = candidates(
        t.clause,
        prev_clause,
        t.before,
        prev_gold,
        lexicon,
        stats,
        prior_weights(),
        comp,
        cfg,
        recents[i],
    )
    forms = [(c.form, c.source) for c in ranked]
    quality = [jaccard(f.postcondition, t.postcondition) for f, _ in forms]
    best = max(quality, default=0.0)
    outcome = (
        outcome_gold(t, forms, quality, comp, cfg) if gold == "outcome" and best > 0.0 else None
    )
    if best == 1.0:
        info["gold_in_candidates"] += 1
    if outcome is not None:
        info["outcome_gold"] += 1
        gold_mask = outcome
    elif best == 1.0:
        gold_mask = [q == 1.0 for q in quality]
    elif gold in ("closest", "outcome") and best > 0.0:
        # the candidates nearest the demonstration stand in for it
        gold_mask = [q == best for q in quality]
    else:
        forms.append((golds[i], "search"))
        quality.append(1.0)
        gold_mask = [False] * (len(forms) - 1) + [True]
    info["best_jaccard_sum"] += best
    info["candidates"] += len(forms)
    rows = []
    for f, source in forms:
        vec = features(f, ctxs[i], stats, prev_gold, source)
        if i + 1 < len(seq):  # the next clause's features see this candidate as z_{i-1}
            vec = vec + features(golds[i + 1], ctxs[i + 1], stats, f, "search")
        rows.append(vec)
    qa = np.asarray(quality)
    return crf.PLInstance(
        np.vstack(rows),
        np.asarray(gold_mask, dtype=bool),
        qa,
        np.asarray([k < len(ranked) for k in range(len(forms))]),
        # soft target (gold="soft"): every candidate in proportion to its
        # Jaccard with the demonstration, squared to favour the closest
        qa**SOFT_POWER if gold == "soft" else None,
    )


#: Candidates planned per tuning clause by ``gold = "outcome"`` (the closest by Jaccard).
OUTCOME_CANDIDATES = 3


def outcome_gold(
    inst: Any,
    forms: Sequence[tuple[Any, str]],
    quality: Sequence[float],
    comp: Components,
    cfg: InferenceConfig,
) -> list[bool] | None:
    """Gold mask of ``gold = "outcome"``: among the :data:`OUTCOME_CANDIDATES` candidates
    closest to the demonstrated postcondition, the ones whose *planned and simulated* outcome
    is closest to the demonstrated segment's (Jaccard of the atoms each changes, as END
    counts them; ties by postcondition Jaccard). What is scored is what inference would
    execute: the planner's plan, shaped as inference shapes it. ``None`` without a planner or
    when no such candidate can be planned.
    """
    from envlex.model.execute import shaped_plan
    from envlex.world.outcome import jaccard

    if comp.planner is None:
        return None
    order = sorted((k for k, q in enumerate(quality) if q > 0.0), key=lambda k: (-quality[k], k))[
        :OUTCOME_CANDIDATES
    ]
    demo = inst.before.changed(comp.simulator.run(inst.before, inst.actions).env)
    scored: dict[int, tuple[float, float]] = {}
    for k in order:
        done = shaped_plan(inst.before, forms[k][0].postcondition, comp, cfg)
        if done.solved:
            scored[k] = (jaccard(inst.before.changed(done.env), demo), quality[k])
    if not scored:
        return None
    top = max(scored.values())
    return [scored.get(k) == top for k in range(len(forms))]


def _gctx(comp: Components, recent: tuple[str, ...]) -> GroundingContext:
    make = comp.grounding_context or GroundingContext
    return make(recent=recent)

