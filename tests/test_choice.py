"""Choosing by expected Jaccard (envlex.model.choice) and the Reranker's ``mbr`` switch."""

from __future__ import annotations

import math

import numpy as np
import pytest
from test_inference import kitchen, lf

from envlex.model.choice import (
    by_expected_jaccard,
    expected_jaccard,
    kind_keys,
    relation_first,
    relation_targets,
    softmax,
)
from envlex.model.features import N_FEATURES
from envlex.model.ranker import Reranker, SparseRanker
from envlex.model.scored import Scored
from envlex.world.environment import Literal, atom
from envlex.world.instruction import Clause, Description, Relation

FEATS = np.zeros(N_FEATURES)


def _scored(post: str, score: float) -> Scored:
    return Scored(lf(post), "search", score, FEATS)


def test_softmax_is_a_distribution_and_sharpens_with_a_low_temperature() -> None:
    p = softmax([1.0, 0.0, 0.0])
    assert p.sum() == pytest.approx(1.0)
    assert p[0] == pytest.approx(math.e / (math.e + 2))
    assert softmax([1.0, 0.0], 0.5)[0] > softmax([1.0, 0.0])[0]


def test_a_form_the_rest_of_the_mass_supports_beats_a_lone_slightly_better_one() -> None:
    # the lone form is the single most probable one, but two forms that share most of the
    # other's literals hold more mass between them
    lone = _scored("(Near Robot Cup_1)", 1.0)
    both = _scored("(On Cup_1 Table_1) & (Grasping Robot Mug_1)", 0.9)
    near = _scored("(On Cup_1 Table_1)", 0.8)
    util = expected_jaccard([lone, both, near])
    p = softmax([1.0, 0.9, 0.8])
    assert util[0] == pytest.approx(p[0])  # it shares nothing with the others
    assert util[1] == pytest.approx(p[1] + 0.5 * p[2])
    assert util[2] == pytest.approx(p[2] + 0.5 * p[1])
    out = by_expected_jaccard([lone, both, near])
    assert [c.form for c in out] == [both.form, near.form, lone.form]
    assert [c.score for c in out] == pytest.approx(sorted(util, reverse=True))


def test_by_kind_the_burners_support_one_another_instead_of_splitting_the_mass() -> None:
    """Four forms put the kettle on each of four burners; each shares only the lifting with
    the others, so by object the lifting alone is the choice; by kind the four are one form,
    and the ranker's order picks the burner."""
    burners = [
        _scored(f"(On Kettle StoveFire_{k}) & !(On Kettle Sink)", 1.0 - 0.01 * k)
        for k in (1, 2, 3, 4)
    ]
    lift = _scored("!(On Kettle Sink)", 0.9)
    ranked = [*burners, lift]
    assert by_expected_jaccard(ranked)[0].form == lift.form
    by_kind = by_expected_jaccard(ranked, by_kind=True)
    assert by_kind[0].form == burners[0].form  # the best-scored of the four
    util = expected_jaccard(ranked, by_kind=True)
    p = softmax([c.score for c in ranked])
    assert util[0] == pytest.approx(p[:4].sum() + 0.5 * p[4])
    assert util[4] == pytest.approx(0.5 * p[:4].sum() + p[4])


def test_kind_keys_count_each_pattern_as_often_as_it_occurs() -> None:
    """Two books on the shelf are not one: the patterns intersect as multisets."""
    two = lf("(On Book_1 Shelf_1) & (On Book_2 Shelf_1)").postcondition
    one = lf("(On Book_2 Shelf_1)").postcondition
    assert len(set(kind_keys(two))) == 2 and set(kind_keys(one)) < set(kind_keys(two))
    util = expected_jaccard([_scored("(On Book_1 Shelf_1) & (On Book_2 Shelf_1)", 0.0),
                             _scored("(On Book_2 Shelf_1)", 0.0)], by_kind=True)  # fmt: skip
    assert util == pytest.approx([0.75, 0.75])  # J = 1/2 between them, 1 with themselves


