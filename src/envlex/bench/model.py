"""The ``predict`` benchmark: the full model's seconds per test text, in process."""

from __future__ import annotations

from functools import partial

from envlex.bench import BenchContext, benchmark, timed


@benchmark(
    "predict",
    help="seconds per test text of the full model (in process, trained model cached) and "
    "planner calls per clause",
    variant="full",
)
def bench_predict(ctx: BenchContext) -> None:
    """The full model on a seeded sample of test texts (default 10), each from its start
    environment with the training lexicon: seconds per text and planner calls per clause."""
    import random

    from envlex.pipeline.predict import corpus_pipeline, text_input
    from envlex.world.veil import load_corpus

    corpus = load_corpus()
    ids = sorted(random.Random(ctx.seed).sample(list(corpus.test_ids), ctx.sample_size(10)))
    pipe, _ = corpus_pipeline(corpus, ctx.config)
    system = pipe.system(ctx.option("variant", "full"))
    seconds: list[float] = []
    calls: list[int] = []
    for eid in ctx.progress(ids, "predict", total=len(ids)):
        pred, sec = timed(partial(system.predict, text_input(corpus[eid])))
        seconds.append(sec)
        calls.extend(t.planner_calls for t in pred.trace)
    ctx.note("texts", ids)
    ctx.timings("seconds per test text", seconds)
    ctx.note("planner_calls_per_clause", round(sum(calls) / len(calls), 2) if calls else None)


@benchmark(
    "train",
    help="seconds to train the corpus model from scratch (no training cache): wall and CPU, "
    "this process and its workers",
)
def bench_train(ctx: BenchContext) -> None:
    """The corpus model trained as ``envlex train`` trains it, without the training cache,
    once: most of it is generating the ranker's candidate lists, i.e. the same candidate
    generation that ``envlex run`` and every model row of ``make eval`` spend their time in."""
    import time

    from envlex.pipeline.models import corpus_model
    from envlex.planning.planners import children_cpu_seconds
    from envlex.world.veil import load_corpus

    corpus = load_corpus()
    cpu0, kids0 = time.process_time(), children_cpu_seconds()
    _, wall = timed(lambda: corpus_model(corpus, ctx.config, cache=False, progress=not ctx.quiet))
    cpu = time.process_time() - cpu0 + children_cpu_seconds() - kids0
    ctx.timings("training wall", [wall])
    ctx.timings("training CPU (this process and its workers)", [cpu])
    ctx.note("train_texts", len(corpus.train_ids))
