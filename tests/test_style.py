"""The learned plan style: counting habits, the repair step, files, and the shaping name."""

from __future__ import annotations

import json

import pytest
from conftest import needs_veil
from fakes import ScriptedPlanner

from envlex.errors import InputError
from envlex.planning.shaping import LEARNED_STYLE, check_steps
from envlex.planning.solve import GoalSolver, PlanningConfig, clear_memo
from envlex.planning.style import Style, learn_style, load_style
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


def _segment(env: Environment, texts: list[str]) -> list[tuple[Environment, Action]]:
    out, cur = [], env
    for a in _acts(*texts):
        out.append((cur, a))
        cur = SIM.step(cur, a).env
    return out


def _style(take_from_fridge: bool = True) -> Style:
    """A style from three demonstrated segments: walk before grasping and before putting down,
    open the fridge before taking from it and close it after."""
    put = ["moveto Kettle", "grasp Kettle", "moveto Sink", "keep Kettle On Sink"]
    segs = [_segment(_kitchen(), put), _segment(_kitchen(), put)]
    if take_from_fridge:
        fridge = _kitchen(atom("In", "Coke_1", "Fridge"))
        take = ["moveto Fridge", "open FridgeLeftDoor", "moveto Coke_1", "grasp Coke_1"]
        segs.append(_segment(fridge, [*take, "close FridgeLeftDoor"]))
    return learn_style(segs)


def test_learn_style_counts_walks_openings_and_closings() -> None:
    style = _style()
    assert style.walk_roles("grasp") == ["arg0"] and style.walks_before("grasp")
    assert style.walk_roles("keep") == ["arg1"]
    assert (style.opened, style.not_opened, style.closed, style.left_open) == (1, 0, 1, 0)
    assert style.opens and style.closes and not style.waits_after("grasp")
    assert dict(style.kinds)["moveto"] == 6


def test_the_repair_walks_right_before_the_action() -> None:
    env = _kitchen()
    plan = _acts("moveto Kettle", "moveto Sink", "grasp Kettle", "keep Kettle On Sink")
    goal = [Literal(atom("On", "Kettle", "Sink"))]
    out = _style().apply(env, plan, SIM, goal)
    assert [str(a) for a in out] == [
        "moveto Kettle",
        "grasp Kettle",
        "moveto Sink",
        "keep Kettle On Sink",
    ]


def test_the_repair_opens_and_closes_what_demonstrators_open() -> None:
    env = _kitchen(atom("In", "Coke_1", "Fridge"))
    plan = _acts("moveto Coke_1", "grasp Coke_1")
    goal = [Literal(atom("Grasping", "Robot", "Coke_1"))]
    out = [str(a) for a in _style().apply(env, plan, SIM, goal)]
    assert out == [
        "moveto Fridge",
        "open FridgeLeftDoor",
        "moveto Coke_1",
        "grasp Coke_1",
        "close FridgeLeftDoor",
    ]
    # a style learned without takings from closed containers does not open
    plain = [str(a) for a in _style(take_from_fridge=False).apply(env, plan, SIM, goal)]
    assert plain == ["moveto Coke_1", "grasp Coke_1"]


def test_a_repair_that_loses_a_goal_literal_keeps_the_plan() -> None:
    env = _kitchen()
    plan = _acts("moveto Sink")  # a walk the goal asks for, and that nothing else needs
    assert _style().apply(env, plan, SIM, [Literal(atom("Near", "Robot", "Sink"))]) == tuple(plan)
    assert _style().apply(env, plan, SIM) == tuple(plan)
    bad = _acts("grasp Kettle")  # does not run: left alone
    assert _style().apply(env, bad, SIM) == tuple(bad)


def test_style_files_round_trip_and_errors_name_the_file(tmp_path) -> None:  # noqa: ANN001
    style = _style()
    path = tmp_path / "style.json"
    style.save(path)
    assert load_style(path) == style
    assert Style.from_json(json.loads(path.read_text())) == style
    with pytest.raises(InputError, match="missing.json"):
        load_style(tmp_path / "missing.json")
    (tmp_path / "bad.json").write_text('{"opened": "many"}')
    with pytest.raises(InputError, match="bad.json"):
        load_style(tmp_path / "bad.json")


def test_learned_style_is_a_shaping_step_of_the_solver() -> None:
    clear_memo()
    env = _kitchen()
    goal = [Literal(atom("On", "Kettle", "Sink"))]
    planner = ScriptedPlanner(
        steps=(("moveto", "kettle"), ("moveto", "sink"), ("grasp", "kettle"))
        + (("keep", "kettle", "onto", "sink"),)
    )
    sol = GoalSolver(planner, SIM, PlanningConfig((LEARNED_STYLE,), False), style=_style())(
        env, goal
    )
    assert sol.verified and [str(a) for a in sol.actions][:2] == ["moveto Kettle", "grasp Kettle"]
    assert check_steps([LEARNED_STYLE]) == (LEARNED_STYLE,)
    with pytest.raises(ValueError, match="needs a style"):
        GoalSolver(planner, SIM, PlanningConfig((LEARNED_STYLE,), False))