def test_open_kinds_merge_only_what_the_text_leaves_open() -> None:
    """With the categories the descriptions name kept (``named``), the burners of "the
    stove" still count as one, but the two books of "the book" stay two objects: the
    lifting then loses to the burners, and moving the other book no longer counts for
    moving the named one. The Reranker's ``open_kinds`` keeps the described categories."""
    two = lf("(On Book_1 Shelf_1) & (On Kettle StoveFire_2)").postcondition
    keys = kind_keys(two, frozenset({"Book"}))
    assert {k for k, _ in keys} == {(True, "On", ("Book_1", "Shelf")), (True, "On", ("Kettle",
                                    "StoveFire"))}  # fmt: skip
    books = [_scored("(On Book_1 Shelf_1)", 0.0), _scored("(On Book_2 Shelf_1)", 0.0)]
    assert expected_jaccard(books, by_kind=True) == pytest.approx([1.0, 1.0])
    assert expected_jaccard(books, True, True, frozenset({"Book"})) == pytest.approx([0.5, 0.5])
    burners = [
        _scored(f"(On Kettle StoveFire_{k}) & !(On Kettle Sink)", 1.0 - 0.01 * k)
        for k in (1, 2, 3, 4)
    ]
    ranked = [*burners, _scored("!(On Kettle Sink)", 0.9)]
    kettle = frozenset({"Kettle", "Stove"})  # "put the kettle on the stove"
    assert by_expected_jaccard(ranked, by_kind=True, named=kettle)[0].form == burners[0].form
    env = kitchen()
    clause = Clause("put", (Description("kettle", "kettle"), Description("stove", "stove")))
    names = ("va|put|+On(x,x)",)
    ranker = SparseRanker(np.zeros(N_FEATURES), names, np.array([1.0]))
    described = {"Kettle": "d0", "Stove": "d1"}
    by_object = Reranker(ranker, mbr=True)(clause, None, env, ranked, described)
    assert by_object[0].form == ranked[4].form  # the lifting all four share
    opened = Reranker(ranker, mbr=True, open_kinds=True)(clause, None, env, ranked, described)
    assert opened[0].form == burners[0].form


def test_compared_by_what_they_change_forms_with_a_no_op_literal_are_one() -> None:
    """With ``atoms``, two forms that differ only in a literal that holds already (the cup
    stands on no table) are the same change, so they support one another against a lone
    form of slightly higher score; compared as written they split their mass. The
    Reranker's ``changes_only`` passes e_i."""
    env = kitchen()  # the cup stands on the sink, on no table
    lone = _scored("(Near Robot Cup_1)", 1.5)
    grasp = _scored("(Grasping Robot Cup_1) & !(On Cup_1 Sink_1)", 0.9)
    noop = _scored("(Grasping Robot Cup_1) & !(On Cup_1 Sink_1) & !(On Cup_1 Table_1)", 0.9)
    ranked = [lone, grasp, noop]
    p = softmax([1.5, 0.9, 0.9])
    as_written = expected_jaccard(ranked)
    assert as_written[1] == pytest.approx(p[1] + 2 / 3 * p[2])
    changed = expected_jaccard(ranked, atoms=env.atoms)
    assert changed[1] == pytest.approx(changed[2]) == pytest.approx(p[1] + p[2])
    assert changed[0] == pytest.approx(p[0])
    names = ("va|take|+Near(Robot,x)", "va|take|+Grasping(Robot,x)")
    ranker = SparseRanker(np.zeros(N_FEATURES), names, np.array([1.5, 0.9]))
    clause = Clause("take", (Description("cup", "cup"),))
    assert Reranker(ranker, mbr=True)(clause, None, env, ranked)[0].form == lone.form
    both = Reranker(ranker, mbr=True, changes_only=True)(clause, None, env, ranked)
    assert both[0].form in (grasp.form, noop.form)


def test_with_k_hypotheses_only_the_best_scored_k_are_choices() -> None:
    """An amalgam of two common literals agrees a little with everything and wins a flat
    distribution; with the choices limited to the 2 best-scored forms it follows them, and
    the expectation still counts every candidate."""
    place = _scored("(On Kettle StoveFire_3) & (Near Robot StoveFire_3)", 1.0)
    fill = _scored("(state Kettle Water) & (Near Robot Sink)", 0.98)
    amalgam = _scored("(Near Robot StoveFire_3) & (state Kettle Water)", 0.7)
    extra = [_scored(f"(Near Robot StoveFire_3) & (state Kettle Water) & (On Cup_{k} Sink)", 0.6)
             for k in (1, 2, 3)]  # fmt: skip
    ranked = [place, fill, amalgam, *extra]
    assert by_expected_jaccard(ranked)[0].form == amalgam.form
    two = by_expected_jaccard(ranked, hypotheses=2)
    assert [c.form for c in two[:2]] == [place.form, fill.form]
    util = expected_jaccard(ranked)
    assert two[0].score == pytest.approx(util[0])  # the same expectation as without K
    assert two[2].form == amalgam.form  # the rest follow, by expected Jaccard
    assert by_expected_jaccard(ranked, hypotheses=len(ranked)) == by_expected_jaccard(ranked)
    assert by_expected_jaccard(ranked, hypotheses=1)[0].form == place.form


