"""The new-verb protocol (``envlex new-verbs``) on one pipeline's planner and simulator.

Each verb with enough aligned clauses in the dev split's fit part is hidden in turn and its
dev clauses predicted (see :mod:`envlex.evaluation.new_verbs`); training texts only. A
report computed before from identical code, configuration, corpus and package versions is
read from the result cache (:mod:`envlex.evaluation.result_cache`).
"""

from __future__ import annotations

import time
from collections.abc import Mapping, Sequence
from typing import Any

from envlex.config import cache_dir
from envlex.evaluation.new_verbs import NewVerbReport, new_verb_report
from envlex.evaluation.relatives import relative_report
from envlex.evaluation.result_cache import ResultCache, result_key, run_context
from envlex.model.components import Components
from envlex.model.envlex_parts import EnvlexParts
from envlex.pipeline.core import Pipeline
from envlex.protocols import Grounder
from envlex.world.corpus_check import corpus_digest
from envlex.world.veil import Corpus


def new_verbs(
    corpus: Corpus,
    config: dict[str, Any],
    *,
    planner: str | None = None,
    cache: bool = True,
    min_clauses: int = 8,
    variant: str = "full",
    progress: bool = False,
    backoff: bool = False,
    backoff_penalty: float | None = None,
    jobs: int = 1,
    ranker: bool = False,
    relatives: Mapping[str, Sequence[str]] | None = None,
) -> NewVerbReport:
    """The new-verb report of the dev model (trained or read from the model cache);
    ``backoff_penalty`` defaults to ``[envlex] backoff_penalty``. ``cache`` false retrains the
    dev model and computes the report even when the result cache has it. With ``relatives``
    (``{verb: relatives}``, :func:`~envlex.evaluation.relatives.read_relatives`) no verb is
    hidden: its clauses are said with each relative instead
    (:mod:`envlex.evaluation.relatives`)."""
    pipe = Pipeline.from_config(config, planner=planner)
    parts = EnvlexParts.from_config(pipe.config.get("envlex"))
    if backoff_penalty is None:
        backoff_penalty = parts.backoff_penalty
    results = ResultCache(cache_dir(pipe.config, "results") if cache else None)
    key = result_key(
        run_context(pipe.config, pipe.planner.name, corpus_digest(corpus.root)),
        report="new-verbs",
        min_clauses=min_clauses,
        variant=variant,
        backoff=backoff,
        backoff_penalty=backoff_penalty,
        ranker=ranker,  # the [envlex] parts it applies are in the configuration
        relatives=sorted((v, list(r)) for v, r in relatives.items()) if relatives else None,
    )
    found = results.get(key)
    if isinstance(found, NewVerbReport):
        found.meta["reused"] = True  # its seconds are those of the run that computed it
        return found
    start = time.perf_counter()

    def factory(grounder: Grounder) -> Components:
        return Components(grounder, pipe.planner, pipe.simulator, planning=pipe.planning)

    shared: dict[str, Any] = {
        "cache_dir": str(cache_dir(pipe.config, "models")) if cache else None,
        "variant_weights": variant,
        "progress": progress,
        "jobs": jobs,
        "ranker": ranker,
        "parts": parts,
        "backoff": backoff,
        "backoff_penalty": backoff_penalty,
    }
    if relatives:
        report = relative_report(corpus, pipe.config, factory, relatives, **shared)
    else:
        report = new_verb_report(corpus, pipe.config, factory, min_clauses=min_clauses, **shared)
    report.meta["seconds"] = round(time.perf_counter() - start, 1)
    results.put(key, report)
    return report
