"""What a run did, for people and programs: :class:`RunReport`, its text and its JSON.

``envlex run`` prints :func:`format_report` (or :func:`report_json` with ``--json``); the
same JSON object is what every other front end (the demo, a server) hands out.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

from envlex.semantics.plausibility import TRIMMED
from envlex.world.action import Action
from envlex.world.environment import Atom, Environment
from envlex.world.instruction import Clause, ClauseTrace, Condition

#: Exit statuses of a run: success (at least one clause grounded); no clause grounded, the
#: planner having answered (unsolvable, or plans the simulator refuted); no clause grounded
#: and the planner failed (an error or a time-out, the run's time limit included).
EXIT_OK = 0
EXIT_NONE_GROUNDED = 3
EXIT_PLANNER_FAILED = 4

#: Planner outcomes that are failures of the planner rather than answers about the goal.
FAILURES = frozenset({"error", "timeout"})

_CONTROL = re.compile(r"[\x00-\x08\x0a-\x1f\x7f-\x9f\u200b-\u200f\u202a-\u202e\u2066-\u2069]")


def printable(text: str) -> str:
    """``text`` with control and bidirectional-formatting characters escaped (``\\x1b``),
    so a message or report cannot move a terminal's cursor or reorder what it shows."""
    return _CONTROL.sub(lambda m: m.group(0).encode("unicode_escape").decode("ascii"), text)

_ORIGIN_RE = re.compile(r"\b(train|test) (\S+?)#(\d+)\b")


@dataclass(frozen=True)
class ClauseReport:
    """One clause: what was parsed and what the model did with it."""

    index: int
    clause: Clause
    trace: ClauseTrace
    origin_text: str = ""
    problem_file: str = ""

    @property
    def grounded(self) -> bool:
        return bool(self.trace.postcondition)

    @property
    def planner_outcomes(self) -> list[dict[str, str]]:
        """Each planner call's answer for this clause (status and message)."""
        return list(self.trace.extra.get("planner_outcomes") or [])

    @property
    def skipped(self) -> str:
        """Why the clause was not carried out at all (a condition of its branch is false in
        the environment it was reached in, or the text says not to do it), or ``""``."""
        return str(self.trace.extra.get("skipped") or "")

    @property
    def planner_failed(self) -> bool:
        """Not grounded, and the planner failed (error or time-out) rather than answered."""
        return not self.grounded and any(
            o.get("status") in FAILURES for o in self.planner_outcomes
        )


@dataclass(frozen=True)
class RunReport:
    """Everything ``envlex run`` shows for one text."""

    text: str
    env_source: str
    initial: Environment
    final: Environment
    clauses: tuple[ClauseReport, ...]
    actions: tuple[Action, ...]
    inapplicable: int
    parser: str = "envlex"
    model: str = ""
    planner: str = ""
    timings: dict[str, float] = field(default_factory=dict)
    planner_stats: dict[str, Any] = field(default_factory=dict)
    pddl_dir: str = ""

    @property
    def grounded(self) -> int:
        return sum(c.grounded for c in self.clauses)

    @property
    def added(self) -> list[Atom]:
        return sorted(self.initial.diff(self.final)[0])

    @property
    def removed(self) -> list[Atom]:
        return sorted(self.initial.diff(self.final)[1])

    @property
    def time_limited(self) -> bool:
        """Whether the run's time limit cut it short."""
        return any(
            "time limit" in o.get("message", "") for c in self.clauses for o in c.planner_outcomes
        )

    @property
    def exit_status(self) -> int:
        if self.grounded:
            return EXIT_OK
        if self.clauses and all(c.skipped for c in self.clauses):
            return EXIT_OK  # nothing to do (conditions false, or negated) is the answer
        if any(c.planner_failed for c in self.clauses):
            return EXIT_PLANNER_FAILED
        return EXIT_NONE_GROUNDED


#: ``(kind, example id, clause number) -> the clause's sentence`` (``None`` if unknown).
Lookup = Callable[[str, str, int], "str | None"]


