"""Table 3 on VEIL-500: every selected system on the test texts, written to a results folder.

:func:`evaluate` trains what the rows need (cached), runs them
(:func:`~envlex.evaluation.runner.run_experiment`) on the planner and simulator of one
:class:`~envlex.pipeline.core.Pipeline`, and writes ``results/<timestamp>/`` as each system
finishes (``table3.md``, ``table3.csv``, ``examples.jsonl``, ``run.json``).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import asdict, dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from envlex.config import cache_dir
from envlex.evaluation.corpus_setup import CorpusSetup
from envlex.evaluation.result_cache import ResultCache, result_key, run_context
from envlex.evaluation.rows import Row, select_rows
from envlex.evaluation.runner import SystemResult, run_experiment
from envlex.evaluation.tables import ResultWriter, new_clause_report, versions
from envlex.pipeline.core import Pipeline
from envlex.workers import cpus
from envlex.world.corpus_check import digest_record
from envlex.world.veil import Corpus


@dataclass(frozen=True)
class Evaluation:
    """A finished evaluation: where it was written and the rows' results."""

    directory: Path
    results: tuple[SystemResult, ...]

    @property
    def table_markdown(self) -> str:
        return (self.directory / "table3.md").read_text(encoding="utf-8")


def evaluate(
    corpus: Corpus,
    config: dict[str, Any],
    *,
    systems: str | None = None,
    parser: str = "corpus",
    planner: str | None = None,
    jobs: int = 1,
    scheduler: str | None = None,
    out: str | Path = "results",
    model_cache: bool = True,
    result_cache: bool = True,
    limit: int | None = None,
    progress: bool = False,
    on_start: Callable[[Path], None] | None = None,
) -> Evaluation:
    """Run the selected rows on the corpus and write the results directory.

    ``scheduler`` runs the texts on a Dask cluster (see ``run_experiment``).
    ``result_cache`` reuses a row computed before from identical code, configuration, corpus
    and package versions (``[cache] results``, :mod:`envlex.evaluation.result_cache`);
    ``run.json`` lists the reused rows under ``reused``.
    ``on_start`` gets the directory as soon as it exists. On Ctrl-C the finished systems
    stay written (with ``interrupted`` in ``run.json``) and the interrupt propagates.
    """
    wall = time.perf_counter()
    started = datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    rows = select_rows(systems, parser)
    pipe = Pipeline.from_config(config, planner=planner)  # fails early on a bad planner
    setup = CorpusSetup(
        corpus,
        pipe.config,
        pipe.planner,
        pipe.simulator,
        model_cache=cache_dir(pipe.config, "models") if model_cache else None,
        progress=progress,
        limit=limit,
    )
    writer = ResultWriter(out)
    info: dict[str, Any] = {
        "title": f"VEIL-500, {len(setup.test_ids)} test texts",
        "started": started,
        "complete": False,
        "configuration": pipe.config,
        "planner": pipe.planner.name,
        "parser": parser,
        "systems_requested": [r.key for r in rows],
        "jobs": jobs,
        "scheduler": scheduler,
        "seed": setup.seed,
        "limit": limit,
        "train_texts": len(corpus.train_ids),
        "test_texts": len(setup.test_ids),
        "corpus": digest_record(corpus.root),
        "versions": versions(),
        "cpus": cpus(),
    }
    cache = ResultCache(cache_dir(pipe.config, "results") if result_cache else None)
    context = run_context(pipe.config, pipe.planner.name, info["corpus"]["digest"])

    def key_of(row: Row) -> str:
        return result_key(context, row=asdict(row), test_ids=list(setup.test_ids))

    reused: dict[str, SystemResult] = {}
    for r in rows:
        hit = cache.get(key_of(r)) if r.reproduced else None
        if isinstance(hit, SystemResult) and hit.row == r:
            reused[r.key] = hit
    info["reused"] = list(reused)  # in table order
    todo = [r for r in rows if r.reproduced and r.key not in reused]
    stored = set(reused)
    if on_start:
        on_start(writer.dir)
    t0 = time.perf_counter()
    if todo:  # every row reused: nothing to train or load
        setup.prepare(todo, jobs)
    info["training_seconds"] = round(time.perf_counter() - t0, 2)
    info["training"] = dict(setup.timings)
    texts = setup.texts({r.parser for r in todo}) if todo else []

    last: list[SystemResult] = []

    def on_system(results: list[SystemResult]) -> None:
        last[:] = results
        for res in results:
            if res.row.reproduced and res.row.key not in stored:
                stored.add(res.row.key)  # kept as soon as it is finished
                cache.put(key_of(res.row), res)
        full = next((r for r in results if r.row.key == "full"), None)
        if full is not None and "report" not in info:
            info["report"] = new_clause_report(
                setup.train_instances, setup.train_verbs, setup.test_examples, full
            )
        info["wall_seconds"] = round(time.perf_counter() - wall, 2)
        writer.write(results, info)

    try:
        results = run_experiment(
            rows,
            texts,
            setup.system,
            setup.simulator,
            jobs=jobs,
            scheduler=scheduler,
            stats=setup.planner_stats,
            on_system=on_system,
            progress=progress,
            finished=reused,
        )
    except KeyboardInterrupt:
        info["interrupted"] = True
        info["wall_seconds"] = round(time.perf_counter() - wall, 2)
        writer.write(last, info)  # the finished systems stay written
        raise
    if "report" not in info:
        info["report"] = new_clause_report(
            setup.train_instances, setup.train_verbs, setup.test_examples, None
        )
    info["complete"] = True
    info["finished"] = datetime.now(UTC).strftime("%Y-%m-%dT%H:%M:%SZ")
    info["wall_seconds"] = round(time.perf_counter() - wall, 2)
    writer.write(results, info)
    writer.finish()
    return Evaluation(writer.dir, tuple(results))
