"""The ``run`` benchmark: ``envlex run --example N --model FILE`` as a user runs it."""

from __future__ import annotations

import json
import sys
import tempfile
import time
from pathlib import Path

from envlex.bench import BenchContext, benchmark, cache_config
from envlex.errors import InputError


@benchmark(
    "run",
    help="wall seconds of `envlex run --example N --model FILE` (a subprocess, as a user "
    "runs it) on test examples, cold and warm plan cache, per phase, and the imports of one "
    "run; targets: median 1.0 s cold, 0.6 s warm",
    parser="envlex",
)
def bench_run(ctx: BenchContext) -> None:
    """``envlex run`` end to end on ``--sample`` (default 5) test examples with a trained model.

    Each example runs twice on fresh caches: cold (every planner call runs, the model is read
    from its JSON), then warm (plans, and the loaded model of ``[cache] model_files``, from
    the disk caches). The plan cache starts with the planner's command line already resolved
    (``engines/``, written by any earlier run), as on a machine where envlex has run once;
    that first run, which imports unified-planning to resolve it, is reported on its own.
    The model is the corpus model of the training cache, written once to a file. Also
    reports each phase of the runs (start-up, i.e. the interpreter and the imports;
    loading the environment and the model; parsing; choosing the postconditions; planning)
    and ``python -X importtime``'s top entries for one warm run.
    """
    import os
    import random
    import shutil
    import subprocess

    from envlex.model.store import save_model
    from envlex.pipeline.models import corpus_model
    from envlex.planning.planners import children_cpu_seconds
    from envlex.world.veil import load_corpus

    corpus = load_corpus()
    ids = sorted(random.Random(ctx.seed).sample(list(corpus.test_ids), ctx.sample_size(5)))
    ctx.note("examples", ids)
    stored = corpus_model(corpus, ctx.config, progress=not ctx.quiet)
    walls: dict[str, list[float]] = {"first": [], "cold": [], "warm": []}
    cpus: dict[str, list[float]] = {}
    parts: dict[str, list[float]] = {}
    calls: list[float] = []
    with tempfile.TemporaryDirectory(prefix="envlex-bench-run-") as tmp:
        model = save_model(
            stored.model, stored.grounder, Path(tmp, "model.json"), stored.trained_on
        )

        def run(ex_id: int, cache: Path, kind: str) -> None:
            cfg = cache_config(Path(tmp, f"cfg-{kind}-{ex_id}.toml"), cache)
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
                if kind in ("cold", "warm"):
                    t = {k: float(v) for k, v in report["timings"].items()}
                    planning = float(report["planner_stats"].get("planner_s", 0.0))
                    t["start_up_s"] = max(0.0, walls[kind][-1] - t.get("total_s", 0.0))
                    t["choose_s"] = max(0.0, t.get("infer_s", 0.0) - planning)
                    t["plan_s"] = planning
                    for k, v in t.items():
                        parts.setdefault(f"{k} ({kind})", []).append(v)

        first = Path(tmp, "plans-first")
        run(ids[0], first, "first")
        for ex_id in ctx.progress(ids, "envlex run"):
            plans = Path(tmp, f"plans-{ex_id}")
            if (first / "engines").is_dir():
                shutil.copytree(first / "engines", plans / "engines")
            run(ex_id, plans, "cold")
            run(ex_id, plans, "warm")
        imports = _import_profile(ids[0], Path(tmp, f"cfg-warm-{ids[0]}.toml"), model, ctx)
    ctx.timings("envlex run, first run (resolves the planner's command)", walls["first"])
    ctx.timings("envlex run, cold plan cache", walls["cold"])
    ctx.timings("envlex run, warm plan cache", walls["warm"])
    for kind, v in cpus.items():
        ctx.timings(f"envlex run CPU (user+sys), {kind}", v)
    ctx.note("planner runs per example (cold)", calls)
    for k, v in sorted(parts.items()):
        ctx.timings(f"phase {k}", v)
    for seconds, name in imports:
        print(f"{ctx.name}: import (cumulative) {seconds:8.4f}s {name}", flush=True)
    ctx.note("imports (cumulative s, top)", [[round(s, 4), n] for s, n in imports])


def _import_profile(ex_id: int, cfg: Path, model: Path, ctx: BenchContext) -> list:
    """``python -X importtime`` of one warm ``envlex run``: the top entries by cumulative time.

    Only modules imported at the top level of their importer are listed once, with the
    time of everything they imported in turn; and every third-party package (a name without
    a dot, outside envlex and the standard library), however deep its import, so that nltk
    or networkx shows its whole cost even when an envlex module imports it."""
    import os
    import subprocess

    argv = [sys.executable, "-X", "importtime", "-m", "envlex", "--config", str(cfg), "run"]
    argv += ["--example", str(ex_id), "--model", str(model), "--json"]
    argv += ["--parser", ctx.option("parser")]
    res = subprocess.run(argv, capture_output=True, text=True, env=dict(os.environ))
    return import_rows(res.stderr)


def import_rows(importtime: str) -> list[tuple[float, str]]:
    """The rows :func:`_import_profile` reports from ``python -X importtime``'s output:
    all imports, the top modules to depth 1, then third-party packages at any depth."""
    rows, packages = [], []
    for line in importtime.splitlines():
        if not line.startswith("import time:") or "|" not in line:
            continue
        _, cumulative, raw = line[len("import time:") :].split("|")
        depth = (len(raw) - len(raw.lstrip()) - 1) // 2  # two spaces per level below the top
        if not cumulative.strip().isdigit():
            continue
        name, seconds = raw.strip(), int(cumulative) / 1e6
        if depth <= 1:
            rows.append((seconds, depth, name))
        elif "." not in name and name not in sys.stdlib_module_names and seconds >= 0.01:
            packages.append((seconds, f"(package) {name}"))
    total = sum(s for s, d, _ in rows if d == 0)
    top = sorted(((s, ("  " * d) + n) for s, d, n in rows), reverse=True)[:12]
    return [(total, "(all imports)"), *top, *sorted(packages, reverse=True)]
