"""Running systems on prepared test texts: in order, or spread over processes.

The runner (:func:`run_experiment`) knows nothing about how systems are built: it takes a
``factory(row) -> System``, the prepared test texts and a simulator, so tests drive it with
fakes (:class:`~envlex.evaluation.corpus_setup.CorpusSetup` builds the real systems).

Work is spread over processes with ``jobs > 1``: systems run in parallel, and the texts of a
system whose lexicon does not grow (``grows`` false) are cut into chunks that run in
parallel too. A growing system runs its texts in order in one process; growing systems with
the same ``share`` (a candidate memo, :mod:`envlex.model.candidate_memo`) run one after the
other in the same process (their results arrive together, when the last of them is done).
Results are merged by (row, text position), so what is written does not depend on ``jobs``.
"""

from __future__ import annotations

import math
import multiprocessing as mp
import queue as queue_mod
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from envlex.evaluation.metrics import Summary, TextScore, end, ied, summarize
from envlex.evaluation.rows import ROW_KEYS, Row
from envlex.protocols import Simulator, System
from envlex.workers import pool_worker_init
from envlex.world.action import Action
from envlex.world.environment import Environment
from envlex.world.instruction import TextInput, TextPrediction

# --------------------------------------------------------------------------- texts & results


@dataclass(frozen=True)
class EvalText:
    """A test text prepared for scoring: the input per parser and the demonstrated outcome."""

    id: int | str
    text: str
    initial: Environment
    gold: tuple[Action, ...]
    gold_final: Environment
    inputs: tuple[tuple[str, TextInput], ...]

    def input(self, parser: str) -> TextInput:
        for name, inp in self.inputs:
            if name == parser:
                return inp
        raise KeyError(f"text {self.id} has no {parser!r} parse")


@dataclass(frozen=True)
class TextResult:
    """One system's prediction on one text, scored."""

    index: int
    id: int | str
    score: TextScore
    prediction: TextPrediction
    clauses: tuple[str, ...]
    inapplicable: int
    seconds: float


@dataclass
class SystemResult:
    """All texts of one row, in text order, with timing and planner counters."""

    row: Row
    texts: list[TextResult] = field(default_factory=list)
    planner: dict[str, float] = field(default_factory=dict)

    @property
    def summary(self) -> Summary:
        return summarize(t.score for t in self.texts)

    @property
    def seconds(self) -> float:
        return math.fsum(t.seconds for t in self.texts)


def score_prediction(
    text: EvalText, pred: TextPrediction, simulator: Simulator
) -> tuple[TextScore, int]:
    """IED and END of a prediction; its actions are simulated from the text's start."""
    run = simulator.run(text.initial, pred.actions)
    bad = run.inapplicable
    score = TextScore(
        text.id, ied(pred.actions, text.gold), end(text.initial, run.env, text.gold_final)
    )
    return score, bad


# --------------------------------------------------------------------------- running


def _numeric(d: Mapping[str, Any] | None) -> dict[str, float]:
    return {
        k: v for k, v in (d or {}).items() if isinstance(v, int | float) and not isinstance(v, bool)
    }


_COUNTERS = ("calls", "hits", "misses", "memo_hits", "memo_misses")


def _delta(before: Mapping[str, float], after: Mapping[str, float]) -> dict[str, float]:
    return {k: after[k] - before.get(k, 0) for k in sorted(after) if k in _COUNTERS}


#: What a worker process needs, set by the parent before forking (inherited, not pickled).
_WORK: dict[str, Any] = {}


def _run_texts(
    key: str,
    indexes: Sequence[int],
    notify: Callable[[str], None],
    work: Mapping[str, Any] | None = None,
) -> tuple[str, list[TextResult], dict[str, float]]:
    work = _WORK if work is None else work
    systems, texts, rows = work["systems"], work["texts"], work["rows"]
    simulator, stats = work["simulator"], work["stats"]
    system: System = systems[key]
    parser = rows[key].parser
    before = _numeric(stats()) if stats else {}
    out = []
    for i in indexes:
        text = texts[i]
        inp = text.input(parser)
        start = time.perf_counter()
        pred = system.predict(inp)
        seconds = time.perf_counter() - start
        score, bad = score_prediction(text, pred, simulator)
        read = pred.read or inp.clauses  # as the system read them (the envlex compounds)
        out.append(TextResult(i, text.id, score, pred, tuple(map(str, read)), bad, seconds))
        notify(key)
    after = _numeric(stats()) if stats else {}
    return key, out, _delta(before, after)


