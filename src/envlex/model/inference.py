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

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from envlex.evaluation.system import ClauseTrace, TextInput, TextPrediction
from envlex.language.clause import Clause
from envlex.model.features import ClauseContext, FeatureStats, describe, env_mask, features
from envlex.semantics.logical_form import LexicalEntry, LogicalForm, format_postcondition
from envlex.world.action import Action
from envlex.world.environment import ROBOT, Atom, Environment, Literal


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
    exact_limit: int = 500  # mappings enumerated exactly per entry; more: approximate
    search_beam: int = 200
    search_rounds: int = 3
    search_max_candidates: int = 300  # conjunctions scored per search round (time budget)
    max_entries: int = 40  # most frequent lexicon entries instantiated per verb
    recent: int = 40  # action-object occurrences remembered for anaphora (oldest first)
    # reorder each plan so that a moveto comes right before the action that needs it, as
    # demonstrations do (the planner tends to walk to every object first); kept only when the
    # reordered plan reaches the same environment
    interleave_moves: bool = True
    # open a closed container before grasping from it and close it after, as demonstrations
    # do (the domain lets the robot grasp through a closed door); kept only when the final
    # environment differs from the planner's in Near atoms at most
    open_containers: bool = True

    @classmethod
    def from_config(cls, cfg: dict[str, Any] | None) -> InferenceConfig:
        """Read the ``[model]`` table (unknown keys, e.g. training ones, are ignored)."""
        cfg = cfg or {}
        known = {k: cfg[k] for k in cls.__dataclass_fields__ if k in cfg}
        return cls(**known)


@dataclass(frozen=True)
class Scored:
    """A candidate with its source, score and features."""

    form: LogicalForm
    source: str  # "lexicon" or "search"
    score: float
    feats: np.ndarray = field(compare=False, repr=False)


@dataclass
class Components:
    """The collaborators of inference; defaults are the project's real modules."""

    grounder: Any
    planner: Any
    simulator: Any
    instantiate: Callable[..., Any] | None = None
    search: Callable[..., Any] | None = None
    solve: Callable[..., Any] | None = None
    grounding_context: Callable[..., Any] | None = None
    solved: Any = None  # the status value meaning "a plan was found"

    def __post_init__(self) -> None:
        if self.instantiate is None:
            from envlex.semantics.instantiate import instantiate

            self.instantiate = instantiate
        if self.search is None:
            from envlex.semantics.search import search

            self.search = search
        if self.solve is None:
            from envlex.planning.solve import solve_goal

            self.solve = solve_goal
        if self.solved is None:
            from envlex.planning.solve import PlanStatus

            self.solved = PlanStatus.SOLVED
        if self.grounding_context is None:
            from envlex.language.grounding import GroundingContext

            self.grounding_context = GroundingContext


def verb_of(clause: Clause) -> str:
    """The lexicon key of the clause's verb."""
    from envlex.semantics.lexicon import verb_key

    return verb_key(clause.verb)


def candidates(
    clause: Clause,
    prev_clause: Clause | None,
    env: Environment,
    prev_form: LogicalForm | None,
    lexicon: Any,
    stats: FeatureStats,
    weights: np.ndarray,
    comp: Components,
    cfg: InferenceConfig,
    recent: Sequence[str] = (),
) -> tuple[list[Scored], int, int]:
    """Ranked, de-duplicated candidates of one clause: ``(ranked, explored, approximated)``.

    ``recent`` lists the objects touched by the actions so far, oldest first (for anaphora).

    Candidates with the same ground postcondition merge (the higher score is kept).
    """
    verb = verb_of(clause)
    gctx = comp.grounding_context(recent=tuple(recent))  # type: ignore[misc]
    cc = ClauseContext(clause, env, comp.grounder, gctx, verb)
    states = stats.states or None

    cache: dict[tuple[LogicalForm, str], np.ndarray] = {}

    def feats(lf: LogicalForm, source: str) -> np.ndarray:
        key = (lf, source)
        if key not in cache:
            cache[key] = features(lf, cc, stats, prev_form, source)
        return cache[key]

    # The mappings (instantiation) are chosen without the environment features, as the
    # tuning candidates are (the prior weights have none): with them the mapping can prefer
    # objects whose literals happen to be false over the described ones, a kind of candidate
    # the CRF never saw. The search (below) and the ranking use all of θ.
    gen_weights = weights * env_mask()

    def scorer(source: str) -> Callable[[LogicalForm], float]:
        def score(lf: LogicalForm) -> float:
            return float(feats(lf, source) @ gen_weights)

        return score

    def search_scorer(lf: LogicalForm) -> float:
        return float(feats(lf, "search") @ weights)

    pool: list[tuple[LogicalForm, str]] = []
    explored = approximated = 0
    if cfg.use_lexicon:
        score_lex = scorer("lexicon")
        for entry in lexicon.entries(verb)[: cfg.max_entries]:
            res = comp.instantiate(  # type: ignore[misc]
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
            )
            explored += int(res.explored)
            approximated += int(bool(res.approximated))
            pool.extend((lf, "lexicon") for lf in res.forms)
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
        )
        explored += int(res.explored)
        pool.extend((lf, "search") for lf in res.forms)
    best: dict[frozenset, Scored] = {}
    for lf, source in pool:
        vec = feats(lf, source)
        s = Scored(lf, source, float(vec @ weights), vec)
        key = lf.postcondition
        if key not in best or s.score > best[key].score:
            best[key] = s
    ranked = sorted(
        best.values(), key=lambda c: (-c.score, format_postcondition(c.form.postcondition))
    )
    return ranked, explored, approximated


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


