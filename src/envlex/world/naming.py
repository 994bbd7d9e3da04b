"""VEIL names in PDDL and the wiring of an object set: one mapping for compiler and simulator.

PDDL identifiers are the VEIL names in lower case (``Tv_1PowerButton`` -> ``tv_1powerbutton``);
a state name that would clash with an object name gets the prefix ``st-``. The relation words
of ``keep`` are the domain constants ``onto``/``into``/``inside``. The *wiring* of the objects
(which knob lights which fire, which button switches which device, what a receptacle can hold,
...) is derived from object names, categories and affordances alone, and becomes static facts
of the problem. :func:`ground_action` maps a VEIL action to its PDDL schema and arguments.

The problem compiler (:mod:`envlex.planning.pddl`) and the simulator
(:mod:`envlex.world.simulator`) both use this one naming, so a plan and a simulated action
mean the same thing.
"""

from __future__ import annotations

import re
from collections.abc import Container, Iterable, Mapping
from dataclasses import dataclass
from functools import lru_cache

from envlex.world.action import ACTION_NAMES, KEEP_RELATIONS, Action
from envlex.world.environment import ROBOT, Atom, Environment, category_of

#: ``keep`` relation words and their domain constants.
RELATION_CONSTANTS: Mapping[str, str] = {"On": "onto", "In": "into", "Inside": "inside"}
RELATION_WORDS: Mapping[str, str] = {v: k for k, v in RELATION_CONSTANTS.items()}

#: Contents: states that flow between objects (poured, filled, squeezed, added).
CONTENTS: tuple[str, ...] = (
    "CanadaDry",
    "CD",
    "Chocolate",
    "Coffee",
    "Coke",
    "Egg",
    "EnergyDrink",
    "IceCream",
    "Ramen",
    "Salt",
    "Vanilla",
    "Water",
)
#: TV channels, in channel-up order (cyclic).
CHANNELS: tuple[str, ...] = tuple(f"Channel{i}" for i in range(1, 7))
#: Stocks a tool can take a portion of (a spoon takes scoops from the ice cream).
STOCKS: tuple[str, ...] = ("HasChips", "ScoopsLeft")
#: States set by switches, doors and buttons (``StoveFireN`` are added by the wiring).
SWITCH_STATES: tuple[str, ...] = (
    "DoorIsOpen",
    "IsOn",
    "IsOpen",
    "LeftDoorIsOpen",
    "MicrowaveIsOn",
    "RightDoorIsOpen",
    "TapIsOn",
    "WaterDispenserIsOpen",
)
#: Other state names of the household (levels).
OTHER_STATES: tuple[str, ...] = ("Volume",)

# --- category knowledge used by the wiring (per category, never per example) ---------------

#: What a vessel (an ``IsPourable`` object) can hold.
_VESSEL_HOLDS = (
    "CanadaDry",
    "Chocolate",
    "Coffee",
    "Coke",
    "EnergyDrink",
    "IceCream",
    "Ramen",
    "Salt",
    "Vanilla",
    "Water",
)
#: What other receptacles can hold, by category.
_CATEGORY_HOLDS: Mapping[str, tuple[str, ...]] = {
    "Plate": ("Chocolate", "Egg", "IceCream", "Ramen", "Salt", "Vanilla"),
    "Xbox": ("CD",),
}
#: What adding an ingredient of a category gives the receptacle.
_CONFERS: Mapping[str, str] = {"BoiledEgg": "Egg", "Ramen": "Ramen", "Salt": "Salt"}
#: Portions (pseudo-objects named in ``add``): the stock they draw from a held tool, and
#: the content they give.
_PORTIONS: Mapping[str, tuple[str, str]] = {"IceCreamScoop": ("ScoopsLeft", "IceCream")}
#: The power state of a device category (toggled by its power button).
_POWER_STATE: Mapping[str, str] = {"Fridge": "WaterDispenserIsOpen", "Microwave": "MicrowaveIsOn"}
_DEFAULT_POWER = "IsOn"
#: Devices that fill what the robot holds while their power state is on.
_DISPENSES: Mapping[str, str] = {"Fridge": "Water"}
#: Objects opened by a whole-object gesture (not a door part), and the state it sets.
_OPEN_STATE: Mapping[str, str] = {"BagOfChips": "IsOpen"}
_DOOR_PARTS: Mapping[str, str] = {
    "LeftDoor": "LeftDoorIsOpen",
    "RightDoor": "RightDoorIsOpen",
    "Door": "DoorIsOpen",
}
#: Door parts whose opening stops the device (the fridge's dispenser sits in its left door).
_STOPPING_DOORS = ("LeftDoor", "Door")
#: A knob on a fixture without burners is a tap: it runs water onto its host.
_TAP_STATE, _TAP_CONTENT = "TapIsOn", "Water"

