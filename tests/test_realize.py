"""Realization from demonstrations: instantiation, realize's three outcomes, the index."""

from __future__ import annotations

import pytest
from conftest import needs_veil
from fakes import ScriptedPlanner

from envlex.errors import InputError
from envlex.planning.planners import PlanStatus
from envlex.planning.realize import (
    DemonstrationIndex,
    DemonstrationRecord,
    How,
    counterparts,
    instantiate,
    realize,
)
from envlex.planning.solve import GoalSolver, clear_memo
from envlex.world.action import Action
from envlex.world.environment import Environment, Literal, ObjectInfo, atom
from envlex.world.simulator import default_simulator

SIM = default_simulator()


def _room(*extra: ObjectInfo, atoms: tuple = ()) -> Environment:
    objs = [
        ObjectInfo("Robot"),
        ObjectInfo("Kettle", frozenset({"IsGraspable", "IsPourable"})),
        ObjectInfo("Mug_1", frozenset({"IsGraspable", "IsPourable"})),
        ObjectInfo("Sink", frozenset({"IsPlaceableOn"})),
        ObjectInfo("SinkKnob", frozenset({"IsTurnable"})),
        ObjectInfo("Table_1", frozenset({"IsPlaceableOn"})),
        *extra,
    ]
    return Environment.make(objs, atoms)


def _stove(n: int) -> list[ObjectInfo]:
    out = [ObjectInfo("Stove", frozenset({"Turnable"}))]
    for k in range(1, n + 1):
        out += [
            ObjectInfo(f"StoveFire_{k}", frozenset({"IsPlaceableOn"})),
            ObjectInfo(f"StoveKnob_{k}"),
        ]
    return out


def _tv(name: str) -> list[ObjectInfo]:
    return [ObjectInfo(name, frozenset({"Pressable"})), ObjectInfo(f"{name}PowerButton")]


def _acts(*texts: str) -> tuple[Action, ...]:
    return tuple(Action.parse(t) for t in texts)


def _lit(pred: str, *args: str, positive: bool = True) -> Literal:
    return Literal(atom(pred, *args), positive)


FILL = _acts("moveto Mug_1", "grasp Mug_1", "moveto Sink", "keep Mug_1 On Sink", "turn SinkKnob")


def test_record_knows_the_hosts_of_the_parts_it_uses() -> None:
    env = _room(*_stove(3), *_tv("Tv_1"))
    demo = _acts("moveto Stove", "turn StoveKnob_3", "press Tv_1PowerButton")
    rec = DemonstrationRecord.of("train 1#0", env, demo, {"?v0": "StoveFire_3"})
    assert dict(rec.hosts) == {"StoveKnob_3": "Stove", "Tv_1PowerButton": "Tv_1"}
    assert rec.substitution({"?v0": "StoveFire_1"}) == {"StoveFire_3": "StoveFire_1"}


def test_parts_follow_their_host_and_knobs_their_burner() -> None:
    old = _room(*_stove(3), *_tv("Tv_1"))
    new = _room(*_stove(3), *_tv("Tv_2"))
    demo = _acts(
        "moveto Kettle",
        "grasp Kettle",
        "moveto StoveFire_3",
        "keep Kettle On StoveFire_3",
        "turn StoveKnob_3",
        "press Tv_1PowerButton",
    )
    rec = DemonstrationRecord.of("train 1#0", old, demo, {})
    subst = {"Kettle": "Mug_1", "StoveFire_3": "StoveFire_1", "Tv_1": "Tv_2"}
    acts, dropped = instantiate(rec, subst, new)
    assert [str(a) for a in acts] == [
        "moveto Mug_1",
        "grasp Mug_1",
        "moveto StoveFire_1",
        "keep Mug_1 On StoveFire_1",
        "turn StoveKnob_1",
        "press Tv_2PowerButton",
    ]
    assert dropped == ()


def test_objects_without_a_counterpart_drop_their_actions() -> None:
    old = _room(ObjectInfo("Book_1", frozenset({"IsGraspable"})))
    new = _room()
    rec = DemonstrationRecord.of(
        "train 2#1", old, _acts("moveto Book_1", "grasp Book_1", "moveto Sink"), {}
    )
    assert counterparts(rec, {}, new)["Book_1"] is None
    acts, dropped = instantiate(rec, {}, new)
    assert [str(a) for a in acts] == ["moveto Sink"]
    assert [str(a) for a in dropped] == ["moveto Book_1", "grasp Book_1"]
    # a name taken by the substitution is not reused for another demonstration object
    rec2 = DemonstrationRecord.of("train 2#2", new, _acts("moveto Kettle", "moveto Mug_1"), {})
    cp = counterparts(rec2, {"Kettle": "Mug_1"}, new)
    assert cp["Kettle"] == "Mug_1" and cp["Mug_1"] is None


def _solver(planner: ScriptedPlanner) -> GoalSolver:
    clear_memo()
    return GoalSolver(planner, SIM)


