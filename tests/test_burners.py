"""Burner states follow the pot (``semantics.burners``), and the envlex system's lists do so
only when its ranker was trained so."""

from __future__ import annotations

from envlex.model.components import InferenceConfig
from envlex.semantics.burners import (
    StoveView,
    burner_renaming,
    follow_burners,
    form_following_burners,
)
from envlex.semantics.logical_form import LexicalEntry, LogicalForm, parse_postcondition
from envlex.world.environment import Environment, ObjectInfo, atom
from envlex.world.switches import burners_of


def _kitchen(*atoms: tuple[str, ...]) -> Environment:
    objs = [ObjectInfo("Robot"), ObjectInfo("Stove", frozenset({"Turnable"}))]
    for k in (1, 2, 3, 4):
        objs += [
            ObjectInfo(f"StoveFire_{k}", frozenset({"IsPlaceableOn"})),
            ObjectInfo(f"StoveKnob_{k}"),
        ]
    objs += [
        ObjectInfo("Kettle", frozenset({"IsGraspable", "IsPlaceableOn"})),
        ObjectInfo("Plate_1", frozenset({"IsGraspable"})),
        ObjectInfo("Sink", frozenset({"IsPlaceableOn"})),
    ]
    return Environment.make(objs, [atom(*a) for a in atoms])


def _post(text: str) -> frozenset:
    return frozenset(parse_postcondition(text))


def test_the_burners_are_read_off_the_wiring() -> None:
    env = _kitchen()
    assert burners_of(env) == {f"StoveFire_{k}": ("Stove", f"StoveFire{k}") for k in (1, 2, 3, 4)}
    assert burners_of(Environment.make([ObjectInfo("Robot")], [])) == {}


def test_turning_on_the_stove_lights_the_burner_under_the_pot_the_text_moved() -> None:
    """The entry of "turn on the stove" lit burner 4 where it was learned; here the text has
    put the kettle on burner 3, and a plate stands on burner 4 as VEIL's homes keep them:
    only what the text's actions touched counts."""
    env = _kitchen(("On", "Kettle", "StoveFire_3"), ("On", "Plate_1", "StoveFire_1"))
    post = _post("(Near Robot Stove) & (state Stove StoveFire4)")
    assert follow_burners(post, env, {"Kettle"}) == _post(
        "(Near Robot Stove) & (state Stove StoveFire3)"
    )
    assert follow_burners(post, env) is post  # nothing touched: nothing to follow
    assert follow_burners(post, env, {"Plate_1", "Kettle"}) == _post(
        "(Near Robot Stove) & (state Stove StoveFire1)"  # both matter: burner 1 comes first
    )
    lit = _kitchen(("On", "Kettle", "StoveFire_3"), ("state", "Stove", "StoveFire3"))
    assert follow_burners(post, lit, {"Kettle"}) is post  # its burner burns already


def test_a_form_that_puts_the_pot_on_a_burner_lights_that_one() -> None:
    """An entry that put the kettle on burner 3 and lit it, mapped to burner 1."""
    env = _kitchen(("On", "Kettle", "Sink"))
    post = _post(
        "(On Kettle StoveFire_1) & (Near Robot StoveFire_3) & (state Stove StoveFire3)"
    )
    assert burner_renaming(post, env) == {"StoveFire_3": "StoveFire_1"}
    assert follow_burners(post, env) == _post(
        "(On Kettle StoveFire_1) & (Near Robot StoveFire_1) & (state Stove StoveFire1)"
    )
    # two lit, one of them the right one: the other stays
    both = _post("(On Kettle StoveFire_1) & (state Stove StoveFire1) & (state Stove StoveFire4)")
    assert follow_burners(both, env) is both


def test_turning_off_moves_to_a_burner_that_burns() -> None:
    env = _kitchen(
        ("On", "Kettle", "StoveFire_2"),
        ("state", "Stove", "StoveFire2"),
        ("state", "Stove", "StoveFire3"),
    )
    post = _post("!(state Stove StoveFire4)")
    assert follow_burners(post, env, {"Kettle"}) == _post("!(state Stove StoveFire2)")
    assert follow_burners(post, env) == _post("!(state Stove StoveFire2)")  # the first lit
    burning = _post("!(state Stove StoveFire3)")
    assert follow_burners(burning, env, {"Kettle"}) is burning  # it burns: kept


def test_turning_off_the_stove_named_as_a_whole_turns_off_every_burner_that_burns() -> None:
    """"Turn on the stove and then turn it off": the entry of turning off switched one burner
    of two; the stove is off when none burns, as conditions read it."""
    env = _kitchen(("state", "Stove", "StoveFire1"), ("state", "Stove", "StoveFire4"))
    one = _post("!(state Stove StoveFire4)")
    both = _post("!(state Stove StoveFire1) & !(state Stove StoveFire4)")
    assert StoveView.of(env, (), {"Stove"}).follow(one) == both
    assert StoveView.of(env, (), {"Stove"}).follow(both) is both
    assert StoveView.of(env).follow(one) is one  # "the burner": that one
    assert StoveView.of(env, (), {"StoveFire_4"}).follow(one) is one
    # a form that also lights a burner of it is left as it is
    swap = _post("!(state Stove StoveFire4) & (state Stove StoveFire2)")
    assert StoveView.of(env, (), {"Stove"}).follow(swap) is swap
    # the rule follows a moved burner too: burner 3 does not burn, so 1 and 4 go off
    moved = _post("!(state Stove StoveFire3)")
    assert StoveView.of(env, (), {"Stove"}).follow(moved) == both