_IDENT_RE = re.compile(r"^[a-z][a-z0-9_-]*$")

#: Schemas whose PDDL arguments after the first are fixed by a static wiring fact.
WIRED: Mapping[str, str] = {"turn": "knob", "press": "button", "open": "door", "close": "door"}


def ident(name: str) -> str:
    out = re.sub(r"[^a-z0-9_-]", "_", name.lower())
    if not _IDENT_RE.match(out):
        out = "o" + out
    return out


def _state_kind(state: str) -> str:
    if state in CONTENTS:
        return "content"
    if state in CHANNELS:
        return "channel"
    if state in STOCKS:
        return "stock"
    if state in SWITCH_STATES or re.fullmatch(r"[A-Za-z]+Fire\d+", state):
        return "switchstate"
    return "statename"


# --------------------------------------------------------------------------- wiring


def _fact(pred: str, *args: str) -> tuple[str, ...]:
    return (pred, *args)


def wiring(names: tuple[str, ...], affs: Mapping[str, frozenset[str]]) -> list[tuple[str, ...]]:
    """Static wiring facts in VEIL spelling: ``(pred, arg, ...)`` for the objects ``names``
    with affordances ``affs``."""
    present = set(names)
    cats = {n: category_of(n) for n in names}
    out: list[tuple[str, ...]] = []

    def prefix_object(name: str) -> str | None:
        """The longest other object name that ``name`` starts with."""
        best = None
        for other in names:
            if (
                other != name
                and name.startswith(other)
                and (best is None or len(other) > len(best))
            ):
                best = other
        return best

    for n in names:
        cat = cats[n]
        # knobs: "StoveKnob_k" lights fire k of the stove; a knob without burners is a tap
        if cat.endswith("Knob") and cat != "Knob":
            host = cat[: -len("Knob")]
            if host in present:
                m = re.search(r"_(\d+)$", n)
                burners = [o for o in names if cats[o] == f"{host}Fire"]
                if burners and m:
                    out.append(_fact("knob", n, host, host, f"{host}Fire{m.group(1)}"))
                elif not burners:
                    out.append(_fact("knob", n, host, n, _TAP_STATE))
                    out.append(_fact("fills-on", n, _TAP_STATE, host, _TAP_CONTENT))
        # buttons: "<Host><Function>Button"; a remote's buttons act on the remote's device
        if n.endswith("Button") and n != "Button":
            found = prefix_object(n)
            if found is not None:
                host = found
                func = n[len(host) : -len("Button")]
                device = host
                if category_of(host).endswith("Remote"):
                    device = prefix_object(host) or host
                dcat = cats.get(device, category_of(device))
                power = _POWER_STATE.get(dcat, _DEFAULT_POWER)
                out.append(_fact("button", n, host, device, power))
                if func in ("", "Power"):
                    out.append(_fact("power-button", n))
                elif func == "VolumeUp":
                    out.append(_fact("raises", n, "Volume"))
                elif func in ("VolumeDown", "Mute"):
                    out.append(_fact("lowers", n, "Volume"))
                elif func == "ChannelUp":
                    out.append(_fact("channel-up", n))
                elif func == "ChannelDown":
                    out.append(_fact("channel-down", n))
                if dcat in _DISPENSES:
                    out.append(_fact("fills-held", device, power, _DISPENSES[dcat]))
        # doors: "<Device>LeftDoor" etc.; an openable object without door parts opens itself
        for part, st in _DOOR_PARTS.items():
            if n.endswith(part) and n[: -len(part)] in present:
                device = n[: -len(part)]
                out.append(_fact("door", n, device, device, st))
                dcat = cats[device]
                if dcat in _POWER_STATE and part in _STOPPING_DOORS:
                    out.append(_fact("opening-stops", n, _POWER_STATE[dcat]))
                break
        if "Openable" in affs.get(n, ()) and not any(
            o in present for o in (n + "LeftDoor", n + "RightDoor")
        ):
            out.append(_fact("door", n, n, n, "DoorIsOpen"))
            if cat in _POWER_STATE:
                out.append(_fact("opening-stops", n, _POWER_STATE[cat]))
        if cat in _OPEN_STATE:
            out.append(_fact("door", n, n, n, _OPEN_STATE[cat]))
        # what receptacles hold, what ingredients give
        holds = set(_CATEGORY_HOLDS.get(cat, ()))
        if "IsPourable" in affs.get(n, ()):
            holds |= set(_VESSEL_HOLDS)
        out.extend(_fact("can-hold", n, c) for c in sorted(holds))
        if "IsPlaceableOn" in affs.get(n, ()):
            out.append(_fact("keepable", "onto", n))
        if "IsPlaceableIn" in affs.get(n, ()):
            out.extend(_fact("keepable", r, n) for r in ("into", "inside"))
        if "IsAddable" in affs.get(n, ()) or cat in _PORTIONS:
            out.append(_fact("ingredient", n))
        if cat in _CONFERS:
            out.append(_fact("confers", n, _CONFERS[cat]))
        if cat in _PORTIONS:
            stock, content = _PORTIONS[cat]
            out.append(_fact("isportion", n))
            out.append(_fact("portion", n, stock, content))
    if any(cats[n] == "Tv" for n in names):
        for a, b in zip(CHANNELS, CHANNELS[1:] + CHANNELS[:1], strict=True):
            out.append(_fact("next-channel", a, b))
    return out


