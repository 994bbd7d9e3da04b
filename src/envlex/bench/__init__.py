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
Benchmarks are a front end like the CLI: they run envlex through :mod:`envlex.pipeline` and
the library, never through ``envlex.cli``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, TypeVar

from envlex.errors import EnvlexError, InputError

#: Modules whose import registers benchmarks.
MODULES: tuple[str, ...] = (
    "envlex.bench.planner",
    "envlex.bench.planner_table",
    "envlex.bench.run",
    "envlex.bench.scale",
    "envlex.bench.model",
    "envlex.bench.parser",
    "envlex.bench.serve",
)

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
    from envlex.evaluation.planning_check import percentile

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


def cache_config(path: Path, cache: Path) -> Path:
    """Write to ``path`` a configuration whose plan cache and model-file cache (``[cache]
    model_files``) live under ``cache``, so that a run with it starts cold there."""
    path.write_text(
        f'[planner]\ncache_dir = "{cache}"\n[cache]\nmodel_files = "{cache}/model-files"\n'
    )
    return path


def time_each(func: Callable[[T], Any], items: Iterable[T]) -> list[float]:
    """Seconds of ``func(item)`` for each item."""
    out = []
    for x in items:
        start = time.perf_counter()
        func(x)
        out.append(time.perf_counter() - start)
    return out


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
