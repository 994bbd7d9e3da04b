"""The library entry point: ``Pipeline`` does the work, ``envlex run`` only prints it."""

from __future__ import annotations

import json
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import pytest
from fakes import walk_and_grasp

from envlex.config import PROJECT_ROOT, load_config
from envlex.errors import InputError
from envlex.pipeline import Pipeline, report_json
from envlex.world.action import Action
from envlex.world.envfile import read_environment_file
from envlex.world.instruction import ClauseTrace, TextPrediction

ENV_FILE = PROJECT_ROOT / "data" / "demo" / "env-flat.json"
TEXT = "take the mug from the counter and put it on the snack table"


def _without_timings(doc: dict) -> dict:
    return {k: v for k, v in doc.items() if k not in ("timings", "planner_stats", "model")}


def test_cli_json_is_the_pipelines_report(demo_model_file: Path, tmp_path: Path) -> None:
    cfg = tmp_path / "envlex.toml"
    cfg.write_text(f'[planner]\ncache_dir = "{tmp_path / "plans"}"\n', encoding="utf-8")
    pipe = Pipeline.from_config(load_config(cfg), model=demo_model_file)
    report = pipe.run(TEXT, read_environment_file(ENV_FILE), env_source=str(ENV_FILE))
    argv = [sys.executable, "-m", "envlex", "--config", str(cfg), "run", "--env", str(ENV_FILE)]
    argv += ["--text", TEXT, "--model", str(demo_model_file), "--json"]
    res = subprocess.run(argv, capture_output=True, text=True, cwd=tmp_path, timeout=600)
    assert res.returncode == report.exit_status == 0, res.stderr
    assert _without_timings(json.loads(res.stdout)) == _without_timings(report_json(report))


def test_one_system_serves_every_run_unless_one_is_given(demo_model_file: Path) -> None:
    pipe = Pipeline.from_config(model=demo_model_file)
    env = read_environment_file(ENV_FILE)
    pipe.run("pick up the plate", env)
    first = pipe._system
    pipe.run("pick up the mug", env)
    assert first is not None and pipe._system is first

    class Fixed:
        name, grows = "fixed", False

        def predict(self, inp):  # noqa: ANN001, ANN202
            tr = ClauseTrace(
                str(inp.clauses[0]), "(Near Robot Mug_1)", "fake", plan=("moveto Mug_1",)
            )
            return TextPrediction((Action("moveto", ("Mug_1",)),), (tr,))

    rep = pipe.run("pick up the mug", env, system=Fixed())
    assert [str(a) for a in rep.actions] == ["moveto Mug_1"] and pipe._system is first


def test_injected_simulator_and_bad_input(demo_model_file: Path) -> None:
    sim = walk_and_grasp()
    pipe = Pipeline.from_config(model=demo_model_file, simulator=sim)
    assert pipe.simulator is sim
    with pytest.raises(InputError, match="empty"):
        pipe.run("   ", read_environment_file(ENV_FILE))
    with pytest.raises(InputError, match="unknown planner"):
        Pipeline.from_config(planner="no-such-planner")
    with pytest.raises(InputError, match="shaping"):
        Pipeline.from_config({**load_config(), "planning": {"shaping": ["teleport"]}})


def test_the_report_shows_what_each_description_was_grounded_to(demo_model_file: Path) -> None:
    # the model's argmax ρ per description, in the clause's environment; a description that
    # no object of the home matches says so instead of naming an object
    from envlex.pipeline.report import format_report

    pipe = Pipeline.from_config(model=demo_model_file)
    env = read_environment_file(ENV_FILE)
    rep = pipe.run(TEXT, env)
    take = rep.clauses[0]
    grounding = take.trace.extra["grounding"]
    assert len(grounding) == len(take.clause.descriptions)
    mug = [d.text for d in take.clause.descriptions].index("mug")
    assert grounding[mug] is not None and grounding[mug].startswith("Mug")
    text = format_report(rep)
    assert f"mug -> {grounding[mug]}" in text
    it = rep.clauses[1].trace.extra["grounding"][0]  # "it": what the first clause handled
    assert it is not None and any(it in step.split() for step in take.trace.plan)
    # the same line for a clause whose description matches nothing here
    none = replace(take.trace, extra={**take.trace.extra, "grounding": [None] * len(grounding)})
    bare = replace(rep, clauses=(replace(take, trace=none),))
    assert "mug -> (no object matches)" in format_report(bare)


def test_a_branch_is_decided_where_its_clauses_are_reached(demo_model_file: Path) -> None:
    # "if the TV is on" is false in the start environment, but the first clause makes it true
    from envlex.pipeline.report import EXIT_OK, format_report

    pipe = Pipeline.from_config(model=demo_model_file)
    env = read_environment_file(ENV_FILE)
    assert not any(a.pred == "state" and a.args[1] == "IsOn" for a in env.atoms)
    rep = pipe.run("Turn on the TV. If the TV is on, turn it off", env)
    first, second = rep.clauses
    assert "IsOn" in first.trace.postcondition
    assert second.clause.guards and not second.skipped and second.grounded
    alone = pipe.run("If the TV is on, turn it off", env)
    (only,) = alone.clauses
    assert only.skipped and not only.trace.plan and not alone.actions
    assert alone.exit_status == EXIT_OK  # nothing to do is the answer, not a failure
    text = format_report(alone)
    assert 'skipped: the condition "the tv is on" does not hold when it is reached' in text
    assert "1 skipped," in text
    assert report_json(alone)["clauses"][0]["skipped"]


def test_make_sure_acts_only_when_the_state_does_not_hold(demo_model_file: Path) -> None:
    from envlex.pipeline.report import EXIT_OK, format_report

    pipe = Pipeline.from_config(model=demo_model_file)
    env = read_environment_file(ENV_FILE)  # the TV is off
    rep = pipe.run("Make sure the TV is off", env)
    (only,) = rep.clauses
    assert only.clause.verb == "turn" and only.clause.particles == ("off",)
    assert only.skipped and not rep.actions and rep.exit_status == EXIT_OK
    assert 'skipped: "the tv is off" holds already when it is reached' in format_report(rep)
    on = pipe.run("Make sure the TV is on", env)
    assert not on.clauses[0].skipped and on.clauses[0].grounded


def test_a_clause_the_text_says_not_to_do_is_not_carried_out(demo_model_file: Path) -> None:
    from envlex.pipeline.report import format_report

    pipe = Pipeline.from_config(model=demo_model_file)
    env = read_environment_file(ENV_FILE)
    rep = pipe.run("Take the mug but do not open the fridge", env)
    take, fridge = rep.clauses
    assert take.grounded and not take.skipped
    assert fridge.clause.negated and fridge.skipped and not fridge.trace.plan
    assert all(a.name != "open" for a in rep.actions)
    assert 'skipped: the text says not to ("do not open the fridge")' in format_report(rep)
