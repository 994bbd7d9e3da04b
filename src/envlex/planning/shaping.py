"""Plan shaping: named steps that rewrite a planner's plan into the style of demonstrations.

A planner returns a shortest plan in its own order: it walks to every object first and grasps
through closed doors. People walk right before the action that needs it and open a container
before taking something out, closing it after. Each step here rewrites a plan that way and is
kept only when the rewritten plan still reaches what the planner's plan reached (up to
``Near`` atoms for :func:`open_containers`), so shaping never changes what a plan achieves.

Steps are applied by :func:`envlex.planning.solve.solve_goal` in the order the ``[planning]
shaping`` list of the configuration names them, for every system that plans. The step
``learned_style`` (:mod:`envlex.planning.style`) replaces both with statistics counted in
demonstrations; the solver must then be given the :class:`~envlex.planning.style.Style`.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable, Mapping, Sequence
from typing import TYPE_CHECKING, Any

from envlex.errors import InputError
from envlex.planning.eliminate import ELIMINATE_ACTIONS, eliminate_actions
from envlex.protocols import Simulator
from envlex.world.action import Action
from envlex.world.environment import ROBOT, Atom, Environment, Literal

if TYPE_CHECKING:  # the learned step's type only; style.py needs nothing from here
    from envlex.planning.style import Style

#: Preparatory actions that :func:`interleave_moves` delays until an action needs them.
PREPARATORY: tuple[str, ...] = ("moveto",)  # adding "grasp" measured worse


def _pull(
    env: Environment, act: Action, pending: list[Action], sim: Simulator, depth: int
) -> tuple[list[int], Environment] | None:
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
    sim: Simulator,
    preparatory: Sequence[str] = PREPARATORY,
) -> tuple[Action, ...]:
    """``actions`` with each preparatory action (``moveto``, ``grasp``) moved to just before
    the first later action that cannot run without it (demonstration style: walk to X, grasp X,
    walk to Y, put X on Y). Preparatory actions nothing needs stay at the end, in their order
    (a grasp still pulls the moveto it needs). Returns ``actions`` unchanged if the reordered
    plan does not reach the same environment."""
    acts = tuple(actions)
    if not any(a.name in preparatory for a in acts):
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


def _door_of(env: Environment, container: str, sim: Simulator) -> tuple[Action, Action] | None:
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


def _drop_idle_moves(
    env: Environment, actions: Sequence[Action], sim: Simulator
) -> tuple[Action, ...]:
    """``actions`` without the ``moveto X`` steps taken while the robot is already near X."""
    out, cur = [], env
    for act in actions:
        if act.name == "moveto" and cur.holds([Literal(Atom("Near", (ROBOT, act.args[0])))]):
            continue
        out.append(act)
        cur = sim.step(cur, act).env
    return tuple(out)


def open_containers(
    env: Environment, actions: Sequence[Action], sim: Simulator
) -> tuple[Action, ...]:
    """``actions`` where each ``grasp X`` of an object inside a container with a closed door
    is wrapped in ``[moveto C,] open D, … grasp X, close D`` (demonstration style). Returns
    ``actions`` unchanged when the result does not reach the planner's final environment up to
    ``Near`` atoms."""
    acts = tuple(actions)
    if not any(a.name == "grasp" for a in acts):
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

    res = sim.run(env, new)
    if res.inapplicable or _core(res.env) != _core(sim.run(env, acts).env):
        return acts
    return new


#: A shaping step: ``(environment, plan, simulator) -> plan``.
Step = Callable[[Environment, Sequence[Action], Simulator], tuple[Action, ...]]

#: The steps by the name the configuration uses.
STEPS: Mapping[str, Step] = {
    "interleave_moves": interleave_moves,
    "open_containers": open_containers,
}


#: The learned step (:class:`envlex.planning.style.Style`): it needs the style's counts, so a
#: solver that names it must be given a style.
LEARNED_STYLE = "learned_style"

#: The step that needs the goal (:func:`release_unasked`).
RELEASE_UNASKED = "release_unasked"
#: The steps that take the goal (besides the learned style).
GOAL_STEPS: tuple[str, ...] = (ELIMINATE_ACTIONS, RELEASE_UNASKED)


def release_unasked(
    env: Environment, actions: Sequence[Action], sim: Simulator, goal: Iterable[Literal]
) -> tuple[Action, ...]:
    """``actions`` that also let go of what the plan picked up and the goal does not ask the
    robot to hold, each ``release`` right after the object's last action.

    A training postcondition is everything a demonstrated segment changed, so one without
    ``(Grasping Robot X)`` comes from a segment that ended with X put down or let go, as in
    the demonstrations' frequent "grasp X, release X" (taking X off what it stood on). The
    planner reaches ``!(On X Y)`` by grasping X and stops there. An object the robot held
    before the plan is left alone. A release is kept only when the plan still runs and reaches
    ``goal``."""
    acts = tuple(actions)
    goal = frozenset(goal)
    asked = {lit.atom.args[1] for lit in goal if lit.positive and lit.atom.pred == "Grasping"}
    for obj in sorted(sim.run(env, acts).env.held - env.held - asked):
        last = max((i for i, a in enumerate(acts) if obj in a.objects), default=len(acts) - 1)
        new = (*acts[: last + 1], Action("release", (obj,)), *acts[last + 1 :])
        res = sim.run(env, new)
        if not res.inapplicable and res.env.holds(goal):
            acts = new
    return acts


def drop_reopened(
    env: Environment, actions: Sequence[Action], sim: Simulator
) -> tuple[Action, ...]:
    """``actions`` without each ``close D`` that a later ``open D`` undoes, and that ``open``.

    Shaping closes a door after taking something out or putting something in, as people do;
    when the planner's plan opens that door again later (the goal wants it open), the pair
    is two wasted actions ("grasp X, close D, open D"). A pair is dropped only when the plan
    still runs and ends as it did but for ``Near`` atoms, which neither action touches."""
    acts = tuple(actions)
    final: frozenset[Atom] | None = None  # simulated only once a pair is found
    i = 0
    while i < len(acts):
        j = _reopening(acts, i)
        if j is not None:
            final = final if final is not None else _core(sim.run(env, acts).env)
            new = (*acts[:i], *acts[i + 1 : j], *acts[j + 1 :])
            res = sim.run(env, new)
            if not res.inapplicable and _core(res.env) == final:
                acts = new
                continue
        i += 1
    return acts


def _reopening(acts: Sequence[Action], i: int) -> int | None:
    """The index of the first ``open D`` after ``acts[i]`` when that is a ``close D``."""
    if acts[i].name != "close":
        return None
    reopen = Action("open", acts[i].args)
    return next((k for k in range(i + 1, len(acts)) if acts[k] == reopen), None)


def _core(e: Environment) -> frozenset[Atom]:
    return frozenset(a for a in e.atoms if a.pred != "Near")


def check_steps(names: Sequence[str]) -> tuple[str, ...]:
    """``names`` as a tuple, or :class:`InputError` naming an unknown step."""
    unknown = [n for n in names if n not in STEPS and n not in (LEARNED_STYLE, *GOAL_STEPS)]
    if unknown:
        raise InputError(
            f"[planning] shaping: unknown step(s) {', '.join(map(repr, unknown))}; "
            f"known: {', '.join([*STEPS, LEARNED_STYLE, *GOAL_STEPS])}"
        )
    return tuple(names)


def shape(
    env: Environment,
    actions: Sequence[Action],
    simulator: Simulator,
    steps: Sequence[str],
    *,
    style: Style | None = None,
    goal: Iterable[Literal] | None = None,
) -> tuple[Action, ...]:
    """``actions`` rewritten by each named step in turn (``learned_style`` by ``style``, which
    keeps ``goal``), then without the doors closed only to be opened again
    (:func:`drop_reopened`)."""
    acts = tuple(actions)
    for name in steps:
        if name == LEARNED_STYLE:
            if style is None:
                raise ValueError(f"shaping step {LEARNED_STYLE!r} needs a style")
            acts = style.apply(env, acts, simulator, goal)
        elif name in GOAL_STEPS:
            if goal is None:
                raise ValueError(f"shaping step {name!r} needs the goal")
            step = release_unasked if name == RELEASE_UNASKED else eliminate_actions
            acts = step(env, acts, simulator, goal)
        else:
            acts = STEPS[name](env, acts, simulator)
    # A step may close a door that the planner's plan opens again later: drop both.
    return drop_reopened(env, acts, simulator) if steps else acts


#: The steps of ``data/envlex.toml``'s ``[planning] shaping`` (used when a configuration has no
#: ``[planning]`` table; a test checks the two agree).
DEFAULT_STEPS: tuple[str, ...] = (ELIMINATE_ACTIONS, "interleave_moves", "open_containers")


def configured_steps(config: Mapping[str, Any] | None) -> tuple[str, ...]:
    """The shaping steps of a configuration's ``[planning] shaping`` list, checked."""
    section = (config or {}).get("planning")
    if not isinstance(section, Mapping) or "shaping" not in section:
        return DEFAULT_STEPS
    steps = section["shaping"]
    if not isinstance(steps, list | tuple) or not all(isinstance(x, str) for x in steps):
        raise InputError(f"[planning] shaping must be a list of step names, not {steps!r}")
    return check_steps(steps)
