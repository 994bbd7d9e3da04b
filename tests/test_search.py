"""Environment-driven search (Section 7) on small hand-made environments."""

from __future__ import annotations

import numpy as np
from fakes import NameGrounder

from envlex.semantics.logical_form import LogicalForm, parse_postcondition
from envlex.semantics.search import (
    PLURAL_LIMIT,
    candidate_literals,
    canonical_form,
    expand_objects,
    plural,
    referred_objects,
    search,
)
from envlex.world.environment import Environment, ObjectInfo, atom, category_of
from envlex.world.instruction import Clause, Description

G, ON = frozenset({"IsGraspable"}), frozenset({"IsPlaceableOn"})


ENV = Environment.make(
    [
        ObjectInfo("Robot"),
        ObjectInfo("Kettle_1", G | {"IsPourable"}),
        ObjectInfo("Mug_1", G),
        ObjectInfo("Stove", ON | {"Turnable"}),
        # its knobs light its burners: StoveFire1/2 are states only they set
        ObjectInfo("StoveKnob_1"),
        ObjectInfo("StoveKnob_2"),
        ObjectInfo("StoveFire_1"),
        ObjectInfo("StoveFire_2"),
        ObjectInfo("Counter_1", ON),
        ObjectInfo("Tv_1", frozenset({"Pressable"})),
    ],
    [
        atom("On", "Kettle_1", "Counter_1"),
        atom("Near", "Robot", "Counter_1"),
        atom("state", "Tv_1", "IsOn"),
    ],
)
STATES = {"Stove": {"StoveFire1", "StoveFire2"}, "Kettle": {"Water"}}
HEAT = Clause("heat", (Description.from_text("kettle"), Description.from_text("stove")))
TARGET = parse_postcondition("(On Kettle_1 Stove) & (state Stove StoveFire1)")


def target_score(form: LogicalForm) -> float:
    """+1 per literal of the target conjunction, −1 per other literal."""
    post = form.postcondition
    return len(post & TARGET) - len(post - TARGET)


def test_referred_objects_use_both_clauses():
    prev = Clause("take", (Description.from_text("mug"),))
    assert referred_objects(HEAT, None, ENV, NameGrounder()) == ("Kettle_1", "Stove")
    assert referred_objects(HEAT, prev, ENV, NameGrounder()) == ("Kettle_1", "Mug_1", "Stove")
    unknown = Clause("heat", (Description.from_text("toaster"),))
    assert referred_objects(unknown, None, ENV, NameGrounder()) == ()


def test_candidate_literals_change_the_environment():
    lits = candidate_literals(["Kettle_1", "Stove", "Tv_1"], ENV, STATES)
    text = {str(lit) for lit in lits}
    assert "(On Kettle_1 Stove)" in text
    assert "(Grasping Robot Kettle_1)" in text
    assert "(state Stove StoveFire2)" in text and "(state Kettle_1 Water)" in text
    assert "!(state Tv_1 IsOn)" in text  # a true atom is proposed negated
    assert "(Grasping Robot Stove)" not in text  # not graspable
    assert "(On Stove Kettle_1)" not in text  # a stove is not carried
    assert all(not ENV.holds([lit]) for lit in lits)  # each would change something
    # the kettle leaves the counter it stands on, though no description refers to the counter
    assert "!(On Kettle_1 Counter_1)" in text
    assert not any("Counter_1" in t for t in text - {"!(On Kettle_1 Counter_1)"})


def test_search_finds_a_two_atom_conjunction():
    res = search(HEAT, None, ENV, NameGrounder(), target_score, "heat", states=STATES)
    assert res.best is not None
    assert res.best.postcondition == TARGET
    assert res.best.entry.anchoring == ()
    assert res.best.entry.source == "search" and res.best.entry.verb == "heat"
    # State names stay concrete in the generalized body; objects become variables.
    body = {str(lit) for lit in res.best.entry.body}
    assert any("StoveFire1" in b for b in body)
    args = {x for lit in res.best.entry.body for x in lit.atom.args}
    assert "Kettle_1" not in args and "Stove" not in args
    singles = len(candidate_literals(res.objects, ENV, STATES))
    assert singles < res.explored <= singles + singles * (singles - 1) // 2 + 2000
    assert res.rounds >= 1
    # The forms are sorted best first.
    scores = [target_score(f) for f in res.forms]
    assert scores == sorted(scores, reverse=True)


def test_search_stops_when_the_score_does_not_rise():
    flat = search(HEAT, None, ENV, NameGrounder(), lambda f: 0.0, "heat", states=STATES)
    singles = len(candidate_literals(flat.objects, ENV, STATES))
    assert flat.rounds == 1  # one round of conjunctions, no gain, stop
    assert flat.explored > singles
    none = search(HEAT, None, ENV, NameGrounder(), lambda f: 0.0, "heat", max_rounds=0)
    assert none.explored == len(none.forms) == len(candidate_literals(none.objects, ENV))