@needs_veil
def test_the_style_of_the_fit_texts(corpus) -> None:  # noqa: ANN001
    """On VEIL-500's fit texts people walk to what they grasp nearly always, open a closed
    container before taking from it more often than not, and put a thing into the microwave
    before switching it on more often than not."""
    from envlex.evaluation.realize_eval import fit_style

    style = fit_style(corpus, 13)
    walks = dict(dict(style.walks)["grasp"])
    assert walks["arg0"] > 0.95 * sum(walks.values())
    assert style.opens and style.walk_roles("keep")[0] == "arg1"
    assert style.loads_first("Microwave")


def _appliances(*atoms) -> Environment:  # noqa: ANN002
    objs = [
        ObjectInfo("Robot"),
        ObjectInfo("Mug_1", frozenset({"IsGraspable"})),
        ObjectInfo("Kettle", frozenset({"IsGraspable"})),
        ObjectInfo("Microwave", frozenset({"IsPlaceableIn", "Openable", "Pressable"})),
        ObjectInfo("MicrowaveDoor"),
        ObjectInfo("MicrowaveButton"),
        ObjectInfo("Stove", frozenset({"Turnable"})),
        ObjectInfo("StoveKnob_1"),
        ObjectInfo("StoveFire_1", frozenset({"IsPlaceableOn"})),
    ]
    return Environment.make(objs, atoms)


def _load_style(first: bool) -> Style:
    """A style from segments that load the microwave and the stove before switching them on
    (``first``) or after."""
    load = ["moveto Mug_1", "grasp Mug_1", "moveto Microwave", "keep Mug_1 In Microwave"]
    press = ["moveto Microwave", "press MicrowaveButton"]
    put = ["moveto Kettle", "grasp Kettle", "moveto StoveFire_1", "keep Kettle On StoveFire_1"]
    turn = ["moveto Stove", "turn StoveKnob_1"]
    env = _appliances(atom("state", "Microwave", "DoorIsOpen"))
    if first:
        return learn_style([_segment(env, load + press), _segment(env, put + turn)])
    return learn_style([_segment(env, press + load), _segment(env, turn + put)])


def test_demonstrators_load_an_appliance_before_switching_it_on() -> None:
    style = _load_style(first=True)
    assert style.load_order == (("Microwave", 1, 0), ("Stove", 1, 0))
    assert style.loads_first("Microwave") and style.loads_first("Stove")
    assert not _load_style(first=False).loads_first("Microwave")
    assert not style.loads_first("Fridge")  # a kind never seen
    assert Style.from_json(style.to_json()) == style
    env = _appliances(atom("state", "Microwave", "DoorIsOpen"))
    goal = [
        Literal(atom("In", "Mug_1", "Microwave")),
        Literal(atom("state", "Microwave", "MicrowaveIsOn")),
    ]
    plan = _acts("moveto Microwave", "press MicrowaveButton", "moveto Mug_1", "grasp Mug_1")
    plan += _acts("moveto Microwave", "keep Mug_1 In Microwave")
    assert SIM.run(env, plan).env.holds(goal)
    out = [str(a) for a in style.apply(env, plan, SIM, goal)]
    assert out.index("keep Mug_1 In Microwave") < out.index("press MicrowaveButton")
    assert SIM.run(env, [Action.parse(a) for a in out]).env.holds(goal)
    # learned the other way round, the planner's order stays
    other = [str(a) for a in _load_style(first=False).apply(env, plan, SIM, goal)]
    assert other.index("press MicrowaveButton") < other.index("keep Mug_1 In Microwave")
    # the stove: the knob is turned after the kettle is on its burner
    goal = [Literal(atom("On", "Kettle", "StoveFire_1"))]
    plan = _acts("moveto Stove", "turn StoveKnob_1", "moveto Kettle", "grasp Kettle")
    plan += _acts("moveto StoveFire_1", "keep Kettle On StoveFire_1")
    out = [str(a) for a in style.apply(env, plan, SIM, goal)]
    assert out.index("keep Kettle On StoveFire_1") < out.index("turn StoveKnob_1")
    # a style that loads microwaves first and says nothing of stoves leaves the knob first
    mw = Style(load_order=(("Microwave", 3, 1),))
    out = [str(a) for a in mw.apply(env, plan, SIM, goal)]
    assert out.index("turn StoveKnob_1") < out.index("keep Kettle On StoveFire_1")
