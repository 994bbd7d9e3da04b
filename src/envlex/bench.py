"""``python -m envlex.bench``: named timing benchmarks (``make bench`` runs them all).

A benchmark is a function registered with the :func:`benchmark` decorator; it gets a
:class:`BenchContext` and reports timings with ``ctx.timings(label, seconds)``, which prints
one ``median/p95`` line per label. When every benchmark has run, one JSON object with all
figures is printed as the last line of standard output.

To add one, write in your module::

    from envlex.bench import BenchContext, benchmark

    @benchmark("crf", help="CRF inference per clause")
    def bench_crf(ctx: BenchContext) -> None:
        ctx.timings("infer", [time_one(x) for x in ctx.progress(items, "crf")])

and add the module's name to :data:`MODULES` (a one-line edit), so ``main`` imports it.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import tempfile
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from envlex.errors import EnvlexError, InputError

#: Modules whose import registers benchmarks (this one registers ``planner`` itself).
MODULES: tuple[str, ...] = ("envlex.cli.parse_eval",)

T = TypeVar("T")


@dataclass(frozen=True)
class Benchmark:
    """A registered benchmark: its name, function, help line and default options."""

    name: str
    func: Callable[[BenchContext], Any]
    help: str = ""
    options: dict[str, str] = field(default_factory=dict)


#: The registry, by name, in registration order.
BENCHMARKS: dict[str, Benchmark] = {}


def benchmark(
    name: str, help: str = "", **options: str
) -> Callable[[Callable[[BenchContext], Any]], Callable[[BenchContext], Any]]:
    """Register the decorated function as benchmark ``name``.

    Keyword ``options`` are string defaults the function reads with ``ctx.option(key)``; a
    user overrides them with ``-o KEY=VALUE``.
    """

    def register(func: Callable[[BenchContext], Any]) -> Callable[[BenchContext], Any]:
        if name in BENCHMARKS and BENCHMARKS[name].func is not func:
            raise ValueError(f"benchmark {name!r} registered twice")
        BENCHMARKS[name] = Benchmark(
            name, func, help or (func.__doc__ or "").strip().split("\n")[0], dict(options)
        )
        return func

    return register


def summarize(seconds: Sequence[float]) -> dict[str, Any]:
    """``n``, median, 95th percentile, mean and max of a list of durations (seconds)."""
    from envlex.cli.check_planning import percentile

    if not seconds:
        return {"n": 0, "median_s": None, "p95_s": None, "mean_s": None, "max_s": None}
    return {
        "n": len(seconds),
        "median_s": round(statistics.median(seconds), 5),
        "p95_s": round(percentile(seconds, 95) or 0.0, 5),
        "mean_s": round(statistics.fmean(seconds), 5),
        "max_s": round(max(seconds), 5),
    }


@dataclass
class BenchContext:
    """What a running benchmark sees: sample size, seed, options, config; where it reports."""

    name: str
    sample: int | None
    seed: int
    config: dict[str, Any]
    options: dict[str, str]
    quiet: bool = False
    results: dict[str, Any] = field(default_factory=dict)

    def sample_size(self, default: int) -> int:
        """``--sample`` if given, else the benchmark's own ``default``."""
        return self.sample if self.sample is not None else default

    def option(self, key: str, default: str | None = None) -> str:
        """A ``-o KEY=VALUE`` option, else the registered default, else ``default``."""
        if key in self.options:
            return self.options[key]
        if default is None:
            raise InputError(f"benchmark {self.name!r} has no option {key!r}")
        return default

    def timings(self, label: str, seconds: Sequence[float]) -> dict[str, Any]:
        """Record and print the median/p95 line of ``label``; returns the summary."""
        s = summarize(seconds)
        self.results[label] = s
        if s["n"]:
            line = (
                f"{self.name}: {label}: n={s['n']} median={s['median_s']:.4f}s "
                f"p95={s['p95_s']:.4f}s mean={s['mean_s']:.4f}s max={s['max_s']:.4f}s"
            )
        else:
            line = f"{self.name}: {label}: n=0"
        print(line, flush=True)
        return s

    def note(self, key: str, value: Any) -> None:
        """Record an extra figure (JSON-serialisable) in the summary."""
        self.results[key] = value

    def progress(self, items: Iterable[T], desc: str, total: int | None = None) -> Iterator[T]:
        """``items`` with a tqdm bar on stderr (off when quiet or stderr is not a terminal)."""
        from tqdm import tqdm

        return iter(
            tqdm(
                items,
                desc=desc,
                total=total,
                file=sys.stderr,
                leave=False,
                disable=self.quiet or not sys.stderr.isatty(),
            )
        )


