"""Realization from demonstrations: replay a training clause's actions in a new environment.

A lexical entry learned from a training clause keeps that clause's demonstrated action
sequence (a :class:`DemonstrationRecord`, found by the entry's origin in a
:class:`DemonstrationIndex`). When the entry is chosen for a new clause, :func:`realize`
instantiates the sequence under the new mapping and uses it if it reaches the goal:

1. objects are substituted (the entry's anchoring ξ composed with the new mapping ξi);
   appliance parts that are not variables themselves (knobs, doors, buttons, taps, a stove's
   burners) follow their host through the same wiring the problem compiler uses
   (:func:`envlex.world.naming.naming`): ``MicrowaveButton`` of the demonstration's
   ``Microwave`` becomes the button of the microwave the new mapping names, ``StoveKnob_3``
   becomes ``StoveKnob_1`` when burner ``StoveFire_3`` was mapped to ``StoveFire_1``;
   other objects keep their name when the new environment has them (the texts share 22
   rooms), else take the one object of their category there; actions on objects with no
   counterpart are dropped;
2. the result is simulated; if every action runs and the goal holds at the end it is the
   answer (``realized``; also when the goal holds before the first action that cannot run,
   which is then cut with what follows); otherwise the longest applicable prefix is kept
   and the rest of the goal is planned from where the prefix leaves the robot
   (``prefix+planned``); if that fails too, the goal is planned from the start (``planned``).

Demonstrators walk about, release and close things that no postcondition mentions: that is
why a replayed demonstration is closer to how people act than a planner's shortest plan.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from enum import StrEnum
from typing import Any

from envlex.errors import InputError
from envlex.planning.solve import GoalSolver, Solution
from envlex.world.action import KEEP_RELATIONS, Action
from envlex.world.environment import ROBOT, Environment, Literal, category_of
from envlex.world.naming import naming


class How(StrEnum):
    """How a realization was obtained."""

    REALIZED = "realized"  # the instantiated demonstration, whole
    PREFIX = "prefix+planned"  # its longest applicable prefix, the rest planned
    PLANNED = "planned"  # planned from the start (no usable demonstration)
    FAILED = "failed"  # neither reached the goal: no actions


@dataclass(frozen=True)
class DemonstrationRecord:
    """The demonstrated actions of one training clause, with what is needed to move them.

    ``anchoring`` maps the entry's variables to the demonstration's objects (the entry's ξ);
    ``hosts`` maps each wired part the actions use (knob, door, button) to its host object
    in the demonstration's environment.
    """

    origin: str
    actions: tuple[Action, ...]
    anchoring: tuple[tuple[str, str], ...] = ()
    hosts: tuple[tuple[str, str], ...] = ()

    @classmethod
    def of(
        cls,
        origin: str,
        before: Environment,
        actions: Sequence[Action],
        anchoring: Mapping[str, str] | Iterable[tuple[str, str]],
    ) -> DemonstrationRecord:
        """A record from the demonstration's environment before the segment and its actions."""
        used = {o for a in actions for o in a.objects}
        nm = naming(before)
        hosts = {}
        for (_kind, part), args in nm.wired.items():
            host = nm.object_of.get(args[0], part)
            if part in used and host != part:
                hosts[part] = host
        pairs = anchoring.items() if isinstance(anchoring, Mapping) else anchoring
        return cls(origin, tuple(actions), tuple(sorted(pairs)), tuple(sorted(hosts.items())))

    def substitution(self, mapping: Mapping[str, str]) -> dict[str, str]:
        """Demonstration object → new object, through the anchoring and ``mapping`` (ξi)."""
        anchor = dict(self.anchoring)
        return {anchor[v]: o for v, o in mapping.items() if v in anchor}

    def to_json(self) -> dict[str, Any]:
        return {
            "actions": [str(a) for a in self.actions],
            "anchoring": [list(p) for p in self.anchoring],
            "hosts": [list(p) for p in self.hosts],
        }

    @classmethod
    def from_json(cls, origin: str, data: Mapping[str, Any]) -> DemonstrationRecord:
        return cls(
            origin,
            tuple(Action.parse(str(t)) for t in data["actions"]),
            tuple(sorted((str(v), str(o)) for v, o in data.get("anchoring", []))),
            tuple(sorted((str(p), str(h)) for p, h in data.get("hosts", []))),
        )


@dataclass(frozen=True)
class DemonstrationIndex:
    """Demonstrations by the origin of the lexical entry learned from them (``train 12#3``)."""

    records: tuple[DemonstrationRecord, ...] = ()
    _by_origin: dict[str, DemonstrationRecord] = field(
        init=False, repr=False, compare=False, default_factory=dict
    )

    def __post_init__(self) -> None:
        self._by_origin.update((r.origin, r) for r in self.records)

    @classmethod
    def build(
        cls,
        items: Iterable[
            tuple[str, Environment, Sequence[Action], Mapping[str, str] | Iterable[tuple[str, str]]]
        ],
    ) -> DemonstrationIndex:
        """From ``(origin, environment before, actions, anchoring)``; the first of an origin
        wins, records sorted by origin."""
        seen: dict[str, DemonstrationRecord] = {}
        for origin, before, actions, anchoring in items:
            if origin not in seen and actions:
                seen[origin] = DemonstrationRecord.of(origin, before, actions, anchoring)
        return cls(tuple(seen[o] for o in sorted(seen)))

    def get(self, origin: str) -> DemonstrationRecord | None:
        """The demonstration of an entry's origin, or ``None``."""
        return self._by_origin.get(origin)

    def __len__(self) -> int:
        return len(self.records)

    def __contains__(self, origin: object) -> bool:
        return origin in self._by_origin

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict ``{origin: record}`` (a model file can carry it)."""
        return {r.origin: r.to_json() for r in self.records}

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> DemonstrationIndex:
        """Rebuild an index written by :meth:`to_json`; ``InputError`` if malformed."""
        if not isinstance(data, Mapping):
            raise InputError("demonstration index: expected an object of origin -> record")
        out = []
        for origin, item in data.items():
            try:
                out.append(DemonstrationRecord.from_json(str(origin), item))
            except (KeyError, TypeError, ValueError) as exc:
                raise InputError(f"demonstration {origin!r}: malformed ({exc})") from None
        return cls(tuple(sorted(out, key=lambda r: r.origin)))


# --------------------------------------------------------------------------- instantiation

_INDEX_RE = re.compile(r"^(.*?)_(\d+)$")


def _part_counterpart(
    part: str, host: str, new_host: str, subst: Mapping[str, str], env: Environment
) -> str | None:
    """The part of ``new_host`` in ``env`` that plays the role ``part`` plays for ``host``."""
    nm = naming(env)
    wired = {p for (_k, p), args in nm.wired.items() if nm.object_of.get(args[0]) == new_host}
    suffix = part[len(host) :] if part.startswith(host) else None
    if suffix is not None:
        # a knob follows its burner: StoveKnob_3 lights StoveFire_3 on the same host
        m = _INDEX_RE.match(suffix)
        if m:
            fire = subst.get(f"{host}Fire_{m.group(2)}")
            fm = _INDEX_RE.match(fire or "")
            if fire and fm and fm.group(1) == f"{new_host}Fire":
                cand = f"{new_host}{m.group(1)}_{fm.group(2)}"
                if cand in wired:
                    return cand
        if new_host + suffix in wired:
            return new_host + suffix
    # otherwise the one part of the new host with the same role (``Knob``, ``LeftDoor``)
    same = sorted(p for p in wired if _role(p, new_host) == _role(part, host))
    return same[0] if len(same) == 1 else None


def _role(part: str, host: str) -> str:
    """The part's name relative to its host, without instance numbers (``Knob``, ``LeftDoor``)."""
    rest = part[len(host) :] if part.startswith(host) else part
    return category_of(rest).rstrip("_") or category_of(part)


def counterparts(
    demo: DemonstrationRecord, subst: Mapping[str, str], env: Environment
) -> dict[str, str | None]:
    """Each object of the demonstration's actions → its counterpart in ``env`` (or ``None``).

    In order: the substitution; a wired part through its host; the same name when ``env``
    has it and no other object is mapped there; the one object of its category in ``env``
    that nothing else is mapped to.
    """
    names = set(env.names)
    used = {o for a in demo.actions for o in a.objects}
    hosts = dict(demo.hosts)
    out: dict[str, str | None] = {ROBOT: ROBOT}
    taken = set(subst.values())
    for o in sorted(used):
        if o in subst:
            out[o] = subst[o] if subst[o] in names else None
    for o in sorted(used - set(out)):
        if o in hosts:
            h = hosts[o]
            nh = subst.get(h) or (h if h in names else None)
            out[o] = _part_counterpart(o, h, nh, subst, env) if nh else None
    taken |= {v for v in out.values() if v}
    by_cat: dict[str, list[str]] = {}
    for n in sorted(names):
        by_cat.setdefault(category_of(n), []).append(n)
    for o in sorted(used - set(out)):
        if o in names and o not in taken:
            out[o] = o
        else:
            free = [n for n in by_cat.get(category_of(o), []) if n not in taken]
            out[o] = free[0] if len(free) == 1 else None
        if out[o]:
            taken.add(out[o])  # type: ignore[arg-type]
    return out


def instantiate(
    demo: DemonstrationRecord, subst: Mapping[str, str], env: Environment
) -> tuple[tuple[Action, ...], tuple[Action, ...]]:
    """``(actions, dropped)``: the demonstration in ``env``'s objects, and the demonstrated
    actions left out because an object of theirs has no counterpart there."""
    cp = counterparts(demo, subst, env)
    out, dropped = [], []
    for act in demo.actions:
        args = []
        for a in act.args:
            if act.name == "keep" and a in KEEP_RELATIONS:
                args.append(a)
            else:
                args.append(cp.get(a) or "")
        if all(args) or not act.args:
            out.append(Action(act.name, tuple(args)))
        else:
            dropped.append(act)
    return tuple(out), tuple(dropped)


# --------------------------------------------------------------------------- realization


@dataclass(frozen=True)
class Realization:
    """What :func:`realize` did: the actions, how they were obtained, and where they lead.

    ``instantiated`` is the demonstration in the new environment's objects (before any
    prefix cut), ``dropped`` the demonstrated actions without a counterpart, ``prefix`` how
    many instantiated actions open ``actions``; ``solution`` the planner's answer for the
    rest (or the whole), if one was asked.
    """

    how: How
    actions: tuple[Action, ...]
    final: Environment
    reached: bool
    origin: str = ""
    instantiated: tuple[Action, ...] = ()
    dropped: tuple[Action, ...] = ()
    prefix: int = 0
    solution: Solution | None = None

    def describe(self) -> str:
        """For people: ``actions realized from training example 12, clause 2`` etc."""
        # origins count clauses from 0 ("train 12#1"); people count them from 1
        ex_id, _, clause = self.origin.removeprefix("train ").partition("#")
        where = f"{ex_id}, clause {int(clause) + 1}" if clause.isdigit() else self.origin
        if self.how is How.REALIZED:
            return f"actions realized from training example {where}"
        if self.how is How.PREFIX:
            return (
                f"{self.prefix} action(s) realized from training example {where}, "
                f"{len(self.actions) - self.prefix} planned"
            )
        return "planned" if self.how is How.PLANNED else "no plan reaches the goal"


def _applicable_prefix(
    env: Environment, actions: Sequence[Action], solver: GoalSolver
) -> tuple[int, Environment]:
    sim = solver.simulator
    assert sim is not None
    cur = env
    for k, act in enumerate(actions):
        r = sim.step(cur, act)
        if not r.applicable:
            return k, cur
        cur = r.env
    return len(actions), cur


def realize(
    env: Environment,
    demo: DemonstrationRecord | None,
    substitution: Mapping[str, str],
    goal: Iterable[Literal],
    solver: GoalSolver,
) -> Realization:
    """Carry out ``goal`` in ``env`` the way ``demo`` did (see the module docstring).

    ``substitution`` maps the demonstration's objects to objects of ``env``
    (:meth:`DemonstrationRecord.substitution` builds it from a logical form's mapping);
    ``solver`` plans what the demonstration does not reach and must have a simulator.
    With ``demo=None`` this is plain planning.
    """
    if solver.simulator is None:
        raise ValueError("realization needs a solver with a simulator")
    goal = frozenset(goal)
    origin = demo.origin if demo else ""
    inst: tuple[Action, ...] = ()
    dropped: tuple[Action, ...] = ()
    if demo is not None:
        inst, dropped = instantiate(demo, substitution, env)
    if inst:
        k, mid = _applicable_prefix(env, inst, solver)
        if k and mid.holds(goal):  # whole, or up to an action that cannot run once it holds
            return Realization(How.REALIZED, inst[:k], mid, True, origin, inst, dropped, k)
        if k:
            sol = solver(mid, goal)
            if sol.ok and sol.final is not None:
                acts = inst[:k] + sol.actions
                final = solver.simulator.run(env, acts).env
                if final.holds(goal):
                    return Realization(How.PREFIX, acts, final, True, origin, inst, dropped, k, sol)
    sol = solver(env, goal)
    if sol.ok:
        final = solver.simulator.run(env, sol.actions).env
        return Realization(How.PLANNED, sol.actions, final, True, origin, inst, dropped, 0, sol)
    return Realization(How.FAILED, (), env, False, origin, inst, dropped, 0, sol)
