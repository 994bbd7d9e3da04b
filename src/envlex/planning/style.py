"""Plan style learned from demonstrations: one plan-repair step with counted statistics.

A planner's plan reaches the goal in few actions, in its own order. People walk to an object
right before they use it, sometimes walk to something they are already next to, open a
closed container before they take something out or put something in and close it after,
put the mug into the microwave before they switch it on (a kind of appliance at a time:
they light a burner before the kettle is on it about as often as after), and wait after
pouring or switching an appliance. :func:`learn_style` counts these habits in
demonstrated segments (the fit texts' clauses) and :meth:`Style.apply` rewrites a plan by
them: an appliance is switched on after the plan's last load of it when demonstrators do so
with its kind more often than not (:func:`load_before_switching`; the planner's order if
that does not run), the planner's own ``moveto`` steps are set aside, each remaining action
gets the walk the demonstrations most often make before an action of its kind (or, when it
cannot run otherwise, the one that lets it run), opening, closing and waiting are added
where the demonstrations do so more often than not, and the result is kept only if it runs,
reaches the goal, and leaves the world as the planner's plan does up to ``Near`` atoms.

It replaces the two hand-written steps of :mod:`envlex.planning.shaping`
(``interleave_moves``, ``open_containers``); ``[planning] shaping = ["learned_style"]`` selects
it, with the statistics from a style file (:meth:`Style.to_json`).
"""

from __future__ import annotations

import json
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from envlex.errors import InputError
from envlex.files import write_atomic
from envlex.protocols import Simulator
from envlex.world.action import Action
from envlex.world.environment import ROBOT, Atom, Environment, Literal, category_of
from envlex.world.naming import naming
from envlex.world.switches import burners_of, switches_of

#: Where a walk before an action goes: one of the action's object arguments, or the host of
#: its first argument (a knob's stove, a door's fridge).
ROLES: tuple[str, ...] = ("arg0", "arg1", "arg2", "host")
#: Counter keys that are not roles.
NONE, OTHER = "none", "other"
#: The share of demonstrations above which a habit is applied ("more often than not").
THRESHOLD = 0.5
#: The plain counts of a :class:`Style` (its fields that are one number each).
_COUNTS: tuple[str, ...] = (
    "redundant", "no_walk", "opened", "not_opened", "closed", "left_open",
)  # fmt: skip


def _near(env: Environment, obj: str) -> bool:
    return Atom("Near", (ROBOT, obj)) in env.atoms


def _role_object(act: Action, role: str, env: Environment) -> str | None:
    objs = act.objects
    if role.startswith("arg"):
        k = int(role[3:])
        return objs[k] if k < len(objs) else None
    if role == "host" and objs:
        nm = naming(env)
        for (_kind, part), args in nm.wired.items():
            if part == objs[0]:
                return nm.object_of.get(args[0])
    return None


def _closed_doors(env: Environment, container: str) -> list[tuple[str, str]]:
    """``(door part, open state)`` of ``container``'s doors that are closed in ``env``."""
    nm = naming(env)
    out = []
    for (kind, part), args in sorted(nm.wired.items()):
        if kind != "door" or nm.object_of.get(args[0]) != container:
            continue
        state = nm.state_of.get(args[2], "")
        if not env.holds([Literal(Atom("state", (container, state)))]):
            out.append((part, state))
    return out


def _container(act: Action, env: Environment) -> str | None:
    """The container an action takes from (``grasp X`` of X in C) or puts into (``keep X In C``)."""
    if act.name == "grasp":
        inside = sorted(a.args[1] for a in env.atoms if a.pred == "In" and a.args[0] == act.args[0])
        return inside[0] if inside else None
    if act.name == "keep" and len(act.args) == 3 and act.args[1] in ("In", "Inside"):
        return act.args[2]
    return None


def _switched_on(act: Action, env: Environment) -> str | None:
    """The device a ``press`` or ``turn`` switches on in ``env`` (its knob or button sets a
    state on it that does not hold yet: the microwave's power, a burner), else ``None``."""
    if act.name not in ("press", "turn") or not act.args:
        return None
    for sw in switches_of(env).get(act.args[0], ()):
        if sw.part == act.args[0] and sw.power:
            if Atom("state", (sw.device, sw.state)) not in env.atoms:
                return sw.device
    return None


def _loaded(act: Action, env: Environment) -> str | None:
    """The device a ``keep`` puts something into or onto: the destination itself when a knob
    or button of it switches it (the microwave), or the stove of a burner."""
    if act.name != "keep" or len(act.args) != 3:
        return None
    dest = act.args[2]
    burner = burners_of(env).get(dest)
    if burner is not None:
        return burner[0]
    own = switches_of(env).get(dest, ())
    return dest if any(sw.device == dest and sw.power for sw in own) else None