def timed(func: Callable[[], T]) -> tuple[T, float]:
    """``(func(), seconds)`` by the wall clock."""
    start = time.perf_counter()
    out = func()
    return out, time.perf_counter() - start


def time_each(func: Callable[[T], Any], items: Iterable[T]) -> list[float]:
    """Seconds of ``func(item)`` for each item."""
    return [timed(lambda x=x: func(x))[1] for x in items]


# ----------------------------------------------------------------------------- planner


@benchmark(
    "planner",
    help="seconds per planner call on a check-planning sample: cold, from the plan cache, "
    "through unified-planning's PDDLReader+OneshotPlanner, and solve_goal's memo",
    planners="",
    compare_up="fast-downward",
    up_sample="10",
)
def bench_planner(ctx: BenchContext) -> None:
    """Planner calls on a check-planning sample (default 40): cold, cached, memo, UP route.

    Options: ``planners`` (comma list; default the configured one), ``compare_up`` (planners
    also timed through unified-planning's full route), ``up_sample`` (how many problems).
    """
    from envlex.cli.check_planning import sample_cases
    from envlex.planning import pddl
    from envlex.planning.planners import (
        CachedPlanner,
        PlanStatus,
        make_planner,
        planner_config,
    )
    from envlex.planning.solve import clear_memo, solve_goal
    from envlex.world.veil import load_corpus

    DEFINITE = (PlanStatus.SOLVED, PlanStatus.UNSOLVABLE)  # noqa: N806
    cases = [
        c
        for c in sample_cases(load_corpus(), ctx.sample_size(40), ctx.seed)
        if not c.before.holds(c.goal)
    ]  # a goal that holds needs no planner call
    domain = pddl.domain_text()
    texts = [pddl.problem_text(c.before, sorted(c.goal)) for c in cases]
    # Different clauses can pose the same problem; time each distinct one once, so that
    # "cold" means cold.
    problems = list(dict.fromkeys(texts))
    ctx.note("problems", len(problems))
    ctx.note("repeated problems dropped", len(texts) - len(problems))
    ctx.note(
        "mean_objects",
        round(statistics.fmean(len(c.before.objects) for c in cases), 1) if cases else None,
    )
    names = [n for n in ctx.option("planners").split(",") if n] or [
        str(planner_config(ctx.config).get("name") or "fast-downward")
    ]
    with tempfile.TemporaryDirectory(prefix="envlex-bench-") as tmp:
        first: CachedPlanner | None = None
        for name in names:
            planner = CachedPlanner(make_planner(name, ctx.config, cache=False), Path(tmp, name))
            first = first or planner
            cold = [planner.solve(domain, p) for p in ctx.progress(problems, f"{name} cold")]
            # Timeouts and errors are not cached (they would be retried): time the rest.
            definite = [p for p, r in zip(problems, cold, strict=True) if r.status in DEFINITE]
            warm = time_each(
                lambda p, pl=planner: pl.solve(domain, p), ctx.progress(definite, f"{name} cached")
            )
            ctx.timings(f"{name} cold", [r.seconds for r in cold])
            ctx.timings(
                f"{name} cold, CPU of planner processes",
                [r.cpu_seconds for r in cold if r.cpu_seconds is not None],
            )
            ctx.timings(f"{name} cached", warm)
            ctx.note(f"{name} statuses", _count(r.status.value for r in cold))
            ctx.note(f"{name} cache", planner.stats())
        # solve_goal's in-process memo: a repeated (env, goal) request (the first pass is
        # answered from the warm disk cache above).
        assert first is not None
        clear_memo()
        for c in cases:
            solve_goal(c.before, c.goal, first)
        ctx.timings(
            "solve_goal memo hit",
            [timed(lambda c=c: solve_goal(c.before, c.goal, first))[1] for c in cases],
        )
        clear_memo()
    # The full unified-planning route on a subset: its Python overhead alone (PDDLReader
    # parse + PDDLWriter write-back, what OneshotPlanner.solve does before the planner
    # starts), and whole calls.
    subset = problems[: int(ctx.option("up_sample"))]
    ctx.timings(
        "PDDLReader+PDDLWriter only", time_each(lambda p: _up_round_trip(domain, p), subset)
    )
    for name in [n for n in ctx.option("compare_up").split(",") if n]:
        cfg = {**ctx.config, "planner": {**planner_config(ctx.config), "mode": "up"}}
        up = make_planner(name, cfg, cache=False)
        results = [
            timed(lambda p=p, pl=up: pl.solve(domain, p)) for p in ctx.progress(subset, "up")
        ]
        ctx.timings(f"{name} up-path (PDDLReader+OneshotPlanner)", [t for _, t in results])
        ctx.note(f"{name} up-path statuses", _count(r.status.value for r, _ in results))
        errors = [r.message for r, _ in results if r.message]
        if errors:
            ctx.note(f"{name} up-path first error", errors[0][:300])