# --------------------------------------------------------------------------- naming


@dataclass(frozen=True)
class Naming:
    """The reversible VEIL <-> PDDL name mapping and static facts of one object set."""

    objects: Mapping[str, str]  # VEIL object -> PDDL
    states: Mapping[str, str]  # VEIL state name -> PDDL
    object_of: Mapping[str, str]  # PDDL -> VEIL object
    state_of: Mapping[str, str]  # PDDL -> VEIL state
    statics: frozenset[tuple[str, ...]]  # PDDL static atoms (pred, args...)
    types: Mapping[str, str]  # PDDL object -> its most specific type (thing/device/tap/tool)
    wired: Mapping[tuple[str, str], tuple[str, ...]]  # (schema pred, VEIL obj) -> PDDL args

    def obj(self, name: str) -> str:
        try:
            return self.objects[name]
        except KeyError:
            raise ValueError(f"unknown object {name!r}") from None

    def state(self, name: str) -> str:
        if name not in self.states:
            raise ValueError(f"unknown state name {name!r}")
        return self.states[name]

    def atom(self, a: Atom) -> tuple[str, ...]:
        """An environment atom as a PDDL tuple ``(pred, args...)``."""
        if a.pred == "state" and len(a.args) == 2:
            return ("state", self.obj(a.args[0]), self.state(a.args[1]))
        return (a.pred.lower(), *(self.obj(x) for x in a.args))

    def veil_atom(self, t: tuple[str, ...]) -> Atom:
        """A PDDL fluent tuple back as an environment atom."""
        pred = _FLUENT_CASE[t[0]]
        if pred == "state":
            return Atom(pred, (self.object_of[t[1]], self.state_of[t[2]]))
        return Atom(pred, tuple(self.object_of[x] for x in t[1:]))


