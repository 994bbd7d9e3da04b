"""Table 3: every system on the test texts, scored, and written beside the paper's figures.

The runner (:func:`run_experiment`) knows nothing about how systems are built: it takes a
``factory(row) -> System``, the prepared test texts and a simulator, so tests drive it with
fakes. :class:`CorpusSetup` builds the real systems from VEIL-500.

Work is spread over processes with ``jobs > 1``: systems run in parallel, and the texts of a
system whose lexicon does not grow (``grows`` false) are cut into chunks that run in
parallel too. A growing system runs its texts in order in one process. Results are merged by
(row, text position), so the written files do not depend on ``jobs``. Every file is
rewritten whenever a system finishes, so an interrupted run keeps the finished systems.
"""

from __future__ import annotations

import csv
import io
import json
import math
import multiprocessing as mp
import os
import platform
import queue as queue_mod
import signal
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field, replace
from datetime import UTC, datetime
from functools import cached_property
from importlib import metadata
from pathlib import Path
from typing import Any

from envlex.evaluation.metrics import Summary, TextScore, end, ied, jaccard, summarize
from envlex.evaluation.system import System, TextInput, TextPrediction
from envlex.world.action import Action
from envlex.world.environment import Environment

# --------------------------------------------------------------------------- rows


@dataclass(frozen=True)
class Row:
    """One line of Table 3: our key for it, its label, the paper's figures, the parser used."""

    key: str
    label: str
    paper_ied: str = ""
    paper_end: str = ""
    parser: str = "corpus"
    reproduced: bool = True


#: Table 3 in the paper's order, plus the row for envlex's own parser and the planning ceiling
#: (each test clause's demonstrated postcondition, planned as the model rows plan).
ROWS: tuple[Row, ...] = (
    Row("chance", "Chance", "0.3", "0.5"),
    Row("templates", "Manually Defined Templates", "2.5", "1.8"),
    Row("ubl", "UBL-Best Parse (Kwiatkowski et al. 2010)", "5.3", "6.9", reproduced=False),
    Row("veil", "VEIL (Misra et al. 2014)", "14.8", "20.7"),
    Row("train-only", "Model with only train-time lexicon induction", "20.8", "26.8"),
    Row("test-only", "Model with only test-time lexicon induction", "21.9", "25.9"),
    Row("full", "Full model", "22.3", "28.8"),
    Row("no-env", "Full model without environment features", "16.0", "16.6"),
    Row("full-envlex", "Full model (envlex parser)", parser="envlex"),
    Row("oracle", "Oracle: demonstrated postconditions"),
)
ROW_KEYS: tuple[str, ...] = tuple(r.key for r in ROWS)
MODEL_VARIANTS: dict[str, str] = {
    "train-only": "train-only",
    "test-only": "test-only",
    "full": "full",
    "no-env": "no-env",
    "full-envlex": "full",
}
CSV_COLUMNS: tuple[str, ...] = (
    "system",
    "ied",
    "end",
    "paper_ied",
    "paper_end",
    "texts",
    "seconds",
)


def select_rows(spec: str | None, parser: str = "corpus") -> tuple[Row, ...]:
    """The rows named in a comma list (all when empty), in table order; ``parser`` replaces
    the corpus parse of every row but the envlex-parser one."""
    from envlex.errors import InputError

    if parser not in ("corpus", "envlex"):
        raise InputError(f"unknown parser {parser!r} (known: corpus, envlex)")
    wanted = [w.strip() for w in (spec or "").split(",") if w.strip()]
    unknown = [w for w in wanted if w not in ROW_KEYS]
    if unknown:
        raise InputError(f"unknown system(s) {', '.join(unknown)}; known: {', '.join(ROW_KEYS)}")
    rows = [r for r in ROWS if not wanted or r.key in wanted]
    return tuple(replace(r, parser=parser) if r.parser == "corpus" else r for r in rows)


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


