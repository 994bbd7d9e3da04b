"""solve_goal: no planner call for a goal that holds, memo, decoding, simulator check; and
Fast Downward plans for VEIL-500 problems validated by unified-planning's plan validator."""

from __future__ import annotations

import warnings

import pytest
from conftest import needs_veil
from fakes import ScriptedPlanner, pick_and_place

from envlex.planning import pddl
from envlex.planning import solve as solve_mod
from envlex.planning.planners import PlanStatus, make_planner
from envlex.planning.solve import clear_memo, memo_stats, solve_goal
from envlex.world.action import Action
from envlex.world.environment import Environment, Literal, ObjectInfo, atom

ENV = Environment.make(
    [ObjectInfo("Robot"), ObjectInfo("Cup_1", frozenset({"IsGraspable"})), ObjectInfo("Table")],
    [atom("On", "Cup_1", "Table")],
)
GOAL = [Literal(atom("Grasping", "Robot", "Cup_1")), Literal(atom("On", "Cup_1", "Table"), False)]


@pytest.fixture(autouse=True)
def fake_compiler(monkeypatch):
    """Stand-ins for the compiler so these tests exercise solve_goal alone."""
    monkeypatch.setattr(pddl, "domain_text", lambda: "(define (domain d))")
    monkeypatch.setattr(pddl, "problem_text", lambda env, goal, name="t": f"problem {sorted(goal)}")

    def decode(name, args, env):
        by_lower = {n.lower(): n for n in env.names}
        if name == "explode":
            raise ValueError("no such action")
        return Action(name, tuple(by_lower[a] for a in args))

    monkeypatch.setattr(pddl, "decode_action", decode)
    clear_memo()
    yield
    clear_memo()


def test_goal_that_holds_needs_no_planner():
    planner = ScriptedPlanner()
    sol = solve_goal(
        ENV, [Literal(atom("On", "Cup_1", "Table"))], planner, pick_and_place(unplace=True)
    )
    assert sol.status is PlanStatus.SOLVED and sol.actions == () and sol.verified
    assert planner.problems == []
    assert solve_goal(ENV, [], planner).solved and planner.problems == []


def test_plan_is_decoded_and_verified():
    planner = ScriptedPlanner()
    sol = solve_goal(ENV, GOAL, planner, pick_and_place(unplace=True))
    assert sol.actions == (Action("moveto", ("Cup_1",)), Action("grasp", ("Cup_1",)))
    assert sol.verified is True and sol.ok and sol.final is not None
    assert sol.problem == planner.problems[0]
    assert solve_goal(ENV, GOAL, ScriptedPlanner(), memo=False).verified is None


def test_simulator_can_refute_a_plan():
    sol = solve_goal(
        ENV, GOAL, ScriptedPlanner(), pick_and_place(unplace=True, extra_inapplicable=1), memo=False
    )
    assert sol.solved and sol.verified is False and not sol.ok
    assert "1 inapplicable" in sol.message
    sol = solve_goal(
        ENV, GOAL, ScriptedPlanner(), pick_and_place(unplace=True, reach=False), memo=False
    )
    assert sol.verified is False and "(Grasping Robot Cup_1)" in sol.message


def test_undecodable_step_is_error():
    sol = solve_goal(ENV, GOAL, ScriptedPlanner(steps=[("explode", "cup_1")]))
    assert sol.status is PlanStatus.ERROR and "explode" in sol.message


def test_memo_reuses_definite_answers_only():
    planner = ScriptedPlanner()
    first = solve_goal(ENV, GOAL, planner)
    again = solve_goal(ENV, list(reversed(GOAL)), planner)  # same goal, other order
    assert again is first and len(planner.problems) == 1
    assert memo_stats()["hits"] == 1
    solve_goal(ENV, GOAL[:1], planner)
    assert len(planner.problems) == 2
    timeouts = ScriptedPlanner(steps=(), status=PlanStatus.TIMEOUT)
    timeouts.identity = "timeouts"
    solve_goal(ENV, GOAL, timeouts)
    solve_goal(ENV, GOAL, timeouts)
    assert len(timeouts.problems) == 2


