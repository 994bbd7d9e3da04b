"""Lexicon induction (Section 6) on hand-made demonstrations, plus one corpus-backed check."""

from __future__ import annotations

import json
import time

import pytest

from envlex.errors import InputError
from envlex.semantics.lexicon import (
    Lexicon,
    induce_lexicon,
    instance_environments,
    state_catalog,
    training_instances,
    verb_key,
)
from envlex.semantics.logical_form import LexicalEntry, parse_postcondition
from envlex.semantics.plausibility import physically_plausible
from envlex.world.action import Action
from envlex.world.environment import Environment, ObjectInfo, atom
from envlex.world.instruction import Clause, Description
from envlex.world.veil import CorpusClause, Demonstration, Example, tuning_split

OBJECTS = (
    ObjectInfo("Robot"),
    ObjectInfo("Cup_1", frozenset({"IsGraspable"})),
    ObjectInfo("Mug_1", frozenset({"IsGraspable"})),
    ObjectInfo("Table_1", frozenset({"IsPlaceableOn"})),
    ObjectInfo("Sink_1", frozenset({"IsPlaceableOn"})),
    ObjectInfo("Tv_1", frozenset({"Pressable"})),
)


def _env(*atoms):
    return Environment.make(OBJECTS, atoms)


def _demo_example(example_id: int = 7, cup: str = "Cup_1") -> Example:
    """Put the cup in the sink (steps 0-3), an unaligned clause, then a wait (no change)."""
    other = "Mug_1" if cup == "Cup_1" else "Cup_1"
    e0 = _env(atom("On", cup, "Table_1"), atom("On", other, "Table_1"))
    e1 = e0.apply([atom("Near", "Robot", cup)])
    e2 = e1.apply([atom("Grasping", "Robot", cup)], [atom("On", cup, "Table_1")])
    e3 = e2.apply([atom("Near", "Robot", "Sink_1")])
    e4 = e3.apply([atom("On", cup, "Sink_1")], [atom("Grasping", "Robot", cup)])
    e5 = e4  # "wait" changes nothing
    actions = tuple(
        Action.parse(a)
        for a in (f"moveto {cup}", f"grasp {cup}", "moveto Sink_1", f"keep {cup} On Sink_1", "wait")
    )
    demo = Demonstration(OBJECTS, (e0, e1, e2, e3, e4, e5), actions)
    put = Clause("puts", (Description.from_text("cup"), Description.from_text("sink")))
    clauses = (
        CorpusClause(put, 0, 3),
        CorpusClause(Clause("look", (Description.from_text("tv"),)), 4, 3),  # unaligned
        CorpusClause(Clause("wait"), 4, 4),
    )
    return Example(example_id, "put the cup in the sink, look at the tv, wait", clauses, demo)


def test_verb_key_lemmatizes():
    assert verb_key("Puts") == "put"
    assert verb_key("taking") == "take"
    assert verb_key("put") == "put"


def test_training_instances_keep_aligned_clauses_only():
    insts = training_instances([_demo_example()])
    assert [(i.example_id, i.clause_index) for i in insts] == [(7, 0), (7, 2)]
    put, wait = insts
    assert put.verb == "put"
    assert len(put.actions) == 4
    assert put.postcondition == parse_postcondition(
        "(On Cup_1 Sink_1) & (Near Robot Cup_1) & (Near Robot Sink_1) & !(On Cup_1 Table_1)"
    )
    assert wait.postcondition == frozenset()


def test_induction_from_demonstration():
    lex = induce_lexicon(training_instances([_demo_example()]))
    assert len(lex) == 1  # the no-op "wait" gives no entry
    assert lex.verbs() == {"put"}
    (entry,) = lex.entries("putting")
    assert entry.source == "train" and entry.origin == "train 7#0"
    assert len(entry.variables) == 3
    assert sorted(o for _, o in entry.anchoring) == ["Cup_1", "Sink_1", "Table_1"]
    # The body mentions no object, only variables and the robot.
    body_args = {x for lit in entry.body for x in lit.atom.args}
    assert body_args <= {"Robot", *entry.variables}
    # Grounding with the anchoring gives back the demonstrated change.
    assert entry.ground(entry.anchor) == training_instances([_demo_example()])[0].postcondition


