"""Logical forms: generalization, grounding, parsing, structural equality."""

from __future__ import annotations

import pytest

from envlex.semantics.logical_form import (
    LexicalEntry,
    LogicalForm,
    changed_postcondition,
    format_postcondition,
    parse_postcondition,
    shared_literal,
)
from envlex.world.environment import atom


def test_parse_and_format_round_trip() -> None:
    text = "(On Kettle StoveFire_2) & !(Grasping Robot Kettle)"
    post = parse_postcondition(text)
    assert format_postcondition(post) == text
    assert parse_postcondition("true") == frozenset()
    with pytest.raises(ValueError):
        parse_postcondition("(On Kettle & Sink")


def test_equal_parsed_literals_are_one_object() -> None:
    # the feature memos rely on it: equal keys found by identity, without __eq__
    a = parse_postcondition("(On Kettle Sink) & !(state Kettle IsOn)")
    b = parse_postcondition("!(state Kettle IsOn) & (On Kettle Sink)")
    assert a == b
    assert all(any(x is y for y in b) for x in a)
    assert shared_literal("On", ("Kettle", "Sink")) in a


def test_same_structure_over_other_objects_gives_the_same_body() -> None:
    a = parse_postcondition(
        "(On Kettle StoveFire_2) & (state StoveFire_2 IsOn) & !(Grasping Robot Kettle)"
    )
    b = parse_postcondition("(On Pot_3 Burner_1) & (state Burner_1 IsOn) & !(Grasping Robot Pot_3)")
    ea = LexicalEntry.from_postcondition("place", a)
    eb = LexicalEntry.from_postcondition("place", b)
    assert ea.body == eb.body
    assert ea != eb  # anchored to different objects
    assert LexicalEntry.from_postcondition(
        "place", a, anchored=False
    ) == LexicalEntry.from_postcondition(
        "place", b, anchored=False, source="search"
    )  # source does not take part in equality


def test_grounding_a_logical_form() -> None:
    post = parse_postcondition("(On Kettle Sink) & !(Grasping Robot Kettle)")
    entry = LexicalEntry.from_postcondition("put", post)
    assert entry.variables == ("?v0", "?v1")
    lf = LogicalForm.of(entry, entry.anchor)
    assert lf.postcondition == post
    other = LogicalForm.of(
        entry, {v: {"Kettle": "Cup_1", "Sink": "Table_1"}[o] for v, o in entry.anchoring}
    )
    assert other.postcondition == parse_postcondition(
        "(On Cup_1 Table_1) & !(Grasping Robot Cup_1)"
    )
    with pytest.raises(ValueError, match="unmapped"):
        entry.ground({})


def test_changed_postcondition() -> None:
    before = frozenset({atom("On", "Cup", "Table")})
    after = frozenset({atom("Grasping", "Robot", "Cup")})
    assert format_postcondition(changed_postcondition(before, after)) == (
        "(Grasping Robot Cup) & !(On Cup Table)"
    )
