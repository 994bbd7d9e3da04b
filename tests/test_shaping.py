"""Plan shaping: the named steps, their configuration, and solve_goal applying them."""

from __future__ import annotations

import pytest
from fakes import ScriptedPlanner

from envlex.errors import InputError
from envlex.planning import shaping
from envlex.planning.shaping import (
    DEFAULT_STEPS,
    configured_steps,
    drop_reopened,
    interleave_moves,
    open_containers,
    shape,
)
from envlex.planning.solve import GoalSolver, PlanningConfig, clear_memo, solve_goal
from envlex.world.action import Action
from envlex.world.environment import Environment, Literal, ObjectInfo, atom
from envlex.world.simulator import default_simulator

SIM = default_simulator()


def _kitchen(*atoms) -> Environment:  # noqa: ANN002
    objs = [
        ObjectInfo("Robot"),
        ObjectInfo("Kettle", frozenset({"IsGraspable"})),
        ObjectInfo("Sink", frozenset({"IsPlaceableOn"})),
        ObjectInfo("Fridge", frozenset({"IsPlaceableIn", "Openable"})),
        ObjectInfo("FridgeLeftDoor"),
        ObjectInfo("Coke_1", frozenset({"IsGraspable"})),
    ]
    return Environment.make(objs, atoms)


def _acts(*texts: str) -> list[Action]:
    return [Action.parse(t) for t in texts]


def test_interleave_moves_walks_right_before_the_action_that_needs_it() -> None:
    env = _kitchen()
    plan = _acts("moveto Kettle", "moveto Sink", "grasp Kettle", "keep Kettle On Sink")
    out = interleave_moves(env, plan, SIM)
    assert [str(a) for a in out] == [
        "moveto Kettle",
        "grasp Kettle",
        "moveto Sink",
        "keep Kettle On Sink",
    ]
    assert SIM.run(env, out).env == SIM.run(env, plan).env
    assert interleave_moves(env, out, SIM) == out  # already in style


def test_open_containers_opens_before_and_closes_after() -> None:
    env = _kitchen(atom("In", "Coke_1", "Fridge"))
    plan = _acts("moveto Coke_1", "grasp Coke_1")
    out = [str(a) for a in open_containers(env, plan, SIM)]
    assert out[0] == "moveto Fridge" and "open FridgeLeftDoor" in out
    assert out.index("open FridgeLeftDoor") < out.index("grasp Coke_1")
    assert out[-1] == "close FridgeLeftDoor"
    # the shaped plan still reaches what the planner's reached, up to Near atoms
    core = lambda e: {a for a in e.atoms if a.pred != "Near"}  # noqa: E731
    assert core(SIM.run(env, _acts(*out)).env) == core(SIM.run(env, plan).env)


def test_a_door_closed_only_to_be_opened_again_stays_open() -> None:
    # The goal wants the fridge open: the planner opens it after the grasp, and the closing
    # that open_containers adds after the grasp would be undone right away.
    env = _kitchen(atom("In", "Coke_1", "Fridge"))
    plan = _acts("moveto Coke_1", "grasp Coke_1", "moveto Fridge", "open FridgeLeftDoor")
    goal = [Literal(atom("state", "Fridge", "LeftDoorIsOpen"))]
    goal.append(Literal(atom("Grasping", "Robot", "Coke_1")))
    out = [str(a) for a in shape(env, plan, SIM, DEFAULT_STEPS, goal=goal)]
    assert "close FridgeLeftDoor" not in out and out.count("open FridgeLeftDoor") == 1
    assert out.index("open FridgeLeftDoor") < out.index("grasp Coke_1")
    after = SIM.run(env, _acts(*out))
    assert not after.inapplicable
    assert after.env.holds([Literal(atom("state", "Fridge", "LeftDoorIsOpen"))])
    assert after.env.holds([Literal(atom("Grasping", "Robot", "Coke_1"))])
    # a door closed and left closed is kept
    closed = _acts("moveto Fridge", "open FridgeLeftDoor", "close FridgeLeftDoor")
    assert drop_reopened(env, closed, SIM) == tuple(closed)
    # the pair is dropped wherever it is, and nothing else goes
    pair = _acts("moveto Fridge", "open FridgeLeftDoor", "close FridgeLeftDoor")
    pair += _acts("moveto Kettle", "open FridgeLeftDoor", "grasp Kettle")
    assert [str(a) for a in drop_reopened(env, pair, SIM)] == [
        "moveto Fridge",
        "open FridgeLeftDoor",
        "moveto Kettle",
        "grasp Kettle",
    ]