def _worker_init() -> None:
    # The parent handles Ctrl-C and terminates the pool; workers must not print tracebacks.
    pool_worker_init()


#: One system's results on a task's texts: (row key, results, planner counter deltas).
_Done = tuple[str, list[TextResult], dict[str, float]]


def _worker_task(keys: Sequence[str], indexes: Sequence[int]) -> list[_Done]:
    q = _WORK["queue"]
    return [_run_texts(key, indexes, lambda k: q.put(k)) for key in keys]


def _cluster_task(
    work: Mapping[str, Any], keys: Sequence[str], indexes: Sequence[int]
) -> list[_Done]:
    return [_run_texts(key, indexes, lambda k: None, work) for key in keys]


def _chunks(n: int, parts: int) -> list[list[int]]:
    parts = max(1, min(parts, n))
    size = math.ceil(n / parts) if n else 0
    return [list(range(s, min(s + size, n))) for s in range(0, n, size)] if n else [[]]


class _Bars:
    """One tqdm bar per system (texts done), on stderr; a no-op when disabled."""

    def __init__(self, rows: Sequence[Row], total: int, enabled: bool) -> None:
        self.bars: dict[str, Any] = {}
        if not enabled:
            return
        from tqdm import tqdm

        for pos, row in enumerate(r for r in rows if r.reproduced):
            self.bars[row.key] = tqdm(
                total=total,
                desc=f"{row.key:>12}",
                unit="text",
                position=pos,
                leave=True,
                file=sys.stderr,
            )

    def update(self, key: str, n: int = 1) -> None:
        if key in self.bars:
            self.bars[key].update(n)

    def close(self) -> None:
        for bar in self.bars.values():
            bar.close()


def run_experiment(
    rows: Sequence[Row],
    texts: Sequence[EvalText],
    factory: Callable[[Row], System],
    simulator: Simulator,
    *,
    jobs: int = 1,
    stats: Callable[[], Mapping[str, Any]] | None = None,
    on_system: Callable[[list[SystemResult]], None] | None = None,
    progress: bool = False,
    scheduler: str | None = None,
    finished: Mapping[str, SystemResult] | None = None,
) -> list[SystemResult]:
    """Run every reproduced row on every text; ``on_system`` gets the finished rows (in
    table order) each time one more finishes. Returns all rows in table order.

    ``finished`` holds rows computed before (a result cache's): they are not run again.

    ``scheduler`` runs the texts on a Dask cluster (an address, or ``"local"`` for a
    LocalCluster of ``jobs`` workers; :mod:`envlex.evaluation.distributed`) with the same
    results as ``jobs = 1``."""
    rows = tuple(rows)
    by_key = {r.key: r for r in rows}
    done: dict[str, SystemResult] = {r.key: SystemResult(r) for r in rows if not r.reproduced}
    done.update({k: v for k, v in (finished or {}).items() if k in by_key})
    todo = tuple(r for r in rows if r.key not in done)

    def finished_rows() -> list[SystemResult]:
        return [done[r.key] for r in rows if r.key in done]

    if on_system and done:
        on_system(finished_rows())
    if not todo:
        return finished_rows()
    bars = _Bars(todo, len(texts), progress)
    try:
        if scheduler:
            _run_cluster(
                scheduler,
                todo,
                by_key,
                texts,
                factory,
                simulator,
                stats,
                jobs,
                bars,
                done,
                lambda: on_system(finished_rows()) if on_system else None,
            )
        elif jobs <= 1:
            for row in todo:
                _WORK.update(
                    systems={row.key: factory(row)},
                    texts=texts,
                    rows=by_key,
                    simulator=simulator,
                    stats=stats,
                )
                _, results, delta = _run_texts(row.key, range(len(texts)), bars.update)
                done[row.key] = SystemResult(row, results, delta)
                if on_system:
                    on_system(finished_rows())
        else:
            _run_parallel(
                todo,
                by_key,
                texts,
                factory,
                simulator,
                stats,
                jobs,
                bars,
                done,
                lambda: on_system(finished_rows()) if on_system else None,
            )
    finally:
        bars.close()
        _WORK.clear()
    return finished_rows()


