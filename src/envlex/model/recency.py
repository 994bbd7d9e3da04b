"""What anaphora remembers of a text so far: the objects most recently touched or named.

Grounding reads an anaphor ("it", "them") by recency (:class:`~envlex.language.grounding.
GroundingContext`): the objects of the actions so far, oldest first. With ``[model]
mention_recency`` the objects a clause's descriptions named come after its actions' objects,
so that an entry which also touched something else does not take the anaphor of the next
clause with it. With ``[envlex] anaphora_switches`` an anaphor of a clause that switches
something on or off reads only things with a knob or button (:func:`switchable`).
"""

from __future__ import annotations

from collections.abc import Sequence

from envlex.language.verbs import SWITCH_PARTICLES, clause_particles
from envlex.semantics.logical_form import LogicalForm
from envlex.world.action import Action
from envlex.world.environment import ROBOT, Environment
from envlex.world.instruction import Clause
from envlex.world.switches import switches_of


def recent_objects(actions: Sequence[Action], limit: int) -> tuple[str, ...]:
    """The objects of the last actions, one per occurrence, oldest first (robot left out)."""
    objs = tuple(o for a in actions for o in a.objects if o != ROBOT)
    return objs[-limit:] if limit > 0 else ()


def mentioned_last(
    recent: tuple[str, ...], form: LogicalForm, ground: Sequence[str | None], limit: int
) -> tuple[str, ...]:
    """``recent`` followed by the clause's described objects (``ground``, argmax ρ per
    description) that ``form`` involves, the first description's last."""
    objs = set(form.objects)
    said = tuple(o for o in reversed(ground) if o is not None and o in objs)
    out = recent + said
    return out[-limit:] if limit > 0 else ()


def switchable(clause: Clause, env: Environment, recent: Sequence[str]) -> frozenset[str]:
    """What an anaphor of a clause that switches something on or off can read: the objects
    it could read otherwise (``recent``, and what the robot holds) that have a knob or a
    button ("put the mug in the microwave and turn it on": the microwave, not the mug).
    Empty, which leaves the anaphor as it is, for another clause and when none has one."""
    if not any(d.anaphor for d in clause.descriptions):
        return frozenset()
    if not SWITCH_PARTICLES & set(clause_particles(clause)):
        return frozenset()
    controls = switches_of(env)
    return frozenset(o for o in (*recent, *env.held) if any(s.power for s in controls.get(o, ())))
