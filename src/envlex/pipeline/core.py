"""The end-to-end path in one object: text + environment → clauses → postconditions → plans.

:class:`Pipeline` is what every front end (``envlex run``, the demo, ``predict``, ``eval``,
``make bench``) builds from the configuration: a planner and a simulator made once, a model
obtained on first use (model file, training cache, or training now), and the system that
carries out a text. :func:`carry_out` does the work of one text on injected parts, so tests
run it with fakes.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from typing import Any, TextIO

from envlex.config import cache_dir, load_config
from envlex.errors import InputError
from envlex.model.envlex_parts import ABLATIONS, EnvlexParts
from envlex.model.envlex_system import make_envlex_system
from envlex.model.store import StoredModel, read_document
from envlex.model.systems import ModelSystem, make_model_system
from envlex.pipeline.models import (
    Note,
    Obtained,
    has_loaded_form,
    obtain_model,
    origin_lookup_for,
)
from envlex.pipeline.pddl_files import write_pddl
from envlex.pipeline.report import ClauseReport, Lookup, RunReport, describe_origin
from envlex.planning.planners import make_planner
from envlex.planning.planners.logged import LoggingPlanner
from envlex.planning.solve import PlanningConfig, memo_stats, time_limit
from envlex.protocols import Planner, Simulator, System
from envlex.semantics.synonyms import read_as
from envlex.world.action import Action
from envlex.world.environment import Environment
from envlex.world.instruction import Clause, ClauseTrace, TextInput
from envlex.world.simulator import Simulator as DomainSimulator


@lru_cache(maxsize=4)
def _simulator(domain_cache: str | None) -> DomainSimulator:
    return DomainSimulator(cache_dir=domain_cache)


def simulator_for(config: Mapping[str, Any]) -> DomainSimulator:
    """The household domain's simulator, its parse cached where ``[cache] domain`` says."""
    where = cache_dir(config, "domain")
    return _simulator(str(where) if where is not None else None)


def run_time_limit(config: Mapping[str, Any]) -> float | None:
    """``[run] time_limit`` in seconds (``0`` or absent: no limit), checked."""
    section = config.get("run")
    value = section.get("time_limit", 0) if isinstance(section, Mapping) else 0
    if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
        raise InputError(f"[run] time_limit must be a number of seconds (0: none), not {value!r}")
    if value == float("inf"):
        return None
    return float(value) or None


#: ``[run] system`` / ``envlex run --system``: name -> the system key it runs.
RUN_SYSTEMS: Mapping[str, str] = {"envlex": "envlex", "paper": "full"}


def run_system(config: Mapping[str, Any]) -> str:
    """``[run] system`` (default ``envlex``), checked: the system key :meth:`Pipeline.run` uses."""
    section = config.get("run")
    value = section.get("system", "envlex") if isinstance(section, Mapping) else "envlex"
    if value not in RUN_SYSTEMS:
        raise InputError(
            f"[run] system must be one of {', '.join(map(repr, RUN_SYSTEMS))}, not {value!r}"
        )
    return RUN_SYSTEMS[value]


def parse_text(text: str, env: Environment) -> list[Clause]:
    """envlex's parser: the clause sequence of ``text`` in ``env``, each branch condition
    left to be decided where its branch is reached (``Clause.guards``)."""
    from envlex.language.parse import parse

    return list(parse(text, env, defer=True))


def simulate(
    simulator: Simulator, env: Environment, plan: Sequence[str]
) -> tuple[Environment, int]:
    """The environment after ``plan`` (action texts) and how many actions were inapplicable."""
    acts = [Action.parse(a) for a in plan]
    if not acts:
        return env, 0
    res = simulator.run(env, acts)
    return res.env, res.inapplicable


