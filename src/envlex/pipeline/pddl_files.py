"""The PDDL a run gave its planner, written out for people to inspect (``--emit-pddl``).

The directory must be new, empty, or one envlex wrote before (it holds :data:`MARKER`); in
that last case the files of the earlier run are removed first, so no stale ``clause-05.pddl``
stays beside the new ones. Nothing is written through a symbolic link.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from envlex.errors import InputError
from envlex.planning.pddl import domain_text, problem_text
from envlex.planning.relevance import prune as prune_env
from envlex.protocols import Simulator
from envlex.semantics.logical_form import parse_postcondition
from envlex.world.action import Action
from envlex.world.environment import Environment
from envlex.world.instruction import Clause, ClauseTrace


def write_pddl(
    out_dir: Path,
    initial: Environment,
    clauses: Sequence[Clause],
    traces: Sequence[ClauseTrace],
    simulator: Simulator,
    *,
    prune: bool = False,
) -> dict[int, str]:
    """Write ``domain.pddl`` and ``clause-NN.pddl`` (+ ``.plan``) per grounded clause.

    Each problem starts from the environment the clause's plan ran in (the earlier plans
    simulated), with the whole home. With ``prune`` (``[planning] prune``) the planner first
    got the same problem with only the goal's neighbourhood (:mod:`envlex.planning.relevance`),
    and its plan was checked in the whole home: that problem is ``clause-NN.pruned.pddl``,
    written where the pruning left something out, so that a PDDL planner run by hand on it
    sees what envlex's planner saw. Returns the (whole-home) problem file of each grounded
    clause, by clause index.
    """
    prepare_directory(out_dir)
    _write(out_dir / MARKER, "written by envlex run --emit-pddl; its files are replaced\n")
    _write(out_dir / "domain.pddl", domain_text())
    written: dict[int, str] = {}
    env = initial
    for i, tr in enumerate(traces):
        if tr.postcondition:
            goal = sorted(parse_postcondition(tr.postcondition))
            name = f"clause-{i + 1:02d}"
            text = problem_text(env, goal, name=f"envlex-{name}")
            head = (
                f"; envlex run, clause {i + 1}: {clauses[i]}\n"
                f"; goal (postcondition): {tr.postcondition}\n"
            )
            _write(out_dir / f"{name}.pddl", head + text)
            small = prune_env(env, goal) if prune else env
            if small is not env:
                note = (
                    f"; the problem the planner got first: the goal's neighbourhood only, "
                    f"{len(small.objects)} of the home's {len(env.objects)} objects; its plan "
                    f"is checked in the whole home, {name}.pddl\n"
                )
                pruned = problem_text(small, goal, name=f"envlex-{name}-pruned")
                _write(out_dir / f"{name}.pruned.pddl", head + note + pruned)
            plan = "".join(f"({a.lower()})\n" for a in tr.plan) or "; empty plan\n"
            _write(out_dir / f"{name}.plan", plan)
            written[i] = str(out_dir / f"{name}.pddl")
        acts = [Action.parse(a) for a in tr.plan]
        if acts:
            env = simulator.run(env, acts).env
    return written


#: The file that marks a directory envlex wrote PDDL into.
MARKER = ".envlex-pddl"
_OURS = ("domain.pddl", "clause-*.pddl", "clause-*.plan")  # also clause-NN.pruned.pddl


def prepare_directory(out_dir: Path) -> None:
    """Make ``out_dir`` ready: create it, or empty what an earlier run wrote there.

    Raises :class:`InputError` for a symbolic link, a file, or a directory with files envlex
    did not write (nothing is changed then).
    """
    if out_dir.is_symlink():
        raise InputError(f"{out_dir}: is a symbolic link; give a real directory for the PDDL")
    if out_dir.exists():
        if not out_dir.is_dir():
            raise InputError(f"{out_dir}: exists and is not a directory")
        entries = list(out_dir.iterdir())
        if entries and not (out_dir / MARKER).is_file():
            raise InputError(
                f"{out_dir}: not empty and not written by envlex; give a new or empty directory"
            )
        for pattern in _OURS:
            for old in out_dir.glob(pattern):
                if old.is_symlink() or old.is_file():
                    old.unlink()
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise InputError(f"{out_dir}: cannot create: {exc.strerror}") from None


def _write(path: Path, text: str) -> None:
    # O_NOFOLLOW: a link planted where a file goes is refused, not followed.
    flags = os.O_WRONLY | os.O_CREAT | os.O_TRUNC | getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags, 0o644)
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            fh.write(text)
    except OSError as exc:
        raise InputError(f"{path}: cannot write: {exc.strerror}") from None