def test_ties_keep_the_score_order_and_short_lists_pass_through() -> None:
    a, b = _scored("(On Cup_1 Table_1)", 2.0), _scored("(In Cup_1 Sink_1)", 2.0)
    out = by_expected_jaccard([a, b])
    # equal scores, disjoint postconditions: equal utilities, so the text decides as before
    assert [c.form for c in out] == [b.form, a.form]
    assert [c.score for c in out] == pytest.approx([0.5, 0.5])
    assert by_expected_jaccard([b, a]) == out
    assert by_expected_jaccard([a]) == [a] and by_expected_jaccard([]) == []


def test_the_reranker_chooses_by_expected_jaccard_only_when_asked() -> None:
    env = kitchen()
    clause = Clause("put", (Description("cup", "cup"),))
    ranked = [
        _scored("(Near Robot Cup_1)", 0.0),
        _scored("(On Cup_1 Table_1) & (Grasping Robot Mug_1)", 0.0),
        _scored("(On Cup_1 Table_1)", 0.0),
    ]
    names = ("va|put|+Grasping(Robot,x)", "va|put|+Near(Robot,x)", "va|put|+On(x,x)")
    ranker = SparseRanker(np.zeros(N_FEATURES), names, np.array([-0.1, 1.2, 1.0]))
    plain = Reranker(ranker)(clause, None, env, ranked)
    assert plain[0].form == ranked[0].form  # the best score
    chosen = Reranker(ranker, mbr=True)(clause, None, env, ranked)
    # the two forms that put the cup on the table hold more mass than walking up to it
    assert [c.form for c in chosen] == [ranked[2].form, ranked[1].form, ranked[0].form]
    assert {c.form for c in chosen} == {c.form for c in ranked}
    # a cold softmax puts nearly all the mass on the best score: its form comes first again
    cold = Reranker(ranker, mbr=True, temperature=0.05)(clause, None, env, ranked)
    assert cold[0].form == ranked[0].form


def _put_cup_on_table() -> Clause:
    return Clause(
        "put",
        (Description("cup", "cup"), Description("table", "table")),
        (Relation(0, 1, "on"),),
    )


def test_relation_targets_are_the_on_and_in_words_not_yet_true() -> None:
    env = kitchen()  # the cup stands on the sink
    clause = _put_cup_on_table()
    described = {"Cup_1": "d0", "Table_1": "d1"}
    assert relation_targets(clause, env, described) == [Literal(atom("On", "Cup_1", "Table_1"))]
    # already true, an object no description names, or a walk ("to"): nothing asked
    back = Clause("put", clause.descriptions[:1] + (Description("sink", "sink"),))
    back = Clause("put", back.descriptions, (Relation(0, 1, "on"),))
    assert relation_targets(back, env, {"Cup_1": "d0", "Sink_1": "d1"}) == []
    assert relation_targets(clause, env, {"Cup_1": "d0"}) == []
    walk = Clause("bring", clause.descriptions, (Relation(0, 1, "to"),))
    assert relation_targets(walk, env, described) == []


def test_relation_first_puts_the_forms_that_do_what_the_word_says_first() -> None:
    env = kitchen()
    clause = _put_cup_on_table()
    described = {"Cup_1": "d0", "Table_1": "d1"}
    ranked = [
        _scored("(Grasping Robot Cup_1) & (Near Robot Table_1)", 0.0),
        _scored("(Near Robot Table_1)", 0.0),
        _scored("(On Cup_1 Table_1) & (Near Robot Table_1)", 0.0),
        _scored("(On Cup_1 Table_1)", 0.0),
    ]
    out = relation_first(ranked, clause, env, described)
    assert [c.form for c in out] == [ranked[i].form for i in (2, 3, 0, 1)]  # stable
    # no candidate holds the literal: the order stays
    assert relation_first(ranked[:2], clause, env, described) == ranked[:2]
    names = ("va|put|+Grasping(Robot,x)",)
    ranker = SparseRanker(np.zeros(N_FEATURES), names, np.array([1.0]))
    first = Reranker(ranker, mbr=True, relation_first=True)(
        clause, None, env, ranked, described
    )
    assert first[0].form.postcondition >= {Literal(atom("On", "Cup_1", "Table_1"))}
    plain = Reranker(ranker, mbr=True)(clause, None, env, ranked, described)
    assert plain[0].form == ranked[0].form  # without the switch the held cup wins


