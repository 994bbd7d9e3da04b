"""What grounding knows of the past (:class:`GroundingContext`): the objects the actions so
far touched, which the recency evidence of ρ reads (:mod:`envlex.language.grounding`)."""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from functools import cached_property

from envlex.world.action import Action
from envlex.world.environment import ROBOT


@dataclass(frozen=True)
class GroundingContext:
    """What grounding knows of the past: objects touched by actions so far, oldest first.

    One entry per action object occurrence (``grasp Cup; keep Cup On Table`` gives
    ``("Cup", "Cup", "Table")``).
    """

    recent: tuple[str, ...] = ()
    #: When not empty, the only objects an anaphor can read: what the clause's words allow
    #: ("turn it on": a thing with a knob or button; :func:`envlex.model.recency.switchable`).
    anaphor_objects: frozenset[str] = frozenset()

    @classmethod
    def from_actions(cls, actions: Iterable[Action]) -> GroundingContext:
        """The context after ``actions`` (the Robot left out)."""
        return cls(tuple(o for a in actions for o in a.objects if o != ROBOT))

    @cached_property
    def recency(self) -> Mapping[str, float]:
        """``(last position + 1) / len(recent)`` for each object in ``recent``: 1 for the latest."""
        n = len(self.recent)
        return {o: (i + 1) / n for i, o in enumerate(self.recent)}
