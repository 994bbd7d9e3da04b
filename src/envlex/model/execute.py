"""Planning one postcondition as the model rows do: planner, plan shaping, simulator.

Inference (``envlex.model.inference.infer``) asks ``Components.solve`` (a
:class:`~envlex.planning.solve.GoalSolver`: planner, the configured plan shaping, simulator
check) for a clause's candidates in rank order and keeps the first verified plan. The
clause-level protocols (the new-verb protocol, the oracle row of Table 3) need exactly the
same steps for one clause or one given postcondition; they are here so that every caller
plans and shapes alike.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from envlex.model.components import Components, InferenceConfig
from envlex.model.scored import Scored
from envlex.world.action import Action
from envlex.world.environment import Environment, Literal


@dataclass(frozen=True)
class Executed:
    """A planned and simulated postcondition: the shaped actions and the environment after."""

    actions: tuple[Action, ...]
    env: Environment
    solved: bool
    calls: int = 1


def shaped_plan(
    env: Environment, post: Iterable[Literal], comp: Components, cfg: InferenceConfig
) -> Executed:
    """Plan ``post`` from ``env`` as inference does (shaped, checked) and simulate it.

    Unsolved (unreachable, timeout, error) or refuted by the simulator: no actions, ``env``
    unchanged. ``cfg`` is accepted for symmetry with :func:`first_satisfiable`.
    """
    if comp.solve is None:
        raise ValueError("planning a postcondition needs a planner (Components.planner)")
    sol = comp.solve(env, frozenset(post))
    if sol.status != comp.solved or sol.verified is False:
        return Executed((), env, False)
    acts = tuple(sol.actions)
    return Executed(acts, comp.simulator.run(env, acts).env, True)


def first_satisfiable(
    ranked: Sequence[Scored], env: Environment, comp: Components, cfg: InferenceConfig
) -> tuple[Scored | None, Executed]:
    """The first of ``ranked`` the planner can reach (at most ``cfg.max_planner_calls``
    calls, as inference's beam of 1), with its shaped plan; ``(None, no actions)`` if none."""
    calls = 0
    for cand in ranked:
        if calls >= cfg.max_planner_calls:
            break
        calls += 1
        done = shaped_plan(env, cand.form.postcondition, comp, cfg)
        if done.solved:
            return cand, Executed(done.actions, done.env, True, calls)
    return None, Executed((), env, False, calls)