def test_target_first_puts_the_forms_that_touch_what_the_word_names_first() -> None:
    """Looser than relation_first: any literal over the object after "on" (or a part of it)
    counts; a form that only picks the cup up goes after them."""
    from envlex.model.choice import relation_objects, target_first

    env = kitchen()
    clause = _put_cup_on_table()
    described = {"Cup_1": "d0", "Table_1": "d1"}
    assert relation_objects(clause, described) == {"Table_1"}
    ranked = [
        _scored("(Grasping Robot Cup_1)", 0.0),
        _scored("(Near Robot Table_1) & (Grasping Robot Cup_1)", 0.0),
        _scored("(On Cup_1 Sink_1)", 0.0),
        _scored("(On Cup_1 Table_1)", 0.0),
    ]
    out = target_first(ranked, clause, described)
    assert [c.form for c in out] == [ranked[i].form for i in (1, 3, 0, 2)]  # stable
    assert target_first(ranked[:1], clause, described) == ranked[:1]  # none touches: as given
    stove = _scored("(On Kettle StoveFire_2)", 0.0)
    lift = _scored("!(On Kettle Sink_1)", 0.0)
    on_stove = Clause(
        "put",
        (Description.from_text("kettle"), Description.from_text("stove")),
        (Relation(0, 1, "on"),),
    )
    got = target_first([lift, stove], on_stove, {"Kettle": "d0", "Stove": "d1"})
    assert got[0].form == stove.form  # a burner is a part of the stove
    names = ("va|put|+Grasping(Robot,x)",)
    ranker = SparseRanker(np.zeros(N_FEATURES), names, np.array([1.0]))
    first = Reranker(ranker, mbr=True, target_first=True)(clause, None, env, ranked, described)
    assert "Table_1" in str(first[0].form.postcondition)
    plain = Reranker(ranker, mbr=True)(clause, None, env, ranked, described)
    assert plain[0].form == ranked[0].form  # without the switch the held cup wins


def test_number_agreement_puts_the_forms_with_more_of_a_kind_than_named_last() -> None:
    from envlex.model.choice import number_agreement

    def take(head: str) -> Clause:
        return Clause("take", (Description(head, head, ()),), (), f"take the {head}")

    described = {"Book_1": "d0"}
    ranked = [
        _scored("(Grasping Robot Book_1) & (Grasping Robot Book_2)", 1.0),
        _scored("(Grasping Robot Book_1) & (Near Robot Shelf_1)", 0.5),
        _scored("(Grasping Robot Book_2) & (Grasping Robot Book_3)", 0.2),
        _scored("(Near Robot Book_1)", 0.1),
    ]
    out = number_agreement(ranked, take("book"), described)
    assert [c.form for c in out] == [ranked[i].form for i in (1, 3, 0, 2)]  # stable
    # "the books", "them": any number of books
    assert number_agreement(ranked, take("books"), described) == ranked
    assert number_agreement(ranked, take("them"), described) == ranked
    # two descriptions of the kind name two ("put the book beside the other book")
    two = Clause("put", (Description("book", "book", ()),) * 2, (), "put the book by the book")
    assert number_agreement(ranked, two, {"Book_1": "d0", "Book_2": "d1"}) == ranked
    # every candidate has too many, or none: the order stays
    assert number_agreement([ranked[0], ranked[2]], take("book"), described) == [
        ranked[0],
        ranked[2],
    ]
    names = ("va|take|+Grasping(Robot,x)",)
    ranker = SparseRanker(np.zeros(N_FEATURES), names, np.array([1.0]))
    env = kitchen()
    on = Reranker(ranker, agree_number=True)(take("book"), None, env, ranked, described)
    off = Reranker(ranker)(take("book"), None, env, ranked, described)
    assert on[0].form == ranked[1].form and off[0].form == ranked[0].form


