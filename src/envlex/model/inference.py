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
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

import numpy as np

from envlex.errors import InputError
from envlex.language.conditions import skip_reason
from envlex.language.grounding import GroundingContext
from envlex.language.lexical import verb_key
from envlex.model.candidate_memo import CandidateMemo, Ident
from envlex.model.features import (
    ClauseContext,
    described_objects,
    env_mask,
    features,
    grounding,
    objects_described,
    reanchored,
)
from envlex.model.recency import mentioned_last, recent_objects, switchable
from envlex.model.scored import Scored, clause_trace, planner_outcome, rank_order
from envlex.model.stats import FeatureStats
from envlex.planning.planners import PlanStatus
from envlex.planning.solve import GoalSolver, PlanningConfig, Solution, time_left
from envlex.protocols import Grounder, Lexicon, Planner, Simulator
from envlex.semantics.burners import StoveView, instantiating
from envlex.semantics.instantiate import InstantiationResult, ValidMemo, instantiate
from envlex.semantics.logical_form import LexicalEntry, LogicalForm, Postcondition
from envlex.semantics.plausibility import TRIMMED, trimmed
from envlex.semantics.search import SearchResult, canonical_form, referred_objects, search
from envlex.world.action import Action
from envlex.world.environment import Environment, Literal
from envlex.world.instruction import Clause, ClauseTrace, TextInput, TextPrediction


@dataclass(frozen=True)
class InferenceConfig:
    """Switches and limits of inference (``[model]`` keys of the configuration)."""

    use_lexicon: bool = True
    use_search: bool = True
    grow: bool = True
    beam: int = 1
    max_planner_calls: int = 3
    keep_per_entry: int = 3  # best mappings kept per lexicon entry
    domain_top_k: int = 4  # objects per variable when instantiation must approximate
    # mappings enumerated exactly per entry; more: approximate (500 before; docs/speed.md)
    exact_limit: int = 50
    search_beam: int = 200
    search_rounds: int = 3
    search_max_candidates: int = 300  # conjunctions scored per search round (time budget)
    # the search of a verb without lexicon entries also refers to plural descriptions' other
    # objects, parts, hosts and supports (semantics.search.expand_objects; the envlex system's
    # when its ranker was trained so, not the paper's)
    search_expand: bool = False
    # any verb's search also refers to the places it names (semantics.search.verb_named)
    search_named: bool = False
    max_entries: int = 40  # most frequent lexicon entries instantiated per verb
    # a verb back-off form keeps only its literals about an object the clause describes
    # ("described", or true: argmax ρ per description) or that the search refers to
    # ("referred"); an entry borrowed whole also brings what its clause did to other objects
    backoff_trim: bool | str = False
    # a lexicon form also as a candidate "trimmed" to its literals about the described objects
    # (argmax ρ per description): an entry brings what its clause did to other objects too
    lexicon_trim: bool = False
    recent: int = 40  # action-object occurrences remembered for anaphora (oldest first)
    # after a clause, the objects its descriptions named (and its form involves) count as
    # the most recent, its first description's last: "grab a glass, fill it" means the glass
    # even when the chosen entry also grasped a plate after it
    mention_recency: bool = False
    anaphora_switches: bool = False  # "turn it on": a thing with a knob or button (recency.py)
    # a form's burner states follow the pot (semantics.burners; the envlex system's
    # [envlex] follow_burners, not the paper's)
    follow_burners: bool = False

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any] | None) -> InferenceConfig:
        """Read the ``[model]`` table (unknown keys, e.g. training ones, are ignored)."""
        cfg = cfg or {}
        moved = sorted(k for k in ("interleave_moves", "open_containers") if k in cfg)
        if moved:
            raise InputError(
                f"[model] {', '.join(moved)}: plan shaping is a planning step now; list the "
                'steps in [planning] shaping, e.g. ["interleave_moves", "open_containers"]'
            )
        known = {k: cfg[k] for k in cls.__dataclass_fields__ if k in cfg}
        if known.get("backoff_trim", False) not in (False, True, "described", "referred"):
            raise InputError('[model] backoff_trim must be false, true, "described" or "referred"')
        return cls(**known)


