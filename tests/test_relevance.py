"""Relevance pruning: which objects a goal can involve, and that a plan made without the
others still reaches the goal in the full home (the real planner and simulator)."""

from __future__ import annotations

import pytest

from envlex.planning.relevance import neighbourhood, prune, sources
from envlex.world.environment import Environment, Literal, ObjectInfo, atom


def _home() -> Environment:
    def thing(name: str, *affordances: str) -> ObjectInfo:
        return ObjectInfo(name, frozenset(affordances))

    objects = [
        ObjectInfo("Robot"),
        thing("Counter_1", "IsPlaceableOn"),
        thing("Table_1", "IsPlaceableOn"),
        thing("Sink", "IsPlaceableOn"),
        thing("SinkKnob", "IsTurnable"),
        thing("Tv_1", "Pressable"),
        thing("Tv_1PowerButton"),
        thing("Tv_1Remote_1", "IsGraspable"),
        thing("Tv_1Remote_1PowerButton"),
        thing("Mug_1", "IsGraspable", "IsPourable"),
        thing("Box_1", "IsGraspable"),
        thing("IceCream_1", "IsGraspable"),
        thing("Syrup_1", "IsGraspable", "IsSqueezeable"),
        thing("Spoon_1", "IsGraspable", "IsPlacable", "IsScoopable"),
        thing("Glass_1", "IsGraspable", "IsPourable"),
        thing("Radio_1", "IsGraspable"),
        thing("IceCreamScoop"),  # the portion that ``add`` names
    ]
    on_counter = ("Mug_1", "Box_1", "IceCream_1", "Syrup_1", "Spoon_1", "Glass_1", "Radio_1")
    atoms = [atom("On", o, "Counter_1") for o in on_counter]
    atoms += [
        atom("On", "Tv_1Remote_1", "Table_1"),
        atom("state", "IceCream_1", "ScoopsLeft"),
        atom("state", "Syrup_1", "Chocolate"),
        atom("state", "Glass_1", "Water"),
        atom("state", "Radio_1", "IsOn"),
    ]
    return Environment.make(objects, atoms)


PUT = [Literal(atom("On", "Mug_1", "Table_1"))]
FILL = [Literal(atom("state", "Mug_1", "Water"))]
TV = [Literal(atom("state", "Tv_1", "IsOn"))]


def test_a_goal_without_contents_keeps_what_it_names_and_what_they_stand_on() -> None:
    """Putting the mug on the table: the mug, the table and the counter the mug stands on;
    nothing else of the home, whatever its state (the radio is on) or use (the scoop)."""
    assert neighbourhood(_home(), PUT) == {"Robot", "Mug_1", "Table_1", "Counter_1"}


def test_parts_hosts_and_held_things_are_kept() -> None:
    """Switching the TV on: its button, its remote and the remote's button (parts, closed),
    and what the remote lies on; a box the robot holds stays; a goal naming a part keeps the
    part's host (the sink of its knob)."""
    home = _home()
    tv = neighbourhood(home, TV)
    assert {"Tv_1", "Tv_1PowerButton", "Tv_1Remote_1", "Tv_1Remote_1PowerButton"} <= tv
    assert "Table_1" in tv and "Mug_1" not in tv
    held = Environment.make(
        home.objects,
        [a for a in home.atoms if a.args[0] != "Box_1"] + [atom("Grasping", "Robot", "Box_1")],
    )
    assert "Box_1" in neighbourhood(held, PUT)
    knob = neighbourhood(home, [Literal(atom("state", "SinkKnob", "TapIsOn"))])
    assert {"SinkKnob", "Sink"} <= knob  # the knob's host


def test_a_goal_about_a_content_keeps_its_sources() -> None:
    """Water for the mug: the glass of water and the sink's tap (its knob and the sink), and
    the scoop (every scooping tool); not the chocolate syrup, the ice cream or the radio."""
    home = _home()
    assert {"Glass_1", "SinkKnob", "Spoon_1"} <= sources(home, {"Water"})
    kept = neighbourhood(home, FILL)
    assert {"Mug_1", "Glass_1", "SinkKnob", "Sink", "Spoon_1", "Counter_1"} <= kept
    assert not {"Syrup_1", "IceCream_1", "Radio_1", "Box_1"} & kept
    chocolate = neighbourhood(home, [Literal(atom("state", "Mug_1", "Chocolate"))])
    assert "Syrup_1" in chocolate and "Glass_1" not in chocolate
    # ice cream: its portion, added from a tool that scooped what holds the scoops
    assert {"IceCreamScoop", "IceCream_1", "Spoon_1"} <= sources(home, {"IceCream"})


@pytest.mark.parametrize(
    "goal", [PUT, FILL, TV, [Literal(atom("state", "Mug_1", "IceCream"))]]
)
def test_the_pruned_problems_plan_reaches_the_goal_in_the_full_home(goal) -> None:
    """The real planner on the pruned problem; the plan is checked in the full home."""
    from envlex.planning.planners import make_planner
    from envlex.planning.solve import solve_goal
    from envlex.world.simulator import default_simulator

    home = _home()
    small = prune(home, goal)
    assert "Box_1" not in small.names and "Radio_1" not in small.names
    planner = make_planner("fd-grounded-ff", cache=False)
    sol = solve_goal(home, goal, planner, default_simulator(), memo=False, prune=True)
    assert sol.solved and sol.verified, sol.message
    assert "box_1" not in sol.problem.lower()  # the pruned problem's plan was kept