def _load_order(segment: Sequence[tuple[Environment, Action]]) -> Counter[tuple[str, bool]]:
    """Per switching on of a device that the segment also loads: the device's kind
    (:func:`~envlex.world.environment.category_of`) and whether every load of it came
    before."""
    loads: dict[str, list[int]] = {}
    ons: list[tuple[int, str]] = []
    for i, (env, act) in enumerate(segment):
        if (dev := _loaded(act, env)) is not None:
            loads.setdefault(dev, []).append(i)
        if (dev := _switched_on(act, env)) is not None:
            ons.append((i, dev))
    out: Counter[tuple[str, bool]] = Counter()
    for i, dev in ons:
        if dev in loads:
            out[(category_of(dev), max(loads[dev]) < i)] += 1
    return out


def load_before_switching(
    env: Environment,
    acts: Sequence[Action],
    sim: Simulator,
    kinds: Callable[[str], bool] = lambda _kind: True,
) -> tuple[Action, ...]:
    """``acts`` with each action that switches on a device of a kind ``kinds`` accepts moved
    right after the plan's last load of that device when it came before it ("press the
    button, put the mug in" becomes "put the mug in, press the button"); ``acts`` unchanged
    when nothing moves or the plan does not run. The walks are the style's to give, so the
    caller rewrites the result."""
    if not any(a.name == "keep" for a in acts) or not any(
        a.name in ("press", "turn") for a in acts
    ):
        return tuple(acts)  # nothing to reorder: spare the simulation
    order = list(acts)
    cur, info = env, []
    for act in order:
        info.append((_switched_on(act, cur), _loaded(act, cur)))
        r = sim.step(cur, act)
        if not r.applicable:
            return tuple(acts)
        cur = r.env
    moved = False
    for i in reversed(range(len(order))):
        dev = info[i][0]
        if dev is None or not kinds(category_of(dev)):
            continue
        last = max((j for j, (_, d) in enumerate(info) if d == dev and j > i), default=None)
        if last is None:
            continue
        order.insert(last, order.pop(i))
        info.insert(last, info.pop(i))
        moved = True
    return tuple(order) if moved else tuple(acts)


