"""``envlex run`` / ``envlex train``: the report on fakes, and the CLI as a subprocess.

The subprocess tests cover good input on the demo household, every class of bad
environment input (exit 2 with a message naming the field), unknown and not-installed
planners, an empty text, and a model file of another version.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from fakes import walk_and_grasp

from envlex.config import PROJECT_ROOT
from envlex.world.action import Action
from envlex.world.environment import Environment, ObjectInfo, atom
from envlex.world.instruction import Clause, ClauseTrace, Description, Relation, TextPrediction

DEMO = PROJECT_ROOT / "data" / "demo"
ENV_FILE = DEMO / "env-flat.json"


# --------------------------------------------------------------------------- fakes


class FakeSystem:
    def __init__(self, traces: list[ClauseTrace]) -> None:
        self.traces = traces
        self.inputs = []

    def predict(self, inp):  # type: ignore[no-untyped-def]
        self.inputs.append(inp)
        acts = tuple(Action.parse(a) for t in self.traces for a in t.plan)
        return TextPrediction(acts, tuple(self.traces))


def _env() -> Environment:
    objs = [
        ObjectInfo("Robot"),
        ObjectInfo("Mug_1", frozenset({"IsGraspable"})),
        ObjectInfo("Table_1", frozenset({"IsPlaceableOn"})),
    ]
    return Environment.make(objs, [atom("On", "Mug_1", "Table_1")])


def _clauses() -> list[Clause]:
    d = Description.from_text
    return [
        Clause("take", (d("mug"), d("table")), (Relation(0, 1, "from"),), "take the mug"),
        Clause("wiggle", (d("it"),), (), "wiggle it"),
    ]


def test_execute_reports_clauses_origin_plan_and_change(tmp_path: Path) -> None:
    from envlex.pipeline import carry_out, format_report, report_json

    traces = [
        ClauseTrace(
            "take(mug, table)",
            "(Grasping Robot Mug_1)",
            "lexicon",
            "take train 7#2",
            explored=12,
            planner_calls=1,
            plan=("moveto Mug_1", "grasp Mug_1"),
        ),
        ClauseTrace("wiggle(it)", explored=5, planner_calls=3),
    ]
    rep = carry_out(
        "take the mug from the table and wiggle it",
        _env(),
        _clauses(),
        FakeSystem(traces),
        walk_and_grasp(),
        env_source="test",
        origin_lookup=lambda k, e, c: "take the mug",
        emit_dir=tmp_path / "pddl",
    )
    assert rep.grounded == 1 and rep.exit_status == 0
    assert [str(a) for a in rep.added] == ["(Grasping Robot Mug_1)", "(Near Robot Mug_1)"]
    assert rep.removed == []
    doc = report_json(rep)
    assert doc["clauses"][0]["verb"] == "take"
    assert doc["clauses"][0]["relations"] == [{"left": "mug", "word": "from", "right": "table"}]
    assert doc["clauses"][1]["descriptions"][0]["anaphor"] is True
    assert doc["clauses"][0]["origin_text"].startswith(
        "lexicon entry of verb 'take' learned from training example 7, clause 3"
    )
    assert doc["clauses"][1]["grounded"] is False and doc["clauses"][1]["plan"] == []
    assert "infer_s" in doc["timings"] and "emit_pddl_s" in doc["timings"]
    # Only the grounded clause has a problem file, compiled in the clause's start environment.
    files = sorted(p.name for p in (tmp_path / "pddl").iterdir())
    assert files == [".envlex-pddl", "clause-01.pddl", "clause-01.plan", "domain.pddl"]
    problem = (tmp_path / "pddl" / "clause-01.pddl").read_text()
    assert "; goal (postcondition): (Grasping Robot Mug_1)" in problem
    assert "(:goal (and (grasping robot mug_1)))" in problem  # from the clause's start env
    assert "(on mug_1 table_1)" in problem
    assert (tmp_path / "pddl" / "clause-01.plan").read_text() == "(moveto mug_1)\n(grasp mug_1)\n"
    text = format_report(rep)
    for needle in (
        "clause 1: take(mug, table)",
        "postcondition: (Grasping Robot Mug_1)",
        '"take the mug"',
        "plan (2 actions): moveto Mug_1; grasp Mug_1",
        "+ (Near Robot Mug_1)",
        "none satisfiable",
        "1 of 2 clause(s) grounded",
    ):
        assert needle in text, needle


def test_execute_none_grounded_is_exit_3() -> None:
    from envlex.pipeline import carry_out

    rep = carry_out(
        "wiggle it",
        _env(),
        _clauses()[1:],
        FakeSystem([ClauseTrace("wiggle(it)")]),
        walk_and_grasp(),
    )
    assert rep.grounded == 0 and rep.exit_status == 3
    assert rep.added == [] and rep.removed == []


def test_search_origin_is_named() -> None:
    from envlex.pipeline import describe_origin

    tr = ClauseTrace("switch(tv)", "(state Tv_1 IsOn)", "search", "switch", explored=40)
    assert describe_origin(tr, None).startswith("test-time search")


def test_trimmed_origin_names_the_entry_and_the_cut() -> None:
    from envlex.pipeline import describe_origin

    tr = ClauseTrace("put(cup)", "(On Cup_1 Table_1)", "trimmed", "put train 12#2")
    said = describe_origin(tr, lambda kind, ex, i: "Put the cup on the table")
    assert said == (
        "lexicon entry of verb 'put' learned from training example 12, clause 3 \"Put the cup "
        'on the table", kept to its literals about the described objects'
    )


# --------------------------------------------------------------------------- subprocess


def envlex(
    *args: str, cwd: Path, env: dict[str, str] | None = None, timeout: float = 300
) -> subprocess.CompletedProcess[str]:
    """Run ``python -m envlex ARGS`` and capture its output."""
    full = {**os.environ, **(env or {})}
    return subprocess.run(
        [sys.executable, "-m", "envlex", *args],
        cwd=cwd,
        env=full,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


@pytest.fixture(scope="session")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A working directory whose envlex.toml keeps the plan cache inside it."""
    d = tmp_path_factory.mktemp("run")
    (d / "envlex.toml").write_text('[planner]\ncache_dir = ".cache/plans"\n', encoding="utf-8")
    return d


