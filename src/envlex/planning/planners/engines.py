"""unified-planning's engines (Fast Downward, SymK, ENHSP) obtained by name from its factory.

Fast path. Every call of these engines through unified-planning's object model costs a
``PDDLReader`` parse of domain and problem, then a ``PDDLWriter`` round trip back to PDDL
text, then a parse of the plan, all in Python, before and after the planner process itself.
Our compiler already produces PDDL text, and all three engines are ``PDDLPlanner`` engines,
i.e. they are defined by a command line over a domain file and a problem file
(``_get_cmd``). So by default (``mode = "direct"``) we ask the factory's engine for that
command line, run it on the compiler's files with our own timeout, read the IPC plan file
and let the engine classify any exit code other than "0 with a plan" (``_result_status``).
The command line is remembered in the plan cache (``engines/``), so a process whose plans
need a planner run does not import unified-planning again. ``mode = "up"`` keeps the
full ``PDDLReader`` + ``OneshotPlanner.solve`` route (used by ``make bench`` to measure the
difference, and for engines that are not ``PDDLPlanner``\\ s). See ``docs/planning.md``.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import re
import shutil
import sys
import tempfile
import time
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from types import SimpleNamespace
from typing import Any

from envlex.errors import InputError, PlannerUnavailable
from envlex.files import write_atomic
from envlex.planning.planners.base import (
    DEFAULT_TIMEOUT,
    PlanResult,
    PlanStatus,
    Step,
    children_cpu_seconds,
    excerpt,
    file_names,
    fill,
    parse_ipc_plan,
    read_plan_file,
    run_process,
    tail,
)
from envlex.versions import version_label

#: Our name -> (unified-planning engine name, Python module, PyPI package).
UP_ENGINES: dict[str, tuple[str, str, str]] = {
    "fast-downward": ("fast-downward", "up_fast_downward", "up-fast-downward"),
    "fast-downward-ff": ("fast-downward", "up_fast_downward", "up-fast-downward"),
    "symk": ("symk", "up_symk", "up-symk"),
    "enhsp": ("enhsp", "up_enhsp", "up-enhsp"),
}

#: Engine parameters a planner name stands for (``[planner.params.NAME]`` adds to them):
#: ``fast-downward-ff`` is Fast Downward with greedy best-first search on the FF heuristic
#: and its preferred operators, a cheaper search than ``lama-first``'s landmarks.
PRESETS: dict[str, dict[str, Any]] = {
    "fast-downward-ff": {
        "fast_downward_search_config": "let(hff,ff(),lazy_greedy([hff],preferred=[hff]))"
    },
}

MODES: tuple[str, ...] = ("direct", "up")


def _up_status_map() -> dict[Any, PlanStatus]:
    from unified_planning.engines import PlanGenerationResultStatus as S

    return {
        S.SOLVED_SATISFICING: PlanStatus.SOLVED,
        S.SOLVED_OPTIMALLY: PlanStatus.SOLVED,
        S.UNSOLVABLE_PROVEN: PlanStatus.UNSOLVABLE,
        S.UNSOLVABLE_INCOMPLETELY: PlanStatus.UNSOLVABLE,
        S.TIMEOUT: PlanStatus.TIMEOUT,
    }


_BAD_INPUT_TEXT = re.compile(r"grammar is violated|syntax error|parse error", re.I)

# What the engines' exit-code classification reads of a problem: only its metrics.
_NO_METRICS = SimpleNamespace(quality_metrics=[])


def _make_engine(name: str, params: Mapping[str, Any]) -> Any:
    """``OneshotPlanner(name=...)`` for our planner ``name``, with errors that say what to do."""
    engine_name, _, package = UP_ENGINES[name]
    import unified_planning.shortcuts as up
    from unified_planning.exceptions import UPException

    up.get_environment().credits_stream = None  # no credits banner on every process
    try:
        return up.OneshotPlanner(name=engine_name, params=dict(params))
    except UPException as exc:
        raise PlannerUnavailable(
            f"planner {name!r}: unified-planning cannot create engine {engine_name!r} "
            f"({type(exc).__name__}: {exc}); reinstall it with `pip install {package}`"
        ) from None
    except TypeError as exc:  # an unknown engine parameter in [planner.params]
        raise InputError(f"planner {name!r}: bad parameters {dict(params)}: {exc}") from None


def _command_template(engine: Any) -> tuple[str, ...] | None:
    """The engine's command line with ``{domain}``/``{problem}``/``{plan}`` for the files.

    ``None`` when the engine is not a ``PDDLPlanner`` or its command does not simply contain
    the file names it is given (then every call goes through unified-planning).
    """
    from unified_planning.engines import PDDLPlanner

    if not isinstance(engine, PDDLPlanner):
        return None
    template = tuple(str(a) for a in engine._get_cmd("{domain}", "{problem}", "{plan}"))
    probe = file_names(os.path.join(tempfile.gettempdir(), "envlex-probe"))
    real = [str(a) for a in engine._get_cmd(*(str(probe[k]) for k in probe))]
    if [fill(a, probe) for a in template] != real:
        return None
    return template


def _memo_path(memo_dir: Path, name: str, identity: str, package: str) -> Path:
    """Where the command of this planner, interpreter and installed versions is remembered."""
    # The environment (sys.prefix), not the interpreter's path: `python`, `python3` and the
    # `envlex` script of one virtualenv share the memo.
    versions = [version_label("unified-planning"), version_label(package)]
    key = json.dumps([identity, sys.prefix, *versions])
    digest = hashlib.sha256(key.encode("utf-8")).hexdigest()[:16]
    return memo_dir / f"{name}-{digest}.json"


def _load_command_memo(path: Path) -> tuple[str, ...] | None:
    """A remembered command whose programs still exist, else ``None`` (rebuilt by the caller)."""
    try:
        argv = json.loads(path.read_text(encoding="utf-8"))["argv"]
    except (OSError, ValueError, KeyError, TypeError):
        return None
    if not isinstance(argv, list) or not argv or not all(isinstance(a, str) for a in argv):
        return None
    # The interpreter and the driver script: absolute paths that a reinstall may remove.
    if not all(os.path.exists(a) for a in argv if os.path.isabs(a) and "{" not in a):
        return None
    return tuple(argv)


def _store_command_memo(path: Path, argv: Sequence[str]) -> None:
    try:
        write_atomic(path, json.dumps({"argv": list(argv)}))
    except OSError:  # a read-only cache only costs the next process the engine's import
        pass


class UPPlanner:
    """A unified-planning engine obtained by name from ``OneshotPlanner``.

    With ``memo_dir`` (the plan cache's ``engines/`` folder) the engine's command line is
    remembered on disk once the factory has built the engine, keyed by the planner's options,
    the interpreter and the installed versions of unified-planning and the engine package.
    A later process that finds it runs the planner without importing unified-planning (about
    a second of start-up, most of it scipy.stats through ConfigSpace) unless a call needs the
    engine to classify an exit code other than "0 with a plan".
    """

    def __init__(
        self,
        name: str,
        params: Mapping[str, Any] | None = None,
        timeout: float = DEFAULT_TIMEOUT,
        mode: str = "direct",
        memo_dir: str | Path | None = None,
    ) -> None:
        if name not in UP_ENGINES:
            raise InputError(f"unknown unified-planning planner {name!r}")
        if mode not in MODES:
            raise InputError(f"planner mode {mode!r}: expected one of {', '.join(MODES)}")
        engine_name, module, package = UP_ENGINES[name]
        if importlib.util.find_spec(module) is None:
            raise PlannerUnavailable(
                f"planner {name!r} is not installed (Python package {package} missing): "
                f"install it with `pip install {package}`"
            )
        if name == "enhsp" and shutil.which("java") is None:
            raise PlannerUnavailable(
                "planner 'enhsp' needs a Java runtime (11 or newer) and no `java` is on PATH: "
                "install one, e.g. `apt-get install default-jre-headless`, or choose another "
                "planner (--planner fast-downward)"
            )
        self.name = name
        self.timeout = float(timeout)
        self.mode = mode
        self.params = dict(params or {})
        # What a cached plan depends on: engine, its options and the installed versions.
        self.identity = ":".join(
            (
                name,
                json.dumps(self.params, sort_keys=True),
                f"unified-planning={version_label('unified-planning')}",
                f"{package}={version_label(package)}",
            )
        )
        self._engine_obj: Any = None
        self.last_proven = False  # whether the last call's "unsolvable" was proven
        #: The engine's argv with ``{domain}``, ``{problem}``, ``{plan}`` (direct mode only).
        self.command: tuple[str, ...] | None = None
        memo = _memo_path(Path(memo_dir), name, self.identity, package) if memo_dir else None
        if mode == "direct" and memo is not None:
            self.command = _load_command_memo(memo)
        if self.command is None:
            engine = self._engine  # build it now: unknown parameters fail here, not mid-run
            if mode == "direct":
                self.command = _command_template(engine)
                if self.command is not None and memo is not None:
                    _store_command_memo(memo, self.command)

    def __repr__(self) -> str:
        return f"UPPlanner({self.name!r}, mode={self.mode!r}, timeout={self.timeout})"

    @property
    def _engine(self) -> Any:
        """The unified-planning engine, built by the factory on first use."""
        if self._engine_obj is None:
            self._engine_obj = _make_engine(self.name, self.params)
        return self._engine_obj

    def solve(self, domain: str, problem: str, timeout: float | None = None) -> PlanResult:
        """Plan ``problem`` in ``domain`` (PDDL text) within ``timeout`` seconds."""
        limit = self.timeout if timeout is None else float(timeout)
        start, cpu = time.perf_counter(), children_cpu_seconds()
        self.last_proven = False
        try:
            if self.command is not None:
                status, steps, msg = self._solve_direct(domain, problem, limit)
            else:
                status, steps, msg = self._solve_up(domain, problem, limit)
        except OSError as exc:  # e.g. the planner binary vanished or is not executable
            status, steps, msg = PlanStatus.ERROR, (), f"cannot run: {exc}"
        if status is PlanStatus.TIMEOUT and not msg:
            msg = f"no plan within {limit:g} s"
        if msg:
            msg = f"{self.name}: {msg}"
        return PlanResult(
            status,
            steps,
            self.name,
            time.perf_counter() - start,
            msg,
            cpu_seconds=children_cpu_seconds() - cpu,
            proven=status is PlanStatus.UNSOLVABLE and self.last_proven,
        )

    def _solve_direct(
        self, domain: str, problem: str, limit: float
    ) -> tuple[PlanStatus, tuple[Step, ...], str]:
        assert self.command is not None
        with tempfile.TemporaryDirectory(prefix="envlex-plan-") as tmp:
            paths = file_names(tmp)
            paths["{domain}"].write_text(domain, encoding="utf-8")
            paths["{problem}"].write_text(problem, encoding="utf-8")
            run = run_process([fill(a, paths) for a in self.command], tmp, limit)
            text = read_plan_file(paths["{plan}"])
        if run.timed_out:
            return PlanStatus.TIMEOUT, (), ""
        if run.returncode == 0 and text is not None:
            # Every engine's classification of this case (checked in the tests): solved.
            status, up_status = PlanStatus.SOLVED, None
            self.last_proven = False
        else:
            try:
                up_status = self._engine._result_status(_NO_METRICS, text, run.returncode, [])
                status = _up_status_map().get(up_status, PlanStatus.ERROR)
            except PlannerUnavailable:
                raise
            except Exception:  # noqa: BLE001 -- classification is best effort
                up_status = None
                status = PlanStatus.SOLVED if text is not None else PlanStatus.ERROR
            self.last_proven = getattr(up_status, "name", "") == "UNSOLVABLE_PROVEN"
        if status is PlanStatus.SOLVED:
            if text is None:
                return PlanStatus.ERROR, (), f"exit code {run.returncode} but no plan file"
            try:
                return status, parse_ipc_plan(text), ""
            except ValueError as exc:
                return PlanStatus.ERROR, (), f"unreadable plan: {exc}"
        if status is PlanStatus.UNSOLVABLE and _BAD_INPUT_TEXT.search(run.stdout + run.stderr):
            # ENHSP reports a syntax error, then plans the rest and calls it unsolvable.
            return PlanStatus.ERROR, (), f"the planner rejected the PDDL: {excerpt(run)}"
        if status is PlanStatus.ERROR:
            what = getattr(up_status, "name", "error")
            return status, (), f"{what} (exit code {run.returncode}): {excerpt(run)}"
        return status, (), ""

    def _solve_up(
        self, domain: str, problem: str, limit: float
    ) -> tuple[PlanStatus, tuple[Step, ...], str]:
        from unified_planning.io import PDDLReader

        try:
            with warnings.catch_warnings():  # its own use of deprecated pyparsing names
                warnings.simplefilter("ignore", DeprecationWarning)
                task = PDDLReader().parse_problem_string(domain, problem)
        except Exception as exc:  # noqa: BLE001 -- pyparsing and UP raise many kinds
            return PlanStatus.ERROR, (), f"unified-planning cannot read the PDDL: {exc}"
        result = self._engine.solve(task, timeout=limit)
        status = _up_status_map().get(result.status, PlanStatus.ERROR)
        self.last_proven = result.status.name == "UNSOLVABLE_PROVEN"
        if status is PlanStatus.SOLVED and result.plan is not None:
            steps = tuple(
                (ai.action.name, *(str(p) for p in ai.actual_parameters))
                for ai in result.plan.actions
            )
            return status, steps, ""
        if status is PlanStatus.ERROR:
            logs = " ".join(m.message for m in result.log_messages or ())
            return status, (), f"{result.status.name}: {tail(logs)}"
        return status, (), ""
