"""The LAPKT planners of the ``lapkt`` package (BFWS and its relatives), as a process.

``pip install lapkt`` ships a C++ toolkit with a Python driver, ``lapkt_cmd.py``, which reads
PDDL with Tarski, grounds it and runs the chosen search. Its Tarski front end rejects the
household domain: it cannot expand a ``forall`` effect over a type that has no constants
("universal effect elimination ... No constants were defined!"), so every call ends in an
error whose message says so. The planner is kept by name so that the planner table of
``make bench`` shows it and so that a later LAPKT release can be tried with one option.
"""

from __future__ import annotations

import importlib.util
import sys
import tempfile
import time
from pathlib import Path

from envlex.errors import PlannerUnavailable
from envlex.planning.planners.base import (
    DEFAULT_TIMEOUT,
    PlanResult,
    PlanStatus,
    children_cpu_seconds,
    excerpt,
    file_names,
    parse_ipc_plan,
    read_plan_file,
    run_process,
)


def lapkt_driver() -> Path:
    """``lapkt_cmd.py`` of the installed ``lapkt`` package."""
    if importlib.util.find_spec("lapkt") is None:
        raise PlannerUnavailable(
            "planner 'lapkt-bfws' is not installed (Python package lapkt missing): "
            "install it with `pip install lapkt`"
        )
    for folder in (Path(sys.executable).parent, Path(sys.prefix, "bin")):
        if Path(folder, "lapkt_cmd.py").is_file():
            return Path(folder, "lapkt_cmd.py")
    raise PlannerUnavailable("the lapkt package has no lapkt_cmd.py next to the interpreter")


class LapktPlanner:
    """LAPKT's BFWS (``search_type``, default ``DUAL-BFWS``) through ``lapkt_cmd.py``."""

    def __init__(
        self, name: str, search_type: str = "DUAL-BFWS", timeout: float = DEFAULT_TIMEOUT
    ) -> None:
        self.name = name
        self.search_type = search_type
        self.timeout = float(timeout)
        self.driver = lapkt_driver()
        from envlex.versions import version_label

        self.identity = f"{name}:BFWS:{search_type}:lapkt={version_label('lapkt')}"

    def __repr__(self) -> str:
        return f"LapktPlanner({self.name!r}, {self.search_type!r}, timeout={self.timeout})"

    def solve(self, domain: str, problem: str, timeout: float | None = None) -> PlanResult:
        """Plan ``problem`` in ``domain`` (PDDL text) within ``timeout`` seconds."""
        limit = self.timeout if timeout is None else float(timeout)
        start, cpu = time.perf_counter(), children_cpu_seconds()
        with tempfile.TemporaryDirectory(prefix="envlex-plan-") as tmp:
            paths = file_names(tmp)
            paths["{domain}"].write_text(domain, encoding="utf-8")
            paths["{problem}"].write_text(problem, encoding="utf-8")
            argv = [sys.executable, str(self.driver), "BFWS", "-d", str(paths["{domain}"])]
            argv += ["-p", str(paths["{problem}"]), "--plan_file", str(paths["{plan}"])]
            argv += ["--search_type", self.search_type]
            run = run_process(argv, tmp, limit)
            text = read_plan_file(paths["{plan}"])
        status, msg = PlanStatus.ERROR, ""
        steps: tuple[tuple[str, ...], ...] = ()
        if run.timed_out:
            status, msg = PlanStatus.TIMEOUT, f"no plan within {limit:g} s"
        elif run.returncode == 0 and text is not None:
            try:
                status, steps = PlanStatus.SOLVED, parse_ipc_plan(text)
            except ValueError as exc:
                msg = f"unreadable plan: {exc}"
        elif run.returncode == 0 and "no solution" in run.stdout.lower():
            status = PlanStatus.UNSOLVABLE
        else:
            msg = f"error (exit code {run.returncode}): {excerpt(run)}"
        return PlanResult(
            status,
            steps,
            self.name,
            time.perf_counter() - start,
            f"{self.name}: {msg}" if msg else "",
            cpu_seconds=children_cpu_seconds() - cpu,
        )