def _up_round_trip(domain: str, problem: str) -> None:
    import warnings

    from unified_planning.io import PDDLReader, PDDLWriter

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", DeprecationWarning)
        task = PDDLReader().parse_problem_string(domain, problem)
    writer = PDDLWriter(task)
    writer.get_domain()
    writer.get_problem()


def _count(values: Iterable[str]) -> dict[str, int]:
    out: dict[str, int] = {}
    for v in values:
        out[v] = out.get(v, 0) + 1
    return dict(sorted(out.items()))


# ----------------------------------------------------------------------------- main


def _parse_options(pairs: Sequence[str]) -> dict[str, str]:
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise InputError(f"-o expects KEY=VALUE, not {pair!r}")
        out[key.strip()] = value.strip()
    return out


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m envlex.bench",
        description="Run envlex's timing benchmarks (all, or those named with --only) and "
        "print one median/p95 line per measured label, then one JSON summary line.",
    )
    parser.add_argument(
        "--only", action="append", metavar="NAME", help="run only this benchmark (repeatable)"
    )
    parser.add_argument("--list", action="store_true", help="list the benchmarks and exit")
    parser.add_argument(
        "--sample",
        type=int,
        metavar="N",
        help="sample size (default: each benchmark's own, e.g. 40 problems)",
    )
    parser.add_argument("--seed", type=int, help="sampling seed (default: seed in envlex.toml)")
    parser.add_argument(
        "-o",
        "--option",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="benchmark option, e.g. -o planners=fast-downward,symk",
    )
    parser.add_argument("--config", metavar="FILE", help="configuration file")
    parser.add_argument("--quiet", action="store_true", help="no progress bars")
    return parser


def load_benchmarks() -> dict[str, Benchmark]:
    """Import :data:`MODULES` (registering their benchmarks) and return the registry."""
    import importlib

    for module in MODULES:
        importlib.import_module(module)
    return BENCHMARKS


def main(argv: Sequence[str] | None = None) -> int:
    """Run the selected benchmarks; exit 1 if any failed, 2 on bad options."""
    from envlex.config import load_config

    args = build_parser().parse_args(argv)
    try:
        registry = load_benchmarks()
        if args.list:
            for b in registry.values():
                opts = " ".join(f"{k}={v!r}" for k, v in b.options.items())
                print(f"{b.name}: {b.help}" + (f" [options: {opts}]" if opts else ""))
            return 0
        names = args.only or list(registry)
        unknown = [n for n in names if n not in registry]
        if unknown:
            raise InputError(
                f"unknown benchmark {', '.join(unknown)}; known: {', '.join(registry)}"
            )
        if args.sample is not None and args.sample <= 0:
            raise InputError(f"--sample must be positive, not {args.sample}")
        config = load_config(args.config)
        seed = int(config.get("seed", 13)) if args.seed is None else args.seed
        options = _parse_options(args.option)
    except EnvlexError as exc:
        print(f"envlex.bench: {exc}", file=sys.stderr)
        return exc.exit_code
    summary: dict[str, Any] = {}
    failed = False
    for name in names:
        bench = registry[name]
        ctx = BenchContext(
            name, args.sample, seed, config, {**bench.options, **options}, args.quiet
        )
        start = time.perf_counter()
        try:
            bench.func(ctx)
        except EnvlexError as exc:
            print(f"envlex.bench: {name}: {exc}", file=sys.stderr)
            ctx.note("error", str(exc))
            failed = True
        ctx.note("wall_s", round(time.perf_counter() - start, 2))
        summary[name] = ctx.results
    print(json.dumps({"benchmarks": summary, "seed": seed, "sample": args.sample}))
    return 1 if failed else 0


# ----------------------------------------------------------------------------- envlex run


