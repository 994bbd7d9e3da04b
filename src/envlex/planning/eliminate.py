"""Greedy action elimination: a plan without the actions its goal does not need.

The default planner's search is greedy (best-first on the FF heuristic), so its plans can
take a detour the goal never asked for. Asked to leave a glass of water on the sink with the
tap on, it walked to the fridge and pressed the dispenser's button first, then placed the glass
and turned the tap, which fills it anyway. Each detour is an action a demonstration lacks
(IED) and a change the instruction did not ask for (END).

Greedy action elimination (Nakhost and Müller, ICAPS 2010) removes them: drop one action and
every later action that no longer applies; keep the shorter plan when it still reaches the
goal, and try the action now at that position; else go on to the next, in one pass from first
to last. It checks plans in the simulator, so the domain's conditional effects (a tap that
fills what stands on its sink) are what decide.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from envlex.protocols import Simulator
from envlex.world.action import Action
from envlex.world.environment import Environment, Literal

#: The shaping step's name (``[planning] shaping``).
ELIMINATE_ACTIONS = "eliminate_actions"


def eliminate_actions(
    env: Environment, actions: Sequence[Action], sim: Simulator, goal: Iterable[Literal]
) -> tuple[Action, ...]:
    """``actions`` without each action whose removal (with the later actions that then no
    longer apply) still reaches ``goal`` from ``env``, tried first to last; ``actions``
    itself when no action can go, or when the plan does not reach ``goal`` to begin with."""
    acts = tuple(actions)
    goal = frozenset(goal)
    run = sim.run(env, acts)
    if not acts or run.inapplicable or not run.env.holds(goal):
        return acts
    i, before = 0, env  # ``before``: the environment before ``acts[i]`` (all of them apply)
    while i < len(acts):
        rest, end = _applicable(before, acts[i + 1 :], sim)
        if end.holds(goal):
            acts = (*acts[:i], *rest)  # the action at ``i`` is a new one now: try it too
        else:
            before = sim.step(before, acts[i]).env
            i += 1
    return acts


def _applicable(
    env: Environment, acts: Sequence[Action], sim: Simulator
) -> tuple[list[Action], Environment]:
    """Those of ``acts`` that apply when run from ``env`` in turn, skipping the others, and
    the environment they end in."""
    kept = []
    for act in acts:
        step = sim.step(env, act)
        if step.applicable:
            kept.append(act)
            env = step.env
    return kept, env
