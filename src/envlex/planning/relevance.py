"""Relevance pruning: the planner sees the objects a goal can involve, not the whole house.

A planner's cost grows with what the problem file holds: grounding ``keep X onto Y`` alone
is |graspable| × |surfaces|, and a grounder reads every object before it knows which ones
the goal needs. :func:`prune` keeps the goal's :func:`neighbourhood`:

* what the goal names, the robot and what it holds;
* for a goal about a content or a stock (``(state Mug_1 Water)``, ``ScoopsLeft``), the
  :func:`sources` it can come from: the things holding it, the taps, dispensers and
  ingredients that give it (the problem compiler's wiring), the portions of it and what
  holds their stock, and the scooping tools;
* closed under parts and hosts (a TV's buttons and its remote, the stove of a burner and its
  knobs, a fridge's doors, the sink of a tap's knob) and under what a kept object stands on
  or is in.

Nothing else can matter to such a goal in ``domains/household.pddl``: no action needs a
free surface, an empty hand or an open container to take something from, and what flows
comes only from those sources. Planning a goal then costs what the goal needs, however
many objects the home holds.

The pruned problem is a relaxation for speed only: :func:`~envlex.planning.solve.solve_goal`
checks its plan in the full environment with the full simulator, and plans the full problem
when the pruned one yields no plan that checks out.
"""

from __future__ import annotations

import bisect
from collections.abc import Iterable

from envlex.world.environment import ROBOT, Environment, Literal, part_of
from envlex.world.naming import CONTENTS, STOCKS, naming

#: State names that flow between objects or are taken in portions: contents and stocks.
FLOW_STATES: frozenset[str] = frozenset(CONTENTS) | frozenset(STOCKS)

#: Static facts (PDDL) whose first object gives the content or stock in their last place:
#: a tap's knob, a dispenser, an ingredient, a portion's stock and content.
_SOURCE_FACTS: frozenset[str] = frozenset(
    {"tap-content", "dispenses", "confers", "portion-stock", "portion-content"}
)


def sources(env: Environment, flows: Iterable[str]) -> frozenset[str]:
    """The objects a content or stock of ``flows`` can come from: those holding it, the taps,
    dispensers and ingredients that give it, the portions that hold it, and every scooping
    tool (from the problem compiler's wiring, :mod:`envlex.world.naming`)."""
    nm = naming(env)
    wanted = {nm.states[c] for c in flows if c in nm.states}
    out: set[str] = set()
    for fact in nm.statics:
        if fact[0] in _SOURCE_FACTS and fact[-1] in wanted:
            out.add(fact[1])
    # a portion is scooped from what holds its stock (the ice cream's scoops)
    wanted |= {f[2] for f in nm.statics if f[0] == "portion-stock" and f[1] in out}
    found = {nm.object_of[o] for o in out}
    found |= {
        a.args[0] for a in env.atoms if a.pred == "state" and nm.states.get(a.args[1]) in wanted
    }
    found |= {nm.object_of[o] for o, t in nm.types.items() if t == "tool"}
    return frozenset(found)


def neighbourhood(env: Environment, goal: Iterable[Literal]) -> frozenset[str]:
    """The objects ``goal`` can involve (see the module docstring)."""
    goal = list(goal)
    names = sorted(env.names)
    present = set(names)
    supports: dict[str, set[str]] = {}
    for a in env.atoms:
        if a.pred in ("On", "In") and len(a.args) == 2:
            supports.setdefault(a.args[0], set()).add(a.args[1])
    start = {x for lit in goal for x in lit.atom.args if x in present}
    start |= env.held
    flows = {lit.atom.args[1] for lit in goal if lit.atom.pred == "state"} & FLOW_STATES
    if flows:
        start |= sources(env, flows)
    keep = {ROBOT} & present
    frontier = sorted(start)
    while frontier:
        o = frontier.pop()
        if o in keep:
            continue
        keep.add(o)
        hosts = (h for h in (o[:i] for i in range(1, len(o))) if h in present and part_of(o, h))
        parts = (m for m in _after(names, o) if part_of(m, o))
        frontier.extend(x for x in (*hosts, *parts, *supports.get(o, ())) if x not in keep)
    return frozenset(keep)


def _after(names: list[str], prefix: str) -> Iterable[str]:
    # the names sharing ``prefix`` follow it directly in sorted order
    i = bisect.bisect_right(names, prefix)
    while i < len(names) and names[i].startswith(prefix):
        yield names[i]
        i += 1


def prune(env: Environment, goal: Iterable[Literal]) -> Environment:
    """``env`` with only the goal's :func:`neighbourhood` and the atoms among it."""
    drop = frozenset(env.names) - neighbourhood(env, goal)
    if not drop:
        return env
    objects = [o for o in env.objects if o.name not in drop]
    atoms = [a for a in env.atoms if not drop.intersection(a.args)]
    return Environment.make(objects, atoms)
