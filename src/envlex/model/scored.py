"""A scored candidate of a clause, and what inference records about each clause."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from envlex.model.features import describe
from envlex.planning.solve import Solution
from envlex.semantics.logical_form import LogicalForm, format_postcondition
from envlex.world.action import Action
from envlex.world.instruction import Clause, ClauseTrace


@dataclass(frozen=True)
class Scored:
    """A candidate with its source, score and features."""

    form: LogicalForm
    source: str  # "lexicon" or "search"
    score: float
    feats: np.ndarray = field(compare=False, repr=False)


def rank_order(c: Scored) -> tuple[float, str]:
    """The order of ranked candidates: best score first, ties by postcondition text."""
    return (-c.score, format_postcondition(c.form.postcondition))


def planner_outcome(sol: Solution) -> dict[str, str]:
    """One planner answer for the report: its status (``solved``, ``unsolvable``,
    ``timeout``, ``error``, or ``refuted`` when the simulator rejected the plan) and message."""
    status = "refuted" if sol.verified is False else sol.status.value
    return {"status": status, "message": sol.message}


#: How many of a clause's best candidates besides the chosen one its trace names.
ALTERNATIVES = 3


def alternatives(ranked: Sequence[Scored], chosen: Scored | None) -> list[dict[str, Any]]:
    """The :data:`ALTERNATIVES` best candidates other than ``chosen``, in rank order (those
    above it could not be planned): postcondition, source and score, for a person to see
    what else the ranking weighed."""
    taken = chosen.form.postcondition if chosen is not None else None
    out = [c for c in ranked[: ALTERNATIVES + 1] if c.form.postcondition != taken]
    out = out[:ALTERNATIVES]
    return [
        {
            "postcondition": format_postcondition(c.form.postcondition),
            "source": c.source,
            "score": round(c.score, 4),
        }
        for c in out
    ]


def clause_trace(
    clause: Clause,
    chosen: Scored | None,
    plan: Sequence[Action],
    calls: int,
    explored: int,
    approximated: int,
    ranked: Sequence[Scored],
    weights: np.ndarray,
    known: bool,
) -> ClauseTrace:
    """What inference reports about one clause: the chosen candidate (or none), its plan,
    the search's counts and the best of the other candidates (:func:`alternatives`)."""
    extra: dict[str, Any] = {
        "candidates": len(ranked),
        "approximated": approximated,
        "verb_known": known,
        "alternatives": alternatives(ranked, chosen),
    }
    if chosen is None:
        return ClauseTrace(str(clause), explored=explored, planner_calls=calls, extra=extra)
    entry = chosen.form.entry
    extra.update(
        score=round(chosen.score, 4),
        contributions=describe(chosen.feats, weights),
        entry=str(entry),
        mapping=dict(chosen.form.mapping),
    )
    return ClauseTrace(
        clause=str(clause),
        postcondition=format_postcondition(chosen.form.postcondition),
        source=chosen.source,
        origin=f"{entry.verb} {entry.origin}".strip() if entry.origin else entry.verb,
        explored=explored,
        planner_calls=calls,
        plan=tuple(str(a) for a in plan),
        extra=extra,
    )
