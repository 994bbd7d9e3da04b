"""The Table 3 runner on fake systems: files, determinism, --jobs, interruption, the CLI."""

from __future__ import annotations

import csv
import io
import json
import os
from dataclasses import replace
from types import SimpleNamespace

import pytest
from fakes import walker

from envlex.errors import InputError
from envlex.evaluation.rows import ROW_KEYS, ROWS, Row, select_rows
from envlex.evaluation.runner import EvalText, SystemResult, run_experiment
from envlex.evaluation.tables import ResultWriter, new_clause_report, table_csv, table_markdown
from envlex.world.action import Action
from envlex.world.environment import Environment, ObjectInfo, atom
from envlex.world.instruction import Clause, ClauseTrace, TextInput, TextPrediction

OBJS = tuple(ObjectInfo(f"Thing_{i}") for i in range(6)) + (ObjectInfo("Robot"),)


def make_texts(n: int = 7) -> list[EvalText]:
    out = []
    for i in range(n):
        env = Environment.make(OBJS, [])
        gold = (Action("moveto", (f"Thing_{i % 6}",)), Action("moveto", (f"Thing_{(i + 1) % 6}",)))
        inp = TextInput(100 + i, f"text {i}", (Clause("go"), Clause("go")), env)
        out.append(
            EvalText(100 + i, inp.text, env, gold, walker().run(env, gold).env, (("corpus", inp),))
        )
    return out


class Stateless:
    """Moves to the text's first gold thing for even positions (a wrong one for odd), then
    waits."""

    grows = False

    def __init__(self, name: str) -> None:
        self.name = name

    def predict(self, inp: TextInput) -> TextPrediction:
        i = int(inp.id) - 100
        k = i % 6 if i % 2 == 0 else (i + 3) % 6
        acts = (Action("moveto", (f"Thing_{k}",)), Action("wait"))
        return TextPrediction(
            acts, (ClauseTrace("go()", "(Near Robot X)", "fake", plan=("wait",)),)
        )


class Growing:
    """Gets better with every text it has seen: its output depends on the order of texts."""

    grows = True
    name = "growing"

    def __init__(self) -> None:
        self.seen = 0

    def predict(self, inp: TextInput) -> TextPrediction:
        self.seen += 1
        k = (int(inp.id) - 100) % 6 if self.seen > 3 else 5
        return TextPrediction((Action("moveto", (f"Thing_{k}",)),))


class StatelessUBL(Stateless):
    """Stateless, with UBL's clause statuses in the traces: odd positions unparsed."""

    def predict(self, inp: TextInput) -> TextPrediction:
        pred = super().predict(inp)
        status = "unparsed" if (int(inp.id) - 100) % 2 else "ok"
        trace = tuple(replace(t, extra={"ubl": status}) for t in pred.trace)
        return TextPrediction(pred.actions, trace)


def factory(row: Row):
    if row.key == "ubl":
        return StatelessUBL(row.key)
    return Growing() if row.key in ("full", "test-only") else Stateless(row.key)


SYSTEMS = "chance,ubl,veil,full,test-only,train-only"


def run_once(tmp_path, name: str, jobs: int, texts=None):
    rows = select_rows(SYSTEMS)
    writer = ResultWriter(tmp_path / "results", stamp=name)
    info = {"title": "fake", "seed": 1}
    results = run_experiment(
        rows,
        texts or make_texts(),
        factory,
        walker(),
        jobs=jobs,
        on_system=lambda r: writer.write(r, info),
    )
    writer.finish()
    return writer.dir, results


def csv_without_seconds(path) -> list[list[str]]:
    rows = list(csv.reader(io.StringIO(path.read_text())))
    col = rows[0].index("seconds")
    return [r[:col] + r[col + 1 :] for r in rows]


