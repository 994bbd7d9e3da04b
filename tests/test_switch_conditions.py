"""Switches and doors: what "the stove is on" means is read off the wiring, and an order to
bring about what holds already ("turn off the tv" with the tv off) asks for nothing."""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import needs_veil

from envlex.config import PROJECT_ROOT
from envlex.language.conditions import default_condition_holds, implied_condition, skip_reason
from envlex.language.parse import parse
from envlex.pipeline import Pipeline
from envlex.world.envfile import read_environment_file
from envlex.world.environment import Environment, ObjectInfo, atom
from envlex.world.switches import switches_of
from envlex.world.veil import Corpus

FLAT = PROJECT_ROOT / "data" / "demo" / "env-flat.json"


def kitchen(*states: tuple[str, str]) -> Environment:
    objs = [
        ObjectInfo("Stove", frozenset({"Turnable"})),
        ObjectInfo("StoveKnob_1"),
        ObjectInfo("StoveFire_1", frozenset({"IsPlaceableOn"})),
        ObjectInfo("Fridge", frozenset({"IsPlaceableIn", "Openable"})),
        ObjectInfo("FridgeLeftDoor"),
        ObjectInfo("FridgeRightDoor"),
        ObjectInfo("Microwave", frozenset({"IsPlaceableIn", "Openable"})),
        ObjectInfo("MicrowaveDoor"),
    ]
    return Environment.make(objs, [atom("state", o, s) for o, s in states])


def holds(text: str, env: Environment) -> bool | None:
    """Whether the *unless* condition read from ``text`` holds in ``env``."""
    (clause,) = parse(text, defer=True)
    (guard,) = clause.guards
    return default_condition_holds(guard, env)


def test_the_wiring_says_which_controls_an_object_has() -> None:
    wiring = switches_of(kitchen())
    assert {(s.kind, s.part, s.state) for s in wiring["Stove"]} == {
        ("knob", "StoveKnob_1", "StoveFire1")
    }
    assert {s.state for s in wiring["Fridge"]} == {"LeftDoorIsOpen", "RightDoorIsOpen"}
    assert [s.state for s in wiring["FridgeLeftDoor"]] == ["LeftDoorIsOpen"]
    assert [s.part for s in wiring["StoveFire_1"]] == ["StoveKnob_1"]  # the knob lights it
    assert "Mug" not in wiring


def test_a_stove_is_on_when_a_burner_is_lit() -> None:
    # the stove has no IsOn state: its knob lights a burner, and that is what "on" means
    assert holds("turn on the stove", kitchen()) is False
    assert holds("turn on the stove", kitchen(("Stove", "StoveFire1"))) is True
    assert holds("turn off the stove", kitchen()) is True
    assert holds("turn the stove off", kitchen(("Stove", "StoveFire1"))) is False
    assert holds("turn off the fire", kitchen(("Stove", "StoveFire1"))) is False
    assert holds("turn off the fire", kitchen()) is True


def test_a_door_is_the_door_its_words_name() -> None:
    micro_open = kitchen(("Microwave", "DoorIsOpen"))
    fridge_open = kitchen(("Fridge", "LeftDoorIsOpen"))
    assert holds("close the fridge door", micro_open) is True  # the microwave's is no matter
    assert holds("close the fridge door", fridge_open) is False
    assert holds("open the fridge", fridge_open) is True
    assert holds("shut the microwave", micro_open) is False


@pytest.mark.parametrize(
    "text",
    [
        "turn it off",  # an anaphor: what it is is known only when the clause is reached
        "switch on the light in the kitchen",
        "turn on the stove and the tv",
    ],
)
def test_only_a_plain_description_gets_an_implied_condition(text: str) -> None:
    verb, *words = text.split()
    assert implied_condition(verb, words) is None


def test_a_frame_with_its_own_condition_gets_no_implied_one() -> None:
    (clause,) = parse("open the fridge if it is closed", defer=True)
    assert [g.text for g in clause.guards] == ["it is closed"]


def test_an_order_for_what_holds_already_is_skipped() -> None:
    (clause,) = parse("Turn off the TV", defer=True)
    (guard,) = clause.guards
    assert (guard.kind, guard.text, clause.opens) == ("unless", "the tv is off", 1)
    env = read_environment_file(FLAT)  # the tv is off
    on = env.apply(added=[atom("state", "Tv_1", "IsOn")])
    assert skip_reason(clause, env)[0] == '"the tv is off" holds already when it is reached'
    assert skip_reason(clause, on)[0] == ""
    assert [c.verb for c in parse("Turn off the TV", env)] == []
    assert [c.verb for c in parse("Turn off the TV", on)] == ["turn"]


def test_the_pipeline_skips_only_what_holds_when_it_is_reached(demo_model_file: Path) -> None:
    from envlex.pipeline.report import format_report

    pipe = Pipeline.from_config(model=demo_model_file)
    env = read_environment_file(FLAT)
    rep = pipe.run("Turn on the TV, then turn the TV off, then turn off the TV", env)
    first, second, third = rep.clauses
    assert not first.skipped and first.grounded
    assert not second.skipped  # the first clause turned it on: now there is work
    assert third.skipped and not third.trace.plan
    assert not any(a.pred == "state" and a.args[1] == "IsOn" for a in rep.final.atoms)
    assert 'skipped: "the tv is off" holds already when it is reached' in format_report(rep)


def test_only_a_control_of_the_object_can_switch_it() -> None:
    from envlex.semantics.plausibility import literal_plausible
    from envlex.world.environment import Literal

    env = read_environment_file(FLAT)

    def plausible(obj: str, state: str, positive: bool = True) -> bool:
        return literal_plausible(Literal(atom("state", obj, state), positive), env)

    assert plausible("Tv_1", "IsOn") and plausible("SinkKnob", "TapIsOn")
    assert plausible("Fridge", "LeftDoorIsOpen") and plausible("Stove", "StoveFire1")
    # no knob, button or door sets these: no plan can reach them
    assert not plausible("Pillow_1", "TapIsOn") and not plausible("FridgeRightDoor", "TapIsOn")
    assert not plausible("Stove", "StoveFire2")  # the flat's stove has one burner
    assert plausible("Pillow_1", "TapIsOn", positive=False)  # true already, and harmless


@needs_veil
def test_every_recorded_switch_is_one_the_wiring_allows(corpus: Corpus) -> None:
    # every state a knob, button or door set in the corpus's demonstrations (all 469 texts:
    # this checks the physics, it tunes nothing) passes the plausibility check
    from envlex.semantics.plausibility import literal_plausible
    from envlex.world.environment import Literal
    from envlex.world.naming import is_switch_state

    seen = 0
    for i in corpus.all_ids:
        envs = corpus[i].demo.environments
        for before, after in zip(envs, envs[1:], strict=False):
            for a in after.atoms - before.atoms:
                if a.pred == "state" and is_switch_state(a.args[1]):
                    seen += 1
                    assert literal_plausible(Literal(a), before), (i, a)
    assert seen > 500