def test_a_demonstration_that_reaches_the_goal_is_used_whole() -> None:
    env = _room()
    rec = DemonstrationRecord.of("train 3#0", env, FILL, {"?v0": "Mug_1"})
    goal = [_lit("On", "Kettle", "Sink"), _lit("state", "Kettle", "Water")]
    planner = ScriptedPlanner(status=PlanStatus.UNSOLVABLE)
    r = realize(env, rec, rec.substitution({"?v0": "Kettle"}), goal, _solver(planner))
    assert r.how is How.REALIZED and r.reached and planner.calls == 0
    assert [str(a) for a in r.actions][:2] == ["moveto Kettle", "grasp Kettle"]
    assert r.final.holds(goal) and r.prefix == len(r.actions)
    assert "realized from training example 3, clause 1" in r.describe()  # 1-based for people


def test_the_longest_applicable_prefix_and_the_rest_planned() -> None:
    env = _room()
    demo = _acts("moveto Mug_1", "grasp Mug_1", "keep Mug_1 On Sink")  # keep: not near the sink
    rec = DemonstrationRecord.of("train 4#1", env, demo, {"?v0": "Mug_1"})
    goal = [_lit("On", "Mug_1", "Sink")]
    planner = ScriptedPlanner(steps=(("moveto", "sink"), ("keep", "mug_1", "onto", "sink")))
    r = realize(env, rec, {"Mug_1": "Mug_1"}, goal, _solver(planner))
    assert r.how is How.PREFIX and r.prefix == 2 and r.reached
    assert [str(a) for a in r.actions] == [
        "moveto Mug_1",
        "grasp Mug_1",
        "moveto Sink",
        "keep Mug_1 On Sink",
    ]
    assert planner.calls == 1 and "2 action(s) realized" in r.describe()


def test_planned_without_a_demonstration_and_failed_when_nothing_reaches() -> None:
    env = _room()
    goal = [_lit("Grasping", "Robot", "Mug_1")]
    grasp = ScriptedPlanner(steps=(("moveto", "mug_1"), ("grasp", "mug_1")))
    ok = realize(env, None, {}, goal, _solver(grasp))
    assert ok.how is How.PLANNED and ok.reached and len(ok.actions) == 2
    rec = DemonstrationRecord.of("train 5#0", env, _acts("moveto Sink"), {})
    bad = realize(env, rec, {}, goal, _solver(ScriptedPlanner(status=PlanStatus.UNSOLVABLE)))
    assert bad.how is How.FAILED and not bad.reached and bad.actions == ()
    assert bad.instantiated == _acts("moveto Sink")
    with pytest.raises(ValueError, match="simulator"):
        realize(env, None, {}, goal, GoalSolver(ScriptedPlanner()))


def test_index_round_trips_through_json_and_rejects_malformed_files() -> None:
    env = _room(*_stove(2))
    idx = DemonstrationIndex.build(
        [
            ("train 7#1", env, _acts("moveto Stove", "turn StoveKnob_2"), {"?v0": "Stove"}),
            ("train 3#0", env, FILL, [("?v0", "Mug_1")]),
            ("train 3#0", env, _acts("wait"), {}),  # the first of an origin wins
            ("train 9#9", env, (), {}),  # nothing demonstrated: not kept
        ]
    )
    assert len(idx) == 2 and "train 9#9" not in idx
    again = DemonstrationIndex.from_json(idx.to_json())
    assert again == idx and again.get("train 3#0").actions == FILL  # type: ignore[union-attr]
    assert again.get("train 7#1").hosts == (("StoveKnob_2", "Stove"),)  # type: ignore[union-attr]
    with pytest.raises(InputError, match="train 1#0"):
        DemonstrationIndex.from_json({"train 1#0": {"actions": ["fly Mug_1"]}})
    with pytest.raises(InputError):
        DemonstrationIndex.from_json(["not", "a", "mapping"])  # type: ignore[arg-type]


@needs_veil
def test_training_demonstrations_realize_their_own_postconditions(corpus) -> None:  # noqa: ANN001
    """Replayed in its own environment, a clause's demonstration reaches its postcondition;
    a demonstration moved to another clause with the same generalized postcondition does
    too, most of the time."""
    from envlex.semantics.demonstrations import BodyIndex, demonstration_index
    from envlex.semantics.lexicon import induce_lexicon, training_instances

    examples = corpus.examples(corpus.train_ids[:40])
    insts = [i for i in training_instances(examples) if i.postcondition]
    idx = demonstration_index(insts)
    solver = _solver(ScriptedPlanner(status=PlanStatus.UNSOLVABLE))
    own = []
    for i in insts:
        rec = idx.get(i.origin)
        assert rec is not None
        own.append(
            realize(i.before, rec, {o: o for _, o in rec.anchoring}, i.postcondition, solver)
        )
    assert sum(r.how is How.REALIZED for r in own) >= 0.9 * len(insts)
    forms = BodyIndex(induce_lexicon(insts))
    moved = []
    for i in insts:
        form = forms.form_for(i.verb, i.postcondition)
        assert form is not None and form.postcondition == i.postcondition
        if form.entry.origin != i.origin:
            rec = idx.get(form.entry.origin)
            assert rec is not None
            subst = rec.substitution(dict(form.mapping))
            moved.append((i, realize(i.before, rec, subst, i.postcondition, solver)))
    assert moved and all(r.final.holds(i.postcondition) for i, r in moved if r.reached)
    assert sum(r.how is How.REALIZED for _, r in moved) >= 0.5 * len(moved)
