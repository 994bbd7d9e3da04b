"""Readings of "get the cup, fill it with water and microwave it" and "bin the chips" in
homes the training texts did not show: the training texts' word for a kind of thing counts
when the home lacks the kind the word names best, the robot ends a clause holding what the
text is about, a new verb that names a place of the home ("bin") says where the object goes,
and "it" reads what the previous clause named before what its plan touched."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
from test_choice import _scored

from envlex.config import PROJECT_ROOT, load_config
from envlex.language.alignment import WordAlignment
from envlex.language.grounding import Grounder
from envlex.model.choice import held_described, verb_named_first
from envlex.model.envlex_parts import ABLATIONS, EnvlexParts
from envlex.model.features import N_FEATURES
from envlex.model.ranker import Reranker, SparseRanker
from envlex.pipeline import Pipeline
from envlex.semantics.search import referred_objects, verb_named
from envlex.world.envfile import read_environment_file
from envlex.world.environment import Environment, ObjectInfo, atom
from envlex.world.instruction import Clause, Description

GRASP = frozenset({"IsGraspable"})


def home() -> Environment:
    objs = [
        ObjectInfo("Robot"),
        ObjectInfo("Glass_1", GRASP),
        ObjectInfo("Glass_2", GRASP),
        ObjectInfo("InstantRamen_1", GRASP),
        ObjectInfo("BagOfChips_1", GRASP),
        ObjectInfo("Counter_1", frozenset({"IsPlaceableOn"})),
        ObjectInfo("GarbageBin_1", frozenset({"IsPlaceableIn"})),
        ObjectInfo("Microwave", frozenset({"IsPlaceableIn", "Openable"})),
        ObjectInfo("MicrowaveButton"),
    ]
    on = [atom("On", o, "Counter_1") for o in ("Glass_1", "Glass_2", "InstantRamen_1")]
    return Environment.make(objs, on)


def clause(verb: str, head: str) -> Clause:
    return Clause(verb, (Description(head, head, ()),), (), f"{verb} the {head}")


# ------------------------------------------------------------------ the word of the corpus


def test_a_kind_the_training_texts_called_by_the_word_is_no_absence() -> None:
    # "cup" names LongCup best, but the corpus's demonstrators told "cup" also took glasses
    words = WordAlignment({"cup": {"LongCup": 1.0, "Glass": 0.6, "Bowl": 0.2}})
    g = Grounder(dict(Grounder.untrained().weights), words)
    assert g.absent(Description("cup", "cup", ()), home()) is None
    bowls = Environment.make([ObjectInfo("Bowl_1", GRASP), ObjectInfo("Plate_1", GRASP)], [])
    assert g.absent(Description("cup", "cup", ()), bowls) == "LongCup"  # a bowl is not enough


# ------------------------------------------------------------------ what the robot holds


def test_forms_that_end_holding_an_unnamed_kind_go_last() -> None:
    ranked = [
        _scored("(Grasping Robot InstantRamen_1) & !(On Glass_1 Counter_1)", 1.0),
        _scored("(Grasping Robot Glass_2)", 0.8),  # another glass: ρ's guess, not the text's
        _scored("(Grasping Robot Glass_1) & !(On Glass_1 Counter_1)", 0.5),
        _scored("(Near Robot Glass_1) & (Near Robot InstantRamen_1)", 0.1),
    ]
    out = held_described(ranked, home(), {"Glass_1": "d0"})
    assert [c.form for c in out] == [ranked[i].form for i in (1, 2, 3, 0)]  # stable
    # a text about no graspable object (or none at all) leaves the order alone
    assert held_described(ranked, home(), {"Counter_1": "d0"}) == ranked
    assert held_described(ranked, home(), {}) == ranked


def test_the_reranker_applies_it_only_when_asked() -> None:
    # lexicon candidates of a verb the ranker has no indicator of keep the CRF's order
    ranked = [
        replace(_scored("(Grasping Robot InstantRamen_1)", 1.0), source="lexicon"),
        replace(_scored("(Grasping Robot Glass_1)", 0.5), source="lexicon"),
    ]
    ranker = SparseRanker(np.zeros(N_FEATURES), ("va|put|+Grasping(Robot,x)",), np.array([1.0]))
    get = clause("get", "cup")
    on = Reranker(ranker, hold_described=True)(get, None, home(), ranked, {"Glass_1": "d0"})
    off = Reranker(ranker)(get, None, home(), ranked, {"Glass_1": "d0"})
    assert on[0].form == ranked[1].form and off[0].form == ranked[0].form


# ------------------------------------------------------------------ a verb made from a noun


def test_a_verb_names_the_objects_whose_name_ends_in_it() -> None:
    env = home()
    assert verb_named("bin", env) == {"GarbageBin_1"}
    assert verb_named("microwave", env) == {"Microwave"}  # not its button
    assert verb_named("microwaved", env) == {"Microwave"}
    assert verb_named("take", env) == set() and verb_named("go", env) == set()
    dry = Environment.make([ObjectInfo("CanadaDry_1", GRASP)], [])
    assert verb_named("dry", dry) == set()  # a place only, not the ginger ale


def test_a_verb_names_the_place_whose_noun_wordnet_derives_from_it() -> None:
    """*Nuke* and *zap* share microwave.v.01 with "microwave", whose noun is the oven;
    *refrigerate* gives *refrigerator*, below which is *fridge*. *Lug* gives *luggage*, but
    the bags below it are not where one lugs a thing."""
    from envlex.language.verbs import place_words

    env = home()
    assert verb_named("nuke", env) == {"Microwave"} and verb_named("zap", env) == {"Microwave"}
    kitchen = Environment.make(
        [
            ObjectInfo("Fridge", frozenset({"IsPlaceableIn"})),
            ObjectInfo("Bag_1", frozenset({"IsPlaceableIn"})),
        ],
        [],
    )
    assert verb_named("refrigerate", kitchen) == {"Fridge"}
    assert "bag" not in place_words("lug") and verb_named("lug", kitchen) == set()
    assert place_words("put") & {"counter", "bin", "microwave", "fridge", "table"} == set()
    # "atomize", nuke's first sense, derives no place; "nuke" stays one of its own words
    assert "nuke" in place_words("nuke")


def test_the_widened_search_refers_to_the_object_the_verb_names() -> None:
    class Best:
        def best(self, d: Description, env: Environment, ctx: object = None) -> str | None:
            return "BagOfChips_1" if d.head == "chips" else None

    bin_it = clause("bin", "chips")
    assert "GarbageBin_1" in referred_objects(bin_it, None, home(), Best(), expand=True)
    assert "GarbageBin_1" not in referred_objects(bin_it, None, home(), Best())  # the paper's


def test_forms_that_put_the_object_where_the_verb_says_come_first() -> None:
    ranked = [
        _scored("(Grasping Robot BagOfChips_1)", 1.0),
        _scored("(Near Robot GarbageBin_1)", 0.6),
        _scored("(In BagOfChips_1 GarbageBin_1)", 0.3),
    ]
    described = {"BagOfChips_1": "d0"}
    out = verb_named_first(ranked, clause("bin", "chips"), home(), described)
    assert [c.form for c in out] == [ranked[i].form for i in (2, 0, 1)]
    # a verb that names nothing, or no candidate doing it: the order stays
    assert verb_named_first(ranked, clause("toss", "chips"), home(), described) == ranked
    assert verb_named_first(ranked[:2], clause("bin", "chips"), home(), described) == ranked[:2]
    ranker = SparseRanker(np.zeros(N_FEATURES), ("va|put|+Grasping(Robot,x)",), np.array([1.0]))
    bin_it = clause("bin", "chips")
    on = Reranker(ranker, verb_objects=True)(bin_it, None, home(), ranked, described)
    assert on[0].form == ranked[2].form
    # a known verb too: what it was demonstrated doing may not say where the object goes
    # (the corpus's "microwave" switches the microwave on; its keep Inside adds no In atom)
    entry = [replace(c, source="lexicon") for c in ranked]
    known = Reranker(ranker, verb_objects=True)(bin_it, None, home(), entry, described)
    assert known[0].form == ranked[2].form
    assert Reranker(ranker)(bin_it, None, home(), entry, described) == entry  # switched off


def test_the_search_of_a_known_verb_pairs_what_goes_into_the_place_it_names() -> None:
    """With ``named`` (the envlex system's search for every verb) the place the verb names is
    referred to, and its placing literal, which the demonstrations make rare and so low
    scored, is paired with every other literal before the conjunction rounds."""
    from envlex.semantics.logical_form import LogicalForm
    from envlex.semantics.search import search
    from envlex.world.environment import Literal

    class Best:
        def best(self, d: Description, env: Environment, ctx: object = None) -> str | None:
            return "Glass_1" if d.head == "glass" else None

    into = Literal(atom("In", "Glass_1", "Microwave"))
    near = Literal(atom("Near", "Robot", "Microwave"))

    def score(form: LogicalForm) -> float:  # In atoms score low, as the corpus counts them
        return -5.0 if into in form.postcondition else 1.0 / len(form.postcondition)

    heat = clause("microwave", "glass")
    assert "Microwave" in referred_objects(heat, None, home(), Best(), named=True)
    assert "Microwave" not in referred_objects(heat, None, home(), Best())

    def found(named: bool, expand: bool) -> set[frozenset[Literal]]:  # no conjunction rounds
        res = search(heat, None, home(), Best(), score, "m", beam=50, max_rounds=0,
                     named=named, expand=expand, canonical=False)  # fmt: skip
        return {f.postcondition for f in res.forms}

    named, widened = found(True, False), found(False, True)
    assert frozenset({into, near}) in named and frozenset({into}) in widened
    assert not any(into in p and len(p) > 1 for p in widened)


def test_both_are_switches_of_the_envlex_system_with_rows() -> None:
    parts = EnvlexParts.from_config({"hold_described": False, "verb_objects": False})
    assert not parts.hold_described and not parts.verb_objects
    assert EnvlexParts().hold_described and EnvlexParts().verb_objects
    assert ABLATIONS["envlex-hold"] == "hold_described"
    assert ABLATIONS["envlex-verb-objects"] == "verb_objects"


def test_bin_the_chips_in_the_demo_home(demo_model_file: Path) -> None:
    # "bin" is a verb the demo set never uses; the home's garbage bin is the place it names
    env = read_environment_file(PROJECT_ROOT / "data" / "demo" / "env-home.json")
    rep = Pipeline.from_config(model=demo_model_file).run("bin the chips", env)
    (done,) = rep.clauses
    assert atom("In", "BagOfChips_1", "GarbageBin_1") in rep.final.atoms, done.trace.plan
    off = dict(load_config())
    off["envlex"] = {**off.get("envlex", {}), "verb_objects": False}
    rep = Pipeline.from_config(off, model=demo_model_file).run("bin the chips", env)
    assert atom("In", "BagOfChips_1", "GarbageBin_1") not in rep.final.atoms


def test_the_envlex_system_reads_anaphora_by_mention(demo_model_file: Path) -> None:
    # "fill it with water" ends turning the tap's knob; "microwave it" still means the cup
    assert EnvlexParts().anaphora_mentions and ABLATIONS["envlex-anaphora"] == "anaphora_mentions"
    assert Pipeline.from_config(model=demo_model_file).system().config.mention_recency
    off = dict(load_config())
    off["envlex"] = {**off.get("envlex", {}), "anaphora_mentions": False}
    assert not Pipeline.from_config(off, model=demo_model_file).system().config.mention_recency
    paper = dict(load_config())
    paper["run"] = {**paper.get("run", {}), "system": "paper"}
    assert not Pipeline.from_config(paper, model=demo_model_file).system().config.mention_recency