def score_prediction(text: EvalText, pred: TextPrediction, simulator: Any) -> tuple[TextScore, int]:
    """IED and END of a prediction; its actions are simulated from the text's start."""
    run = simulator.run(text.initial, pred.actions)
    bad = run.inapplicable if isinstance(run.inapplicable, int) else len(run.inapplicable)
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
    key: str, indexes: Sequence[int], notify: Callable[[str], None]
) -> tuple[str, list[TextResult], dict[str, float]]:
    systems, texts, rows = _WORK["systems"], _WORK["texts"], _WORK["rows"]
    simulator, stats = _WORK["simulator"], _WORK["stats"]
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
        out.append(
            TextResult(i, text.id, score, pred, tuple(str(c) for c in inp.clauses), bad, seconds)
        )
        notify(key)
    after = _numeric(stats()) if stats else {}
    return key, out, _delta(before, after)


def _worker_init() -> None:
    # The parent handles Ctrl-C and terminates the pool; workers must not print tracebacks.
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _worker_task(
    key: str, indexes: Sequence[int]
) -> tuple[str, list[TextResult], dict[str, float]]:
    q = _WORK["queue"]
    return _run_texts(key, indexes, lambda k: q.put(k))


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
    simulator: Any,
    *,
    jobs: int = 1,
    stats: Callable[[], Mapping[str, Any]] | None = None,
    on_system: Callable[[list[SystemResult]], None] | None = None,
    progress: bool = False,
) -> list[SystemResult]:
    """Run every reproduced row on every text; ``on_system`` gets the finished rows (in
    table order) each time one more finishes. Returns all rows in table order."""
    rows = tuple(rows)
    by_key = {r.key: r for r in rows}
    done: dict[str, SystemResult] = {r.key: SystemResult(r) for r in rows if not r.reproduced}
    pending = {r.key for r in rows if r.reproduced}

    def finished() -> list[SystemResult]:
        return [done[r.key] for r in rows if r.key in done]

    if on_system and done:
        on_system(finished())
    bars = _Bars(rows, len(texts), progress)
    try:
        if jobs <= 1:
            for row in rows:
                if row.key not in pending:
                    continue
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
                    on_system(finished())
        else:
            _run_parallel(
                rows,
                by_key,
                texts,
                factory,
                simulator,
                stats,
                jobs,
                bars,
                done,
                lambda: on_system(finished()) if on_system else None,
            )
    finally:
        bars.close()
        _WORK.clear()
    return finished()


def _run_parallel(rows, by_key, texts, factory, simulator, stats, jobs, bars, done, report) -> None:
    systems = {r.key: factory(r) for r in rows if r.reproduced}
    ctx = mp.get_context("fork")
    q = ctx.Queue()
    _WORK.update(
        systems=systems, texts=texts, rows=by_key, simulator=simulator, stats=stats, queue=q
    )
    # Growing systems first: each is one long task, the chunked ones fill in around them.
    tasks: list[tuple[str, list[int]]] = []
    for key, system in sorted(
        systems.items(), key=lambda kv: (not kv[1].grows, ROW_KEYS.index(kv[0]))
    ):
        parts = 1 if system.grows else jobs * 3
        tasks += [(key, chunk) for chunk in _chunks(len(texts), parts)]
    remaining = {k: sum(1 for t in tasks if t[0] == k) for k in systems}
    partial: dict[str, list[tuple[list[TextResult], dict[str, float]]]] = {k: [] for k in systems}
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
                key, results, delta = a.get()  # re-raises a worker's exception here
                partial[key].append((results, delta))
                remaining[key] -= 1
                if remaining[key] == 0:
                    merged = sorted(
                        (t for res, _ in partial[key] for t in res), key=lambda t: t.index
                    )
                    counters: dict[str, float] = {}
                    for _, d in partial[key]:
                        for k, v in d.items():
                            counters[k] = counters.get(k, 0) + v
                    done[key] = SystemResult(by_key[key], merged, dict(sorted(counters.items())))
                    report()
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


# --------------------------------------------------------------------------- report