def test_the_envlex_system_merges_only_open_kinds_by_default(demo_model_file) -> None:  # noqa: ANN001
    """``[envlex] mbr_open_kinds`` is on by default and reaches the system's Reranker (and
    its ablation row flips it); ``mbr_changes`` is off."""
    from envlex.config import load_config
    from envlex.model.envlex_parts import ABLATIONS, EnvlexParts
    from envlex.pipeline import Pipeline

    assert EnvlexParts().mbr_open_kinds and not EnvlexParts().mbr_changes
    assert ABLATIONS["envlex-open-kinds"] == "mbr_open_kinds"
    rerank = Pipeline.from_config(model=demo_model_file).system().comp.rerank
    assert isinstance(rerank, Reranker) and rerank.open_kinds and not rerank.changes_only
    off = dict(load_config())
    off["envlex"] = {**off.get("envlex", {}), "mbr_open_kinds": False, "mbr_changes": True}
    rerank = Pipeline.from_config(off, model=demo_model_file).system().comp.rerank
    assert isinstance(rerank, Reranker) and not rerank.open_kinds and rerank.changes_only


def test_undone_last_puts_the_forms_that_undo_what_the_word_asks_last() -> None:
    """"Put the ice cream in the fridge" where it is in already: taking it out, alone or
    onto the table, goes last; the walk stays. Moving it from one table of "the table" to
    another, or the kettle to another burner of "the stove", undoes nothing."""
    from envlex.model.choice import undone_last

    fridge = Clause(
        "put",
        (Description("ice cream", "cream"), Description("fridge", "fridge")),
        (Relation(0, 1, "in"),),
    )
    described = {"IceCream_1": "d0", "Fridge": "d1"}
    out_ = _scored("!(In IceCream_1 Fridge)", 1.0)
    table = _scored("(On IceCream_1 Table_1) & !(In IceCream_1 Fridge)", 0.8)
    walk = _scored("(Near Robot Fridge)", 0.5)
    assert [c.form for c in undone_last([out_, table, walk], fridge, described)] == [
        walk.form, out_.form, table.form,
    ]  # fmt: skip
    on = Clause(
        "put", (Description("beer", "beer"), Description("table", "table")), (Relation(0, 1, "on"),)
    )
    moved = _scored("(On Beer_1 SnackTable_2) & !(On Beer_1 SnackTable_1)", 1.0)
    lifted = _scored("!(On Beer_1 SnackTable_1)", 0.9)
    ranked = [moved, lifted, walk]
    out = undone_last(ranked, on, {"Beer_1": "d0", "SnackTable_1": "d1"})
    assert [c.form for c in out] == [moved.form, walk.form, lifted.form]
    stove = Clause(
        "put", (Description("pot", "pot"), Description("stove", "stove")), (Relation(0, 1, "on"),)
    )
    burner = _scored("(On Kettle StoveFire_3) & !(On Kettle StoveFire_1)", 1.0)
    off = _scored("!(On Kettle StoveFire_1)", 0.9)
    out = undone_last([off, burner], stove, {"Kettle": "d0", "Stove": "d1"})
    assert [c.form for c in out] == [burner.form, off.form]
    assert undone_last([off, walk], Clause("take", (Description("pot", "pot"),)), {}) == [off, walk]


def test_against_particle_last_keeps_turn_off_from_lighting_a_burner() -> None:
    """"Turn off the stove": forms that light a burner (here the one that also turns burner 1
    off) go after those that only switch off; "turn on" the other way round; a door's state
    is no appliance running, and a clause without "on" or "off" is left alone."""
    from envlex.model.choice import against_particle_last

    stove = (Description("stove", "stove"),)
    off = Clause("turn", stove, particles=("off",))
    mixed = _scored("(state Stove StoveFire4) & !(state Stove StoveFire1)", 1.0)
    lit = _scored("(Near Robot Stove) & (state Stove StoveFire4)", 0.9)
    out_ = _scored("!(state Stove StoveFire1)", 0.5)
    door = _scored("(state Microwave DoorIsOpen)", 0.4)
    ranked = [mixed, lit, out_, door]
    assert [c.form for c in against_particle_last(ranked, off)] == [
        out_.form, door.form, mixed.form, lit.form,
    ]  # fmt: skip
    on = Clause("turn", stove, particles=("on",))
    assert [c.form for c in against_particle_last(ranked, on)] == [
        lit.form, door.form, mixed.form, out_.form,
    ]  # fmt: skip
    assert against_particle_last(ranked, Clause("turn", stove)) == ranked
    both = Clause("turn", stove, particles=("on", "off"))
    assert against_particle_last(ranked, both) == ranked
