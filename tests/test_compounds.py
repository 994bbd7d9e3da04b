"""Two descriptions joined by "of" that one object is named by are that one object's: "the bag
of chips" is the bag of chips, not the garbage bag and the chips."""

from __future__ import annotations

from pathlib import Path

from envlex.config import load_config
from envlex.language.compounds import compound_descriptions
from envlex.language.parse import parse
from envlex.model.envlex_parts import ABLATIONS, EnvlexParts
from envlex.pipeline import Pipeline
from envlex.world.environment import Environment, ObjectInfo, atom
from envlex.world.instruction import Clause, Description, Relation

LIVING = Environment.make(
    [ObjectInfo(n) for n in ("BagOfChips_1", "GarbageBag_1", "GarbageBin_1", "CoffeeTable_1")],
    [],
)
KITCHEN = Environment.make(
    [ObjectInfo(n) for n in ("Fridge_1", "FridgeLeftDoor", "Glass_1", "Sink", "IceCream_1")], []
)


def one(text: str) -> Clause:
    (clause,) = parse(text)
    return clause


def test_the_bag_of_chips_is_one_description() -> None:
    merged = compound_descriptions(one("take the bag of chips"), LIVING)
    assert merged.descriptions == (Description("bag of chips", "chips", ("bag",)),)
    assert merged.relations == ()


def test_the_relations_follow_the_merged_description() -> None:
    merged = compound_descriptions(one("throw the bag of chips in the garbage bin"), LIVING)
    assert [d.text for d in merged.descriptions] == ["bag of chips", "garbage bin"]
    assert merged.relations == (Relation(0, 1, "in"),)


def test_only_when_one_object_is_named_by_both_words() -> None:
    # no object is named by glass and water, or by cup and fridge; a home without the bag of
    # chips keeps the two descriptions
    for text, env in [
        ("pour a glass of water", KITCHEN),
        ("take the cup out of the fridge", KITCHEN),
        ("take the bag of chips", Environment.make([ObjectInfo("GarbageBag_1")], [])),
    ]:
        clause = one(text)
        assert compound_descriptions(clause, env) == clause, text
    door = compound_descriptions(one("open the door of the fridge"), KITCHEN)
    assert door.descriptions == (Description("door of fridge", "door", ("fridge",)),)


def test_a_relation_to_no_description_is_left_alone() -> None:
    clause = Clause("take", (Description("bag", "bag"),), (Relation(0, 3, "of"),), "take bag")
    assert compound_descriptions(clause, LIVING) == clause


def test_words_a_parse_split_keep_their_order() -> None:
    # the corpus's parse splits "ice cream" into two descriptions joined by "of"
    clause = Clause(
        "take",
        (Description("ice", "ice"), Description("cream", "cream"), Description("fridge", "fridge")),
        (Relation(0, 1, "of"), Relation(1, 2, "of")),
        "take ice cream out of the fridge",
    )
    scoop = Environment.make([ObjectInfo("IceCreamScoop_1"), *KITCHEN.objects], [])
    merged = compound_descriptions(clause, scoop)
    # the head is the word the object's name ends in: the ice cream's, not the scoop's
    assert merged.descriptions[0] == Description("ice cream", "cream", ("ice",))
    assert [d.text for d in merged.descriptions] == ["ice cream", "fridge"]
    assert merged.relations == (Relation(0, 1, "of"),)


def test_the_envlex_system_takes_the_bag_of_chips(demo_model_file: Path) -> None:
    assert ABLATIONS["envlex-compounds"] == "compounds"
    assert EnvlexParts().compounds  # on by default
    grab, place = frozenset({"IsGraspable"}), frozenset({"IsPlaceableOn", "IsPlaceableIn"})
    home = Environment.make(
        [
            ObjectInfo("Robot"),
            ObjectInfo("BagOfChips_1", grab),
            ObjectInfo("GarbageBag_1", grab),
            ObjectInfo("GarbageBin_1", place),
            ObjectInfo("CoffeeTable_1", place),
        ],
        [atom("On", "BagOfChips_1", "CoffeeTable_1"), atom("On", "GarbageBag_1", "CoffeeTable_1")],
    )
    config = dict(load_config())
    config["envlex"] = {**config.get("envlex", {}), "compounds": True}
    rep = Pipeline.from_config(config, model=demo_model_file).run(
        "throw the bag of chips in the garbage bin", home
    )
    (clause,) = rep.clauses
    assert [d.text for d in clause.clause.descriptions] == ["bag of chips", "garbage bin"]
    touched = {x for a in rep.actions for x in a.args}
    assert "BagOfChips_1" in touched and "GarbageBag_1" not in touched
    config["envlex"] = {**config["envlex"], "compounds": False}
    rep = Pipeline.from_config(config, model=demo_model_file).run(
        "throw the bag of chips in the garbage bin", home
    )
    assert [d.text for d in rep.clauses[0].clause.descriptions] == ["bag", "chips", "garbage bin"]
