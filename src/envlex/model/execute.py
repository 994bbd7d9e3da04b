"""Planning one postcondition as the model rows do: planner, plan shaping, simulator.

Inference (``envlex.model.inference.infer``) calls the planner on a clause's candidates in
rank order and shapes the first plan it gets (``interleave_moves``, ``open_containers``).
The clause-level protocols (the new-verb protocol, the oracle row of Table 3) need exactly the
same steps for one clause or one given postcondition; they are here so that every caller
plans and shapes alike.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass

from envlex.model.inference import (
    Components,
    InferenceConfig,
    Scored,
    interleave_moves,
    open_containers,
)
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
    """Plan ``post`` from ``env``, shape the plan as inference does, and simulate it.

    Unsolved (unreachable, timeout, error): no actions, ``env`` unchanged.
    """
    sol = comp.solve(env, frozenset(post), comp.planner)  # type: ignore[misc]
    if sol.status != comp.solved:
        return Executed((), env, False)
    acts = tuple(sol.actions)
    if cfg.interleave_moves:
        acts = interleave_moves(env, acts, comp.simulator)
    if cfg.open_containers:
        acts = open_containers(env, acts, comp.simulator)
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