#: Preparatory actions that :func:`interleave_moves` delays until an action needs them.
PREPARATORY: tuple[str, ...] = ("moveto",)  # adding "grasp" measured worse


def _pull(env: Environment, act: Action, pending: list[Action], sim: Any, depth: int) -> Any:
    """The shortest list (≤ ``depth``) of pending preparatory actions after which ``act``
    runs in ``env``, in pending order, with the environment before ``act``; ``None`` if none."""
    for k, p in enumerate(pending):
        r = sim.step(env, p)
        if r.applicable and sim.step(r.env, act).applicable:
            return [k], r.env
    if depth > 1:
        for k, p in enumerate(pending):
            r = sim.step(env, p)
            if r.applicable:
                continue
            found = _pull(env, p, pending[:k] + pending[k + 1 :], sim, depth - 1)
            if found is None:
                continue
            (j,), e1 = found
            jj = j if j < k else j + 1
            r = sim.step(e1, p)
            if r.applicable and sim.step(r.env, act).applicable:
                return [jj, k], r.env
    return None


def interleave_moves(
    env: Environment,
    actions: Sequence[Action],
    sim: Any,
    preparatory: Sequence[str] = PREPARATORY,
) -> tuple[Action, ...]:
    """``actions`` with each preparatory action (``moveto``, ``grasp``) moved to just before
    the first later action that cannot run without it (demonstration style: walk to X, grasp X,
    walk to Y, put X on Y). Preparatory actions nothing needs stay at the end, in their order
    (a grasp still pulls the moveto it needs). Returns ``actions`` unchanged if the reordered
    plan does not reach the same environment (or the simulator cannot step single actions)."""
    acts = tuple(actions)
    if not hasattr(sim, "step") or not any(a.name in preparatory for a in acts):
        return acts
    pending = [a for a in acts if a.name in preparatory]
    main = [a for a in acts if a.name not in preparatory]
    out: list[Action] = []
    cur = env

    def emit(act: Action) -> bool:
        nonlocal cur
        r = sim.step(cur, act)
        if not r.applicable:
            found = _pull(cur, act, pending, sim, 2)
            if found is None:
                return False
            idx, _ = found
            for k in idx:
                cur = sim.step(cur, pending[k]).env
                out.append(pending[k])
            for k in sorted(idx, reverse=True):
                pending.pop(k)
            r = sim.step(cur, act)
        out.append(act)
        cur = r.env
        return True

    for act in main:
        if not emit(act):
            return acts
    while pending:  # what is left: grasps pull their moves, other moves close the plan
        nxt = next((p for p in pending if p.name != "moveto"), None)
        if nxt is None:
            out.extend(pending)
            break
        pending.remove(nxt)
        if not emit(nxt):
            return acts
    new = tuple(out)
    if new == acts or sim.run(env, new).env != sim.run(env, acts).env:
        return acts
    return new


def _door_of(env: Environment, container: str, sim: Any) -> tuple[Action, Action] | None:
    """``(open D, close D)`` for a closed door D of ``container`` (with the robot near it),
    found by trying ``open`` on every object; ``None`` if the container has no closed door."""
    near = sim.step(env, Action("moveto", (container,))).env
    before = {a for a in near.atoms if a.pred == "state" and a.args[0] == container}
    for name in env.names:
        r = sim.step(near, Action("open", (name,)))
        if not r.applicable:
            continue
        after = {a for a in r.env.atoms if a.pred == "state" and a.args[0] == container}
        if any("open" in a.args[-1].lower() for a in after - before):
            return Action("open", (name,)), Action("close", (name,))
    return None


def _drop_idle_moves(env: Environment, actions: Sequence[Action], sim: Any) -> tuple[Action, ...]:
    """``actions`` without the ``moveto X`` steps taken while the robot is already near X."""
    out, cur = [], env
    for act in actions:
        if act.name == "moveto" and cur.holds([Literal(Atom("Near", (ROBOT, act.args[0])))]):
            continue
        out.append(act)
        cur = sim.step(cur, act).env
    return tuple(out)


