"""A new verb read as a known WordNet synonym (semantics/synonyms.py, ``[envlex] synonyms``)."""

from __future__ import annotations

import pytest
from test_inference import FakePlanner, comps, kitchen, text, weights

from envlex.errors import InputError
from envlex.model.components import InferenceConfig
from envlex.model.envlex_parts import EnvlexParts
from envlex.model.envlex_system import Reading
from envlex.model.features import FeatureStats
from envlex.model.systems import ModelSystem
from envlex.pipeline.core import carry_out
from envlex.semantics.lexicon import Lexicon
from envlex.semantics.logical_form import LexicalEntry, parse_postcondition
from envlex.semantics.synonyms import SynonymReading, read_as
from envlex.world.instruction import Clause, Description


def lexicon(**verbs: int) -> Lexicon:
    """A lexicon in which each verb has one entry seen ``count`` times."""
    lex = Lexicon()
    post = parse_postcondition("(On Cup_1 Table_1)")
    for verb, count in verbs.items():
        lex.add(LexicalEntry.from_postcondition(verb, post), count)
    return lex


def clause(verb: str, sentence: str = "") -> Clause:
    return Clause(verb, (Description.from_text("cup"),), sentence=sentence or f"{verb} the cup")


def test_a_new_verb_is_read_as_a_known_verb_of_one_of_its_main_synsets() -> None:
    reading = SynonymReading(lexicon(microwave=2, put=5, grab=4, take=6, use=3))
    env = kitchen()
    # microwave.v.01 holds "nuke"; put.v.01 holds "lay" and "position"
    assert reading(clause("nuke"), env).verb == "microwave"
    assert reading(clause("lay"), env).verb == "put"
    assert reading(clause("position"), env).verb == "put"
    # a verb with entries of its own is read as written
    assert reading(clause("put"), env) == clause("put")
    # a relative that is no synonym ("snatch" and "grab" are sisters under seize.v.01), and
    # a synonym through senses the household seldom means ("take" / "use": 0.61), are not
    assert reading(clause("snatch"), env) == clause("snatch")
    assert SynonymReading(lexicon(use=3))(clause("take"), env) == clause("take")
    assert SynonymReading(lexicon(use=3), min_score=0.6)(clause("take"), env).verb == "use"
    # a close hypernym is no synonym: "chuck" is a kind of throwing (0.8), not "throw"
    assert SynonymReading(lexicon(throw=3))(clause("chuck"), env) == clause("chuck")
    # only the verb changes
    got = reading(clause("nuke"), env)
    assert got.descriptions == clause("nuke").descriptions and got.sentence == "nuke the cup"


def test_the_threshold_and_the_verbs_that_count() -> None:
    env = kitchen()
    assert SynonymReading(lexicon(microwave=2), 0.75)(clause("nuke"), env).verb == "nuke"  # 0.72
    assert SynonymReading(lexicon(put=2), 0.75)(clause("lay"), env).verb == "put"  # 1.0
    # a verb seen once in training is as often a parse error as a verb: never a reading
    assert SynonymReading(lexicon(microwave=1))(clause("nuke"), env).verb == "nuke"
    # a verb that gains entries (the search's, across texts) is read as itself from then on
    lex = lexicon(microwave=2)
    reading = SynonymReading(lex)
    lex.add(LexicalEntry.from_postcondition("nuke", parse_postcondition("(On Cup_1 Sink_1)")))
    assert reading(clause("nuke"), env).verb == "nuke"


def test_a_particle_verb_keeps_its_particle() -> None:
    """In "switch on the tv", "switch on" is WordNet's ``switch_on``, a synonym of ``turn_on``."""
    tv = Clause("switch", (Description.from_text("tv"),), sentence="switch on the tv")
    read = SynonymReading(lexicon(turn=3))(tv, kitchen())
    assert (read.verb, read.particles) == ("turn", ("on",))


def test_how_it_was_read_for_people() -> None:
    assert read_as(clause("nuke"), clause("microwave")) == (
        "verb 'nuke' read as its WordNet synonym 'microwave'"
    )
    assert read_as(clause("put"), clause("put")) == ""


def test_the_switch_and_its_threshold_are_configuration() -> None:
    assert not EnvlexParts().synonyms and EnvlexParts().synonym_min == 0.7  # off: docs/model.md
    assert EnvlexParts.from_config({"synonym_min": 0.9}).synonym_min == 0.9
    for bad in (0, -1.0, True, "0.7"):
        with pytest.raises(InputError, match="synonym_min"):
            EnvlexParts.from_config({"synonym_min": bad})
    with pytest.raises(InputError, match="true or false"):
        EnvlexParts.from_config({"synonyms": "yes"})


def test_the_system_carries_out_the_synonym_and_the_report_says_so() -> None:
    """Read "lay the cup on the table" with a lexicon that knows only "put": its entry
    is chosen, the report shows the clause as read and says how its verb was read."""
    planner = FakePlanner()
    lex = lexicon(put=3)
    system = ModelSystem(
        "envlex",
        lex,
        FeatureStats(),
        weights(obj_precision=1.0),
        comps(planner),
        InferenceConfig(use_search=False, grow=False),
        rewrite=Reading(compounds=True, synonyms=SynonymReading(lex)),
    )
    lay = Clause(
        "lay",
        (Description.from_text("cup"), Description.from_text("table")),
        sentence="lay the cup on the table",
    )
    pred = system.predict(text([lay], kitchen()))
    assert [c.verb for c in pred.read] == ["put"]
    assert pred.trace[0].source == "lexicon"
    assert pred.trace[0].postcondition == "(On Cup_1 Table_1)"
    report = carry_out("lay the cup on the table", kitchen(), [lay], system, planner.sim)
    (clause_report,) = report.clauses
    assert clause_report.clause.verb == "put"
    assert clause_report.origin_text.endswith("; verb 'lay' read as its WordNet synonym 'put'")