def test_identical_entries_merge_and_anchoring_distinguishes():
    lex = induce_lexicon(
        training_instances([_demo_example(1), _demo_example(2), _demo_example(3, cup="Mug_1")])
    )
    entries = lex.entries("put")
    assert len(entries) == 2
    assert [lex.count(e) for e in entries] == [2, 1]
    assert entries[0].body == entries[1].body  # same structure over other objects
    assert entries[0].anchor != entries[1].anchor
    assert lex.verb_count("put") == 3


def _entry(verb: str, text: str, *anch: tuple[str, str]) -> LexicalEntry:
    return LexicalEntry(verb, parse_postcondition(text), tuple(sorted(anch)))


def test_lexicon_order_is_deterministic_and_copy_independent():
    a = _entry("open", "(state ?v0 DoorIsOpen)", ("?v0", "Fridge"))
    b = _entry("open", "(state ?v0 IsOpen)", ("?v0", "Bag_1"))
    c = _entry("open", "(Near Robot ?v0)", ("?v0", "Fridge"))
    one, two = Lexicon(), Lexicon()
    for e in (a, b, c):
        one.add(e)
    for e in (c, b, a):
        two.add(e)
    one.add(b)
    two.add(b)
    assert one.entries("open") == two.entries("open")
    assert one.entries("open")[0] == b
    copy = one.copy()
    copy.add(_entry("close", "!(state ?v0 DoorIsOpen)", ("?v0", "Fridge")))
    assert "close" in copy.verbs() and "close" not in one.verbs()
    assert len(one) == 3 and len(copy) == 4


def test_lexicon_json_round_trip():
    lex = induce_lexicon(
        training_instances([_demo_example(1), _demo_example(2), _demo_example(3, cup="Mug_1")])
    )
    lex.add(LexicalEntry("boil", parse_postcondition("(state ?v0 StoveFire1)"), (), "search"))
    data = json.loads(json.dumps(lex.to_json()))
    back = Lexicon.from_json(data)
    assert list(back) == list(lex)
    assert [back.count(e) for e in back] == [lex.count(e) for e in lex]
    assert [e.source for e in back] == [e.source for e in lex]
    assert back.to_json() == data


def test_lexicon_from_json_rejects_malformed():
    with pytest.raises(InputError, match="entry 0"):
        Lexicon.from_json([{"verb": "put", "body": "(On ?v0"}])
    with pytest.raises(InputError):
        Lexicon.from_json([{"body": "(On ?v0 ?v1)"}])


def test_state_catalog_from_environments():
    env = _env(atom("state", "Tv_1", "IsOn"))
    table = state_catalog([env], base={"Tv": ["Channel1"]})
    assert table == {"Tv": frozenset({"IsOn", "Channel1"})}


def test_induction_on_the_corpus(corpus, capsys):
    fit, _ = tuning_split(corpus.train_ids, 13)
    start = time.perf_counter()
    insts = training_instances(corpus.examples(fit))
    lex = induce_lexicon(insts)
    secs = time.perf_counter() - start
    nonempty = [i for i in insts if i.postcondition]
    assert 0 < len(lex) <= len(nonempty)
    assert sum(lex.count(e) for e in lex) == len(nonempty)
    assert lex.verbs() == {i.verb for i in nonempty}
    # Every entry grounds back to some demonstrated change, and the plausibility filters
    # accept every demonstrated change in its own environment.
    posts = {i.postcondition for i in nonempty}
    assert all(e.ground(e.anchor) in posts for e in lex)
    states = state_catalog(instance_environments(insts))
    rejected = [
        i.origin for i in nonempty if not physically_plausible(i.postcondition, i.before, states)
    ]
    assert rejected == []
    with capsys.disabled():
        print(
            f"\n[lexicon] fit split: {len(fit)} texts, {len(insts)} aligned clauses "
            f"({len(insts) - len(nonempty)} no-op), {len(lex)} entries, {len(lex.verbs())} verbs, "
            f"{secs:.1f}s"
        )