@benchmark(
    "run",
    help="wall seconds of `envlex run --example N --model FILE` (a subprocess, as a user "
    "runs it) on test examples, cold and warm plan cache; target median < 3 s",
    parser="envlex",
)
def bench_run(ctx: BenchContext) -> None:
    """``envlex run`` end to end on ``--sample`` (default 5) test examples with a trained model.

    Each example runs twice on a fresh plan cache: cold (every planner call runs), then warm
    (plans from the disk cache). The cache starts with the planner's command line already
    resolved (``engines/``, written by any earlier run), as on a machine where envlex has
    run once; that first run, which imports unified-planning to resolve it, is reported on
    its own. The model is the corpus model of the training cache, written once to a file.
    Also reports the run's own in-process timings.
    """
    import os
    import random
    import shutil
    import subprocess

    from envlex.cli.train_cmd import train_stored
    from envlex.model.store import save_model
    from envlex.planning.planners import children_cpu_seconds
    from envlex.world.veil import load_corpus

    corpus = load_corpus()
    ids = sorted(random.Random(ctx.seed).sample(list(corpus.test_ids), ctx.sample_size(5)))
    ctx.note("examples", ids)
    stored, _ = train_stored(
        corpus, {"corpus": "veil500", "texts": len(corpus.train_ids)}, ctx.config, quiet=ctx.quiet
    )
    walls: dict[str, list[float]] = {"first": [], "cold": [], "warm": []}
    cpus: dict[str, list[float]] = {}
    parts: dict[str, list[float]] = {}
    calls: list[float] = []
    with tempfile.TemporaryDirectory(prefix="envlex-bench-run-") as tmp:
        model = save_model(
            stored.model, stored.grounder, Path(tmp, "model.json"), stored.trained_on
        )

        def run(ex_id: int, cache: Path, kind: str) -> None:
            cfg = Path(tmp, f"cfg-{kind}-{ex_id}.toml")
            cfg.write_text(f'[planner]\ncache_dir = "{cache}"\n')
            argv = [sys.executable, "-m", "envlex", "--config", str(cfg), "run"]
            argv += ["--example", str(ex_id), "--model", str(model), "--json"]
            argv += ["--parser", ctx.option("parser")]
            start, cpu0 = time.perf_counter(), children_cpu_seconds()
            res = subprocess.run(argv, capture_output=True, text=True, env=dict(os.environ))
            walls[kind].append(time.perf_counter() - start)
            # CPU seconds too: on a shared machine they predict an idle machine's wall time.
            cpus.setdefault(kind, []).append(children_cpu_seconds() - cpu0)
            if res.returncode not in (0, 3):
                raise InputError(f"envlex run --example {ex_id} failed: {res.stderr[-300:]}")
            if res.returncode == 0:
                report = json.loads(res.stdout)
                if kind == "cold":
                    calls.append(float(report["planner_stats"]["misses"]))
                if kind == "warm":
                    for k, v in report["timings"].items():
                        parts.setdefault(k, []).append(float(v))

        first = Path(tmp, "plans-first")
        run(ids[0], first, "first")
        for ex_id in ctx.progress(ids, "envlex run"):
            plans = Path(tmp, f"plans-{ex_id}")
            if (first / "engines").is_dir():
                shutil.copytree(first / "engines", plans / "engines")
            run(ex_id, plans, "cold")
            run(ex_id, plans, "warm")
    ctx.timings("envlex run, first run (resolves the planner's command)", walls["first"])
    ctx.timings("envlex run, cold plan cache", walls["cold"])
    ctx.timings("envlex run, warm plan cache", walls["warm"])
    for kind, v in cpus.items():
        ctx.timings(f"envlex run CPU (user+sys), {kind}", v)
    ctx.note("planner runs per example (cold)", calls)
    for k, v in sorted(parts.items()):
        ctx.timings(f"in-process {k} (warm)", v)


# ----------------------------------------------------------------------------- model


@benchmark(
    "predict",
    help="seconds per test text of the full model (in process, trained model cached) and "
    "planner calls per clause",
    variant="full",
)
def bench_predict(ctx: BenchContext) -> None:
    """The full model on a seeded sample of test texts (default 10), each from its start
    environment with the training lexicon: seconds per text and planner calls per clause."""
    import argparse
    import random

    from envlex.cli.predict import _setup, _text_input
    from envlex.world.veil import load_corpus

    corpus = load_corpus()
    ids = sorted(random.Random(ctx.seed).sample(list(corpus.test_ids), ctx.sample_size(10)))
    args = argparse.Namespace(
        config=None,
        corpus=None,
        example=None,
        limit=None,
        planner=None,
        variant=ctx.option("variant", "full"),
        no_cache=False,
        quiet=True,
    )
    _, _, system, _, _, _ = _setup(args)
    seconds, calls = [], []
    for eid in ctx.progress(ids, "predict", total=len(ids)):
        pred, sec = timed(lambda eid=eid: system.predict(_text_input(corpus[eid])))
        seconds.append(sec)
        calls.extend(t.planner_calls for t in pred.trace)
    ctx.note("texts", ids)
    ctx.timings("seconds per test text", seconds)
    ctx.note("planner_calls_per_clause", round(sum(calls) / len(calls), 2) if calls else None)


if __name__ == "__main__":
    # Run through the importable module, so benchmarks that other modules register with
    # `envlex.bench.benchmark` land in the same registry as the ones defined here.
    from envlex.bench import main as _main

    sys.exit(_main())
