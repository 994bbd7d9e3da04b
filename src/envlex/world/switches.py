"""The controls of a home: which knob, button or door sets which state on which object.

Read off the same wiring (:func:`envlex.world.naming.wiring`) that the problem compiler and the
simulator use, so "the stove is on" (a condition) and "(state Stove StoveFire2)" (a goal) mean
what a plan can do: a stove is on when a knob has lit one of its burners.
"""

from __future__ import annotations

import re
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache

from envlex.world.environment import Environment, ObjectInfo
from envlex.world.last import LastByIdentity
from envlex.world.naming import wiring

#: The kinds of control that switch a device on or off (a door opens it).
POWER_KINDS: frozenset[str] = frozenset({"knob", "button"})


@dataclass(frozen=True)
class Switch:
    """One control of the wiring: a knob, button or door ``part`` that sets ``state`` on
    ``device`` (``kind`` is ``knob``, ``button`` or ``door``)."""

    kind: str
    part: str
    device: str
    state: str

    @property
    def power(self) -> bool:
        """Whether it switches its device on or off (a knob or button, not a door)."""
        return self.kind in POWER_KINDS


def switches_of(env: Environment) -> Mapping[str, tuple[Switch, ...]]:
    """The controls each object has a say in, by VEIL name: its own knobs, buttons and doors
    (as host or as the device they set), for a part the part's own control, and for a burner
    the knob that lights it. What "the stove is on" or "the fridge door is open" means in
    ``env``, read off the wiring (cached per object tuple, which every environment a plan
    passes through shares)."""
    objects = env.objects
    # The lru_cache hashes the whole tuple of objects on every call, and plausibility asks
    # thousands of times per clause for the same tuple: the last one is kept by identity.
    return _LAST.get((objects,), lambda: _switches(objects))


_LAST: LastByIdentity[Mapping[str, tuple[Switch, ...]]] = LastByIdentity()


@lru_cache(maxsize=256)
def _switches(objects: tuple[ObjectInfo, ...]) -> Mapping[str, tuple[Switch, ...]]:
    affs = {o.name: o.affordances for o in objects}
    out: dict[str, list[Switch]] = {}
    for fact in wiring(tuple(affs), affs):
        if fact[0] not in ("knob", "button", "door"):
            continue
        part, host, device, state = fact[1:]
        sw = Switch(fact[0], part, device, state)
        burner = re.fullmatch(r"(\w+Fire)(\d+)", state)  # the state StoveFire2 lights StoveFire_2
        lit = f"{burner.group(1)}_{burner.group(2)}" if burner else ""
        for name in dict.fromkeys((part, host, device, *([lit] if lit in affs else []))):
            out.setdefault(name, []).append(sw)
    return {k: tuple(v) for k, v in out.items()}


def burners_of(env: Environment) -> Mapping[str, tuple[str, str]]:
    """Each burner of ``env`` (``StoveFire_3``) → the device and the state its knob sets on it
    (``("Stove", "StoveFire3")``), read off the same wiring as :func:`switches_of`."""
    return _LAST_BURNERS.get((env.objects,), lambda: _burners(env))


_LAST_BURNERS: LastByIdentity[Mapping[str, tuple[str, str]]] = LastByIdentity()


def _burners(env: Environment) -> Mapping[str, tuple[str, str]]:
    out: dict[str, tuple[str, str]] = {}
    for sws in switches_of(env).values():
        for sw in sws:
            burner = re.fullmatch(r"(\w+Fire)(\d+)", sw.state)
            lit = f"{burner.group(1)}_{burner.group(2)}" if burner else ""
            if sw.kind == "knob" and lit in env.names:
                out[lit] = (sw.device, sw.state)
    return out