def describe_origin(trace: ClauseTrace, lookup: Lookup | None) -> str:
    """Where the chosen postcondition came from, in words."""
    if not trace.postcondition:
        return ""
    verb = trace.origin.split(" ")[0] if trace.origin else ""
    m = _ORIGIN_RE.search(trace.origin or "")
    if trace.source == "search":
        return "test-time search (environment-driven; no lexicon entry of this verb was chosen)"
    if trace.source == "backoff":
        # origin: "<known verb> verb 'x' backed off to 'y' (WordNet: ...), train N#M"
        how = trace.origin.split(" ", 1)[1] if " " in trace.origin else trace.origin
        how = _ORIGIN_RE.sub("", how).rstrip(", ")
        if not m:
            return how
        said = lookup(m.group(1), m.group(2), int(m.group(3))) if lookup else None
        quoted = f' "{said}"' if said else ""
        return (
            f"{how}: its lexicon entry learned from training example {m.group(2)}, "
            f"clause {int(m.group(3)) + 1}{quoted}"
        )
    if trace.source == TRIMMED:
        whole = replace(trace, source="lexicon")
        return f"{describe_origin(whole, lookup)}, kept to its literals about the described objects"
    if trace.source != "lexicon":
        return f"{trace.source or 'unknown source'} {trace.origin}".strip()
    if not m:
        return f"lexicon entry of verb {verb!r}"
    kind, ex_id, clause_no = m.group(1), m.group(2), int(m.group(3))
    said = lookup(kind, ex_id, clause_no) if lookup else None
    quoted = f' "{said}"' if said else ""
    if kind == "train":
        return (
            f"lexicon entry of verb {verb!r} learned from training example {ex_id}, "
            f"clause {clause_no + 1}{quoted}"
        )
    return (
        f"lexicon entry of verb {verb!r} found by the search on text {ex_id}, "
        f"clause {clause_no + 1}{quoted}"
    )


def _clause_json(c: ClauseReport) -> dict[str, Any]:
    cl, tr = c.clause, c.trace
    descs = [
        {
            "text": d.text,
            "head": d.head,
            "modifiers": list(d.modifiers),
            **({"relative": d.relative} if d.relative else {}),
            "anaphor": d.anaphor,
        }
        for d in cl.descriptions
    ]
    rels = [
        {
            "left": cl.descriptions[r.left].text if r.left < len(cl.descriptions) else r.left,
            "word": r.word,
            "right": cl.descriptions[r.right].text if r.right < len(cl.descriptions) else r.right,
        }
        for r in cl.relations
    ]
    cond = cl.condition
    extra = {
        k: v for k, v in tr.extra.items() if k not in ("contributions", "planner_outcomes")
    }
    return {
        "index": c.index + 1,
        "sentence": cl.sentence,
        "verb": cl.verb,
        "particles": list(cl.particles),
        "descriptions": descs,
        "relations": rels,
        "condition": _condition_json(cond),
        "guards": [_condition_json(g) for g in cl.guards],
        "skipped": c.skipped or None,
        "duration_minutes": cl.duration,
        "grounded": c.grounded,
        "postcondition": tr.postcondition or None,
        "source": tr.source or None,
        "origin": tr.origin or None,
        "origin_text": c.origin_text or None,
        "explored": tr.explored,
        "planner_calls": tr.planner_calls,
        "plan": list(tr.plan),
        "planner_outcomes": c.planner_outcomes,
        "problem_file": c.problem_file or None,
        "score_contributions": tr.extra.get("contributions"),
        "details": extra,
    }


def _condition_json(cond: Condition | None) -> dict[str, Any] | None:
    if cond is None:
        return None
    return {"kind": cond.kind, "text": cond.text, "formula": cond.postcondition()}


def report_json(rep: RunReport) -> dict[str, Any]:
    """The report as one JSON-ready object."""
    return {
        "text": rep.text,
        "environment": {
            "source": rep.env_source,
            "objects": len(rep.initial.objects),
            "atoms": len(rep.initial.atoms),
        },
        "parser": rep.parser,
        "model": rep.model,
        "planner": rep.planner,
        "clauses": [_clause_json(c) for c in rep.clauses],
        "grounded": rep.grounded,
        "actions": [str(a) for a in rep.actions],
        "inapplicable": rep.inapplicable,
        "net_change": {
            "added": [str(a) for a in rep.added],
            "removed": [str(a) for a in rep.removed],
        },
        "pddl_dir": rep.pddl_dir or None,
        "planner_stats": rep.planner_stats,
        "timings": {k: round(v, 4) for k, v in rep.timings.items()},
        "time_limited": rep.time_limited,
        "exit_status": rep.exit_status,
    }


def _alternative_lines(alts: Iterable[Mapping[str, Any]]) -> list[str]:
    """``-v``: the candidates the ranking put next, one per line with source and score."""
    return [
        f"  next: {a['postcondition']}  ({a['source']}, score {a['score']:g})" for a in alts
    ]


def _desc_line(cl: Clause, grounding: Sequence[str | None] | None = None) -> str:
    # with the model's grounding (argmax ρ per description, in the clause's environment), so
    # that a description no object of the home matches shows as such
    parts = []
    for k, d in enumerate(cl.descriptions):
        extra = " (anaphor)" if d.anaphor else ""
        if d.relative:
            extra += f" [that {d.relative}]"
        if grounding is not None and k < len(grounding):
            extra += f" -> {grounding[k] or '(no object matches)'}"
        parts.append(f"{d.text}{extra}")
    return "; ".join(parts) or "(none)"