def test_select_rows_order_parser_and_errors() -> None:
    assert [r.key for r in select_rows("full,chance")] == ["chance", "full"]
    assert [r.key for r in select_rows(None)] == [r.key for r in ROWS if r.default]
    # a row run only by name: not among the defaults, there when named or with 'all'
    assert "envlex-realign" not in [r.key for r in select_rows(None)]
    assert [r.key for r in select_rows("envlex-realign")] == ["envlex-realign"]
    assert [r.key for r in select_rows("all")] == list(ROW_KEYS)
    assert [r.key for r in select_rows("veil,all")] == list(ROW_KEYS)
    with pytest.raises(InputError, match="bogus"):
        select_rows("all,bogus")
    assert select_rows("envlex-style")[0].key == "envlex-style"
    rows = select_rows("full,full-envlex", parser="envlex")
    assert [r.parser for r in rows] == ["envlex", "envlex"]
    assert select_rows("full")[0].parser == "corpus"
    with pytest.raises(InputError, match="bogus"):
        select_rows("full,bogus")
    with pytest.raises(InputError, match="parser"):
        select_rows("full", parser="stanford")


def test_paper_figures_in_table_order() -> None:
    got = [(r.label.split(" (")[0], r.paper_ied, r.paper_end) for r in ROWS[:10]]
    assert got == [
        ("Chance", "0.3", "0.5"),
        ("Manually Defined Templates", "2.5", "1.8"),
        ("UBL-Best Parse", "5.3", "6.9"),
        ("VEIL", "14.8", "20.7"),
        ("Model with only train-time lexicon induction", "20.8", "26.8"),
        ("Model with only test-time lexicon induction", "21.9", "25.9"),
        ("Full model", "22.3", "28.8"),
        ("Full model without environment features", "16.0", "16.6"),
        ("Full model", "", ""),
        ("Oracle: demonstrated postconditions", "", ""),
    ]
    # rows beyond the paper carry no paper figures
    assert all(not r.paper_ied and not r.paper_end for r in ROWS if r.key.startswith("envlex"))


def test_writes_all_files_with_scores(tmp_path) -> None:
    out, results = run_once(tmp_path, "a", jobs=1)
    for name in ("table3.md", "table3.csv", "examples.jsonl", "run.json"):
        assert (out / name).is_file(), name
    assert (tmp_path / "results" / "latest").resolve() == out.resolve()
    table = list(csv.DictReader(io.StringIO((out / "table3.csv").read_text())))
    assert [r["system"].split(" (")[0] for r in table] == [
        "Chance",
        "UBL-Best Parse",
        "VEIL",
        "Model with only train-time lexicon induction",
        "Model with only test-time lexicon induction",
        "Full model",
    ]
    # Stateless: the 4 texts at even positions get the first of two gold steps right and
    # the second wrong (IED 1/2), and half the changed atoms (END 1/2); the 3 others 0 and 0.
    chance = table[0]
    assert chance["texts"] == "7" and chance["paper_ied"] == "0.3"
    assert chance["ied"] == chance["end"] == "28.6"
    assert table[1]["texts"] == "7"
    md = (out / "table3.md").read_text()
    assert "- Of 7 clauses: 3 unparsed (no complete parse), 0 with an unsatisfiable" in md
    assert "not reproduced" not in md
    recs = [json.loads(x) for x in (out / "examples.jsonl").read_text().splitlines()]
    assert len(recs) == 6 * 7
    assert {"system", "id", "clauses", "trace", "actions", "ied", "end"} <= set(recs[0])
    assert recs[0]["trace"][0]["postcondition"] == "(Near Robot X)"
    run = json.loads((out / "run.json").read_text())
    assert run["seed"] == 1 and run["systems"]["chance"]["texts"] == 7
    assert run["systems"]["ubl"]["clauses"]["unparsed"] == 3
    assert run["systems"]["chance"]["inapplicable_actions"] == 7  # the waits
    assert [r.row.key for r in results] == [
        "chance",
        "ubl",
        "veil",
        "train-only",
        "test-only",
        "full",
    ]


def test_a_row_not_reproduced_shows_the_paper_figures_only() -> None:
    row = Row("x", "Some System", "1.0", "2.0", reproduced=False)
    md = table_markdown([SystemResult(row)], {"title": "fake"})
    assert "| Some System | not reproduced | not reproduced | 1.0 | 2.0 | | 0 | |" in md
    assert table_csv([SystemResult(row)]).splitlines()[1] == "Some System,,,1.0,2.0,0,"


