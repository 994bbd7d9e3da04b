"""The result cache: keys that change with every input, safe storage, rows not run again."""

from __future__ import annotations

import json
import pickle
import subprocess
import sys

from conftest import needs_veil
from test_experiment import SYSTEMS, csv_without_seconds, factory, make_texts

from envlex.evaluation.result_cache import ResultCache, result_key, tree_digest
from envlex.evaluation.rows import select_rows
from envlex.evaluation.runner import run_experiment


def test_key_changes_with_the_context_and_the_parts_not_with_their_order() -> None:
    base = result_key({"configuration": {"seed": 13, "a": 1}}, row="full", parser="corpus")
    assert base == result_key({"configuration": {"a": 1, "seed": 13}}, parser="corpus", row="full")
    assert base != result_key({"configuration": {"seed": 14, "a": 1}}, row="full", parser="corpus")
    assert base != result_key({"configuration": {"seed": 13, "a": 1}}, row="full", parser="envlex")


def test_tree_digest_follows_names_contents_and_the_skipped_folders(tmp_path) -> None:
    (tmp_path / "pkg" / "sub").mkdir(parents=True)
    (tmp_path / "pkg" / "a.py").write_text("x = 1\n")
    (tmp_path / "pkg" / "sub" / "b.py").write_text("y = 2\n")
    (tmp_path / "pkg" / "notes.md").write_text("not code\n")
    trees = [("pkg", tmp_path / "pkg", (".py",), ("skipped",))]
    first = tree_digest(trees)
    (tmp_path / "pkg" / "notes.md").write_text("edited, but not a .py file\n")
    (tmp_path / "pkg" / "skipped").mkdir()
    (tmp_path / "pkg" / "skipped" / "c.py").write_text("z = 3\n")
    assert tree_digest(trees) == first
    (tmp_path / "pkg" / "sub" / "b.py").write_text("y = 3\n")
    assert tree_digest(trees) != first
    (tmp_path / "pkg" / "sub" / "b.py").write_text("y = 2\n")
    assert tree_digest(trees) == first
    (tmp_path / "pkg" / "sub" / "b.py").rename(tmp_path / "pkg" / "sub" / "c.py")
    assert tree_digest(trees) != first  # a renamed file is a different tree
    assert tree_digest([("none", tmp_path / "missing", (".py",), ())]) == tree_digest([])


def test_cache_round_trip_misses_and_unreadable_entries(tmp_path) -> None:
    cache = ResultCache(tmp_path / "results")
    assert cache.get("k") is None and cache.misses == 1
    cache.put("k", {"value": [1, 2]})
    assert cache.get("k") == {"value": [1, 2]} and cache.hits == 1
    (tmp_path / "results" / "k.pickle").write_bytes(pickle.dumps([1])[:3])  # truncated
    assert cache.get("k") is None
    assert not list((tmp_path / "results").glob("*.tmp"))
    off = ResultCache(None)
    off.put("k", 1)
    assert off.get("k") is None


def test_finished_rows_are_not_run_again_and_keep_their_place() -> None:
    rows = select_rows(SYSTEMS)
    texts = make_texts()
    first = run_experiment(rows, texts, factory, _walker())
    by_key = {r.row.key: r for r in first}
    built: list[str] = []

    def counting(row):  # type: ignore[no-untyped-def]
        built.append(row.key)
        return factory(row)

    again = run_experiment(
        rows, texts, counting, _walker(), finished={"veil": by_key["veil"], "full": by_key["full"]}
    )
    assert sorted(built) == sorted(r.key for r in rows if r.key not in ("veil", "full"))
    assert [r.row.key for r in again] == [r.row.key for r in first]
    assert [r.summary for r in again] == [r.summary for r in first]
    assert run_experiment(rows, texts, lambda r: 1 / 0, _walker(), finished=by_key)[0] is first[0]


def _walker():  # type: ignore[no-untyped-def]
    from fakes import walker

    return walker()


@needs_veil
def test_eval_reuses_a_finished_row_and_writes_the_same_table(tmp_path) -> None:
    """Two `envlex eval` runs of one row on two test texts with one result cache: the second
    reuses the row (run.json says so) and writes the same table3.csv; --no-result-cache runs
    it again."""
    cfg = tmp_path / "envlex.toml"
    cfg.write_text(f'[cache]\nresults = "{tmp_path / "results-cache"}"\n')
    out = tmp_path / "out"

    def run(*extra: str) -> dict:
        argv = [sys.executable, "-m", "envlex", "--config", str(cfg), "eval", "--systems"]
        argv += ["veil", "--limit", "2", "--jobs", "1", "--quiet", "--out", str(out)]
        res = subprocess.run(argv + list(extra), capture_output=True, text=True, timeout=900)
        assert res.returncode == 0, res.stderr
        return json.loads((out / "latest" / "run.json").read_text())

    assert run()["reused"] == []
    table = csv_without_seconds(out / "latest" / "table3.csv")
    assert run()["reused"] == ["veil"]
    assert "Reused from the result cache" in (out / "latest" / "table3.md").read_text()
    assert csv_without_seconds(out / "latest" / "table3.csv") == table
    assert run("--no-result-cache")["reused"] == []


def test_new_verbs_reads_a_report_computed_before_unless_told_not_to(tmp_path, monkeypatch) -> None:
    """The protocol's report is kept under its options: the same options read it back (marked
    ``reused``), other options or ``cache=False`` compute it."""
    from types import SimpleNamespace

    import envlex.pipeline.new_verbs as nv
    from envlex.evaluation.new_verbs import NewVerbReport

    calls: list[dict] = []

    def fake_report(corpus, config, comp_factory, **kwargs):  # type: ignore[no-untyped-def]
        calls.append(kwargs)
        return NewVerbReport(("put",), [], {"min_clauses": kwargs["min_clauses"]})

    monkeypatch.setattr(nv, "new_verb_report", fake_report)
    (tmp_path / "corpus").mkdir()
    corpus = SimpleNamespace(root=tmp_path / "corpus")
    config = {"cache": {"results": str(tmp_path / "results")}}
    first = nv.new_verbs(corpus, config, min_clauses=8)  # type: ignore[arg-type]
    assert len(calls) == 1 and "reused" not in first.meta
    again = nv.new_verbs(corpus, config, min_clauses=8)  # type: ignore[arg-type]
    assert len(calls) == 1 and again.meta["reused"] is True and again.verbs == ("put",)
    nv.new_verbs(corpus, config, min_clauses=9)  # type: ignore[arg-type]
    nv.new_verbs(corpus, config, min_clauses=8, cache=False)  # type: ignore[arg-type]
    assert [c["min_clauses"] for c in calls] == [8, 9, 8]
