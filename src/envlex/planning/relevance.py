"""Relevance pruning: the planner sees the objects a goal can involve, not the whole house.

A planner's cost grows with what the problem file holds: grounding ``keep X onto Y`` alone
is |graspable| × |surfaces|. Most objects of a household cannot matter to a goal: a box on a
shelf, never mentioned, holding nothing. :func:`prune` drops such *idle items* from the
problem: portable things (graspable, at most pourable) that the goal does not name, that have
no state (so they hold nothing a plan could use), that the robot does not hold, that nothing
kept stands on or in, and that are no host of parts named after them. Fixtures, devices and
their parts, ingredients, tools and every object with a state stay.

The pruned problem is a relaxation for speed only: :func:`~envlex.planning.solve.solve_goal`
checks its plan in the full environment with the full simulator, and plans the full problem
when the pruned one yields no plan that checks out.
"""

from __future__ import annotations

import bisect
from collections.abc import Iterable

from envlex.world.environment import ROBOT, Environment, Literal, part_of

#: Affordances of the objects that may be dropped (all of them must be among these).
PORTABLE: frozenset[str] = frozenset({"IsGraspable", "IsPourable", "IsPlacable"})


def idle_items(env: Environment, goal: Iterable[Literal]) -> frozenset[str]:
    """The objects of ``env`` that the goal cannot involve (see the module docstring)."""
    named = {x for lit in goal for x in lit.atom.args}
    stateful = {a.args[0] for a in env.atoms if a.pred == "state"}
    held = {a.args[1] for a in env.atoms if a.pred == "Grasping"}
    candidates = {
        o.name
        for o in env.objects
        if o.name != ROBOT
        and "IsGraspable" in o.affordances
        and o.affordances <= PORTABLE
        and o.name not in named
        and o.name not in stateful
        and o.name not in held
    }
    # A host of parts (a remote whose buttons are named after it) keeps its wiring.
    names = sorted(env.names)
    for n in names:
        if n in candidates and any(part_of(m, n) for m in _after(names, n)):
            candidates.discard(n)
    # What a kept object stands on or sits in stays (its support is part of its state).
    supports: dict[str, set[str]] = {}
    for a in env.atoms:
        if a.pred in ("On", "In") and len(a.args) == 2:
            supports.setdefault(a.args[0], set()).add(a.args[1])
    keep: set[str] = set()
    frontier = [o for o in env.names if o not in candidates]
    while frontier:
        o = frontier.pop()
        for s in supports.get(o, ()):
            if s in candidates and s not in keep:
                keep.add(s)
                frontier.append(s)
    return frozenset(candidates - keep)


def _after(names: list[str], prefix: str) -> Iterable[str]:
    # the names sharing ``prefix`` follow it directly in sorted order
    i = bisect.bisect_right(names, prefix)
    while i < len(names) and names[i].startswith(prefix):
        yield names[i]
        i += 1


def prune(env: Environment, goal: Iterable[Literal]) -> Environment:
    """``env`` without its idle items and the atoms that mention them."""
    goal = list(goal)
    drop = idle_items(env, goal)
    if not drop:
        return env
    objects = [o for o in env.objects if o.name not in drop]
    atoms = [a for a in env.atoms if not drop.intersection(a.args)]
    return Environment.make(objects, atoms)
