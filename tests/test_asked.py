"""The asked-for family ``rq`` of the sparse ranker (``[model] ranker_asks``): whether a
candidate does what the clause's on/in words ask of the objects they link, and whether it
touches each described object at all."""

from __future__ import annotations

from test_inference import kitchen, lf

from envlex.model.indicators import indicators, rank_context
from envlex.world.environment import Environment, ObjectInfo, atom
from envlex.world.instruction import Clause, Description, Relation


def _put(word: str, what: str = "cup", where: str = "table") -> Clause:
    return Clause(
        "put", (Description(what, what), Description(where, where)), (Relation(0, 1, word),)
    )


def _rq(ctx, post: str) -> list[str]:  # noqa: ANN001
    return sorted(n for n in indicators(ctx, lf(post), "lexicon") if n.startswith("rq|"))


def test_an_on_word_asks_for_the_left_object_on_the_right_one() -> None:
    env = kitchen()  # the cup stands on the sink
    ctx = rank_context(_put("on"), None, env.atoms, {"Cup_1": "d0", "Table_1": "d1"})
    # done, and both described objects named
    assert _rq(ctx, "(On Cup_1 Table_1)") == ["rq|On|1", "rq|cover|1", "rq|cover|1"]
    # only walking to the table: not done, and the cup left alone
    assert _rq(ctx, "(Near Robot Table_1)") == ["rq|On|0", "rq|cover|0", "rq|cover|1"]
    # the cup put elsewhere: not done (the word names the table)
    assert _rq(ctx, "(On Cup_1 Mug_1)") == ["rq|On|0", "rq|cover|0", "rq|cover|1"]
    # "in" asks for In, not On
    into = rank_context(_put("in"), None, env.atoms, {"Cup_1": "d0", "Table_1": "d1"})
    assert _rq(into, "(On Cup_1 Table_1)") == ["rq|In|0", "rq|cover|1", "rq|cover|1"]
    assert _rq(into, "(In Cup_1 Table_1)") == ["rq|In|1", "rq|cover|1", "rq|cover|1"]


def test_a_part_of_the_named_place_counts_and_a_literal_that_holds_asks_nothing() -> None:
    objs = [
        ObjectInfo("Robot"),
        ObjectInfo("Kettle", frozenset({"IsGraspable"})),
        ObjectInfo("Stove", frozenset()),
        ObjectInfo("StoveFire_3", frozenset({"IsPlaceableOn"})),
        ObjectInfo("Sink", frozenset({"IsPlaceableOn"})),
    ]
    env = Environment.make(objs, [atom("On", "Kettle", "Sink")])
    ctx = rank_context(_put("on", "pot", "stove"), None, env.atoms, {"Kettle": "d0", "Stove": "d1"})
    # a burner of the stove is the stove's place; it also names the stove (its host)
    assert _rq(ctx, "(On Kettle StoveFire_3)") == ["rq|On|1", "rq|cover|1", "rq|cover|1"]
    assert _rq(ctx, "(On Kettle Sink)") == ["rq|On|0", "rq|cover|0", "rq|cover|1"]
    # neither the pot nor the stove: a form about something else altogether
    assert _rq(ctx, "(Near Robot Sink)") == ["rq|On|0", "rq|cover|0", "rq|cover|0", "rq|none"]
    # "put the pot on the sink" when it is there already: the word asks for nothing new
    there = rank_context(_put("on", "pot", "sink"), None, env.atoms, {"Kettle": "d0", "Sink": "d1"})
    assert _rq(there, "(Near Robot Sink)") == ["rq|cover|0", "rq|cover|1"]


def test_no_indicator_without_described_objects_or_when_skipped() -> None:
    env = kitchen()
    bare = rank_context(_put("on"), None, env.atoms)  # nothing grounded
    assert _rq(bare, "(On Cup_1 Table_1)") == []
    to = rank_context(_put("to"), None, env.atoms, {"Cup_1": "d0", "Table_1": "d1"})
    assert _rq(to, "(Near Robot Table_1)") == ["rq|cover|0", "rq|cover|1"]  # "to" asks no literal
    ctx = rank_context(_put("on"), None, env.atoms, {"Cup_1": "d0", "Table_1": "d1"})
    form = lf("(On Cup_1 Table_1)")
    assert not any(n.startswith("rq|") for n in indicators(ctx, form, "search", frozenset({"rq"})))


def test_the_switch_reaches_the_main_rankers_fit_only() -> None:
    from envlex.model.ranker_train import ranker_options
    from envlex.model.train import TrainConfig

    assert "rq" not in ranker_options(TrainConfig())["families"].main
    on = ranker_options(TrainConfig.from_config({"ranker_asks": True}))["families"]
    assert "rq" in on.main
    # the unseen-verb ranker's fits never ask for it: it has no switch there
    assert "rq" not in on.unseen and "rq" in on.dropped(unseen=True)