def test_memo_is_bounded(monkeypatch):
    monkeypatch.setattr(solve_mod, "_MEMO_MAX", 2)
    planner = ScriptedPlanner()
    goals = [[Literal(atom("Near", "Robot", n))] for n in ("Cup_1", "Table", "Robot")]
    for g in goals:
        solve_goal(ENV, g, planner)
    assert memo_stats()["size"] == 2
    solve_goal(ENV, goals[0], planner)  # the oldest was dropped
    assert len(planner.problems) == 4


# ----------------------------------------------------------------------------- VEIL-500


def _household_ready() -> str:
    """Empty when the household domain, compiler and simulator are usable, else why not."""
    from envlex.config import DOMAIN_FILE

    if not DOMAIN_FILE.is_file():
        return "domains/household.pddl not written yet"
    try:
        pddl.problem_text(ENV, [])
        from envlex.world.simulator import default_simulator

        default_simulator().run(ENV, [])
    except NotImplementedError:
        return "the PDDL compiler or simulator is not implemented yet"
    return ""


@needs_veil
def test_fast_downward_plans_for_veil_problems_validate(corpus, monkeypatch):
    monkeypatch.undo()  # the real compiler, not the stand-ins
    why = _household_ready()
    if why:
        pytest.skip(why)
    from unified_planning.engines import ValidationResultStatus
    from unified_planning.io import PDDLReader
    from unified_planning.shortcuts import PlanValidator

    from envlex.evaluation.planning_check import sample_cases
    from envlex.world.simulator import default_simulator

    planner = make_planner("fast-downward", {"planner": {"timeout": 60}}, cache=False)
    domain = pddl.domain_text()
    checked = 0
    for case in sample_cases(corpus, 5, seed=7):
        sol = solve_goal(case.before, case.goal, planner, default_simulator(), memo=False)
        if not sol.result.steps:
            continue
        reader = PDDLReader()
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", DeprecationWarning)
            task = reader.parse_problem_string(domain, sol.problem)
            text = "\n".join("(" + " ".join(s) + ")" for s in sol.result.steps)
            plan = reader.parse_plan_string(task, text)
        with PlanValidator(problem_kind=task.kind) as validator:
            status = validator.validate(task, plan).status
        assert status is ValidationResultStatus.VALID, (case, sol.result.steps)
        # The simulator agrees with the validator that the plan reaches the goal.
        assert sol.verified, (case, sol.message)
        checked += 1
    assert checked >= 3


@pytest.mark.parametrize(
    ("status", "calls"), [(PlanStatus.TIMEOUT, 1), (PlanStatus.UNSOLVABLE, 2)]
)
def test_full_problem_after_the_pruned_one_fails_but_not_after_a_timeout(status, calls):
    """An idle box is pruned; when the pruned problem has no plan the full problem is planned,
    but not when it ran out of time (the full problem is larger: it would too)."""
    box = ObjectInfo("Box_1", frozenset({"IsGraspable"}))
    env = Environment.make([*ENV.objects, box], ENV.atoms)
    planner = ScriptedPlanner(status=status)
    sol = solve_goal(env, GOAL, planner, memo=False, prune=True)
    assert sol.status is status and planner.calls == calls
    assert sol.full_problem is (calls == 2)  # the answer says which problem gave it


def test_a_stored_proof_of_unsolvability_is_reused(tmp_path):
    """A proven "unsolvable" in the plan cache answers the next run: the planner is not asked
    again (only a stored *plan* that fails the simulator's check is dropped)."""
    from dataclasses import replace

    from envlex.planning.planners.base import PlanResult
    from envlex.planning.planners.cache import CachedPlanner

    class Prover(ScriptedPlanner):
        def solve(self, domain, problem, timeout=None) -> PlanResult:
            return replace(super().solve(domain, problem, timeout), proven=True)

    inner = Prover(status=PlanStatus.UNSOLVABLE)
    for _ in range(2):
        sol = solve_goal(ENV, GOAL, CachedPlanner(inner, tmp_path), memo=False)
        assert sol.status is PlanStatus.UNSOLVABLE
    assert inner.calls == 1