_FLUENT_CASE = {"state": "state", "near": "Near", "grasping": "Grasping", "on": "On", "in": "In"}


def _env_key(env: Environment) -> tuple:
    mentioned = sorted({x for a in env.atoms for x in a.objects} - set(env.names))
    states = sorted({a.args[1] for a in env.atoms if a.pred == "state" and len(a.args) == 2})
    return (tuple((o.name, o.affordances) for o in env.objects), tuple(mentioned), tuple(states))


def naming(env: Environment, extra_states: Iterable[str] = ()) -> Naming:
    """The naming and static facts for ``env`` (cached per object set and state names)."""
    key = _env_key(env)
    return _naming(key[0], key[1], tuple(sorted(set(key[2]) | set(extra_states))))


#: Identifiers no object or state may take: the domain's constants, its types and PDDL's own
#: words (an object named ``And`` or ``Thing`` would confuse a planner's parser).
RESERVED: frozenset[str] = frozenset(
    {"robot", "onto", "into", "inside", "object", "thing", "device", "tap", "tool"}
    | {"content", "channel", "stock", "switchstate", "statename"}
    | {"and", "or", "not", "either", "imply", "forall", "exists", "when", "define"}
    | {"domain", "problem", "increase", "decrease", "assign"}
)


def unique_ident(name: str, taken: Container[str], prefix: str = "") -> str:
    """``prefix + ident(name)``, or with ``-2``, ``-3``, ... appended when that is reserved or
    taken. PDDL is case-insensitive, so ``Plate_1`` and ``plate_1`` must differ somewhere;
    VEIL names hold no ``-``, so a suffixed identifier never equals a plain one."""
    base = prefix + ident(name)
    if base not in taken and base not in RESERVED:
        return base
    k = 2
    while f"{base}-{k}" in taken:
        k += 1
    return f"{base}-{k}"


class _Either:
    """Membership in either of two mappings, without copying them."""

    def __init__(self, a: Container[str], b: Container[str]) -> None:
        self.a, self.b = a, b

    def __contains__(self, x: object) -> bool:
        return x in self.a or x in self.b


@lru_cache(maxsize=4096)
def _naming(objs: tuple, mentioned: tuple[str, ...], env_states: tuple[str, ...]) -> Naming:
    affs = {n: a for n, a in objs}
    names = tuple(sorted(set(affs) | set(mentioned)))
    objects: dict[str, str] = {}
    object_of: dict[str, str] = {ROBOT.lower(): ROBOT} if ROBOT in names else {}
    for n in names:
        p = "robot" if n == ROBOT else unique_ident(n, object_of)
        objects[n], object_of[p] = p, n
    facts = wiring(tuple(n for n in names if n in affs), affs)
    wired_states = {
        a
        for f in facts
        for a in f[1:]
        if a not in affs and a not in mentioned and a not in RELATION_WORDS
    }
    vocab = set(CONTENTS) | set(STOCKS) | set(SWITCH_STATES) | set(OTHER_STATES) | set(env_states)
    vocab |= wired_states
    if any(category_of(n) == "Tv" for n in names):
        vocab |= set(CHANNELS)
    states: dict[str, str] = {}
    state_of: dict[str, str] = {}
    for s in sorted(vocab):
        p = ident(s)
        if p in object_of or p in RESERVED or p in state_of:
            p = unique_ident(s, _Either(state_of, object_of), prefix="st-")
        states[s], state_of[p] = p, s

    def conv(x: str) -> str:
        if x in RELATION_WORDS:
            return x
        return objects[x] if x in objects else states[x]

    statics: set[tuple[str, ...]] = set()
    for n, a in affs.items():
        statics.update((aff.lower(), objects[n]) for aff in a)
    wired: dict[tuple[str, str], tuple[str, ...]] = {}
    # most specific type of each object: tap > device > tool > thing
    rank = {"thing": 0, "tool": 1, "device": 2, "tap": 3}
    types = {p: "thing" for p in object_of}

    def promote(p: str, t: str) -> None:
        if rank[t] > rank[types[p]]:
            types[p] = t

    for n, a in affs.items():
        if "IsScoopable" in a:
            promote(objects[n], "tool")
    for f in facts:
        t = (f[0], *(conv(x) for x in f[1:]))
        statics.update(_split_fact(t))
        if f[0] in ("knob", "button", "door"):
            wired.setdefault((f[0], f[1]), t[2:])
            promote(t[3], "device")
        elif f[0] == "fills-on":
            promote(t[1], "tap")
        elif f[0] == "fills-held":
            promote(t[1], "device")
    return Naming(objects, states, object_of, state_of, frozenset(statics), types, wired)