def carry_out(
    text: str,
    env: Environment,
    clauses: Sequence[Clause],
    system: System,
    simulator: Simulator,
    *,
    env_source: str = "",
    parser: str = "envlex",
    model: str = "",
    planner: str = "",
    origin_lookup: Lookup | None = None,
    emit_dir: Path | None = None,
    timings: Mapping[str, float] | None = None,
    planner_stats: Callable[[], dict[str, Any]] | None = None,
    text_id: str = "run",
    prune: bool = False,
) -> RunReport:
    """Carry out ``clauses`` with ``system.predict`` and build the report (with ``emit_dir``,
    also write the domain and each grounded clause's problem and plan there, and with
    ``prune`` each pruned problem the planner got first)."""
    times = dict(timings or {})
    start = time.perf_counter()
    pred = system.predict(TextInput(text_id, text, tuple(clauses), env))
    times["infer_s"] = time.perf_counter() - start
    given, clauses = clauses, pred.read or clauses  # the report shows them as read
    traces = list(pred.trace)
    if len(traces) != len(clauses):  # a system may trace fewer clauses: pad for display
        traces += [ClauseTrace(str(c)) for c in clauses[len(traces) :]]
    final, bad = simulate(simulator, env, [str(a) for a in pred.actions])
    files: dict[int, str] = {}
    if emit_dir is not None:
        t0 = time.perf_counter()
        files = write_pddl(emit_dir, env, clauses, traces, simulator, prune=prune)
        times["emit_pddl_s"] = time.perf_counter() - t0
    reports = tuple(
        ClauseReport(i, c, tr, _origin(tr, origin_lookup, given[i], c), files.get(i, ""))
        for i, (c, tr) in enumerate(zip(clauses, traces, strict=False))
    )
    return RunReport(
        text,
        env_source,
        env,
        final,
        reports,
        tuple(pred.actions),
        bad,
        parser,
        model,
        planner,
        times,
        planner_stats() if planner_stats else {},
        str(emit_dir) if emit_dir else "",
    )


def _origin(trace: ClauseTrace, lookup: Lookup | None, given: Clause, read: Clause) -> str:
    """Where the postcondition came from, and how the verb was read when not as written."""
    origin, note = describe_origin(trace, lookup), read_as(given, read)
    return f"{origin}; {note}" if origin and note else origin or note


def planner_stats(planner: Planner) -> dict[str, Any]:
    """The planner's call/hit counters and the in-process plan memo's."""
    stats = getattr(planner, "stats", None)
    out = dict(stats()) if callable(stats) else {}
    out["memo"] = memo_stats()
    return out


