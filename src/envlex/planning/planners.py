"""Off-the-shelf PDDL planners behind one small interface, with a disk cache of plans.

A planner is chosen by name (:data:`PLANNERS`). The three unified-planning engines are
obtained from unified-planning's factory (``OneshotPlanner(name=...)``); ``command`` runs any
external planner binary from a configured argv template.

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

import enum
import hashlib
import importlib.util
import json
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from types import SimpleNamespace
from typing import Any, Protocol, runtime_checkable

from envlex.errors import InputError, PlannerUnavailable
from envlex.files import write_atomic


class PlanStatus(enum.Enum):
    """How a planner call ended."""

    SOLVED = "solved"
    UNSOLVABLE = "unsolvable"
    TIMEOUT = "timeout"
    ERROR = "error"


Step = tuple[str, ...]


@dataclass(frozen=True)
class PlanResult:
    """One planner call: status, the plan steps ``(name, *args)`` as printed, and timing."""

    status: PlanStatus
    steps: tuple[Step, ...]
    planner: str
    seconds: float
    message: str = ""
    cached: bool = False
    #: CPU seconds of the planner processes (user + system), when a process ran.
    cpu_seconds: float | None = None

    @property
    def solved(self) -> bool:
        return self.status is PlanStatus.SOLVED


@runtime_checkable
class Planner(Protocol):
    """Anything that turns PDDL domain and problem text into a :class:`PlanResult`."""

    name: str

    def solve(self, domain: str, problem: str, timeout: float | None = None) -> PlanResult:
        """Plan; ``timeout`` in seconds (``None``: the planner's configured default)."""
        ...


#: Planner names accepted by :func:`make_planner`.
PLANNERS: tuple[str, ...] = ("fast-downward", "symk", "enhsp", "command")

#: Our name -> (unified-planning engine name, Python module, PyPI package).
_UP_ENGINES: dict[str, tuple[str, str, str]] = {
    "fast-downward": ("fast-downward", "up_fast_downward", "up-fast-downward"),
    "symk": ("symk", "up_symk", "up-symk"),
    "enhsp": ("enhsp", "up_enhsp", "up-enhsp"),
}

MODES: tuple[str, ...] = ("direct", "up")
DEFAULT_TIMEOUT = 20.0

# ----------------------------------------------------------------------------- plan text

_PLAN_LINE = re.compile(
    r"^\s*(?:\d+(?:\.\d+)?\s*:\s*)?\(\s*([^()\s][^()]*?)\s*\)\s*(?:\[\s*[\d.]+\s*\])?\s*$"
)


def parse_ipc_plan(text: str) -> tuple[Step, ...]:
    """Parse an IPC-format plan: one ``(name arg ...)`` per line, ``;`` comments.

    Also accepts the timed form ``0.000: (name arg) [1.000]``. Raises ``ValueError`` on a
    line that is neither.
    """
    steps = []
    for no, raw in enumerate(text.splitlines(), start=1):
        line = raw.split(";", 1)[0].strip()
        if not line:
            continue
        m = _PLAN_LINE.match(line)
        if not m:
            raise ValueError(f"plan line {no} is not an action: {raw.strip()[:60]!r}")
        steps.append(tuple(m.group(1).split()))
    return tuple(steps)


def plan_steps_in_output(text: str) -> tuple[Step, ...]:
    """The action lines of a planner's standard output (other lines ignored)."""
    return tuple(
        tuple(m.group(1).split())
        for line in text.splitlines()
        if (m := _PLAN_LINE.match(line.split(";", 1)[0]))
    )


def _tail(text: str, n: int = 400) -> str:
    text = " ".join(text.strip().split())
    return text if len(text) <= n else "..." + text[-n:]


def _excerpt(run: _Run, lines: int = 6) -> str:
    """The last informative lines a failed planner printed (drivers' INFO chatter left out)."""
    keep = [
        ln.strip()
        for ln in (run.stdout + "\n" + run.stderr).splitlines()
        if ln.strip() and not ln.startswith(("INFO ", "[t="))
    ]
    return _tail(" | ".join(keep[-lines:])) or "(no output)"


# ----------------------------------------------------------------------------- processes


@dataclass(frozen=True)
class _Run:
    returncode: int | None
    stdout: str
    stderr: str
    timed_out: bool


def _run(argv: Sequence[str], cwd: str, timeout: float | None) -> _Run:
    """Run ``argv`` in its own session; on timeout end that session (planner and children)."""
    proc = subprocess.Popen(
        list(argv),
        cwd=cwd,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        stdin=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        out, err = proc.communicate(timeout=timeout)
        timed_out = False
    except subprocess.TimeoutExpired:
        timed_out = True
        _end_session(proc)
        out, err = proc.communicate()
    return _Run(
        proc.returncode, out.decode(errors="replace"), err.decode(errors="replace"), timed_out
    )


def children_cpu_seconds() -> float:
    """CPU seconds used so far by this process' finished child processes (and theirs)."""
    use = resource.getrusage(resource.RUSAGE_CHILDREN)
    return use.ru_utime + use.ru_stime


def _end_session(proc: subprocess.Popen) -> None:
    # The planner drivers start helper processes (translator, search): signal the whole
    # session we created for this one planner process, identified by its id.
    for sig, wait in ((signal.SIGTERM, 2.0), (signal.SIGKILL, 5.0)):
        try:
            os.killpg(proc.pid, sig)
        except ProcessLookupError:
            return
        try:
            proc.wait(timeout=wait)
            return
        except subprocess.TimeoutExpired:
            continue


def _read_plan_file(plan: Path) -> str | None:
    """The plan text at ``plan``, or the best of anytime planners' ``plan.1``, ``plan.2``, ..."""
    if plan.is_file():
        return plan.read_text(encoding="utf-8-sig", errors="replace")
    numbered = sorted(
        (p for p in plan.parent.glob(plan.name + ".*") if p.suffix[1:].isdigit()),
        key=lambda p: int(p.suffix[1:]),
    )
    return numbered[-1].read_text(encoding="utf-8-sig", errors="replace") if numbered else None


# ----------------------------------------------------------------------------- UP engines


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
    engine_name, _, package = _UP_ENGINES[name]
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


def _file_names(tmp: str) -> dict[str, Path]:
    return {
        "{domain}": Path(tmp, "domain.pddl"),
        "{problem}": Path(tmp, "problem.pddl"),
        "{plan}": Path(tmp, "plan"),
    }


def _command_template(engine: Any) -> tuple[str, ...] | None:
    """The engine's command line with ``{domain}``/``{problem}``/``{plan}`` for the files.

    ``None`` when the engine is not a ``PDDLPlanner`` or its command does not simply contain
    the file names it is given (then every call goes through unified-planning).
    """
    from unified_planning.engines import PDDLPlanner

    if not isinstance(engine, PDDLPlanner):
        return None
    template = tuple(str(a) for a in engine._get_cmd("{domain}", "{problem}", "{plan}"))
    probe = _file_names(os.path.join(tempfile.gettempdir(), "envlex-probe"))
    real = [str(a) for a in engine._get_cmd(*(str(probe[k]) for k in probe))]
    if [_fill(a, probe) for a in template] != real:
        return None
    return template


def _memo_path(memo_dir: Path, name: str, identity: str, package: str) -> Path:
    """Where the command of this planner, interpreter and installed versions is remembered."""
    from importlib.metadata import PackageNotFoundError, version

    def _version(dist: str) -> str:
        try:
            return version(dist)
        except PackageNotFoundError:
            return "?"

    key = json.dumps(
        [identity, sys.executable, _version("unified-planning"), _version(package)]
    )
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
        if name not in _UP_ENGINES:
            raise InputError(f"unknown unified-planning planner {name!r}")
        if mode not in MODES:
            raise InputError(f"planner mode {mode!r}: expected one of {', '.join(MODES)}")
        engine_name, module, package = _UP_ENGINES[name]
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
        self.identity = name + ":" + json.dumps(self.params, sort_keys=True)
        self._engine_obj: Any = None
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
        )

    def _solve_direct(
        self, domain: str, problem: str, limit: float
    ) -> tuple[PlanStatus, tuple[Step, ...], str]:
        assert self.command is not None
        with tempfile.TemporaryDirectory(prefix="envlex-plan-") as tmp:
            paths = _file_names(tmp)
            paths["{domain}"].write_text(domain, encoding="utf-8")
            paths["{problem}"].write_text(problem, encoding="utf-8")
            run = _run([_fill(a, paths) for a in self.command], tmp, limit)
            text = _read_plan_file(paths["{plan}"])
        if run.timed_out:
            return PlanStatus.TIMEOUT, (), ""
        if run.returncode == 0 and text is not None:
            # Every engine's classification of this case (checked in the tests): solved.
            status, up_status = PlanStatus.SOLVED, None
        else:
            try:
                up_status = self._engine._result_status(_NO_METRICS, text, run.returncode, [])
                status = _up_status_map().get(up_status, PlanStatus.ERROR)
            except PlannerUnavailable:
                raise
            except Exception:  # noqa: BLE001 -- classification is best effort
                up_status = None
                status = PlanStatus.SOLVED if text is not None else PlanStatus.ERROR
        if status is PlanStatus.SOLVED:
            if text is None:
                return PlanStatus.ERROR, (), f"exit code {run.returncode} but no plan file"
            try:
                return status, parse_ipc_plan(text), ""
            except ValueError as exc:
                return PlanStatus.ERROR, (), f"unreadable plan: {exc}"
        if status is PlanStatus.UNSOLVABLE and _BAD_INPUT_TEXT.search(run.stdout + run.stderr):
            # ENHSP reports a syntax error, then plans the rest and calls it unsolvable.
            return PlanStatus.ERROR, (), f"the planner rejected the PDDL: {_excerpt(run)}"
        if status is PlanStatus.ERROR:
            what = getattr(up_status, "name", "error")
            return status, (), f"{what} (exit code {run.returncode}): {_excerpt(run)}"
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
        if status is PlanStatus.SOLVED and result.plan is not None:
            steps = tuple(
                (ai.action.name, *(str(p) for p in ai.actual_parameters))
                for ai in result.plan.actions
            )
            return status, steps, ""
        if status is PlanStatus.ERROR:
            logs = " ".join(m.message for m in result.log_messages or ())
            return status, (), f"{result.status.name}: {_tail(logs)}"
        return status, (), ""


# ----------------------------------------------------------------------------- command


_UNSOLVABLE_TEXT = re.compile(r"unsolvable|no solution|no plan|problem proven unsolvable", re.I)


class CommandPlanner:
    """Any external PDDL planner, run from an argv template naming ``{domain}``, ``{problem}``.

    The plan is read from the file ``{plan}`` (or anytime planners' ``{plan}.1``, ...) when
    the template names it, otherwise from the action lines of standard output.
    """

    name = "command"

    def __init__(
        self,
        argv: Sequence[str],
        timeout: float = DEFAULT_TIMEOUT,
        unsolvable_exit_codes: Sequence[int] = (),
    ) -> None:
        if isinstance(argv, str) or not argv or not all(isinstance(a, str) for a in argv):
            raise InputError(
                'planner \'command\' needs [planner.command] argv = ["binary", "{domain}", '
                '"{problem}", ...] (a non-empty list of strings) in envlex.toml'
            )
        joined = " ".join(argv)
        missing = [k for k in ("{domain}", "{problem}") if k not in joined]
        if missing:
            raise InputError(
                f"planner 'command': argv {list(argv)} does not mention {' and '.join(missing)}"
            )
        binary = argv[0]
        found = shutil.which(binary)
        if found is None:
            where = "is not an executable file" if os.sep in binary else "is not on PATH"
            raise PlannerUnavailable(
                f"planner 'command': the binary {binary!r} {where} "
                "(set [planner.command] argv in envlex.toml)"
            )
        self.argv = (found, *argv[1:])
        self.timeout = float(timeout)
        self.unsolvable_exit_codes = frozenset(int(c) for c in unsolvable_exit_codes)
        self.identity = "command:" + json.dumps(list(argv))

    def __repr__(self) -> str:
        return f"CommandPlanner({list(self.argv)!r}, timeout={self.timeout})"

    def solve(self, domain: str, problem: str, timeout: float | None = None) -> PlanResult:
        """Run the configured planner on ``domain`` and ``problem`` (PDDL text)."""
        cpu = children_cpu_seconds()
        result = self._solve(domain, problem, timeout)
        return replace(result, cpu_seconds=children_cpu_seconds() - cpu)

    def _solve(self, domain: str, problem: str, timeout: float | None) -> PlanResult:
        limit = self.timeout if timeout is None else float(timeout)
        start = time.perf_counter()
        with tempfile.TemporaryDirectory(prefix="envlex-plan-") as tmp:
            paths = _file_names(tmp)
            paths["{domain}"].write_text(domain, encoding="utf-8")
            paths["{problem}"].write_text(problem, encoding="utf-8")
            argv = [_fill(a, paths) for a in self.argv]
            try:
                run = _run(argv, tmp, limit)
            except OSError as exc:
                return self._result(PlanStatus.ERROR, (), start, f"cannot run {argv[0]}: {exc}")
            text = (
                _read_plan_file(paths["{plan}"]) if any("{plan}" in a for a in self.argv) else None
            )
        if run.timed_out:
            return self._result(PlanStatus.TIMEOUT, (), start, f"no plan within {limit:g} s")
        if text is not None:
            try:
                return self._result(PlanStatus.SOLVED, parse_ipc_plan(text), start)
            except ValueError as exc:
                return self._result(PlanStatus.ERROR, (), start, f"unreadable plan: {exc}")
        steps = plan_steps_in_output(run.stdout)
        if steps and run.returncode == 0:
            return self._result(PlanStatus.SOLVED, steps, start)
        if run.returncode in self.unsolvable_exit_codes or _UNSOLVABLE_TEXT.search(
            run.stdout + run.stderr
        ):
            return self._result(PlanStatus.UNSOLVABLE, (), start)
        return self._result(
            PlanStatus.ERROR,
            (),
            start,
            f"exit code {run.returncode}, no plan: {_excerpt(run)}",
        )

    def _result(
        self, status: PlanStatus, steps: tuple[Step, ...], start: float, msg: str = ""
    ) -> PlanResult:
        return PlanResult(
            status, steps, self.name, time.perf_counter() - start, f"command: {msg}" if msg else ""
        )


def _fill(arg: str, paths: Mapping[str, Path]) -> str:
    for key, path in paths.items():
        arg = arg.replace(key, str(path))
    return arg


# ----------------------------------------------------------------------------- cache


def planner_identity(planner: Planner) -> str:
    """What distinguishes a planner's plans in the cache: name plus its options."""
    return str(getattr(planner, "identity", planner.name))


class CachedPlanner:
    """A planner whose plans are kept on disk, keyed by sha256 of (planner, domain, problem).

    Only definite answers (solved, unsolvable) are stored: a timeout or an error is retried
    next time. ``cache_dir=None`` keeps nothing on disk but still counts calls. Entries are
    written atomically, so processes may share one directory.
    """

    def __init__(self, inner: Planner, cache_dir: str | Path | None) -> None:
        self.inner = inner
        self.name = inner.name
        self.identity = planner_identity(inner)
        self.cache_dir = Path(cache_dir) if cache_dir else None
        self.calls = 0
        self.hits = 0
        self.misses = 0

    def __repr__(self) -> str:
        return f"CachedPlanner({self.inner!r}, {str(self.cache_dir) if self.cache_dir else None!r})"

    def key(self, domain: str, problem: str) -> str:
        """The cache key of a call: hex sha256 of planner identity, domain and problem text."""
        h = hashlib.sha256()
        for part in (self.identity, domain, problem):
            data = part.encode("utf-8")
            h.update(len(data).to_bytes(8, "big"))  # length-prefixed: no ambiguous joins
            h.update(data)
        return h.hexdigest()

    def _path(self, key: str) -> Path:
        assert self.cache_dir is not None
        return self.cache_dir / key[:2] / f"{key}.json"

    def solve(self, domain: str, problem: str, timeout: float | None = None) -> PlanResult:
        """A stored plan if there is one, else the inner planner's (stored if definite)."""
        start = time.perf_counter()
        self.calls += 1
        if self.cache_dir is None:
            self.misses += 1
            return self.inner.solve(domain, problem, timeout)
        path = self._path(self.key(domain, problem))
        hit = _load_entry(path)
        if hit is not None:
            self.hits += 1
            return replace(hit, planner=self.name, seconds=time.perf_counter() - start, cached=True)
        self.misses += 1
        result = self.inner.solve(domain, problem, timeout)
        if result.status in (PlanStatus.SOLVED, PlanStatus.UNSOLVABLE):
            _store_entry(path, result)
        return result

    def stats(self) -> dict[str, Any]:
        """Counters of this process: calls, hits, misses, hit rate, and where the cache is."""
        return {
            "planner": self.name,
            "calls": self.calls,
            "hits": self.hits,
            "misses": self.misses,
            "hit_rate": round(self.hits / self.calls, 4) if self.calls else 0.0,
            "cache_dir": str(self.cache_dir) if self.cache_dir else None,
        }


def _load_entry(path: Path) -> PlanResult | None:
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        return PlanResult(
            PlanStatus(data["status"]),
            tuple(tuple(str(w) for w in s) for s in data["steps"]),
            str(data["planner"]),
            float(data["seconds"]),
            str(data.get("message", "")),
        )
    except FileNotFoundError:
        return None
    except (OSError, ValueError, KeyError, TypeError):  # a damaged entry is a miss
        return None


def _store_entry(path: Path, result: PlanResult) -> None:
    data = {
        "status": result.status.value,
        "steps": [list(s) for s in result.steps],
        "planner": result.planner,
        "seconds": result.seconds,  # the original planning time, for reference
        "message": result.message,
    }
    try:
        write_atomic(path, json.dumps(data))
    except OSError as exc:  # a read-only or full disk must not stop planning
        print(
            f"envlex: warning: cannot write plan cache {path.parent}: {exc.strerror}",
            file=sys.stderr,
        )


# ----------------------------------------------------------------------------- factory


def planner_config(config: Mapping[str, Any] | None = None) -> dict[str, Any]:
    """The ``[planner]`` section: of ``config`` (whole file or section) or the defaults."""
    if config is None:
        from envlex.config import load_config

        config = load_config()
    section = config.get("planner", config)
    return dict(section) if isinstance(section, Mapping) else {}


def make_planner(
    name: str | None = None,
    config: Mapping[str, Any] | None = None,
    *,
    cache: bool = True,
) -> Planner:
    """The planner called ``name`` (default: ``[planner] name``), set up from ``config``.

    Returns a :class:`CachedPlanner` around it unless ``cache=False`` (with no cache
    directory configured the wrapper only counts calls). Raises :class:`InputError` for an
    unknown name or bad options and :class:`PlannerUnavailable` when it cannot run here.
    """
    cfg = planner_config(config)
    name = name or str(cfg.get("name") or "fast-downward")
    try:
        timeout = float(cfg.get("timeout", DEFAULT_TIMEOUT))
    except (TypeError, ValueError):
        raise InputError(
            f"[planner] timeout must be a number of seconds, not {cfg.get('timeout')!r}"
        ) from None
    if timeout <= 0:
        raise InputError(f"[planner] timeout must be positive, not {timeout}")
    if name == "command":
        cmd = cfg.get("command") or {}
        planner: Planner = CommandPlanner(
            cmd.get("argv") or [], timeout, cmd.get("unsolvable_exit_codes") or ()
        )
    elif name in _UP_ENGINES:
        params = (cfg.get("params") or {}).get(name) or {}
        cache_dir = cfg.get("cache_dir") if cache else None
        planner = UPPlanner(
            name,
            params,
            timeout,
            str(cfg.get("mode", "direct")),
            memo_dir=Path(cache_dir, "engines") if cache_dir else None,
        )
    else:
        raise InputError(f"unknown planner {name!r}; known planners: {', '.join(PLANNERS)}")
    if not cache:
        return planner
    return CachedPlanner(planner, cfg.get("cache_dir") or None)