@pytest.fixture(scope="session")
def demo_model(demo_model_file: Path) -> Path:
    """The demo model of ``envlex train --demo`` (conftest), checked as a file."""
    doc = json.loads(demo_model_file.read_text())
    assert doc["format"] == "envlex-model" and doc["version"] == 1
    assert doc["trained_on"]["corpus"] == "demo"
    for key in ("lexicon", "weights", "stats", "grounder"):
        assert key in doc, key
    return demo_model_file


def _bad_env(work: Path, name: str, mutate) -> Path:  # type: ignore[no-untyped-def]
    doc = json.loads(ENV_FILE.read_text())
    mutate(doc)
    p = work / f"{name}.json"
    p.write_text(json.dumps(doc))
    return p


BAD_ENVS = [
    (
        "affordance",
        lambda d: d["objects"][0]["affordances"].append("IsFlyable"),
        "unknown affordance 'IsFlyable'",
    ),
    (
        "unknown-object",
        lambda d: d["relations"].append(["On", "Teapot_9", "Counter_1"]),
        "'Teapot_9', which is not in 'objects'",
    ),
    ("duplicate", lambda d: d["objects"].append({"name": "Kettle"}), "duplicate name 'Kettle'"),
    (
        "predicate",
        lambda d: d["relations"].append(["Under", "Kettle", "Counter_1"]),
        "unknown predicate 'Under'",
    ),
    ("arity", lambda d: d["relations"].append(["Near", "Kettle"]), "Near takes 2 arguments, got 1"),
]


@pytest.mark.parametrize(("name", "mutate", "message"), BAD_ENVS, ids=[b[0] for b in BAD_ENVS])
def test_bad_environment_exits_2_naming_the_problem(work: Path, name, mutate, message) -> None:
    path = _bad_env(work, name, mutate)
    res = envlex("run", "--env", str(path), "--text", "take the kettle", cwd=work)
    assert res.returncode == 2, res.stderr
    assert message in res.stderr
    assert str(path) in res.stderr
    assert "Traceback" not in res.stderr


def test_malformed_json_and_missing_file(work: Path) -> None:
    bad = work / "broken.json"
    bad.write_text('{"objects": [\n  {"name": "Mug_1"\n]}\n')
    res = envlex("run", "--env", str(bad), "--text", "x", cwd=work)
    assert res.returncode == 2 and "broken.json:3: invalid JSON" in res.stderr
    res = envlex("run", "--env", str(work / "nope.json"), "--text", "x", cwd=work)
    assert res.returncode == 2 and "no such environment file" in res.stderr


@pytest.mark.parametrize("text", ["", "   "])
def test_empty_text_exits_2(work: Path, text: str) -> None:
    res = envlex("run", "--env", str(ENV_FILE), "--text", text, cwd=work)
    assert res.returncode == 2
    assert "instruction text is empty" in res.stderr