def test_growing_system_runs_texts_in_order(tmp_path) -> None:
    _, results = run_once(tmp_path, "a", jobs=1)
    full = next(r for r in results if r.row.key == "full")
    assert [t.id for t in full.texts] == [100 + i for i in range(7)]
    # The first three texts are answered before it "learned" (Thing_5: in none of their
    # gold sequences), so IED 0; after that one of two gold steps: IED 1/2.
    assert [round(t.score.ied, 2) for t in full.texts][:3] == [0.0, 0.0, 0.0]
    assert all(t.score.ied == 0.5 for t in full.texts[3:])


def test_two_runs_give_identical_csv_apart_from_seconds(tmp_path) -> None:
    a, _ = run_once(tmp_path, "a", jobs=1)
    b, _ = run_once(tmp_path, "b", jobs=1)
    assert csv_without_seconds(a / "table3.csv") == csv_without_seconds(b / "table3.csv")
    assert (a / "examples.jsonl").read_bytes() == (b / "examples.jsonl").read_bytes()


def test_jobs_two_equals_jobs_one(tmp_path) -> None:
    a, ra = run_once(tmp_path, "a", jobs=1)
    b, rb = run_once(tmp_path, "b", jobs=2)
    assert csv_without_seconds(a / "table3.csv") == csv_without_seconds(b / "table3.csv")
    assert (a / "examples.jsonl").read_bytes() == (b / "examples.jsonl").read_bytes()
    assert [[t.id for t in r.texts] for r in ra] == [[t.id for t in r.texts] for r in rb]


class SharedGrowing(Growing):
    """Growing, with a share (as the envlex rows of one model share a candidate memo); its
    trace says which process answered."""

    share = "one model"

    def __init__(self, name: str) -> None:
        super().__init__()
        self.name = name

    def predict(self, inp: TextInput) -> TextPrediction:
        pred = super().predict(inp)
        return TextPrediction(pred.actions, (ClauseTrace("go()", extra={"pid": os.getpid()}),))


def test_systems_of_one_share_run_in_one_process() -> None:
    from envlex.evaluation.runner import _tasks

    def shared_factory(row: Row):
        if row.key.startswith("envlex"):
            return SharedGrowing(row.key)
        return Growing() if row.key == "full" else Stateless(row.key)

    rows = select_rows("chance,full,envlex,envlex-style,envlex-mbr")
    systems = {r.key: shared_factory(r) for r in rows}
    tasks = _tasks(systems, 7, 2)
    assert tasks[:2] == [(("full",), list(range(7))), (("envlex", "envlex-style", "envlex-mbr"),
                                                        list(range(7)))]  # fmt: skip
    assert all(keys == ("chance",) for keys, _ in tasks[2:])
    runs = {}
    for jobs in (1, 2):
        results = run_experiment(rows, make_texts(), shared_factory, walker(), jobs=jobs)
        runs[jobs] = {r.row.key: r for r in results}
    pids = {
        key: {t.prediction.trace[0].extra["pid"] for t in runs[2][key].texts}
        for key in ("envlex", "envlex-style", "envlex-mbr")
    }
    assert len(set.union(*pids.values())) == 1  # every text of the three in one process
    for key, res in runs[1].items():
        assert [t.score for t in res.texts] == [t.score for t in runs[2][key].texts]


class Interrupting(Stateless):
    def predict(self, inp):
        raise KeyboardInterrupt


def test_interrupt_keeps_finished_systems(tmp_path) -> None:
    rows = select_rows("chance,veil")
    writer = ResultWriter(tmp_path / "results", stamp="x")

    def fac(row):
        return Interrupting(row.key) if row.key == "veil" else Stateless(row.key)

    with pytest.raises(KeyboardInterrupt):
        run_experiment(
            rows,
            make_texts(),
            fac,
            walker(),
            on_system=lambda r: writer.write(r, {"title": "fake"}),
        )
    table = list(csv.DictReader(io.StringIO((writer.dir / "table3.csv").read_text())))
    assert [r["system"] for r in table] == ["Chance"]


