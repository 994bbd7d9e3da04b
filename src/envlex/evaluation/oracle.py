"""The oracle row of Table 3: the demonstrated postconditions, planned like the model's.

"Oracle: demonstrated postconditions" gives each test clause the postcondition its own
demonstration achieved (Section 6: atoms its aligned segment made true, and the negations of
those it made false) instead of a predicted one, and plans it exactly as the model rows plan
their choice: the planner from the environment reached so far, the same plan shaping
(``interleave_moves``, ``open_containers``), the simulator carrying the environment on.
A clause aligned to no action, or whose segment changed nothing, adds nothing; a postcondition
the planner cannot reach from the environment reached so far adds nothing either.

Its IED and END are the ceiling that planning puts on the model rows: a model that always
chose the demonstrated postcondition would score this.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from envlex.evaluation.system import ClauseTrace, TextInput, TextPrediction
from envlex.model.execute import shaped_plan
from envlex.model.inference import Components, InferenceConfig
from envlex.semantics.logical_form import Postcondition, changed_postcondition, format_postcondition


def demonstrated_postconditions(example: Any) -> tuple[Postcondition, ...]:
    """Per corpus clause of ``example``, the change of its aligned segment (empty if none)."""
    out = []
    for i in range(len(example.clauses)):
        before, actions, after = example.segment(i)
        out.append(changed_postcondition(before.atoms, after.atoms) if actions else frozenset())
    return tuple(out)


@dataclass
class OracleSystem:
    """Plans each text's demonstrated postconditions in clause order."""

    posts: Mapping[Any, Sequence[Postcondition]]
    comp: Components
    config: InferenceConfig
    name: str = "oracle"
    grows: bool = False

    def predict(self, inp: TextInput) -> TextPrediction:
        """The shaped plans of the text's demonstrated postconditions, one clause after the
        other from the environment reached so far."""
        if inp.id not in self.posts:
            raise KeyError(f"no demonstration for text {inp.id!r}")
        env = inp.initial
        actions: list[Any] = []
        traces = []
        for i, post in enumerate(self.posts[inp.id]):
            clause = str(inp.clauses[i]) if i < len(inp.clauses) else f"clause {i}"
            if not post or env.holds(post):
                traces.append(ClauseTrace(clause, format_postcondition(post), "oracle"))
                continue
            done = shaped_plan(env, post, self.comp, self.config)
            actions.extend(done.actions)
            env = done.env
            traces.append(
                ClauseTrace(
                    clause,
                    format_postcondition(post),
                    "oracle",
                    planner_calls=1,
                    plan=tuple(str(a) for a in done.actions),
                    extra={"solved": done.solved},
                )
            )
        return TextPrediction(tuple(actions), tuple(traces))


def make_oracle_system(
    examples: Iterable[Any],
    planner: Any,
    simulator: Any,
    config: Mapping[str, Any] | None = None,
    **components: Any,
) -> OracleSystem:
    """The oracle row over ``examples`` (the test texts); ``config`` is the ``[model]`` table,
    whose plan-shaping switches it shares with the model rows."""
    comp = Components(None, planner, simulator, **components)
    posts = {ex.id: demonstrated_postconditions(ex) for ex in examples}
    return OracleSystem(posts, comp, InferenceConfig.from_config(dict(config or {})))