def open_containers(env: Environment, actions: Sequence[Action], sim: Any) -> tuple[Action, ...]:
    """``actions`` where each ``grasp X`` of an object inside a container with a closed door
    is wrapped in ``[moveto C,] open D, … grasp X, close D`` (demonstration style). Returns
    ``actions`` unchanged when the result does not reach the planner's final environment up to
    ``Near`` atoms."""
    acts = tuple(actions)
    if not hasattr(sim, "step") or not any(a.name == "grasp" for a in acts):
        return acts
    out: list[Action] = []
    cur = env
    for act in acts:
        if act.name == "grasp":
            inside = sorted(
                a.args[1] for a in cur.atoms if a.pred == "In" and a.args[0] == act.args[0]
            )
            for c in inside:
                door = _door_of(cur, c, sim)
                if door is None:
                    continue
                j = len(out)
                if j and out[-1] == Action("moveto", act.args):
                    j -= 1  # open before walking to the object
                pre = [door[0]]
                if not cur.holds([Literal(Atom("Near", (ROBOT, c)), True)]):
                    pre.insert(0, Action("moveto", (c,)))
                out[j:j] = pre
                out.append(act)
                out.append(door[1])
                cur = sim.run(env, out).env
                break
            else:
                out.append(act)
                cur = sim.step(cur, act).env
            continue
        out.append(act)
        cur = sim.step(cur, act).env
    new = _drop_idle_moves(env, out, sim)
    if new == acts:
        return acts

    def core(e: Environment) -> frozenset:
        return frozenset(a for a in e.atoms if a.pred != "Near")

    res = sim.run(env, new)
    if res.inapplicable or core(res.env) != core(sim.run(env, acts).env):
        return acts
    return new


def recent_objects(actions: Sequence[Action], limit: int) -> tuple[str, ...]:
    """The objects of the last actions, one per occurrence, oldest first (robot left out)."""
    objs = tuple(o for a in actions for o in a.objects if o != ROBOT)
    return objs[-limit:] if limit > 0 else ()


def _trace(
    clause: Clause,
    chosen: Scored | None,
    plan: Sequence[Action],
    calls: int,
    explored: int,
    approximated: int,
    n_cands: int,
    weights: np.ndarray,
    known: bool,
) -> ClauseTrace:
    extra: dict[str, Any] = {
        "candidates": n_cands,
        "approximated": approximated,
        "verb_known": known,
    }
    if chosen is None:
        return ClauseTrace(str(clause), explored=explored, planner_calls=calls, extra=extra)
    entry = chosen.form.entry
    extra.update(
        score=round(chosen.score, 4),
        contributions=describe(chosen.feats, weights),
        entry=str(entry),
        mapping=dict(chosen.form.mapping),
    )
    return ClauseTrace(
        clause=str(clause),
        postcondition=format_postcondition(chosen.form.postcondition),
        source=chosen.source,
        origin=f"{entry.verb} {entry.origin}".strip() if entry.origin else entry.verb,
        explored=explored,
        planner_calls=calls,
        plan=tuple(str(a) for a in plan),
        extra=extra,
    )


def infer(
    inp: TextInput,
    lexicon: Any,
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
        for st in states:
            ranked, explored, approx = candidates(
                clause,
                prev_clause,
                st.env,
                st.prev_form,
                lexicon,
                stats,
                weights,
                comp,
                cfg,
                st.recent,
            )
            calls, found = 0, 0
            for cand in ranked:
                if calls >= cfg.max_planner_calls or found >= beam:
                    break
                calls += 1
                sol = comp.solve(st.env, cand.form.postcondition, comp.planner)  # type: ignore[misc]
                if sol.status != comp.solved:
                    continue
                found += 1
                acts = tuple(sol.actions)
                if cfg.interleave_moves:
                    acts = interleave_moves(st.env, acts, comp.simulator)
                if cfg.open_containers:
                    acts = open_containers(st.env, acts, comp.simulator)
                run = comp.simulator.run(st.env, acts)
                tr = _trace(
                    clause, cand, acts, calls, explored, approx, len(ranked), weights, known
                )
                nxt.append(
                    _State(
                        st.score + cand.score,
                        run.env,
                        st.actions + acts,
                        st.traces + (tr,),
                        st.chosen + ((i, cand),),
                        cand.form,
                        recent_objects(st.actions + acts, cfg.recent),
                    )
                )
            if not found:  # no satisfiable candidate: no actions, the next clause continues
                tr = _trace(clause, None, (), calls, explored, approx, len(ranked), weights, known)
                nxt.append(replace(st, traces=st.traces + (tr,)))
        nxt.sort(key=lambda s: -s.score)
        states = nxt[:beam]
        prev_clause = clause
    best = states[0]
    if cfg.grow:
        grow_lexicon(lexicon, inp, best.chosen)
    return TextPrediction(best.actions, best.traces)


def grow_lexicon(
    lexicon: Any, inp: TextInput, chosen: Sequence[tuple[int, Scored]]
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
