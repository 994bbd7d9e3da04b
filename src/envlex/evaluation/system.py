"""What every system (baseline or model) is to the experiment: text in, actions out."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

from envlex.language.clause import Clause
from envlex.world.action import Action
from envlex.world.environment import Environment


@dataclass(frozen=True)
class TextInput:
    """One instruction to carry out: its clauses (from some parser) and the start environment."""

    id: int | str
    text: str
    clauses: tuple[Clause, ...]
    initial: Environment


@dataclass(frozen=True)
class ClauseTrace:
    """What a system did for one clause, for people and for ``examples.jsonl``."""

    clause: str
    postcondition: str = ""
    source: str = ""  # "lexicon", "search", "template", "chance", "veil", "" when none
    origin: str = ""  # e.g. the training verb/example a lexicon entry came from
    explored: int = 0  # logical forms considered
    planner_calls: int = 0
    plan: tuple[str, ...] = ()
    extra: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class TextPrediction:
    """A system's answer for one text: the actions it would execute, with a per-clause trace."""

    actions: tuple[Action, ...]
    trace: tuple[ClauseTrace, ...] = ()


class System(Protocol):
    """A system of Table 3. ``grows`` is true when its lexicon grows across test texts, so
    texts must run in order in one process."""

    name: str
    grows: bool

    def predict(self, inp: TextInput) -> TextPrediction: ...
