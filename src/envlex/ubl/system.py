"""UBL-Best Parse as a system of Table 3: parse each clause, plan its best postcondition.

For each clause in turn: the seed noun phrases are the ρ-best objects of the current
environment for its descriptions (ρ sees the objects acted on so far, for pronouns); the
highest-scoring complete parse whose objects all exist in the environment gives the
postcondition; it is planned and the plan simulated, as for the other rows. Each clause's
trace says in ``extra["ubl"]`` what happened:

* ``unparsed`` — no complete parse (a word or phrase the lexicon does not cover);
* ``unsatisfiable`` — parses exist, but every one names an object absent from this
  environment, or the best one is physically impossible (an object on or in two things, held
  and put somewhere, …: :func:`~envlex.semantics.plausibility.physically_plausible`, the check
  every model row applies to its candidates: such goals get no planner call, on which the
  planner only ran out of time), or the planner finds no plan for it (``extra["reason"]``
  says which);
* ``ok`` — a plan was found (possibly empty: the postcondition held already).

The first two contribute no actions.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from typing import Any

from envlex.language.grounding import GroundingContext
from envlex.semantics.logical_form import Postcondition, format_postcondition
from envlex.semantics.plausibility import physically_plausible
from envlex.ubl.chart import viterbi_leaves
from envlex.ubl.learn import UBLModel, clause_tokens
from envlex.ubl.lexicon import LexItem, np_seeds
from envlex.ubl.terms import objects, to_postcondition
from envlex.world.action import Action
from envlex.world.environment import Environment
from envlex.world.instruction import ClauseTrace, TextInput, TextPrediction

#: The values of ``extra["ubl"]``.
STATUSES: tuple[str, ...] = ("ok", "unparsed", "unsatisfiable")

#: A plan for (environment, goal), or ``None`` when the goal cannot be reached.
Solver = Callable[[Environment, Postcondition], "Sequence[Action] | None"]


class UBLSystem:
    """Kwiatkowski et al. (2010)'s UBL, best parse only (see the module docstring)."""

    name = "UBL-Best Parse"
    grows = False

    def __init__(self, model: UBLModel, grounder: Any, solver: Solver, simulator: Any) -> None:
        self.model, self.grounder = model, grounder
        self.solver, self.simulator = solver, simulator

    def predict(self, inp: TextInput) -> TextPrediction:
        env = inp.initial
        actions: list[Action] = []
        traces: list[ClauseTrace] = []
        for clause in inp.clauses:
            acts, trace = self._clause(clause, env, actions)
            if acts:
                env = self.simulator.run(env, acts).env
            actions.extend(acts)
            traces.append(trace)
        return TextPrediction(tuple(actions), tuple(traces))

    def _clause(
        self, clause: Any, env: Environment, done: Sequence[Action]
    ) -> tuple[tuple[Action, ...], ClauseTrace]:
        tokens = clause_tokens(clause)
        ctx = GroundingContext.from_actions(done)
        seeds = np_seeds(tokens, clause, env, self.grounder, ctx, self.model.config.seeds)
        chart, scored = self.model.ranked(tokens, seeds)
        names = frozenset(env.names)
        base = {"parses": len(scored), "words": " ".join(tokens)}
        if not scored:
            return (), ClauseTrace(str(clause), extra={**base, "ubl": "unparsed"})
        chosen = next((k for _, k in scored if objects(chart.nodes[k].term) <= names), None)
        if chosen is None:
            missing = sorted(objects(chart.nodes[scored[0][1]].term) - names)
            extra = {
                **base,
                "ubl": "unsatisfiable",
                "reason": "absent objects: " + " ".join(missing),
            }
            return (), ClauseTrace(str(clause), explored=len(scored), extra=extra)
        post = to_postcondition(chart.nodes[chosen].term)
        assert post is not None
        items = [
            str(leaf) for _, _, leaf in viterbi_leaves(chart, chosen) if isinstance(leaf, LexItem)
        ]
        holds = env.holds(post)
        possible = holds or physically_plausible(post, env)
        plan = () if holds else (self.solver(env, post) if possible else None)
        status, reason = ("ok", "") if plan is not None else ("unsatisfiable", "no plan")
        if holds:
            reason = "holds already"
        elif not possible:
            reason = "physically impossible"
        acts = tuple(plan or ())
        return acts, ClauseTrace(
            clause=str(clause),
            postcondition=format_postcondition(post),
            source="ubl",
            origin=" + ".join(items),
            explored=len(scored),
            planner_calls=0 if holds or not possible else 1,
            plan=tuple(str(a) for a in acts),
            extra={**base, "ubl": status, "reason": reason},
        )


def status_counts(traces: Iterable[ClauseTrace]) -> dict[str, int]:
    """How many clauses were ``ok``, ``unparsed``, ``unsatisfiable``, and how many of the
    unsatisfiable ones named an absent object (``absent_objects``) or asked for something
    physically impossible (``impossible``)."""
    c: Counter[str] = Counter()
    for t in traces:
        status = t.extra.get("ubl")
        if status in STATUSES:
            c[status] += 1
            reason = str(t.extra.get("reason", ""))
            if status == "unsatisfiable" and reason.startswith("absent"):
                c["absent_objects"] += 1
            if status == "unsatisfiable" and reason == "physically impossible":
                c["impossible"] += 1
    return {k: c.get(k, 0) for k in (*STATUSES, "absent_objects", "impossible")}