def test_missing_environment_or_text(work: Path) -> None:
    res = envlex("run", "--text", "take the mug", cwd=work)
    assert res.returncode == 2 and "no environment" in res.stderr
    res = envlex("run", "--env", str(ENV_FILE), cwd=work)
    assert res.returncode == 2 and "no instruction" in res.stderr


def test_unknown_planner(work: Path) -> None:
    res = envlex(
        "run", "--env", str(ENV_FILE), "--text", "take the mug", "--planner", "nope", cwd=work
    )
    assert res.returncode == 2
    assert "unknown planner 'nope'" in res.stderr and "fast-downward" in res.stderr


def test_planner_not_installed_command(work: Path) -> None:
    cfg = work / "missing-planner.toml"
    cfg.write_text(
        '[planner]\nname = "command"\n[planner.command]\n'
        'argv = ["no-such-planner-xyz", "{domain}", "{problem}", "{plan}"]\n'
    )
    res = envlex(
        "--config", str(cfg), "run", "--env", str(ENV_FILE), "--text", "take the mug", cwd=work
    )
    assert res.returncode == 2
    assert "'no-such-planner-xyz' is not on PATH" in res.stderr


def test_planner_not_installed_enhsp_without_java(work: Path) -> None:
    # A PATH without java: enhsp cannot run and must say so (sys.executable is absolute).
    res = envlex(
        "run",
        "--env",
        str(ENV_FILE),
        "--text",
        "take the mug",
        "--planner",
        "enhsp",
        cwd=work,
        env={"PATH": str(work)},
    )
    assert res.returncode == 2
    assert "enhsp" in res.stderr and "Java" in res.stderr


def test_model_file_of_another_version(work: Path) -> None:
    old = work / "old-model.json"
    old.write_text(json.dumps({"format": "envlex-model", "version": 99, "lexicon": []}))
    res = envlex(
        "run", "--env", str(ENV_FILE), "--text", "take the mug", "--model", str(old), cwd=work
    )
    assert res.returncode == 2
    assert "model file version 99" in res.stderr and "envlex train" in res.stderr
    other = work / "not-a-model.json"
    other.write_text(json.dumps({"objects": []}))
    res = envlex("run", "--env", str(ENV_FILE), "--text", "x", "--model", str(other), cwd=work)
    assert res.returncode == 2 and "not an envlex model file" in res.stderr


def test_good_run_json_and_pddl(work: Path, demo_model: Path) -> None:
    out = work / "pddl"
    res = envlex(
        "run",
        "--env",
        str(ENV_FILE),
        "--text",
        "take the mug from the counter and put it on the snack table",
        "--model",
        str(demo_model),
        "--json",
        "--emit-pddl",
        str(out),
        cwd=work,
    )
    assert res.returncode == 0, res.stderr
    doc = json.loads(res.stdout)
    assert [c["verb"] for c in doc["clauses"]] == ["take", "put"]
    assert doc["grounded"] >= 1
    assert doc["actions"] and doc["net_change"]["added"]
    assert all(k in doc["timings"] for k in ("model_s", "parse_s", "infer_s", "total_s"))
    first = doc["clauses"][0]
    assert first["source"] in ("lexicon", "search") and first["postcondition"]
    assert (out / "domain.pddl").read_text().lstrip().startswith(("(define", ";"))
    problem = (out / "clause-01.pddl").read_text()
    assert "(:goal" in problem and "(:init" in problem
    # the problem the planner got first: the same goal over fewer objects
    pruned = (out / "clause-01.pruned.pddl").read_text()
    assert "planner got first" in pruned and "clause-01.pddl" in pruned

    def goal_and_objects(text: str) -> tuple[str, int]:
        body = text[text.index("(:objects") : text.index("(:init")]
        return text[text.index("(:goal") :], len(body.split())

    assert goal_and_objects(pruned)[0] == goal_and_objects(problem)[0]
    assert goal_and_objects(pruned)[1] < goal_and_objects(problem)[1]
    from pddl import parse_problem  # a PDDL reader other than envlex's accepts it

    assert parse_problem(out / "clause-01.pruned.pddl").goal


def test_text_without_a_clause_exits_3(demo_model: Path, capsys) -> None:  # type: ignore[no-untyped-def]
    from envlex.cli import main

    code = main(
        ["run", "--env", str(ENV_FILE), "--text", "hello there", "--model", str(demo_model)]
    )
    assert code == 3
    assert "no clause found" in capsys.readouterr().err


