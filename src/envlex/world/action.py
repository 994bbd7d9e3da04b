"""Primitive robot actions as recorded in VEIL-500 (``keep Kettle On Sink``)."""

from __future__ import annotations

from dataclasses import dataclass

#: The 15 primitive actions, one PDDL schema each.
ACTION_NAMES: tuple[str, ...] = (
    "moveto",
    "grasp",
    "release",
    "keep",
    "place",
    "turn",
    "open",
    "close",
    "press",
    "wait",
    "pour",
    "add",
    "scoop",
    "squeeze",
    "insert",
)

#: Words that stand between the two objects of ``keep`` (``keep A On B``).
KEEP_RELATIONS: tuple[str, ...] = ("On", "In", "Inside")


@dataclass(frozen=True, order=True, slots=True)
class Action:
    """One primitive action; ``args`` are the recorded words after the name."""

    name: str
    args: tuple[str, ...] = ()

    def __str__(self) -> str:
        return " ".join((self.name, *self.args))

    @property
    def objects(self) -> tuple[str, ...]:
        """The object arguments (relation words such as ``On`` left out)."""
        if self.name == "keep":
            return tuple(a for a in self.args if a not in KEEP_RELATIONS)
        return self.args

    @classmethod
    def parse(cls, text: str) -> Action:
        """Parse ``name arg ...``; raises ``ValueError`` for an unknown action name."""
        words = text.split()
        if not words:
            raise ValueError("empty action")
        name = words[0].lower()
        if name not in ACTION_NAMES:
            raise ValueError(f"unknown action name {words[0]!r} (known: {', '.join(ACTION_NAMES)})")
        return cls(name, tuple(words[1:]))
