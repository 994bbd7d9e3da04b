"""Greedy action elimination: the planner's detours go, what the goal needs stays."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from envlex.planning.eliminate import ELIMINATE_ACTIONS, eliminate_actions
from envlex.planning.shaping import DEFAULT_STEPS, configured_steps, shape
from envlex.world.action import Action
from envlex.world.envfile import read_environment_file
from envlex.world.environment import Environment, Literal, atom
from envlex.world.simulator import default_simulator

SIM = default_simulator()
HOME = Path(__file__).resolve().parents[1] / "data" / "demo" / "env-home.json"

#: "Fill it with water" with the glass in hand: the entry learned from "fill it with water
#: from the sink" asks for the glass on the sink, the tap on and water in the glass.
FILL = (
    Literal(atom("On", "Glass_1", "Sink")),
    Literal(atom("state", "Glass_1", "Water")),
    Literal(atom("state", "SinkKnob", "TapIsOn")),
    Literal(atom("Grasping", "Robot", "Glass_1"), False),
)


def _acts(*texts: str) -> tuple[Action, ...]:
    return tuple(Action.parse(t) for t in texts)


def _holding_the_glass() -> Environment:
    env = read_environment_file(HOME)
    return SIM.run(env, _acts("moveto Glass_1", "grasp Glass_1")).env


def test_the_fridges_water_is_a_detour_when_the_tap_fills_the_glass() -> None:
    """The default planner's plan in the demo home: it filled the glass at the fridge's
    dispenser, then placed it and turned the tap, which fills what stands on the sink."""
    env = _holding_the_glass()
    plan = _acts(
        "moveto Fridge",
        "press FridgeButton",
        "moveto Sink",
        "keep Glass_1 On Sink",
        "turn SinkKnob",
    )
    assert SIM.run(env, plan).env.holds(FILL)
    out = eliminate_actions(env, plan, SIM, FILL)
    assert [str(a) for a in out] == ["moveto Sink", "keep Glass_1 On Sink", "turn SinkKnob"]
    assert SIM.run(env, out).env.holds(FILL)
    # the dispenser stays closed: the shorter plan also changes less
    assert Literal(atom("state", "Fridge", "WaterDispenserIsOpen")).holds(env.atoms) is False
    assert not Literal(atom("state", "Fridge", "WaterDispenserIsOpen")).holds(
        SIM.run(env, out).env.atoms
    )
    assert eliminate_actions(env, out, SIM, FILL) == out  # nothing left to drop


def test_what_the_goal_needs_stays() -> None:
    """Without the walk to the fridge the press does nothing (it still applies), and then
    goes too. Without the walk to the sink the keep no longer applies and goes with it, so the
    goal is missed: the walk stays."""
    env = _holding_the_glass()
    plan = _acts("moveto Fridge", "press FridgeButton", "moveto Sink", "keep Glass_1 On Sink")
    goal = (Literal(atom("On", "Glass_1", "Sink")),)
    assert [str(a) for a in eliminate_actions(env, plan, SIM, goal)] == [
        "moveto Sink",
        "keep Glass_1 On Sink",
    ]


def test_a_plan_that_misses_its_goal_is_left_as_it_is() -> None:
    env = _holding_the_glass()
    plan = _acts("moveto Fridge", "press FridgeButton")
    assert eliminate_actions(env, plan, SIM, FILL) == plan
    assert eliminate_actions(env, (), SIM, FILL) == ()


def test_the_step_is_configured_by_name_and_needs_the_goal() -> None:
    from envlex.model.envlex_system import learned_shaping

    assert DEFAULT_STEPS[0] == ELIMINATE_ACTIONS  # a default, first: before any reordering
    steps = configured_steps({"planning": {"shaping": [ELIMINATE_ACTIONS, "open_containers"]}})
    # the envlex system drops its detours before its learned style reorders the plan
    assert learned_shaping(steps) == (ELIMINATE_ACTIONS, "learned_style")
    env = _holding_the_glass()
    plan = _acts("moveto Fridge", "press FridgeButton", "moveto Sink", "keep Glass_1 On Sink")
    with pytest.raises(ValueError, match="needs the goal"):
        shape(env, plan, SIM, [ELIMINATE_ACTIONS])
    out = shape(env, plan, SIM, [ELIMINATE_ACTIONS], goal=[Literal(atom("On", "Glass_1", "Sink"))])
    assert [str(a) for a in out] == ["moveto Sink", "keep Glass_1 On Sink"]


ACTIONS = (
    "moveto Fridge", "press FridgeButton", "moveto Sink", "keep Glass_1 On Sink",
    "turn SinkKnob", "moveto Glass_1", "grasp Glass_1", "release Glass_1", "moveto Kettle",
    "grasp Kettle", "keep Kettle On Sink", "moveto Microwave", "open MicrowaveDoor",
)  # fmt: skip


@settings(max_examples=60, deadline=None, derandomize=True)
@given(st.lists(st.sampled_from(ACTIONS), max_size=8), st.data())
def test_what_is_left_is_part_of_the_plan_and_reaches_its_goal(
    texts: list[str], data: st.DataObject
) -> None:
    """Any plan in the demo home, with a goal of some of the atoms it changes: the plan that
    is left keeps the actions' order, adds nothing, and reaches the goal (or is the plan
    itself when the plan does not)."""
    env = _holding_the_glass()
    plan = _acts(*texts)
    run = SIM.run(env, plan)
    changed = sorted(run.env.atoms ^ env.atoms, key=str)
    picked = data.draw(st.lists(st.sampled_from(changed), max_size=3)) if changed else []
    goal = [Literal(a, a in run.env.atoms) for a in picked]
    out = eliminate_actions(env, plan, SIM, goal)
    it = iter(plan)
    assert all(a in it for a in out)  # a subsequence: the order kept, nothing added
    if run.inapplicable or not run.env.holds(goal):
        assert out == plan
    else:
        after = SIM.run(env, out)
        assert not after.inapplicable and after.env.holds(goal)