def new_clause_report(
    train_instances: Iterable[Any],
    train_verbs: Iterable[str],
    test_examples: Iterable[Any],
    full: SystemResult | None,
) -> dict[str, Any]:
    """Two figures the paper quotes, from the test demonstrations and the full model's run.

    * ``unseen_postcondition``: share of test clauses (aligned, changing something) whose
      generalized demonstrated postcondition occurs for no training clause (paper: 17%);
    * ``new_verbs``: for test clauses whose verb occurs in no training clause, how often the
      full model's chosen postcondition equals the demonstrated one, and how often their
      Jaccard index is at least 0.5 (paper: the search mapped 48% of new verbs correctly).
    """
    from envlex.semantics.lexicon import verb_key
    from envlex.semantics.logical_form import changed_postcondition, generalize, parse_postcondition

    seen = {generalize(t.postcondition)[0] for t in train_instances if t.postcondition}
    known_verbs = set(train_verbs)
    traces: dict[Any, Any] = {}
    if full is not None:
        traces = {t.id: t.prediction.trace for t in full.texts}
    total = unseen = 0
    nv = {"clauses": 0, "exact": 0, "jaccard_0.5": 0, "from_search": 0, "jaccard_sum": 0.0}
    for ex in test_examples:
        trace = traces.get(ex.id, ())
        aligned = len(trace) == len(ex.clauses)
        for i, cc in enumerate(ex.clauses):
            before, actions, after = ex.segment(i)
            gold = changed_postcondition(before.atoms, after.atoms)
            if not actions or not gold:
                continue
            total += 1
            unseen += generalize(gold)[0] not in seen
            if verb_key(cc.clause.verb) in known_verbs or full is None:
                continue
            nv["clauses"] += 1
            pred: frozenset = frozenset()
            if aligned and trace[i].postcondition:
                try:
                    pred = parse_postcondition(trace[i].postcondition)
                except ValueError:
                    pred = frozenset()
                nv["from_search"] += trace[i].source == "search"
            j = jaccard(pred, gold)
            nv["exact"] += pred == gold
            nv["jaccard_0.5"] += j >= 0.5
            nv["jaccard_sum"] += j
    out: dict[str, Any] = {
        "test_clauses_with_change": total,
        "unseen_postcondition": _share(unseen, total),
    }
    if full is not None:
        n = nv["clauses"]
        out["new_verbs"] = {
            "clauses": n,
            "exact": _share(nv["exact"], n),
            "jaccard_at_least_0.5": _share(nv["jaccard_0.5"], n),
            "mean_jaccard": round(nv["jaccard_sum"] / n, 3) if n else 0.0,
            "from_search": _share(nv["from_search"], n),
        }
    return out


def _share(k: int, n: int) -> float:
    return round(k / n, 3) if n else 0.0


def _fmt(x: float) -> str:
    return f"{x:.1f}"


