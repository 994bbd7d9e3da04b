"""What ``envlex serve`` does per request, apart from HTTP: :class:`RunService`.

The service owns one :class:`~envlex.pipeline.Pipeline` (planner, simulator and model made
once, at start) and answers a run request with exactly the object ``envlex run --json``
prints, plus ``links`` to the run's picture and PDDL files, which it keeps in memory.

Requests never run the pipeline at the same time: its parts are not made for it (the
in-process plan memo, the simulator's caches), so one lock lets one run through at a time
and concurrent requests queue. Each run gets a fresh system, with its own copy of the
model's lexicon: entries the search finds for a new verb are not kept from one request to
the next, so an answer does not depend on the requests before it and equals ``envlex run``'s
for the same text and environment.

Nothing a client sends names a file on the server: homes are looked up by name among the
bundled ones read at start, corpus examples by number, and run files by a random run id
and a name from the run's own list.
"""

from __future__ import annotations

import json
import secrets
import tempfile
import threading
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from envlex.errors import EnvlexError, FormatError, InputError
from envlex.pipeline import Pipeline, RunReport, report_json
from envlex.pipeline.pddl_files import write_pddl
from envlex.report.picture import change_svg
from envlex.world.demo_set import DEMO_DIR
from envlex.world.envfile import environment_from_json, read_environment_file
from envlex.world.environment import Environment

#: Largest request body accepted (bytes); a larger one is refused with 413.
MAX_BODY = 1024 * 1024
_FIELDS = ("text", "home", "environment", "example")


class RequestError(EnvlexError):
    """A request the service refuses: HTTP ``status`` and a message for the client."""

    def __init__(self, status: int, message: str) -> None:
        super().__init__(message)
        self.status = status


@dataclass(frozen=True)
class Home:
    """A bundled demo home: its name (the file name without ``.json``) and environment."""

    name: str
    description: str
    env: Environment


@dataclass
class StoredRun:
    """A finished run kept for its downloads: the report and its PDDL files by name."""

    report: RunReport
    files: dict[str, str]
    picture: str | None = None


def bundled_homes(directory: Path = DEMO_DIR) -> dict[str, Home]:
    """The demo homes (``env-*.json`` in ``data/demo``), read once, by name."""
    out = {}
    for path in sorted(directory.glob("env-*.json")):
        doc = json.loads(path.read_text(encoding="utf-8"))
        desc = str(doc.get("description", "")) if isinstance(doc, dict) else ""
        out[path.stem] = Home(path.stem, desc, read_environment_file(path))
    return out


def _decode(raw: bytes, where: str) -> Any:
    try:
        return json.loads(raw)
    except UnicodeDecodeError:
        raise FormatError(where, None, "not UTF-8 text") from None
    except json.JSONDecodeError as exc:
        # located as the CLI locates a broken file: name:line: invalid JSON: ... (column c)
        raise FormatError(
            where, exc.lineno, f"invalid JSON: {exc.msg} (column {exc.colno})"
        ) from None


