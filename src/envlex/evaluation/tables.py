"""Writing a run: ``table3.csv``, ``table3.md``, ``examples.jsonl`` and ``run.json``.

:class:`ResultWriter` rewrites every file whenever a system finishes, so an interrupted run
keeps the finished systems. :func:`new_clause_report` computes two side figures the paper
quotes (unseen postconditions, new verbs) from the test demonstrations and the full model.
"""

from __future__ import annotations

import csv
import io
import json
import os
import platform
import sys
from collections.abc import Iterable, Mapping, Sequence
from datetime import UTC, datetime
from importlib import metadata
from pathlib import Path
from typing import Any

from envlex.evaluation.metrics import jaccard
from envlex.evaluation.rows import CSV_COLUMNS
from envlex.evaluation.runner import SystemResult
from envlex.language.lexical import verb_key
from envlex.semantics.logical_form import changed_postcondition, generalize, parse_postcondition
from envlex.ubl.system import status_counts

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


def _share(k: float, n: float) -> float:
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
    asked = info.get("systems_requested") or []
    if info.get("complete") is False:
        why = "interrupted" if info.get("interrupted") else "still running or stopped"
        lines[1:1] = [
            "",
            f"**Incomplete run ({why})**: {len(results)} of {len(asked) or '?'} rows finished; "
            "the table shows the finished ones.",
        ]
    corpus = info.get("corpus") or {}
    if corpus.get("matches_manifest") is False:
        lines[1:1] = [
            "",
            f"**Warning: the corpus differs from the project's manifest** (digest "
            f"{corpus.get('digest')}, manifest {corpus.get('manifest_digest')}): these are not "
            "figures on the VEIL-500 of the README; `envlex corpus check` names the files.",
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
    lines += _ubl_notes(results)
    if info.get("wall_seconds") is not None:
        lines += ["", f"Wall time: {info['wall_seconds']:.0f} s with --jobs {info.get('jobs', 1)}."]
    keys = set(info.get("reused") or ())
    reused = [r.row.label for r in results if r.row.key in keys]
    if reused:
        lines += [
            "",
            f"Reused from the result cache (computed before from identical code, configuration, "
            f"corpus and package versions; their seconds are that run's): {'; '.join(reused)}. "
            "`envlex eval --no-result-cache` runs them again.",
        ]
    return "\n".join(lines) + "\n"


def _ubl_notes(results: Sequence[SystemResult]) -> list[str]:
    """The UBL row's clause counts (from each trace's ``extra["ubl"]``), if it ran."""
    ubl = next((r for r in results if r.row.key == "ubl" and r.row.reproduced), None)
    if ubl is None:
        return []
    c = status_counts(tr for t in ubl.texts for tr in t.prediction.trace)
    n = sum(c[k] for k in ("ok", "unparsed", "unsatisfiable"))
    if not n:
        return []
    return [
        "",
        "## UBL-Best Parse (test clauses)",
        "",
        f"- Of {n} clauses: {c['unparsed']} unparsed (no complete parse), "
        f"{c['unsatisfiable']} with an unsatisfiable best postcondition "
        f"({c['absent_objects']} naming objects absent from the environment, "
        f"{c['impossible']} physically impossible, "
        f"{c['unsatisfiable'] - c['absent_objects'] - c['impossible']} the planner cannot "
        "reach), "
        f"{c['ok']} planned.",
    ]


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
    ``<root>/<timestamp>/``; :meth:`finish` points ``<root>/latest`` at it, so ``latest`` is
    always a complete run."""

    def __init__(self, root: str | Path, stamp: str | None = None) -> None:
        root = Path(root)
        stamp = stamp or datetime.now(UTC).strftime("%Y%m%dT%H%M%SZ")
        path, n = root / stamp, 1
        while path.exists():
            n += 1
            path = root / f"{stamp}-{n}"
        path.mkdir(parents=True)
        self.root, self.dir = root, path

    def finish(self) -> None:
        """The run is complete: make ``latest`` point at it."""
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
        if r.row.key == "ubl":
            systems[r.row.key]["clauses"] = status_counts(
                tr for t in r.texts for tr in t.prediction.trace
            )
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
