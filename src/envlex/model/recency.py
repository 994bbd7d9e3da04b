"""What anaphora remembers of a text so far: the objects most recently touched or named.

Grounding reads an anaphor ("it", "them") by recency (:class:`~envlex.language.grounding.
GroundingContext`): the objects of the actions so far, oldest first. With ``[model]
mention_recency`` the objects a clause's descriptions named come after its actions' objects,
so that an entry which also touched something else does not take the anaphor of the next
clause with it.
"""

from __future__ import annotations

from collections.abc import Sequence

from envlex.semantics.logical_form import LogicalForm
from envlex.world.action import Action
from envlex.world.environment import ROBOT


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