_Task = tuple[tuple[str, ...], list[int]]


def _tasks(systems: Mapping[str, System], n: int, jobs: int) -> list[_Task]:
    """(row keys, text positions) per task: growing systems first, each one long task (those
    of one ``share`` one task together), then the chunks of the others filling in."""
    tasks: list[_Task] = []
    shared: dict[str, int] = {}  # share -> its task's position
    for key, system in sorted(
        systems.items(), key=lambda kv: (not kv[1].grows, ROW_KEYS.index(kv[0]))
    ):
        share = getattr(system, "share", None) if system.grows else None
        if share is not None and share in shared:
            keys, chunk = tasks[shared[share]]
            tasks[shared[share]] = ((*keys, key), chunk)
            continue
        if share is not None:
            shared[share] = len(tasks)
        parts = 1 if system.grows else jobs * 3
        tasks += [((key,), chunk) for chunk in _chunks(n, parts)]
    return tasks


class _Merger:
    """Collects the tasks' results; a system is done when its last task is in."""

    def __init__(self, tasks, by_key, done, report) -> None:
        self.by_key, self.done, self.report = by_key, done, report
        self.remaining: dict[str, int] = {}
        for keys, _ in tasks:
            for key in keys:
                self.remaining[key] = self.remaining.get(key, 0) + 1
        self.partial: dict[str, list[tuple[list[TextResult], dict[str, float]]]] = {
            k: [] for k in self.remaining
        }

    def add(self, key: str, results: list[TextResult], delta: dict[str, float]) -> None:
        self.partial[key].append((results, delta))
        self.remaining[key] -= 1
        if self.remaining[key] == 0:
            merged = sorted((t for res, _ in self.partial[key] for t in res), key=lambda t: t.index)
            counters: dict[str, float] = {}
            for _, d in self.partial[key]:
                for k, v in d.items():
                    counters[k] = counters.get(k, 0) + v
            self.done[key] = SystemResult(self.by_key[key], merged, dict(sorted(counters.items())))
            self.report()


def _run_cluster(
    scheduler, rows, by_key, texts, factory, simulator, stats, jobs, bars, done, report
) -> None:
    from envlex.evaluation.distributed import client_for, cluster_workers, run_tasks

    systems = {r.key: factory(r) for r in rows if r.reproduced}
    work = {"systems": systems, "texts": texts, "rows": by_key, "simulator": simulator,
            "stats": stats}
    with client_for(scheduler, jobs) as client:
        tasks = _tasks(systems, len(texts), cluster_workers(client))
        merger = _Merger(tasks, by_key, done, report)

        def on_done(task: _Task, result: list[_Done]) -> None:
            for done_one in result:
                bars.update(done_one[0], len(task[1]))
                merger.add(*done_one)

        run_tasks(client, work, _cluster_task, tasks, on_done)


def _run_parallel(rows, by_key, texts, factory, simulator, stats, jobs, bars, done, report) -> None:
    systems = {r.key: factory(r) for r in rows if r.reproduced}
    ctx = mp.get_context("fork")
    q = ctx.Queue()
    _WORK.update(
        systems=systems, texts=texts, rows=by_key, simulator=simulator, stats=stats, queue=q
    )
    tasks = _tasks(systems, len(texts), jobs)
    merger = _Merger(tasks, by_key, done, report)
    pool = ctx.Pool(jobs, initializer=_worker_init)
    try:
        asyncs = [pool.apply_async(_worker_task, task) for task in tasks]
        waiting = list(asyncs)
        while waiting:
            try:
                while True:
                    bars.update(q.get(timeout=0.1))
            except queue_mod.Empty:
                pass
            still = []
            for a in waiting:
                if not a.ready():
                    still.append(a)
                    continue
                for done_one in a.get():  # re-raises a worker's exception here
                    merger.add(*done_one)
            waiting = still
        pool.close()
    except BaseException:
        pool.terminate()
        raise
    finally:
        pool.join()
        while True:  # drain what the bars did not see yet
            try:
                bars.update(q.get_nowait())
            except (queue_mod.Empty, OSError, ValueError):
                break