@dataclass(frozen=True)
class Style:
    """Counted habits of demonstrators (all counts over demonstrated actions).

    ``walks[kind][role]``: how often the action right before an action of ``kind`` is a
    ``moveto`` its role object (``none``: not a moveto, ``other``: to something else);
    ``redundant``/``no_walk``: walks to an object the robot was already near, against actions
    done with no walk before them; ``opened``/``not_opened``: takings from and puttings into a
    container with a closed door, with and without opening it before (in the same segment);
    ``closed``/``left_open``: doors opened in a segment, closed again in it or not;
    ``waits[kind]``/``kinds[kind]``: waits right after an action of ``kind``, and its count;
    ``load_order``: per kind of device (``Microwave``, ``Stove`` for its burners), how often
    it was switched on after every load of it in the same segment, and how often before one.
    """

    walks: tuple[tuple[str, tuple[tuple[str, int], ...]], ...] = ()
    redundant: int = 0
    no_walk: int = 0
    opened: int = 0
    not_opened: int = 0
    closed: int = 0
    left_open: int = 0
    waits: tuple[tuple[str, int], ...] = ()
    kinds: tuple[tuple[str, int], ...] = ()
    load_order: tuple[tuple[str, int, int], ...] = ()

    # --- decisions --------------------------------------------------------------------

    def walk_roles(self, kind: str) -> list[str]:
        """The roles demonstrators walk to before ``kind``, most frequent first."""
        counts = dict(dict(self.walks).get(kind, ()))
        return sorted((r for r in ROLES if counts.get(r)), key=lambda r: (-counts[r], r))

    def walks_before(self, kind: str) -> bool:
        """Whether demonstrators walk right before ``kind`` more often than not."""
        counts = dict(dict(self.walks).get(kind, ()))
        total = sum(counts.values())
        walked = sum(counts.get(r, 0) for r in ROLES)
        return total > 0 and walked / total > THRESHOLD

    def _share(self, yes: int, no: int) -> float:
        return yes / (yes + no) if yes + no else 0.0

    @property
    def walks_when_near(self) -> bool:
        return self._share(self.redundant, self.no_walk) > THRESHOLD

    @property
    def opens(self) -> bool:
        return self._share(self.opened, self.not_opened) > THRESHOLD

    @property
    def closes(self) -> bool:
        return self._share(self.closed, self.left_open) > THRESHOLD

    def loads_first(self, kind: str) -> bool:
        """Whether demonstrators switch a device of ``kind`` on after loading it more often
        than not."""
        after, before = next(((a, b) for k, a, b in self.load_order if k == kind), (0, 0))
        return self._share(after, before) > THRESHOLD

    def waits_after(self, kind: str) -> bool:
        waits, n = dict(self.waits).get(kind, 0), dict(self.kinds).get(kind, 0)
        return self._share(waits, n - waits) > THRESHOLD

    # --- the repair step ----------------------------------------------------------------

    def apply(
        self,
        env: Environment,
        plan: Sequence[Action],
        sim: Simulator,
        goal: Iterable[Literal] | None = None,
    ) -> tuple[Action, ...]:
        """``plan`` rewritten in the demonstrators' style, or ``plan`` itself when the rewrite
        does not run, misses a literal of ``goal`` (by default: the ``Near`` atoms the plan
        ends with) or changes anything but ``Near`` atoms of what the plan reaches."""
        acts = tuple(plan)
        if not acts:
            return acts
        target = sim.run(env, acts)
        if target.inapplicable:
            return acts
        need = (
            frozenset(goal)
            if goal is not None
            else frozenset(Literal(a) for a in target.env.atoms if a.pred == "Near")
        )

        def core(e: Environment) -> frozenset[Atom]:
            return frozenset(a for a in e.atoms if a.pred != "Near")

        # the demonstrators' order of loading and switching on first, the planner's if it fails
        orders = [acts]
        if any(self.loads_first(kind) for kind, _, _ in self.load_order):
            orders.insert(0, load_before_switching(env, acts, sim, self.loads_first))
        for order in dict.fromkeys(orders):
            new = self._rewrite(env, order, sim, need)
            if new is None:
                continue
            if new == acts:
                return acts
            res = sim.run(env, new)
            if not res.inapplicable and res.env.holds(need) and core(res.env) == core(target.env):
                return new
        return acts

    def _rewrite(
        self, env: Environment, acts: tuple[Action, ...], sim: Simulator, goal: frozenset[Literal]
    ) -> tuple[Action, ...] | None:
        moves = [a for a in acts if a.name == "moveto"]
        out: list[Action] = []
        cur = env
        open_doors: list[tuple[str, str]] = []  # (door, host) opened and not closed yet

        def push(a: Action) -> bool:
            nonlocal cur
            r = sim.step(cur, a)
            if r.applicable:
                out.append(a)
                cur = r.env
            return r.applicable

        for act in (a for a in acts if a.name != "moveto"):
            box = _container(act, cur) if self.opens else None
            doors = _closed_doors(cur, box) if box else []
            if doors:
                if not _near(cur, box):  # type: ignore[arg-type]
                    push(Action("moveto", (box,)))  # type: ignore[arg-type]
                push(Action("open", (doors[0][0],)))
                open_doors.append((doors[0][0], box))  # type: ignore[arg-type]
            if not self._walk_and_do(act, cur, sim, moves, push):
                return None
            if self.waits_after(act.name):
                push(Action("wait"))
            if doors:  # close it again: the plan must leave the world as the planner's does
                self._close(open_doors.pop(), push, cur)
        for lit in sorted(goal):  # a walk the goal asks for and no action needed
            if lit.positive and lit.atom.pred == "Near" and not lit.holds(cur.atoms):
                push(Action("moveto", (lit.atom.args[1],)))
        return tuple(out)

    def _walk_and_do(
        self,
        act: Action,
        cur: Environment,
        sim: Simulator,
        moves: list[Action],
        push: Any,
    ) -> bool:
        """Append ``act`` with the walk before it the style asks for (or that it needs)."""
        wanted = []
        for role in self.walk_roles(act.name):
            obj = _role_object(act, role, cur)
            if obj and obj != ROBOT:
                wanted.append(Action("moveto", (obj,)))
        runs = sim.step(cur, act).applicable
        if runs and wanted and self.walks_before(act.name):
            first = wanted[0]
            if not _near(cur, first.args[0]) or self.walks_when_near:
                r = sim.step(cur, first)
                if sim.step(r.env, act).applicable:
                    push(first)
                    return bool(push(act))
        if runs:
            return bool(push(act))
        for mv in [*wanted, *moves]:  # the style's walks first, then the planner's own
            r = sim.step(cur, mv)
            if r.applicable and sim.step(r.env, act).applicable:
                push(mv)
                return bool(push(act))
        return False

    @staticmethod
    def _close(door_host: tuple[str, str], push: Any, cur: Environment) -> None:
        door, host = door_host
        if not _near(cur, host):
            push(Action("moveto", (host,)))
        push(Action("close", (door,)))

    # --- files ----------------------------------------------------------------------------

    def to_json(self) -> dict[str, Any]:
        """A JSON-ready dict of the counts."""
        return {
            "walks": {k: dict(v) for k, v in self.walks},
            "redundant": self.redundant,
            "no_walk": self.no_walk,
            "opened": self.opened,
            "not_opened": self.not_opened,
            "closed": self.closed,
            "left_open": self.left_open,
            "waits": dict(self.waits),
            "kinds": dict(self.kinds),
            "load_order": {k: [a, b] for k, a, b in self.load_order},
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> Style:
        """A style written by :meth:`to_json`; ``InputError`` names a malformed field."""
        try:
            walks = tuple(
                (str(k), tuple(sorted((str(r), int(n)) for r, n in v.items())))
                for k, v in sorted(data.get("walks", {}).items())
            )
            ints = {f: int(data.get(f, 0)) for f in _COUNTS}
            waits = tuple(sorted((str(k), int(n)) for k, n in data.get("waits", {}).items()))
            kinds = tuple(sorted((str(k), int(n)) for k, n in data.get("kinds", {}).items()))
            order = tuple(
                sorted((str(k), int(a), int(b)) for k, (a, b) in data.get("load_order", {}).items())
            )
        except (AttributeError, TypeError, ValueError) as exc:
            raise InputError(f"style: malformed counts ({exc})") from None
        return cls(walks, **ints, waits=waits, kinds=kinds, load_order=order)

    def save(self, path: str | Path) -> None:
        write_atomic(Path(path), json.dumps(self.to_json(), indent=1, sort_keys=True) + "\n")


def load_style(path: str | Path) -> Style:
    """Read a style file; ``InputError`` naming the file when it is missing or malformed."""
    try:
        data = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise InputError(f"{path}: cannot read style file ({exc})") from None
    if not isinstance(data, dict):
        raise InputError(f"{path}: a style file holds a JSON object")
    try:
        return Style.from_json(data)
    except InputError as exc:
        raise InputError(f"{path}: {exc}") from None


def learn_style(segments: Iterable[Sequence[tuple[Environment, Action]]]) -> Style:
    """Count the habits of :class:`Style` in demonstrated segments, each a sequence of
    ``(environment before the action, action)`` (one segment per aligned clause)."""
    walks: dict[str, Counter[str]] = {}
    kinds: Counter[str] = Counter()
    waits: Counter[str] = Counter()
    c = Counter[str]()
    order: Counter[tuple[str, bool]] = Counter()
    for seg in segments:
        seg = list(seg)
        order.update(_load_order(seg))
        opened_here: dict[str, int] = {}
        for i, (env, act) in enumerate(seg):
            kinds[act.name] += 1
            if i + 1 < len(seg) and seg[i + 1][1].name == "wait":
                waits[act.name] += 1
            if act.name == "open":
                opened_here.setdefault(act.args[0], i)
            if act.name != "moveto":
                prev = seg[i - 1] if i else None
                role = NONE
                if prev is not None and prev[1].name == "moveto":
                    role = next(
                        (r for r in ROLES if _role_object(act, r, env) == prev[1].args[0]), OTHER
                    )
                    if role != OTHER:
                        c["redundant" if _near(prev[0], prev[1].args[0]) else "walked"] += 1
                elif any(_near(env, o) for o in act.objects):
                    c["no_walk"] += 1
                walks.setdefault(act.name, Counter())[role] += 1
            box = _container(act, env)
            shut = {d for d, _ in _closed_doors(seg[0][0], box)} if box else set()
            if shut:  # the container was closed when the clause began
                before = {a.args[0] for _, a in seg[:i] if a.name == "open"}
                c["opened" if before & shut else "not_opened"] += 1
        for door, i in opened_here.items():
            later = any(a.name == "close" and a.args[0] == door for _, a in seg[i + 1 :])
            c["closed" if later else "left_open"] += 1
    return Style(
        tuple((k, tuple(sorted(v.items()))) for k, v in sorted(walks.items())),
        c["redundant"],
        c["no_walk"],
        c["opened"],
        c["not_opened"],
        c["closed"],
        c["left_open"],
        tuple(sorted(waits.items())),
        tuple(sorted(kinds.items())),
        tuple(sorted((k, order[(k, True)], order[(k, False)]) for k in {k for k, _ in order})),
    )