def test_verbose_logs_each_planner_call_with_cache_hits() -> None:
    from io import StringIO

    from envlex.planning.planners import PlanResult, PlanStatus
    from envlex.planning.planners.logged import LoggingPlanner

    class Inner:
        name = "fake"

        def __init__(self) -> None:
            self.n = 0

        def solve(self, domain, problem, timeout=None):  # type: ignore[no-untyped-def]
            self.n += 1
            return PlanResult(
                PlanStatus.SOLVED, (("grasp", "mug_1"),), "fake", 0.5, cached=self.n > 1
            )

    log = StringIO()
    p = LoggingPlanner(Inner(), log)
    problem = "(define (problem p) (:domain d) (:goal (and (grasping robot mug_1))))"
    p.solve("(define (domain d))", problem)
    p.solve("(define (domain d))", problem)
    lines = log.getvalue().splitlines()
    assert lines[0].startswith("envlex: planner call 1: solved in 0.50 s (planned, 1 steps)")
    assert "(cache hit" in lines[1] and "goal (and (grasping robot mug_1))" in lines[1]
    assert p.stats() == {"calls": 2}


def _take_the_mug(**extra: object):  # noqa: ANN202
    """The report of "take the mug" carried out by a system that grasps the mug."""
    from envlex.pipeline import carry_out

    tr = ClauseTrace(
        "take(mug)",
        "(Grasping Robot Mug_1)",
        "lexicon",
        "take train 0#0",
        plan=("moveto Mug_1", "grasp Mug_1"),
        extra=dict(extra),
    )
    return carry_out("take the mug", _env(), _clauses()[:1], FakeSystem([tr]), walk_and_grasp())


def test_verbose_shows_the_candidates_ranked_next() -> None:
    from envlex.pipeline import format_report

    alts = [{"postcondition": "(Near Robot Mug_1)", "source": "search", "score": 0.25}]
    rep = _take_the_mug(alternatives=alts)
    line = "  next: (Near Robot Mug_1)  (search, score 0.25)"
    assert line in format_report(rep, verbose=True).splitlines()
    assert "next:" not in format_report(rep)


def test_quiet_prints_only_actions() -> None:
    from argparse import Namespace
    from io import StringIO

    from envlex.cli.run_cmd import emit

    rep = _take_the_mug()
    buf = StringIO()
    emit(rep, Namespace(json=False, quiet=True, verbose=False), buf)
    assert buf.getvalue() == "moveto Mug_1\ngrasp Mug_1\n"
    buf = StringIO()
    emit(rep, Namespace(json=True, quiet=False, verbose=False), buf)
    assert json.loads(buf.getvalue())["actions"] == ["moveto Mug_1", "grasp Mug_1"]


def test_model_store_round_trip_and_refusals(demo_model_file: Path, tmp_path: Path) -> None:
    from envlex.errors import FormatError
    from envlex.model.store import load_model, save_model

    stored = load_model(demo_model_file)
    again = load_model(
        save_model(stored.model, stored.grounder, tmp_path / "m.json", stored.trained_on)
    )
    assert again.model.lexicon.to_json() == stored.model.lexicon.to_json()
    assert list(again.model.weights) == list(stored.model.weights)
    assert again.grounder.to_json() == stored.grounder.to_json()
    assert again.trained_on == {"corpus": "demo", "texts": stored.trained_on["texts"]}
    doc = json.loads((tmp_path / "m.json").read_text())
    doc["features"] = doc["features"][:-1]
    (tmp_path / "other.json").write_text(json.dumps(doc))
    with pytest.raises(FormatError, match="written by another envlex"):
        load_model(tmp_path / "other.json")
    doc["version"] = 2
    (tmp_path / "v2.json").write_text(json.dumps(doc))
    with pytest.raises(FormatError, match="model file version 2, but this envlex reads version 1"):
        load_model(tmp_path / "v2.json")


def test_system_option_names_the_system_that_chose(work: Path, demo_model: Path) -> None:
    """envlex run uses the envlex system unless --system paper; the report says which."""
    args = ("run", "--env", str(ENV_FILE), "--text", "take the mug", "--model", str(demo_model))
    default = envlex(*args, "--json", cwd=work)
    paper = envlex(*args, "--system", "paper", "--json", cwd=work)
    assert default.returncode == 0 and paper.returncode == 0, default.stderr + paper.stderr
    assert json.loads(default.stdout)["model"].endswith("system: envlex")
    assert json.loads(paper.stdout)["model"].endswith("system: paper (full model)")
    bad = envlex(*args, "--system", "fancy", cwd=work)
    assert bad.returncode == 2 and "invalid choice" in bad.stderr