def test_a_moved_lexicon_form_keeps_its_entry_and_a_search_form_becomes_the_new_one() -> None:
    env = _kitchen(("On", "Kettle", "StoveFire_3"))
    entry = LexicalEntry.from_postcondition(
        "turn", parse_postcondition("(Near Robot Stove) & (state Stove StoveFire4)")
    )
    form = LogicalForm.of(entry, dict((v, o) for v, o in entry.anchoring))
    moved = form_following_burners(form, env, {"Kettle"})
    assert moved.entry is entry and moved.mapping == form.mapping
    assert moved.postcondition == _post("(Near Robot Stove) & (state Stove StoveFire3)")
    search = LogicalForm.from_postcondition("light", form.postcondition)
    new = form_following_burners(search, env, {"Kettle"})
    assert new.entry.source == "search" and new.entry.anchoring == ()
    assert new.postcondition == moved.postcondition
    assert new.entry.body != search.entry.body  # what test time would add to the lexicon
    assert form_following_burners(form, env) is form


def test_an_entry_of_turning_off_moves_to_the_burning_burner_before_it_is_instantiated() -> None:
    """Grounded as learned, "turn off the stove" (burner 4) changes nothing where burner 1
    burns, and instantiation would discard it; moved first, it turns burner 1 off, and its
    form keeps the entry it came from. An entry whose variable stands for a burner is left
    to the form-by-form rewrite."""
    from envlex.semantics.burners import entry_following_burners, instantiating
    from envlex.semantics.instantiate import instantiate
    from envlex.world.instruction import Clause, Description

    env = _kitchen(("On", "Kettle", "StoveFire_1"), ("state", "Stove", "StoveFire1"))
    entry = LexicalEntry.from_postcondition(
        "turn", parse_postcondition("!(state Stove StoveFire4)"), origin="train 2#1"
    )
    moved = entry_following_burners(entry, env, {"Kettle"})
    assert moved.body == frozenset(parse_postcondition("!(state ?v0 StoveFire1)"))
    assert moved.anchoring == entry.anchoring and moved.origin == entry.origin
    clause = Clause("turn", (Description.from_text("stove"),))

    def run(inst):  # noqa: ANN001, ANN202
        return inst(entry, clause, env, None, lambda f: 0.0).forms

    assert run(instantiate) == []  # a no-op as learned
    (form,) = run(instantiating(instantiate, {"Kettle"}))
    assert form.entry is entry and form.postcondition == _post("!(state Stove StoveFire1)")
    placed = LexicalEntry.from_postcondition(
        "put", parse_postcondition("(On Kettle StoveFire_3) & (state Stove StoveFire3)")
    )
    assert entry_following_burners(placed, env, {"Kettle"}) is placed


def test_candidates_follow_the_pot_only_with_the_switch() -> None:
    """Inference rewrites the pool's forms (here a lexicon entry's) with ``follow_burners``
    and with the objects the text's actions touched; the paper's configuration does not."""
    from test_inference import FakePlanner, comps, weights

    from envlex.model.inference import candidates
    from envlex.model.stats import FeatureStats
    from envlex.semantics.lexicon import Lexicon
    from envlex.world.instruction import Clause, Description

    lex = Lexicon()
    lex.add(
        LexicalEntry.from_postcondition(
            "turn", parse_postcondition("(state Stove StoveFire4)"), origin="train 1#0"
        )
    )
    env = _kitchen(("On", "Kettle", "StoveFire_2"))
    clause = Clause("turn", (Description.from_text("stove"),))
    comp = comps(FakePlanner())
    w = weights(obj_precision=1.0)

    def posts(cfg: InferenceConfig, recent: tuple[str, ...]) -> set[frozenset]:
        ranked, *_ = candidates(clause, None, env, None, lex, FeatureStats(), w, comp, cfg, recent)
        return {c.form.postcondition for c in ranked if c.source == "lexicon"}

    on = InferenceConfig(use_search=False, follow_burners=True)
    assert posts(on, ("Kettle",)) == {_post("(state Stove StoveFire2)")}
    assert posts(on, ()) == {_post("(state Stove StoveFire4)")}
    assert not InferenceConfig().follow_burners
    assert posts(InferenceConfig(use_search=False), ("Kettle",)) == {
        _post("(state Stove StoveFire4)")
    }


def test_the_envlex_system_follows_the_pot_and_the_paper_model_does_not(demo_model_file) -> None:  # noqa: ANN001
    """``[envlex] follow_burners`` and ``undone_last`` are on by default and reach the system
    (its inference configuration, its Reranker), whose ranker was fit on lists made so
    (``[model] ranker_burners``); their ablation rows flip them; the paper's full model keeps
    the entries' burners."""
    from envlex.model.envlex_parts import ABLATIONS
    from envlex.model.ranker import Reranker
    from envlex.pipeline import Pipeline

    assert ABLATIONS["envlex-burners"] == "follow_burners"
    assert ABLATIONS["envlex-undone"] == "undone_last"
    pipe = Pipeline.from_config(model=demo_model_file)
    ranker = pipe.model().stored.model.ranker
    assert ranker is not None and ranker.follow_burners  # [model] ranker_burners: its lists
    system = pipe.system()
    assert system.config.follow_burners
    assert isinstance(system.comp.rerank, Reranker) and system.comp.rerank.undone_last
    assert not pipe.system("envlex-burners").config.follow_burners
    rerank = pipe.system("envlex-undone").comp.rerank
    assert isinstance(rerank, Reranker) and not rerank.undone_last
    assert not pipe.system("full").config.follow_burners