def test_search_beam_limits_the_result():
    res = search(HEAT, None, ENV, NameGrounder(), target_score, "heat", states=STATES, beam=3)
    assert len(res.forms) == 3
    assert res.best is not None and res.best.postcondition == TARGET


def test_search_is_deterministic():
    a = search(HEAT, None, ENV, NameGrounder(), lambda f: 0.0, "heat", states=STATES)
    b = search(HEAT, None, ENV, NameGrounder(), lambda f: 0.0, "heat", states=STATES)
    assert a.forms == b.forms and a.explored == b.explored
    assert [str(f) for f in a.forms] == sorted(str(f) for f in a.forms)


def test_uncanonical_search_forms_are_the_canonical_ones_numbered_otherwise():
    # inference keeps the scored forms and numbers only the chosen one
    a = search(HEAT, None, ENV, NameGrounder(), target_score, "heat", states=STATES)
    b = search(
        HEAT, None, ENV, NameGrounder(), target_score, "heat", states=STATES, canonical=False
    )
    assert [f.postcondition for f in b.forms] == [f.postcondition for f in a.forms]
    assert [canonical_form("heat", f.postcondition) for f in b.forms] == a.forms
    assert all(f.entry.anchoring == () and f.entry.source == "search" for f in b.forms)


def test_search_without_referred_objects_is_empty():
    res = search(Clause("dance"), None, ENV, NameGrounder(), target_score, "dance")
    assert res.forms == [] and res.explored == 0


class _PluralGrounder(NameGrounder):
    """NameGrounder reading "pillows" as "pillow"."""

    def rho(self, desc: Description, obj: str, env: Environment, ctx: object = None) -> float:
        head = desc.head.lower().removesuffix("s")
        return 1.0 if category_of(obj).lower() == head else 0.0


HOME = Environment.make(
    [ObjectInfo("Robot"), ObjectInfo("Shelf_1", ON), ObjectInfo("Sink", ON)]
    + [ObjectInfo(f"Pillow_{k}", G) for k in range(1, 7)]
    + [ObjectInfo("SinkKnob", frozenset({"Turnable"})), ObjectInfo("Kettle_1", G)],
    [atom("On", "Pillow_2", "Shelf_1"), atom("On", "Kettle_1", "Sink")],
)


def test_expanded_search_refers_to_plurals_parts_hosts_and_supports():
    pillows = Clause("stash", (Description.from_text("pillows"),))
    assert plural(pillows.descriptions[0]) and not plural(Description.from_text("glass"))
    # the paper's search: the best object of each description only
    assert referred_objects(pillows, None, HOME, _PluralGrounder()) == ("Pillow_1",)
    # expanded: PLURAL_LIMIT pillows in all, and the shelf one of them stands on
    got = referred_objects(pillows, None, HOME, _PluralGrounder(), expand=True)
    assert got == ("Pillow_1", "Pillow_2", "Pillow_3", "Pillow_4", "Shelf_1")
    assert PLURAL_LIMIT == 4
    # a knob brings its sink (its host); the sink brings its knob (a part) and the kettle's
    # support is the sink itself; nothing else of the home
    assert expand_objects({"SinkKnob"}, (), HOME) == {"SinkKnob", "Sink"}
    assert expand_objects({"Kettle_1"}, (), HOME) == {"Kettle_1", "Sink"}
    assert expand_objects({"Sink"}, (), HOME) == {"Sink", "SinkKnob"}


def test_expanded_search_is_used_for_a_verb_without_entries_only():
    calls = []

    def spy(*args, **kw):  # noqa: ANN002, ANN003, ANN202
        calls.append(kw.get("expand"))
        return search(*args, **kw)

    from envlex.model.components import Components, InferenceConfig
    from envlex.model.inference import candidates
    from envlex.model.stats import FeatureStats
    from envlex.semantics.lexicon import Lexicon
    from envlex.semantics.logical_form import LexicalEntry

    lex = Lexicon()
    grasp = parse_postcondition("(Grasping Robot ?v0)")
    lex.add(LexicalEntry("grab", grasp, (("?v0", "Pillow_1"),)))
    comp = Components(_PluralGrounder(), None, None, search=spy)  # type: ignore[arg-type]
    cfg = InferenceConfig(search_expand=True, grow=False)
    w = np.zeros(16)
    for verb in ("grab", "stash"):
        clause = Clause(verb, (Description.from_text("pillows"),))
        candidates(clause, None, HOME, None, lex, FeatureStats(), w, comp, cfg)
    assert calls == [False, True]