@dataclass
class Pipeline:
    """Planner, simulator and model for carrying out instructions, made once.

    Build it with :meth:`from_config`; :meth:`run` carries out one text in an environment,
    :meth:`system` gives a Table 3 model variant on the same parts.
    """

    config: dict[str, Any]
    planner: Planner
    simulator: Simulator
    model_path: str | None = None
    corpus_dir: str | None = None
    note: Note | None = None
    progress: bool = False
    #: Seconds a :meth:`run` may take (``[run] time_limit``; ``None``: no limit).
    time_limit: float | None = None
    #: The system :meth:`run` uses by default (``[run] system``: ``envlex`` or ``full``).
    run_system: str = "envlex"
    #: The model file's checked document (read by :meth:`from_config`), not yet built.
    _document: dict[str, Any] | None = field(default=None, repr=False)
    _obtained: Obtained | None = field(default=None, repr=False)
    _system: System | None = field(default=None, repr=False)
    _lookup: Lookup | None = field(default=None, repr=False)

    @classmethod
    def from_config(
        cls,
        config: Mapping[str, Any] | None = None,
        *,
        model: str | Path | StoredModel | None = None,
        planner: str | Planner | None = None,
        simulator: Simulator | None = None,
        corpus_dir: str | None = None,
        note: Note | None = None,
        progress: bool = False,
        log_planner: TextIO | None = None,
    ) -> Pipeline:
        """The pipeline of ``config`` (default: the effective configuration).

        ``model`` is a model file (checked now, so a file of another version fails before
        anything slow runs), a loaded model, or ``None`` (train on what is found, cached);
        ``planner`` a name or a planner (default ``[planner] name``); ``log_planner`` a stream
        that gets one line per planner call.
        """
        cfg = dict(load_config() if config is None else config)
        # checked now, and kept: the model is built from it when first needed (a file whose
        # loaded form is kept was checked when it was kept)
        document = None
        if isinstance(model, str | Path) and not has_loaded_form(model, cfg):
            document = read_document(model)
        plan = planner if planner is not None and not isinstance(planner, str) else None
        if plan is None:
            plan = make_planner(planner if isinstance(planner, str) else None, cfg)
        if log_planner is not None:
            plan = LoggingPlanner(plan, log_planner)
        PlanningConfig.from_config(cfg)  # a bad [planning] table fails here
        EnvlexParts.from_config(cfg.get("envlex"))  # and a bad [envlex] table
        pipe = cls(
            cfg,
            plan,
            simulator if simulator is not None else simulator_for(cfg),
            str(model) if isinstance(model, str | Path) else None,
            corpus_dir,
            note,
            progress,
            run_time_limit(cfg),
            run_system(cfg),
            _document=document,
        )
        return pipe.with_model(model) if isinstance(model, StoredModel) else pipe

    def with_model(self, stored: StoredModel, how: str = "") -> Pipeline:
        """The same planner and simulator around another model."""
        return replace(
            self,
            _obtained=Obtained(stored, how or stored.path or "given model", 0.0),
            _system=None,
            _lookup=None,
        )

    # ---------------------------------------------------------------- parts

    @property
    def planning(self) -> PlanningConfig:
        """How every plan is made (``[planning]``: shaping steps, pruning)."""
        return PlanningConfig.from_config(self.config)

    def model(self) -> Obtained:
        """The model: from the model file, else trained on what is found (once)."""
        if self._obtained is None:
            self._obtained = obtain_model(
                self.model_path,
                self.config,
                corpus_dir=self.corpus_dir,
                progress=self.progress,
                simulator=self.simulator,
                note=self.note,
                document=self._document,
            )
            self._document = None  # built: not kept beside the model
        return self._obtained

    def system(self, variant: str | None = None) -> ModelSystem:
        """A fresh Table 3 model variant (or envlex system, :data:`ABLATIONS`) around the model
        (its own copy of the lexicon); each clause's trace says how its planner calls ended
        (``planner_outcomes``). Without ``variant``: the ``[run] system`` one."""
        variant = variant or self.run_system
        stored = self.model().stored
        if variant in ABLATIONS:
            return make_envlex_system(
                variant,
                stored.model,
                self.planner,
                self.simulator,
                stored.grounder,
                self.config.get("model") or None,
                planning=self.planning,
                parts=EnvlexParts.from_config(self.config.get("envlex")),
            )
        return make_model_system(
            variant,
            stored.model,
            self.planner,
            self.simulator,
            stored.grounder,
            self.config.get("model") or None,
            planning=self.planning,
        )

    def _origin_lookup(self, obtained: Obtained) -> Lookup:
        # made once: it reads the training corpus on its first lookup and keeps it
        if self._lookup is None:
            self._lookup = origin_lookup_for(obtained.stored.trained_on, self.corpus_dir)
        return self._lookup

    def planner_stats(self) -> dict[str, Any]:
        """Planner calls and cache hits so far (see :func:`planner_stats`)."""
        return planner_stats(self.planner)

    # ---------------------------------------------------------------- running

    def run(
        self,
        text: str,
        env: Environment,
        *,
        clauses: Sequence[Clause] | None = None,
        env_source: str = "",
        parser: str = "envlex",
        emit_dir: Path | None = None,
        text_id: str = "run",
        system: System | None = None,
        model_label: str | None = None,
    ) -> RunReport:
        """Carry out ``text`` in ``env``: parse it (unless ``clauses`` are given), choose and
        plan a postcondition per clause, simulate, and report.

        One system serves every call unless ``system`` is given: entries the search finds
        for a new verb join its lexicon, so a later text can reuse them (as in the paper's
        test runs).
        """
        if not text.strip():
            raise InputError(
                'the instruction text is empty: give a text such as "put the mug on the table"'
            )
        timings: dict[str, float] = {}
        t = time.perf_counter()
        obtained = self.model()
        timings["model_s"] = time.perf_counter() - t
        t = time.perf_counter()
        found = list(clauses) if clauses is not None else parse_text(text, env)
        timings["parse_s"] = time.perf_counter() - t
        if system is None:
            if self._system is None:
                self._system = self.system()
            system = self._system
        label = model_label or f"{obtained.stored.description}, {obtained.how}"
        name = getattr(system, "name", "")
        if name:  # which system chose the postconditions (envlex, full, ...)
            label = f"{label}; system: {'paper (full model)' if name == 'full' else name}"
        with time_limit(self.time_limit):
            return carry_out(
                text,
                env,
                found,
                system,
                self.simulator,
                env_source=env_source,
                parser=parser,
                model=label,
                planner=self.planner.name,
                origin_lookup=self._origin_lookup(obtained),
                emit_dir=emit_dir,
                timings=timings,
                planner_stats=self.planner_stats,
                text_id=text_id,
                prune=self.planning.prune,
            )
