"""Search engines fed envlex's own ground task (:mod:`.ground`) in Fast Downward's SAS format.

Fast Downward and SymK are two programs: a Python translator (PDDL → a ground SAS task) and a
C++ search. On household problems the translator is nearly all of a call; its output is one
binary variable per atom (it finds no mutex groups here). So a :class:`GroundedPlanner`
grounds the problem itself, writes the SAS task and runs only the search binary that the
``up-fast-downward`` (or ``up-symk``) package ships, with a search configuration of its own
(``lama-first``'s by default). The plan comes back in IPC format, as from the full planner.
"""

from __future__ import annotations

import importlib.util
import json
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from envlex.errors import PlannerUnavailable
from envlex.planning.planners.base import (
    DEFAULT_TIMEOUT,
    PlanResult,
    PlanStatus,
    Step,
    children_cpu_seconds,
    excerpt,
    parse_ipc_plan,
    read_plan_file,
    run_process,
)
from envlex.planning.planners.ground import (
    GROUNDER_VERSION,
    GroundingError,
    GroundTask,
    ground_text,
)
from envlex.versions import version_label

#: Fast Downward's ``lama-first`` search (its driver's alias, without the translator).
LAMA_FIRST = (
    "let(hlm, eval_modify_costs(landmark_sum(lm_factory=lm_reasonable_orders_hps(lm_rhw()),"
    "pref=false),cost_type=one),let(hff, eval_modify_costs(ff(),cost_type=one),"
    "lazy_greedy([hff,hlm],preferred=[hff,hlm],cost_type=one,reopen_closed=false)))"
)
#: Greedy best-first search with the FF heuristic and its preferred operators only.
LAZY_FF = "let(hff,ff(),lazy_greedy([hff],preferred=[hff]))"
#: SymK's bidirectional symbolic search (shortest plans), as up-symk runs it.
SYM_BD = "sym_bd()"

#: The grounded planners by name: (search engine, ``--search`` configuration).
GROUNDED: dict[str, tuple[str, str]] = {
    "fd-grounded": ("fast-downward", LAMA_FIRST),
    "fd-grounded-ff": ("fast-downward", LAZY_FF),
    "symk-grounded": ("symk", SYM_BD),
}

# Search exit codes (Fast Downward's driver/returncodes.py; SymK shares them).
_UNSOLVABLE, _INCOMPLETE, _OUT_OF_MEMORY, _OUT_OF_TIME = 11, 12, 22, 23


@dataclass(frozen=True)
class Engine:
    """Where a search binary comes from: the Python package and the path inside it."""

    package: str
    module: str
    binary: tuple[str, ...]


ENGINES: dict[str, Engine] = {
    "fast-downward": Engine(
        "up-fast-downward", "up_fast_downward", ("downward", "builds", "release", "bin", "downward")
    ),
    "symk": Engine("up-symk", "up_symk", ("symk", "builds", "release", "bin", "downward")),
}


def search_binary(engine: str) -> Path:
    """The search program of ``engine``'s package (found without importing the package)."""
    eng = ENGINES[engine]
    spec = importlib.util.find_spec(eng.module)
    if spec is None or not spec.submodule_search_locations:
        raise PlannerUnavailable(
            f"the {engine} search engine is not installed (Python package {eng.package} "
            f"missing): install it with `pip install {eng.package}`"
        )
    path = Path(next(iter(spec.submodule_search_locations)), *eng.binary)
    if not os.access(path, os.X_OK):
        raise PlannerUnavailable(f"{eng.package} has no search program at {path}: reinstall it")
    return path


def sas_text(task: GroundTask) -> str:
    """The task in Fast Downward's translator output format (version 3), unit costs."""
    out = ["begin_version", "3", "end_version", "begin_metric", "0", "end_metric"]
    out.append(str(len(task.atoms)))
    for i, atom in enumerate(task.atoms):
        text = f"{atom[0]}({', '.join(atom[1:])})"
        # value 0: the atom holds; value 1: it does not (the translator's naming)
        out += ["begin_variable", f"var{i}", "-1", "2", f"Atom {text}", f"NegatedAtom {text}"]
        out.append("end_variable")
    out.append("0")  # mutex groups
    out.append("begin_state")
    out += ["0" if v else "1" for v in task.init]
    out.append("end_state")
    out += ["begin_goal", str(len(task.goal))]
    out += [f"{a} {0 if v else 1}" for a, v in task.goal]
    out.append("end_goal")
    out.append(str(len(task.operators)))
    for op in task.operators:
        pre = dict(op.pre)
        touched = {e.atom for e in op.effects}
        prevail = [(a, v) for a, v in op.pre if a not in touched]
        out += ["begin_operator", op.name, str(len(prevail))]
        out += [f"{a} {0 if v else 1}" for a, v in prevail]
        out.append(str(len(op.effects)))
        for e in op.effects:
            before = pre.get(e.atom)
            cond = " ".join(f"{a} {0 if v else 1}" for a, v in e.cond)
            head = f"{len(e.cond)} {cond} " if e.cond else "0 "
            pre_value = -1 if before is None else (0 if before else 1)
            out.append(f"{head}{e.atom} {pre_value} {0 if e.value else 1}")
        out += ["1", "end_operator"]
    out.append("0")  # axioms
    return "\n".join(out) + "\n"