def table_csv(results: Sequence[SystemResult]) -> str:
    """``table3.csv``: figures rounded to one decimal, rows in table order."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(CSV_COLUMNS)
    for r in results:
        if not r.row.reproduced:
            w.writerow([r.row.label, "", "", r.row.paper_ied, r.row.paper_end, 0, ""])
            continue
        s = r.summary
        w.writerow(
            [
                r.row.label,
                _fmt(s.ied),
                _fmt(s.end),
                r.row.paper_ied,
                r.row.paper_end,
                s.texts,
                _fmt(r.seconds),
            ]
        )
    return buf.getvalue()


def table_markdown(results: Sequence[SystemResult], info: Mapping[str, Any]) -> str:
    """``table3.md``: the table with the paper's figures, and the run's side figures."""
    lines = [
        f"# Table 3 — {info.get('title', 'test texts')}",
        "",
        "| System | IED | END | paper IED | paper END | parser | texts | seconds |",
        "|---|---:|---:|---:|---:|---|---:|---:|",
    ]
    for r in results:
        if not r.row.reproduced:
            lines.append(
                f"| {r.row.label} | not reproduced | not reproduced | {r.row.paper_ied} "
                f"| {r.row.paper_end} | | 0 | |"
            )
            continue
        s = r.summary
        lines.append(
            f"| {r.row.label} | {_fmt(s.ied)} | {_fmt(s.end)} | {r.row.paper_ied} "
            f"| {r.row.paper_end} | {r.row.parser} | {s.texts} | {_fmt(r.seconds)} |"
        )
    report = info.get("report") or {}
    if report:
        lines += ["", "## New postconditions and new verbs (test texts)", ""]
        if "unseen_postcondition" in report:
            lines.append(
                f"- Test clauses whose demonstrated postcondition (generalized) never occurs in "
                f"training: {100 * report['unseen_postcondition']:.1f}% of "
                f"{report['test_clauses_with_change']} (paper: 17%)."
            )
        nv = report.get("new_verbs")
        if nv and not nv["clauses"]:
            lines.append("- No test clause (with a change) has a verb unseen in training.")
        elif nv:
            lines.append(
                f"- Test clauses with a verb unseen in training: {nv['clauses']}; the full model's "
                f"postcondition equals the demonstrated one for {100 * nv['exact']:.1f}%, "
                f"has Jaccard ≥ 0.5 with it for {100 * nv['jaccard_at_least_0.5']:.1f}% "
                f"(paper: 48% mapped correctly by the search)."
            )
    if info.get("wall_seconds") is not None:
        lines += ["", f"Wall time: {info['wall_seconds']:.0f} s with --jobs {info.get('jobs', 1)}."]
    return "\n".join(lines) + "\n"


def example_records(results: Sequence[SystemResult]) -> Iterable[dict[str, Any]]:
    """One ``examples.jsonl`` record per (system, text): clauses, forms, plans, scores."""
    for r in results:
        for t in r.texts:
            yield {
                "system": r.row.key,
                "id": t.id,
                "clauses": list(t.clauses),
                "trace": [
                    {
                        "clause": c.clause,
                        "postcondition": c.postcondition,
                        "source": c.source,
                        "origin": c.origin,
                        "explored": c.explored,
                        "planner_calls": c.planner_calls,
                        "plan": list(c.plan),
                        "extra": c.extra,
                    }
                    for c in t.prediction.trace
                ],
                "actions": [str(a) for a in t.prediction.actions],
                "inapplicable": t.inapplicable,
                "ied": round(t.score.ied, 4),
                "end": round(t.score.end, 4),
            }


class ResultWriter:
    """Writes ``table3.md``, ``table3.csv``, ``examples.jsonl`` and ``run.json`` into a new
    ``<root>/<timestamp>/`` and points ``<root>/latest`` at it."""

    def __init__(self, root: str | Path, stamp: str | None = None) -> None:
        root = Path(root)
        stamp = stamp or datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
        path, n = root / stamp, 1
        while path.exists():
            n += 1
            path = root / f"{stamp}-{n}"
        path.mkdir(parents=True)
        self.root, self.dir = root, path
        self._link()

    def _link(self) -> None:
        link, tmp = self.root / "latest", self.root / f".latest-{os.getpid()}"
        try:
            if tmp.is_symlink() or tmp.exists():
                tmp.unlink()
            tmp.symlink_to(self.dir.name)
            os.replace(tmp, link)
        except OSError as exc:  # e.g. a file system without symlinks: the run still counts
            print(
                f"envlex eval: warning: cannot point {link} at {self.dir.name}: {exc.strerror}",
                file=sys.stderr,
            )

    def _write(self, name: str, text: str) -> None:
        tmp = self.dir / f".{name}.tmp"
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, self.dir / name)

    def write(self, results: Sequence[SystemResult], info: Mapping[str, Any]) -> None:
        """(Re)write every file for the rows finished so far."""
        self._write("table3.csv", table_csv(results))
        self._write("table3.md", table_markdown(results, info))
        self._write(
            "examples.jsonl",
            "".join(
                json.dumps(rec, sort_keys=True, ensure_ascii=False, default=_jsonable) + "\n"
                for rec in example_records(results)
            ),
        )
        self._write(
            "run.json",
            json.dumps(run_record(results, info), indent=2, sort_keys=True, default=str) + "\n",
        )


def _jsonable(x: Any) -> Any:
    # numpy scalars and arrays, sets and other values a trace's ``extra`` may hold.
    if hasattr(x, "tolist"):
        return x.tolist()
    if isinstance(x, set | frozenset):
        return sorted(str(v) for v in x)
    return str(x)


def run_record(results: Sequence[SystemResult], info: Mapping[str, Any]) -> dict[str, Any]:
    """``run.json``: the configuration and environment of the run, and per-system counters."""
    systems = {}
    totals: dict[str, float] = {}
    for r in results:
        if not r.row.reproduced:
            systems[r.row.key] = {"label": r.row.label, "reproduced": False}
            continue
        s = r.summary
        systems[r.row.key] = {
            "label": r.row.label,
            "parser": r.row.parser,
            "ied": round(s.ied, 3),
            "end": round(s.end, 3),
            "texts": s.texts,
            "seconds": round(r.seconds, 2),
            "planner": r.planner,
            "inapplicable_actions": sum(t.inapplicable for t in r.texts),
        }
        for k, v in r.planner.items():
            totals[k] = totals.get(k, 0) + v
    rec = {k: v for k, v in info.items() if k not in ("title",)}
    rec.update(
        systems=systems,
        planner_calls=totals.get("calls", 0),
        cache_hits=totals.get("hits", 0),
        cache_misses=totals.get("misses", 0),
        plan_memo_hits=totals.get("memo_hits", 0),
    )
    return rec


def versions() -> dict[str, str]:
    """Versions of Python and of the packages a result depends on."""
    out = {"python": platform.python_version()}
    for pkg in (
        "envlex",
        "unified-planning",
        "up-fast-downward",
        "up-symk",
        "up-enhsp",
        "nltk",
        "numpy",
        "scipy",
        "networkx",
    ):
        try:
            out[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            out[pkg] = "not installed"
    return out


# --------------------------------------------------------------------------- real systems


class CorpusSetup:
    """Builds the texts and the real systems of Table 3 from VEIL-500, lazily.

    The grounder is fit on the fit part of :func:`~envlex.world.veil.tuning_split` (as the
    model's own), so the baselines use the same ρ whichever rows are asked for.
    """

    def __init__(
        self,
        corpus: Any,
        config: Mapping[str, Any],
        planner_name: str | None = None,
        *,
        model_cache: str | Path | None = ".cache/model",
        progress: bool = False,
        limit: int | None = None,
    ) -> None:
        self.corpus = corpus
        self.config = dict(config)
        self.planner_name = planner_name
        self.model_cache = model_cache
        self.progress = progress
        self.limit = limit
        self.seed = int(self.config.get("seed", 13))
        self.timings: dict[str, float] = {}

    # ---------------------------------------------------------------- data

    @cached_property
    def train_examples(self) -> list[Any]:
        return self.corpus.examples(self.corpus.train_ids)

    @cached_property
    def test_ids(self) -> tuple[int, ...]:
        ids = tuple(self.corpus.test_ids)
        return ids[: self.limit] if self.limit else ids

    @cached_property
    def test_examples(self) -> list[Any]:
        return self.corpus.examples(self.test_ids)

    @cached_property
    def train_instances(self) -> list[Any]:
        from envlex.semantics.lexicon import training_instances

        return training_instances(self.train_examples)

    @cached_property
    def train_verbs(self) -> frozenset[str]:
        from envlex.semantics.lexicon import verb_key

        return frozenset(verb_key(c.clause.verb) for ex in self.train_examples for c in ex.clauses)

    @cached_property
    def fit_examples(self) -> list[Any]:
        from envlex.world.veil import tuning_split

        fit, _ = tuning_split(self.corpus.train_ids, self.seed)
        return self.corpus.examples(fit)

    # ---------------------------------------------------------------- components

    @cached_property
    def simulator(self) -> Any:
        from envlex.world.simulator import default_simulator

        return default_simulator()

    @cached_property
    def planner(self) -> Any:
        from envlex.planning.planners import make_planner

        return make_planner(self.planner_name, self.config)

    def planner_stats(self) -> Mapping[str, Any]:
        """Planner calls, disk-cache hits and misses, and the in-process plan memo's counts."""
        from envlex.planning.solve import memo_stats

        fn = getattr(self.planner, "stats", None)
        out = dict(fn()) if callable(fn) else {}
        memo = memo_stats()
        out.update(memo_hits=memo.get("hits", 0), memo_misses=memo.get("misses", 0))
        return out

    @cached_property
    def _model_and_grounder(self) -> tuple[Any, Any]:
        from envlex.model.inference import Components
        from envlex.model.train import load_or_train

        start = time.perf_counter()
        out = load_or_train(
            self.corpus,
            self.config,
            lambda g: Components(g, self.planner, self.simulator),
            cache_dir=self.model_cache,
            progress=self.progress,
        )
        self.timings["train_model"] = round(time.perf_counter() - start, 2)
        self.__dict__.setdefault("grounder", out[1])
        return out

    @cached_property
    def grounder(self) -> Any:
        from envlex.language.grounding import Grounder

        start = time.perf_counter()
        g = Grounder.fit(self.fit_examples, seed=self.seed)
        self.timings["fit_grounder"] = round(time.perf_counter() - start, 2)
        return g

    @cached_property
    def model(self) -> Any:
        return self._model_and_grounder[0]

    @cached_property
    def binder(self) -> Any:
        from envlex.evaluation.baselines import GrounderBinder
        from envlex.language.grounding import GroundingContext

        return GrounderBinder(
            self.grounder, lambda clause, env, used: GroundingContext(tuple(used))
        )

    @cached_property
    def solver(self) -> Any:
        from envlex.evaluation.baselines import planner_solver

        return planner_solver(self.planner)

    def prepare(self, rows: Sequence[Row]) -> None:
        """Train what the rows need before any system runs (the model fixes the grounder)."""
        if any(r.key in MODEL_VARIANTS for r in rows):
            _ = self.model
        _ = self.grounder

    # ---------------------------------------------------------------- texts

    def texts(self, parsers: Iterable[str]) -> list[EvalText]:
        """The test texts in ``test_ids.txt`` order, with an input per parser."""
        parsers = sorted(set(parsers))
        out = []
        for ex in self.test_examples:
            initial = ex.demo.initial
            gold = tuple(ex.demo.actions)
            final = self.simulator.run(initial, gold).env
            inputs = tuple(
                (p, TextInput(ex.id, ex.text, self.clauses(ex, p), initial)) for p in parsers
            )
            out.append(EvalText(ex.id, ex.text, initial, gold, final, inputs))
        return out

    @staticmethod
    def clauses(example: Any, parser: str) -> tuple[Any, ...]:
        if parser == "corpus":
            return tuple(c.clause for c in example.clauses)
        from envlex.language.parse import clauses_for

        return tuple(clauses_for(example, parser))

    # ---------------------------------------------------------------- systems

    def system(self, row: Row) -> System:
        """A fresh system for a row (each model variant works on its own copy of the
        lexicon, so growing ones do not leak entries into each other)."""
        from envlex.evaluation import baselines as b

        if row.key == "chance":
            return b.ChanceSystem(
                b.training_bodies(self.train_instances),
                self.binder,
                self.solver,
                self.simulator,
                self.seed,
            )
        if row.key == "templates":
            return b.TemplateSystem(b.load_templates(), self.binder, self.solver, self.simulator)
        if row.key == "veil":
            return b.VeilSystem(
                b.veil_templates(self.train_instances, self.binder), self.binder, self.simulator
            )
        if row.key == "oracle":
            from envlex.evaluation.oracle import make_oracle_system

            return make_oracle_system(
                self.test_examples, self.planner, self.simulator, self.config.get("model")
            )
        if row.key in MODEL_VARIANTS:
            from envlex.model.systems import make_model_system

            return make_model_system(
                MODEL_VARIANTS[row.key],
                self.model,
                self.planner,
                self.simulator,
                self.grounder,
                self.config.get("model") or None,
            )
        raise KeyError(f"no system for row {row.key!r}")