def test_a_step_that_would_change_the_outcome_keeps_the_plan() -> None:
    env = _kitchen()
    plan = _acts("moveto Sink")  # nothing needs the move: it stays
    assert interleave_moves(env, plan, SIM) == tuple(plan)
    near = [Literal(atom("Near", "Robot", "Sink"))]
    assert shape(env, plan, SIM, DEFAULT_STEPS, goal=near) == tuple(plan)


def test_configured_steps_read_and_checked() -> None:
    assert configured_steps(None) == DEFAULT_STEPS
    assert configured_steps({"planning": {"shaping": []}}) == ()
    assert configured_steps({"planning": {"shaping": ["open_containers"]}}) == (
        "open_containers",
    )
    with pytest.raises(InputError, match="unknown step"):
        configured_steps({"planning": {"shaping": ["teleport"]}})
    with pytest.raises(InputError, match="list of step names"):
        configured_steps({"planning": {"shaping": "interleave_moves"}})


def test_defaults_agree_with_the_shipped_configuration() -> None:
    from envlex.config import load_config

    assert configured_steps(load_config()) == DEFAULT_STEPS
    assert set(DEFAULT_STEPS) <= {*shaping.STEPS, *shaping.GOAL_STEPS}


def test_solve_goal_shapes_the_plan_and_keeps_the_planners() -> None:
    clear_memo()
    env = _kitchen()
    goal = [Literal(atom("On", "Kettle", "Sink"))]
    planner = ScriptedPlanner(
        steps=(("moveto", "kettle"), ("moveto", "sink"), ("grasp", "kettle"))
        + (("keep", "kettle", "onto", "sink"),)
    )
    raw = solve_goal(env, goal, planner, SIM, memo=False)
    shaped = GoalSolver(planner, SIM, PlanningConfig(DEFAULT_STEPS, False))(env, goal)
    assert raw.verified and shaped.verified
    assert [str(a) for a in shaped.actions][:2] == ["moveto Kettle", "grasp Kettle"]
    assert shaped.planned == raw.actions and raw.planned == ()
    with pytest.raises(ValueError, match="needs a simulator"):
        GoalSolver(planner, None, PlanningConfig(DEFAULT_STEPS, False))
    with pytest.raises(InputError, match="unknown step"):
        solve_goal(env, goal, planner, SIM, shaping=("teleport",))


def test_release_unasked_lets_go_of_what_the_goal_does_not_hold() -> None:
    """Taking the kettle off the sink: the planner grasps it and stops; the goal does not ask
    to hold it, so the robot lets go right after its last use of it. An object the goal asks
    for, or one held before the plan, stays held."""
    from envlex.planning.shaping import release_unasked

    off = Literal(atom("On", "Kettle", "Sink"), False)
    env = _kitchen(atom("On", "Kettle", "Sink"), atom("In", "Coke_1", "Fridge"))
    plan = _acts("moveto Kettle", "grasp Kettle")
    out = release_unasked(env, plan, SIM, [off])
    assert [str(a) for a in out] == ["moveto Kettle", "grasp Kettle", "release Kettle"]
    assert SIM.run(env, out).env.holds([off])
    held = Literal(atom("Grasping", "Robot", "Kettle"))
    assert release_unasked(env, plan, SIM, [off, held]) == tuple(plan)
    before = _kitchen(atom("Grasping", "Robot", "Coke_1"), atom("On", "Kettle", "Sink"))
    out = release_unasked(before, plan, SIM, [off])
    assert [str(a) for a in out][-1] == "release Kettle" and "release Coke_1" not in map(str, out)
    # the release comes right after the object's last action, before what follows
    walk = _acts("moveto Kettle", "grasp Kettle", "moveto Fridge")
    assert [str(a) for a in release_unasked(env, walk, SIM, [off])] == [
        "moveto Kettle",
        "grasp Kettle",
        "release Kettle",
        "moveto Fridge",
    ]
    with pytest.raises(ValueError, match="needs the goal"):
        shape(env, plan, SIM, ["release_unasked"])
    assert shape(env, plan, SIM, ["release_unasked"], goal=[off])[-1] == Action(
        "release", ("Kettle",)
    )


def test_the_envlex_system_keeps_release_unasked_after_its_learned_style() -> None:
    from envlex.model.envlex_system import learned_shaping

    assert learned_shaping(DEFAULT_STEPS) == ("eliminate_actions", "learned_style")
    steps = configured_steps({"planning": {"shaping": ["interleave_moves", "release_unasked"]}})
    assert learned_shaping(steps) == ("learned_style", "release_unasked")