def _split_fact(t: tuple[str, ...]) -> list[tuple[str, ...]]:
    """The domain's binary facts for one wiring tuple (small signatures keep grounding cheap)."""
    pred = t[0]
    if pred in ("knob", "button", "door"):
        x, h, d, st = t[1:]
        return [(f"is-{pred}", x), ("host", x, h), ("switches", x, d), ("switch-state", x, st)]
    if pred == "fills-on":
        d, st, p, c = t[1:]
        return [("tap-of", p, d), ("tap-state", d, st), ("tap-content", d, c)]
    if pred == "fills-held":
        return [("dispenses", t[1], t[3])]
    if pred == "portion":
        return [("portion-stock", t[1], t[2]), ("portion-content", t[1], t[3])]
    return [t]


def static_facts(env: Environment) -> frozenset[Atom]:
    """Static facts of the problem (affordances and wiring), as atoms in PDDL spelling."""
    return frozenset(Atom(t[0], t[1:]) for t in naming(env).statics)


def is_switch_state(state: str) -> bool:
    """Whether ``state`` is set only by a knob, button or door (``IsOn``, ``StoveFire2``)."""
    return _state_kind(state) == "switchstate"


# --------------------------------------------------------------------------- actions


def ground_action(
    action: Action, env: Environment, nm: Naming | None = None
) -> tuple[str, tuple[str, ...]]:
    """The PDDL schema name and arguments of a VEIL action; ``ValueError`` if it has none."""
    nm = nm or naming(env)
    name, args = action.name, action.args
    if name not in ACTION_NAMES:
        raise ValueError(f"unknown action {name!r}")

    def need(n: int) -> None:
        if len(args) != n:
            raise ValueError(f"{action}: {name} takes {n} argument(s)")

    if name == "wait":
        need(0)
        return name, ()
    if name in ("moveto", "grasp", "release"):
        need(1)
        return name, (nm.obj(args[0]),)
    if name == "keep":
        need(3)
        if args[1] not in KEEP_RELATIONS:
            raise ValueError(f"{action}: relation must be one of {', '.join(KEEP_RELATIONS)}")
        return name, (nm.obj(args[0]), RELATION_CONSTANTS[args[1]], nm.obj(args[2]))
    if name in WIRED:
        need(1)
        obj = nm.obj(args[0])
        wired = nm.wired.get((WIRED[name], args[0]))
        if wired is None:
            raise ValueError(f"{action}: {args[0]} is not a {WIRED[name]} in this environment")
        return name, (obj, *wired)
    if name == "pour" and len(args) == 1:
        return name, (nm.obj(args[0]), nm.obj(args[0]))
    need(2)
    return name, (nm.obj(args[0]), nm.obj(args[1]))


def typed_objects(nm: Naming) -> dict[str, list[str]]:
    """The PDDL objects of a naming by their (most specific) type, including ``robot``."""
    out: dict[str, list[str]] = {"thing": [], "device": [], "tap": [], "tool": []}
    for p in sorted(nm.object_of):
        out[nm.types[p]].append(p)
    by_kind: dict[str, list[str]] = {}
    for s, p in nm.states.items():
        by_kind.setdefault(_state_kind(s), []).append(p)
    for kind in sorted(by_kind):
        out[kind] = sorted(by_kind[kind])
    return out