class GroundedPlanner:
    """envlex's grounding (:mod:`.ground`) + the search program of Fast Downward or SymK.

    ``search`` is the ``--search`` argument of the program. The problem is grounded in this
    process (its CPU time counts in ``cpu_seconds``), the search runs in its own session
    with the time that is left.
    """

    def __init__(
        self,
        name: str,
        engine: str = "fast-downward",
        search: str = LAMA_FIRST,
        timeout: float = DEFAULT_TIMEOUT,
    ) -> None:
        self.name = name
        self.engine = engine
        self.search = search
        self.timeout = float(timeout)
        self.binary = search_binary(engine)
        self.identity = json.dumps(
            [name, "grounded", GROUNDER_VERSION, search, f"{ENGINES[engine].package}="
             f"{version_label(ENGINES[engine].package)}"]
        )

    def __repr__(self) -> str:
        return f"GroundedPlanner({self.name!r}, engine={self.engine!r}, timeout={self.timeout})"

    def solve(self, domain: str, problem: str, timeout: float | None = None) -> PlanResult:
        """Ground ``problem`` in ``domain`` (PDDL text), search within ``timeout`` seconds."""
        limit = self.timeout if timeout is None else float(timeout)
        start, cpu, child = time.perf_counter(), time.process_time(), children_cpu_seconds()
        status, steps, msg, proven = self._solve(domain, problem, limit, start)
        if msg:
            msg = f"{self.name}: {msg}"
        return PlanResult(
            status,
            steps,
            self.name,
            time.perf_counter() - start,
            msg,
            cpu_seconds=(time.process_time() - cpu) + (children_cpu_seconds() - child),
            proven=proven,
        )

    def _solve(
        self, domain: str, problem: str, limit: float, start: float
    ) -> tuple[PlanStatus, tuple[Step, ...], str, bool]:
        try:
            task = ground_text(domain, problem)
        except GroundingError as exc:
            return PlanStatus.ERROR, (), f"cannot ground the problem: {exc}", False
        if task.impossible:  # a goal atom no action can reach: proven without search
            return PlanStatus.UNSOLVABLE, (), "", True
        if not task.goal:
            return PlanStatus.SOLVED, (), "", False
        left = limit - (time.perf_counter() - start)
        if left <= 0:
            return PlanStatus.TIMEOUT, (), f"no plan within {limit:g} s (grounding)", False
        return self._search(task, left, limit)

    def _search(
        self, task: GroundTask, left: float, limit: float
    ) -> tuple[PlanStatus, tuple[Step, ...], str, bool]:
        with tempfile.TemporaryDirectory(prefix="envlex-plan-") as tmp:
            sas = Path(tmp, "output.sas")
            sas.write_text(sas_text(task), encoding="utf-8")
            plan = Path(tmp, "plan")
            argv = [str(self.binary), "--search", self.search, "--internal-plan-file", str(plan)]
            run = run_process(argv, tmp, left, stdin=sas)
            text = read_plan_file(plan)
        if run.timed_out or run.returncode == _OUT_OF_TIME:
            return PlanStatus.TIMEOUT, (), f"no plan within {limit:g} s", False
        if run.returncode == 0 and text is not None:
            try:
                return PlanStatus.SOLVED, parse_ipc_plan(text), "", False
            except ValueError as exc:
                return PlanStatus.ERROR, (), f"unreadable plan: {exc}", False
        if run.returncode == _UNSOLVABLE:
            return PlanStatus.UNSOLVABLE, (), "", True
        if run.returncode == _INCOMPLETE:
            # Fast Downward's lazy searches say "incomplete" whenever they fail; having
            # explored every reachable state they say so, which is a proof (and is cached).
            proven = "Completely explored state space" in run.stdout
            return PlanStatus.UNSOLVABLE, (), "" if proven else "the search gave up", proven
        what = "out of memory" if run.returncode == _OUT_OF_MEMORY else "error"
        return PlanStatus.ERROR, (), f"{what} (exit code {run.returncode}): {excerpt(run)}", False

