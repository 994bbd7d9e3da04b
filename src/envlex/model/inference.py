"""Inference (Section 8): clause by clause, candidates ranked by φ·θ, planner in rank order.

For each clause c_i in environment e_i the candidates are the instantiations of every lexicon
entry of the clause's verb and the forms of the environment-driven search (either source can
be switched off). They are ranked by φ·θ; the planner is called in that order until a
candidate's postcondition is satisfiable (at most ``max_planner_calls`` calls per clause and
partial sequence); the simulator runs the plan and gives e_{i+1}. With ``beam`` > 1 the best
``beam`` partial sequences (by summed score) are kept, each extended by up to ``beam``
satisfiable forms; ``beam = 1`` is the paper's "keep the best satisfiable form". A clause
without a satisfiable candidate adds no action and the next clause continues from e_i.

After a text, every test-time entry (from the search) used by the chosen sequence joins the
lexicon, anchored to the objects it was grounded to, so later texts can reuse it.

Planner, simulator, grounder, and the semantics' ``instantiate``/``search`` functions are all
injected (:class:`Components`), so tests run with fast fakes.
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from envlex.language.conditions import skip_reason
from envlex.model.candidate_memo import Ident
from envlex.model.components import (
    Components,
    Found,
    InferenceConfig,
    clause_context,
    verb_of,
)
from envlex.model.features import (
    described_objects,
    env_mask,
    features,
    grounding,
    objects_described,
    reanchored,
)
from envlex.model.recency import mentioned_last, recent_objects
from envlex.model.scored import Scored, clause_trace, planner_outcome, rank_order
from envlex.model.stats import FeatureStats
from envlex.planning.solve import time_left
from envlex.protocols import Lexicon
from envlex.semantics.burners import StoveView, instantiating
from envlex.semantics.instantiate import ValidMemo
from envlex.semantics.logical_form import LexicalEntry, LogicalForm, Postcondition
from envlex.semantics.plausibility import TRIMMED, trimmed
from envlex.semantics.search import canonical_form, referred_objects
from envlex.world.action import Action
from envlex.world.environment import Environment
from envlex.world.instruction import Clause, ClauseTrace, TextInput, TextPrediction


def candidates(
    clause: Clause,
    prev_clause: Clause | None,
    env: Environment,
    prev_form: LogicalForm | None,
    lexicon: Lexicon,
    stats: FeatureStats,
    weights: np.ndarray,
    comp: Components,
    cfg: InferenceConfig,
    recent: Sequence[str] = (),
) -> tuple[list[Scored], int, int, tuple[str | None, ...]]:
    """Ranked, de-duplicated candidates of one clause: ``(ranked, explored, approximated,
    grounding)``, the last each description's object (argmax ρ; None when no object has any
    evidence), which the clause's trace reports.

    ``recent`` lists the objects touched by the actions so far, oldest first (for anaphora).

    Candidates with the same ground postcondition merge (the higher score is kept).
    ``comp.candidate_memo`` (shared by systems of one model) keeps them before ``comp.rerank``.
    """
    entries = tuple(lexicon.entries(verb_of(clause)))
    memo, key = comp.candidate_memo, None
    found = None
    if memo is not None:
        extra = comp.extra_entries if not entries[: cfg.max_entries] else None
        helpers = (extra, stats, comp.grounder, comp.grounding_context, comp.instantiate)
        key = (clause, prev_clause, env, prev_form, tuple(recent), entries, weights.tobytes(),
               cfg, *map(Ident, (*helpers, comp.search)))  # fmt: skip
        found = memo.get(key)
    if found is None:
        found = _candidates(clause, prev_clause, env, prev_form, list(entries), stats, weights,
                            comp, cfg, recent)  # fmt: skip
        if memo is not None:
            memo.put(key, found)
    kept, explored, approximated, ground = found
    ranked = list(kept)
    if comp.rerank is not None:
        ranked = comp.rerank(clause, prev_clause, env, ranked, objects_described(ground))
    return ranked, explored, approximated, ground


def _candidates(
    clause: Clause,
    prev_clause: Clause | None,
    env: Environment,
    prev_form: LogicalForm | None,
    entries: Sequence[LexicalEntry],
    stats: FeatureStats,
    weights: np.ndarray,
    comp: Components,
    cfg: InferenceConfig,
    recent: Sequence[str],
) -> Found:
    verb = verb_of(clause)
    cc = clause_context(clause, env, comp, recent, cfg.anaphora_switches)
    gctx = cc.gctx
    states = stats.states or None

    cache: dict[tuple[LogicalForm | Postcondition, str], np.ndarray] = {}

    def feats(lf: LogicalForm, source: str) -> np.ndarray:
        # An unanchored form's φ is a function of its postcondition, not of how its variables
        # are numbered: the search scores quick forms and returns canonical ones, which
        # share the vector this way instead of being scored twice.
        key = (lf if lf.entry.anchoring else lf.postcondition, source)
        found = cache.get(key)
        if found is None:
            found = cache[key] = features(lf, cc, stats, prev_form, source)
        return found

    # The mappings (instantiation) are chosen without the environment features, as the
    # tuning candidates are (the prior weights have none): with them the mapping can prefer
    # objects whose literals happen to be false over the described ones, a kind of candidate
    # the CRF never saw. The search (below) and the ranking use all of θ.
    gen_weights = weights * env_mask()

    base: dict[tuple[str, Postcondition, tuple[tuple[str, str], ...]], np.ndarray] = {}

    def scorer(source: str) -> Callable[[LogicalForm], float]:
        def score(lf: LogicalForm) -> float:
            # gen_weights are 0 at the environment features: they need not be computed for
            # the many mappings scored here, only for the forms kept (``feats``, below).
            # Entries sharing a body share a mapping's features but the anchor's.
            key = (source, lf.entry.body, lf.mapping)
            vec = base.get(key)
            if vec is None:
                vec = base[key] = features(lf, cc, stats, prev_form, source, with_env=False)
            else:
                vec = reanchored(vec, lf, cc, stats)
            return float(vec @ gen_weights)

        return score

    def search_scorer(lf: LogicalForm) -> float:
        return float(feats(lf, "search") @ weights)

    pool: list[tuple[LogicalForm, str, float]] = []
    explored = approximated = 0

    @functools.cache  # once per clause: trimming and the re-ranking share it
    def described() -> dict[str, str]:
        return described_objects(cc)

    @functools.cache  # once per clause, not per borrowed entry
    def kept_objects() -> Iterable[str]:
        if cfg.backoff_trim == "referred":
            expand = cfg.search_expand and not entries
            return referred_objects(clause, prev_clause, env, comp.grounder, gctx, expand)
        return described().keys()

    if cfg.use_lexicon:
        inst = comp.instantiate
        if cfg.follow_burners and inst is not None:  # a turn-off entry's burner moves first
            inst = instantiating(inst, recent)
        score_lex = scorer("lexicon")
        shared: ValidMemo = {}  # valid mappings per body, for this clause's environment
        own = [(e, "lexicon", 0.0) for e in entries[: cfg.max_entries]]
        if not own and comp.extra_entries is not None:
            own = [(e, "backoff", off) for e, off in comp.extra_entries(clause)]
        for entry, source, offset in own:
            res = inst(  # type: ignore[misc]
                entry,
                clause,
                env,
                comp.grounder,
                score_lex,
                top_k=cfg.domain_top_k,
                exact_limit=cfg.exact_limit,
                keep=cfg.keep_per_entry,
                ctx=gctx,
                states=states,
                shared=shared,
            )
            explored += int(res.explored)
            approximated += int(bool(res.approximated))
            forms = res.forms
            if source == "backoff" and cfg.backoff_trim:
                forms = trimmed(forms, kept_objects(), env)
            pool.extend((lf, source, offset) for lf in forms)
            if source == "lexicon" and cfg.lexicon_trim:
                whole = {lf.postcondition for lf in forms}
                cut = trimmed(forms, described().keys(), env)
                pool.extend((lf, TRIMMED, offset) for lf in cut if lf.postcondition not in whole)
    if cfg.use_search:
        res = comp.search(  # type: ignore[misc]
            clause,
            prev_clause,
            env,
            comp.grounder,
            # every search literal is false in e_i, so the environment features cannot prefer
            # objects that merely happen to be changeable: the search is scored with all of θ
            search_scorer,
            verb,
            beam=cfg.search_beam,
            max_rounds=cfg.search_rounds,
            max_candidates=cfg.search_max_candidates,
            ctx=gctx,
            states=states,
            expand=cfg.search_expand and not entries,
            named=cfg.search_named,
            canonical=False,  # numbered canonically when chosen (infer): most are not
        )
        explored += int(res.explored)
        pool.extend((lf, "search", 0.0) for lf in res.forms)
    if cfg.follow_burners:
        stove = StoveView.of(env, recent, described())  # read once for every form
        pool = [(stove.form(lf), s, o) for lf, s, o in pool]
    best: dict[frozenset, Scored] = {}
    for lf, source, offset in pool:
        vec = feats(lf, source)
        s = Scored(lf, source, float(vec @ weights) + offset, vec)
        key = lf.postcondition
        if key not in best or s.score > best[key].score:
            best[key] = s
    ranked = tuple(sorted(best.values(), key=rank_order))
    return ranked, explored, approximated, grounding(cc)


@dataclass(frozen=True)
class _State:
    """A partial sequence of the beam."""

    score: float
    env: Environment
    actions: tuple[Action, ...]
    traces: tuple[ClauseTrace, ...]
    chosen: tuple[tuple[int, Scored], ...]  # (clause index, form) of satisfied clauses
    prev_form: LogicalForm | None
    recent: tuple[str, ...]
    branches: tuple[bool, ...] = ()  # decisions of the branches the last clause lay in


def infer(
    inp: TextInput,
    lexicon: Lexicon,
    stats: FeatureStats,
    weights: np.ndarray,
    comp: Components,
    cfg: InferenceConfig = InferenceConfig(),
) -> TextPrediction:
    """Carry out one text; grows ``lexicon`` (in place) when ``cfg.grow``."""
    beam = max(1, cfg.beam)
    states = [_State(0.0, inp.initial, (), (), (), None, ())]
    prev_clause: Clause | None = None
    for i, clause in enumerate(inp.clauses):
        known = bool(lexicon.entries(verb_of(clause)))
        nxt: list[_State] = []
        acted = False
        left = time_left()
        if left is not None and left <= 0:  # the run's time limit: the rest get no actions
            out = {"status": "timeout", "message": "the run's time limit was reached"}
            for st in states:
                tr = clause_trace(clause, None, (), 0, 0, 0, (), weights, known)
                tr.extra["planner_outcomes"] = [out]
                nxt.append(replace(st, traces=st.traces + (tr,)))
            states = nxt
            prev_clause = clause
            continue
        for st in states:
            why, branches = skip_reason(clause, st.env, st.branches)
            why = why or (comp.skip(clause, st.env, st.recent) if comp.skip is not None else "")
            st = replace(st, branches=branches)
            if why:  # negated, or its branch is not taken: no actions, no choice
                tr = clause_trace(clause, None, (), 0, 0, 0, (), weights, known)
                tr.extra["skipped"] = why
                nxt.append(replace(st, traces=st.traces + (tr,)))
                continue
            acted = True
            ranked, explored, approx, ground = candidates(
                clause, prev_clause, st.env, st.prev_form, lexicon, stats, weights, comp, cfg,
                st.recent,
            )  # fmt: skip
            calls, found = 0, 0
            outcomes: list[dict[str, str]] = []  # every planner answer, for the report
            for cand in ranked:
                if calls >= cfg.max_planner_calls or found >= beam:
                    break
                calls += 1
                if comp.execute is not None:
                    sol = comp.execute(st.env, cand.form)
                elif comp.solve is None:
                    raise ValueError("inference needs a planner (Components.planner)")
                else:
                    sol = comp.solve(st.env, cand.form.postcondition)
                outcomes.append(planner_outcome(sol))
                if sol.status != comp.solved or sol.verified is False:
                    continue  # a plan the simulator refutes is no plan
                found += 1
                if cand.source == "search":  # the entry it becomes, as the search numbers it
                    cand = replace(
                        cand, form=canonical_form(cand.form.entry.verb, cand.form.postcondition)
                    )
                acts = tuple(sol.actions)
                run = comp.simulator.run(st.env, acts)
                recent = recent_objects(st.actions + acts, cfg.recent)
                if cfg.mention_recency:
                    recent = mentioned_last(recent, cand.form, ground, cfg.recent)
                tr = clause_trace(
                    clause, cand, acts, calls, explored, approx, ranked, weights, known
                )
                tr.extra["planner_outcomes"] = list(outcomes)
                tr.extra["grounding"] = list(ground)
                if comp.execute is not None and sol.message:
                    tr.extra["how"] = sol.message  # e.g. "actions realized from training ..."
                nxt.append(
                    _State(
                        st.score + cand.score,
                        run.env,
                        st.actions + acts,
                        st.traces + (tr,),
                        st.chosen + ((i, cand),),
                        cand.form,
                        recent,
                        branches,
                    )
                )
            if not found:  # no satisfiable candidate: no actions, the next clause continues
                tr = clause_trace(clause, None, (), calls, explored, approx, ranked, weights,
                                  known)  # fmt: skip
                tr.extra["planner_outcomes"] = outcomes
                tr.extra["grounding"] = list(ground)
                nxt.append(replace(st, traces=st.traces + (tr,)))
        nxt.sort(key=lambda s: -s.score)
        states = nxt[:beam]
        if acted:  # a clause no sequence carried out is no previous clause for the next
            prev_clause = clause
    best = states[0]
    if cfg.grow:
        grow_lexicon(lexicon, inp, best.chosen)
    return TextPrediction(best.actions, best.traces)


def grow_lexicon(
    lexicon: Lexicon, inp: TextInput, chosen: Sequence[tuple[int, Scored]]
) -> list[LexicalEntry]:
    """Add the search-born entries of the chosen sequence, anchored to their grounding objects."""
    added = []
    for i, sc in chosen:
        if sc.source != "search":
            continue
        entry = LexicalEntry(
            verb_of(inp.clauses[i]),
            sc.form.entry.body,
            tuple(sorted(sc.form.mapping)),
            source="search",
            origin=f"test {inp.id}#{i}",
        )
        lexicon.add(entry)
        added.append(entry)
    return added