def test_an_unfinished_run_says_so_and_latest_stays(tmp_path) -> None:
    done, _ = run_once(tmp_path, "done", jobs=1)
    writer = ResultWriter(tmp_path / "results", stamp="cut")
    rows = select_rows("chance,veil")
    fac = lambda row: Interrupting(row.key) if row.key == "veil" else Stateless(row.key)  # noqa: E731
    info = {"title": "fake", "complete": False, "systems_requested": ["chance", "veil"]}
    with pytest.raises(KeyboardInterrupt):
        run_experiment(rows, make_texts(), fac, walker(), on_system=lambda r: writer.write(r, info))
    writer.write([], {**info, "interrupted": True})
    assert "Incomplete run (interrupted)" in (writer.dir / "table3.md").read_text()
    assert (tmp_path / "results" / "latest").resolve() == done.resolve()  # not moved


def test_writer_never_overwrites_a_run(tmp_path) -> None:
    a = ResultWriter(tmp_path, stamp="same")
    b = ResultWriter(tmp_path, stamp="same")
    assert a.dir != b.dir and not (tmp_path / "latest").exists()
    b.finish()
    assert (tmp_path / "latest").resolve() == b.dir.resolve()


def test_new_clause_report_counts_unseen_postconditions_and_new_verbs() -> None:
    from envlex.semantics.logical_form import parse_postcondition
    from envlex.world.veil import CorpusClause, Demonstration, Example

    env0 = Environment.make(OBJS, [])
    env1 = env0.apply([atom("Near", "Robot", "Thing_1")])
    env2 = env1.apply([atom("Grasping", "Robot", "Thing_1")])
    demo = Demonstration(
        OBJS, (env0, env1, env2), (Action("moveto", ("Thing_1",)), Action("grasp", ("Thing_1",)))
    )
    ex = Example(
        7, "go and zap", (CorpusClause(Clause("go"), 0, 0), CorpusClause(Clause("zap"), 1, 1)), demo
    )
    train = [SimpleNamespace(postcondition=parse_postcondition("(Near Robot Thing_3)"))]
    full = SimpleNamespace(
        texts=[
            SimpleNamespace(
                id=7,
                prediction=TextPrediction(
                    (),
                    (
                        ClauseTrace("go()", "(Near Robot Thing_1)", "lexicon"),
                        ClauseTrace("zap()", "(Grasping Robot Thing_1)", "search"),
                    ),
                ),
            )
        ]
    )
    rep = new_clause_report(train, {"go"}, [ex], full)
    assert rep["test_clauses_with_change"] == 2
    assert rep["unseen_postcondition"] == 0.5  # (Near Robot ?v0) was seen, Grasping was not
    assert rep["new_verbs"]["clauses"] == 1
    assert rep["new_verbs"]["exact"] == 1.0 and rep["new_verbs"]["from_search"] == 1.0


def test_cli_without_corpus_runs_the_demo(monkeypatch, capsys) -> None:
    import envlex.cli.eval_cmd as cmd

    monkeypatch.setattr(cmd, "find_corpus", lambda explicit=None: None)
    called = {}

    def fake_demo(config, planner, *, as_json, quiet):  # noqa: ANN001, ANN202
        called.update(planner=planner, as_json=as_json, quiet=quiet)
        return 0

    monkeypatch.setattr(cmd, "print_demo", fake_demo)
    args = SimpleNamespace(
        jobs=1, limit=None, cache_dir=None, config=None, corpus=None, planner=None, quiet=True
    )
    status = cmd.run(args)
    err = capsys.readouterr().err
    assert "VEIL-500 not found" in err and "Looked in" in err
    assert status == 0 and called == {"planner": None, "as_json": False, "quiet": True}


def test_cli_rejects_a_bad_corpus_dir(tmp_path) -> None:
    import envlex.cli.eval_cmd as cmd

    args = SimpleNamespace(
        jobs=1,
        limit=None,
        cache_dir=None,
        config=None,
        corpus=str(tmp_path),
        planner=None,
        quiet=True,
    )
    with pytest.raises(InputError, match="not a VEIL-500 directory"):
        cmd.run(args)
    with pytest.raises(InputError, match="--jobs"):
        cmd.run(SimpleNamespace(**{**vars(args), "jobs": 0}))