@dataclass
class RunService:
    """Answers the JSON API (see the module docstring); thread-safe."""

    pipe: Pipeline
    homes: dict[str, Home] = field(default_factory=bundled_homes)
    corpus: Any | None = None  # a VEIL-500 Corpus when found
    max_runs: int = 64
    _lock: threading.Lock = field(default_factory=threading.Lock, repr=False)
    _runs: OrderedDict[str, StoredRun] = field(default_factory=OrderedDict, repr=False)

    def warm_up(self) -> None:
        """Load the model and everything the first request would (WordNet, the domain)."""
        self.pipe.model()
        home = next(iter(self.homes.values()), None)
        if home is not None:
            with self._lock:
                self.pipe.run("pick up the mug", home.env, system=self.pipe.system())

    # ------------------------------------------------------------------ listings

    def homes_json(self) -> dict[str, Any]:
        """``GET /api/homes``: the bundled homes."""
        return {
            "homes": [
                {
                    "name": h.name,
                    "description": h.description,
                    "objects": len(h.env.objects),
                    "atoms": len(h.env.atoms),
                }
                for h in self.homes.values()
            ]
        }

    def examples_json(self) -> dict[str, Any]:
        """``GET /api/examples``: the VEIL-500 test examples (id, text), when found."""
        if self.corpus is None:
            return {"corpus": False, "examples": []}
        items = [{"id": i, "text": self.corpus[i].text} for i in self.corpus.test_ids]
        return {"corpus": True, "examples": items}

    # ------------------------------------------------------------------ running

    def environment(self, body: dict[str, Any]) -> tuple[Environment, str]:
        """The environment a request names, and how the report describes it."""
        given = [k for k in ("home", "environment", "example") if k in body]
        if len(given) != 1:
            raise InputError(
                "give exactly one of 'home' (a bundled home's name), 'environment' (an "
                "environment object in the environment-file format) or 'example' (a VEIL-500 "
                f"example number); got {', '.join(given) or 'none'}"
            )
        key = given[0]
        value = body[key]
        if key == "home":
            if not isinstance(value, str) or value not in self.homes:
                known = ", ".join(self.homes)
                raise InputError(f"home: unknown home {value!r} (known: {known})")
            return self.homes[value].env, f"bundled home {value}"
        if key == "environment":
            data = (
                _decode(value.encode("utf-8"), "environment") if isinstance(value, str) else value
            )
            return environment_from_json(data, "environment"), "uploaded environment"
        if self.corpus is None:
            raise InputError("example: VEIL-500 was not found by this server")
        if (
            not isinstance(value, int)
            or isinstance(value, bool)
            or value not in self.corpus.all_ids
        ):
            top = max(self.corpus.all_ids)
            raise InputError(f"example: no VEIL-500 example {value!r} (ids 0..{top})")
        return self.corpus[value].demo.initial, f"VEIL-500 example {value} (start environment)"

    def parse(self, raw: bytes) -> tuple[str, Environment, str]:
        """Check a request body: ``(text, environment, its description)`` or InputError."""
        body = _decode(raw, "request body")
        if not isinstance(body, dict):
            raise InputError(
                'request body: must be one JSON object like {"text": ..., "home": ...}'
            )
        unknown = sorted(set(body) - set(_FIELDS))
        if unknown:
            raise InputError(
                f"request body: unknown field {unknown[0]!r} (fields: {', '.join(_FIELDS)})"
            )
        text = body.get("text")
        if not isinstance(text, str):
            raise InputError(
                'text: missing or not a string (give "text": "put the mug on the table")'
            )
        env, source = self.environment(body)
        return text, env, source

    def run(self, raw: bytes) -> dict[str, Any]:
        """``POST /api/run``: carry out the request and answer as ``envlex run --json``."""
        t0 = time.perf_counter()
        if len(raw) > MAX_BODY:
            raise RequestError(413, f"request body over {MAX_BODY} bytes")
        try:
            text, env, source = self.parse(raw)
            load_s = time.perf_counter() - t0
            with self._lock:
                rep = self.pipe.run(text, env, env_source=source, system=self.pipe.system())
                files = self._pddl(rep)
        except InputError as exc:
            raise RequestError(400, str(exc)) from None
        rep.timings["load_env_s"] = load_s
        rep.timings["total_s"] = time.perf_counter() - t0
        run_id = secrets.token_hex(8)
        with self._lock:
            self._runs[run_id] = StoredRun(rep, files)
            while len(self._runs) > self.max_runs:
                self._runs.popitem(last=False)
        return {**report_json(rep), "links": self._links(run_id, rep, files)}

    def _pddl(self, rep: RunReport) -> dict[str, str]:
        """The domain and each grounded clause's problem and plan, as ``--emit-pddl`` writes
        them, read back into memory."""
        with tempfile.TemporaryDirectory(prefix="envlex-serve-") as tmp:
            write_pddl(
                Path(tmp),
                rep.initial,
                [c.clause for c in rep.clauses],
                [c.trace for c in rep.clauses],
                self.pipe.simulator,
                prune=self.pipe.planning.prune,
            )
            return {p.name: p.read_text(encoding="utf-8") for p in sorted(Path(tmp).iterdir())}

    @staticmethod
    def _links(run_id: str, rep: RunReport, files: dict[str, str]) -> dict[str, Any]:
        base = f"/api/runs/{run_id}"
        clauses = []
        for c in rep.clauses:
            name = f"clause-{c.index + 1:02d}"
            if f"{name}.pddl" in files:
                links = {
                    "index": c.index + 1,
                    "problem": f"{base}/files/{name}.pddl",
                    "plan": f"{base}/files/{name}.plan",
                }
                if f"{name}.pruned.pddl" in files:  # what the planner got first
                    links["pruned_problem"] = f"{base}/files/{name}.pruned.pddl"
                clauses.append(links)
        return {
            "run": run_id,
            "picture": f"{base}/picture.svg",
            "domain": f"{base}/files/domain.pddl",
            "clauses": clauses,
        }

    # ------------------------------------------------------------------ downloads

    def _stored(self, run_id: str) -> StoredRun:
        with self._lock:
            run = self._runs.get(run_id)
        if run is None:
            raise RequestError(
                404, f"no run {run_id!r} (runs are kept in memory, the last {self.max_runs})"
            )
        return run

    def file(self, run_id: str, name: str) -> str:
        """A PDDL file of a stored run, by its name in the run's own list."""
        run = self._stored(run_id)
        if name not in run.files:
            raise RequestError(
                404, f"run {run_id} has no file {name!r} (files: {', '.join(run.files)})"
            )
        return run.files[name]

    def picture(self, run_id: str) -> str:
        """The before/after picture of a stored run (drawn on first request, then kept)."""
        run = self._stored(run_id)
        if run.picture is None:
            try:
                run.picture = change_svg(run.report.initial, run.report.final, run.report.text)
            except InputError as exc:
                raise RequestError(500, str(exc)) from None
        return run.picture