#: A clause's candidates before re-ranking: (ranked, explored, approximated, each
#: description's object).
Found = tuple[tuple[Scored, ...], int, int, tuple[str | None, ...]]
#: Plans a postcondition from an environment (a :class:`~envlex.planning.solve.GoalSolver`).
GoalSolve = Callable[[Environment, frozenset[Literal]], Solution]
#: Carries out a chosen logical form from an environment (e.g. realized from its entry's
#: demonstration); by default its postcondition is planned by ``Components.solve``.
FormExecute = Callable[[Environment, LogicalForm], Solution]
#: Extra lexical entries for a clause whose verb has none (verb back-off), each with an offset
#: added to the score of the forms instantiated from it (e.g. a penalty for a weak relation).
ExtraEntries = Callable[[Clause], Sequence[tuple[LexicalEntry, float]]]
#: Re-scores a clause's ranked candidates ``(clause, previous clause, e_i, ranked,
#: described)`` and returns them re-ranked (the envlex system's sparse ranker,
#: :mod:`envlex.model.ranker`); ``described`` is :func:`described_objects`'s answer.
Rerank = Callable[
    [Clause, Clause | None, Environment, list[Scored], Mapping[str, str]], list[Scored]
]
#: Why a clause is not carried out in e_i, after the objects ``recent`` (what an anaphor reads),
#: beyond what its text says (``""``: it is).
ClauseSkip = Callable[[Clause, Environment, Sequence[str]], str]


def clause_context(clause: Clause, env: Environment, comp: Components,  # fmt: skip
                   recent: Sequence[str] = (), switches: bool = False) -> ClauseContext:
    """The :class:`ClauseContext` of ``clause`` in ``env`` (``switches``: :func:`switchable`)."""
    gctx = comp.grounding_context(recent=tuple(recent))  # type: ignore[misc]
    if switches and (only := switchable(clause, env, recent)):
        gctx = replace(gctx, anaphor_objects=only)
    return ClauseContext(clause, env, comp.grounder, gctx, verb_of(clause))


@dataclass
class Components:
    """The collaborators of inference; defaults are the project's real modules.

    ``solve`` plans a candidate's postcondition; by default a
    :class:`~envlex.planning.solve.GoalSolver` over ``planner`` and ``simulator`` with the
    ``planning`` configuration (it stays ``None`` without a planner, as when training).
    ``execute``, when given, carries out a chosen form instead (realization from
    demonstrations); ``extra_entries``, when given, offers entries for a verb the lexicon
    lacks (verb back-off), instantiated like the verb's own with the source ``"backoff"``;
    ``rerank``, when given, orders the candidates instead of the 16 weights (which still
    choose the mappings and steer the search).
    """

    grounder: Grounder
    planner: Planner | None
    simulator: Simulator
    instantiate: Callable[..., InstantiationResult] | None = None
    search: Callable[..., SearchResult] | None = None
    solve: GoalSolve | None = None
    grounding_context: Callable[..., GroundingContext] | None = None
    solved: PlanStatus = PlanStatus.SOLVED  # the status meaning "a plan was found"
    planning: PlanningConfig = PlanningConfig(shaping=(), prune=False)
    execute: FormExecute | None = None
    extra_entries: ExtraEntries | None = None
    rerank: Rerank | None = None
    candidate_memo: CandidateMemo[Found] | None = None
    skip: ClauseSkip | None = None

    def __post_init__(self) -> None:
        if self.instantiate is None:
            self.instantiate = instantiate
        if self.search is None:
            self.search = search
        if self.solve is None and self.planner is not None:
            self.solve = GoalSolver(self.planner, self.simulator, self.planning)
        if self.grounding_context is None:
            self.grounding_context = GroundingContext


def verb_of(clause: Clause) -> str:
    """The lexicon key of the clause's verb."""
    return verb_key(clause.verb)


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