def _rel_line(cl: Clause) -> str:
    def name(i: int) -> str:
        return cl.descriptions[i].text if 0 <= i < len(cl.descriptions) else f"#{i}"

    return "; ".join(f"{name(r.left)} -{r.word}-> {name(r.right)}" for r in cl.relations)


def format_report(rep: RunReport, verbose: bool = False) -> str:
    """The report as text for people."""
    lines = [
        f'text: "{printable(rep.text)}"',
        f"environment: {printable(rep.env_source)} ({len(rep.initial.objects)} objects, "
        f"{len(rep.initial.atoms)} true atoms)",
    ]
    if rep.model:
        lines.append(f"model: {rep.model}")
    lines.append(f"parser: {rep.parser}; planner: {rep.planner}")
    lines.append(f"clauses parsed: {len(rep.clauses)}")
    for c in rep.clauses:
        cl, tr = c.clause, c.trace
        verb = " ".join([cl.verb, *cl.particles])
        lines.append("")
        lines.append(
            f"clause {c.index + 1}: {verb}({', '.join(d.text for d in cl.descriptions)})"
            + (f'   "{printable(cl.sentence.strip())}"' if cl.sentence.strip() else "")
        )
        lines.append(f"  descriptions: {_desc_line(cl, tr.extra.get('grounding'))}")
        if cl.relations:
            lines.append(f"  relations:    {_rel_line(cl)}")
        cond = _condition_json(cl.condition)
        if cond:
            lines.append(
                f"  condition:    {cond['kind']} {cond['text']}"
                + (f"  ~ {cond['formula']}" if cond.get("formula") else "")
            )
        elif cl.guards:  # a later clause of a conditional branch
            g = cl.guards[-1]
            lines.append(f"  condition:    {g.kind} {printable(g.text)} (its branch)")
        if cl.duration:
            lines.append(f"  duration:     {cl.duration:g} minutes")
        if c.grounded:
            lines.append(f"  postcondition: {tr.postcondition}")
            lines.append(f"  from: {c.origin_text}")
            if tr.extra.get("how"):  # the envlex system's realization: how the plan was made
                lines.append(f"  carried out: {printable(str(tr.extra['how']))}")
            if verbose and tr.extra.get("entry"):
                lines.append(f"  entry: {tr.extra['entry']}  mapping: {tr.extra.get('mapping')}")
            if verbose:
                lines.extend(_alternative_lines(tr.extra.get("alternatives") or ()))
        elif c.skipped:
            lines.append(f"  skipped: {printable(c.skipped)}: no actions")
            continue
        elif c.planner_failed:
            lines.append("  postcondition: none: the planner failed, no actions for this clause")
        else:
            lines.append("  postcondition: none satisfiable: no actions for this clause")
        if not c.grounded:
            if verbose:
                lines.extend(_alternative_lines(tr.extra.get("alternatives") or ()))
            for k, o in enumerate(c.planner_outcomes, start=1):
                why = f": {printable(o['message'])}" if o.get("message") else ""
                lines.append(f"  planner call {k}: {o.get('status')}{why}")
        lines.append(
            f"  considered: {tr.explored} logical forms, {tr.planner_calls} planner call(s)"
        )
        late = sum(o.get("status") == "timeout" for o in c.planner_outcomes)
        if late:
            lines.append(
                f"  planner timed out on {late} of {tr.planner_calls} call(s) "
                "([planner] timeout, [run] time_limit)"
            )
        if tr.plan:
            lines.append(f"  plan ({len(tr.plan)} actions): " + "; ".join(tr.plan))
        elif c.grounded:
            lines.append("  plan: none needed (the postcondition already holds)")
        if c.problem_file:
            lines.append(f"  PDDL problem: {c.problem_file}")
    lines.append("")
    added, removed = rep.added, rep.removed
    lines.append(f"net change ({len(added)} added, {len(removed)} removed):")
    lines += [f"  + {a}" for a in added] + [f"  - {a}" for a in removed]
    if not added and not removed:
        lines.append("  (none)")
    total = rep.timings.get("total_s")
    skipped = sum(bool(c.skipped) for c in rep.clauses)
    lines.append(
        f"result: {rep.grounded} of {len(rep.clauses)} clause(s) grounded"
        + (f", {skipped} skipped" if skipped else "")
        + f", {len(rep.actions)} action(s), {rep.inapplicable} inapplicable"
        + (f"; {total:.2f} s" if total else "")
    )
    if rep.time_limited:
        lines.append(
            "time limit reached: the clauses after it got no planner call (raise it with "
            "--time-limit SECONDS or [run] time_limit)"
        )
    if rep.pddl_dir:
        lines.append(f"PDDL written to {rep.pddl_dir}")
    if verbose and rep.planner_stats:
        lines.append("planner: " + ", ".join(f"{k} {v}" for k, v in rep.planner_stats.items()))
    return "\n".join(lines)
