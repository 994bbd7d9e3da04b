"""The envlex system's sparse ranker: indicators, fitting, hiding a verb, re-ranking, files."""

from __future__ import annotations

import numpy as np
import pytest
from test_inference import kitchen, lf

from envlex.model.features import N_FEATURES
from envlex.model.indicators import ANY_VERB, FAMILIES, indicators, rank_context
from envlex.model.ranker import (
    RankItem,
    Reranker,
    SparseRanker,
    fit,
    item_score,
    top1_quality,
)
from envlex.model.scored import Scored
from envlex.world.environment import Literal
from envlex.world.instruction import Clause, Description


def _clause(verb: str, *heads: str) -> Clause:
    return Clause(verb, tuple(Description(h, h) for h in heads))


def test_indicators_name_verb_literals_heads_and_no_ops() -> None:
    env = kitchen()  # the cup stands on the sink
    ctx = rank_context(_clause("put", "cup"), _clause("take", "cup"), env.atoms)
    names = indicators(ctx, lf("(On Cup_1 Sink_1) & (Near Robot Cup_1)"), "lexicon")
    assert "va|put|+On(x,x)" in names and "va|put|+Near(Robot,x)" in names
    assert "vc|put|+On(Cup,Sink)" in names
    assert "env|put|+On(x,x)|1" in names  # already true in e_i: a no-op literal
    assert "env|put|+Near(Robot,x)|0" in names
    assert "pv|take|put|+On(x,x)" in names and "hc|cup|Cup" in names
    assert "vs|put|lexicon" in names and "vn|put|2" in names
    assert not any(n.startswith("near|") for n in names)
    assert "rg|+On(o,o)" in names and "rg|+Near(R,o)" in names  # no description grounded
    walk = indicators(ctx, lf("(Near Robot Cup_1)"), "search")
    assert "near|put" in walk
    roles = rank_context(_clause("put", "cup"), None, env.atoms, {"Cup_1": "d0"})
    assert "rg|+On(d0,o)" in indicators(roles, lf("(On Cup_1 Sink_1)"), "search")
    state = indicators(roles, lf("(state Cup_1 Water)"), "search")
    assert "rg|+state(d0)" in state  # a state literal's role without its state name
    families = {n.split("|")[0] for n in names + walk + state}
    # every family, no other (rw needs a relation word, pt a particle)
    assert families == set(FAMILIES) - {"rw", "pt"}


def test_verb_roles_say_which_described_objects_a_known_verb_changes() -> None:
    """``vr`` pairs the verb with each literal over roles: moving what the text names and
    moving something else are told apart, per verb; a protocol hiding the verb zeroes them."""
    env = kitchen()
    ctx = rank_context(_clause("throw", "cup", "sink"), None, env.atoms,
                       {"Cup_1": "d0", "Sink_1": "d1"})  # fmt: skip
    named = indicators(ctx, lf("(On Cup_1 Sink_1)"), "lexicon")
    other = indicators(ctx, lf("(On Mug_1 Sink_1) & (Near Robot Mug_1)"), "lexicon")
    assert "vr|throw|+On(d0,d1)" in named and "vr|throw|+On(d0,d1)" not in other
    assert {"vr|throw|+On(o,d1)", "vr|throw|+Near(R,o)"} <= set(other)
    assert not any(n.startswith("vr|") for n in indicators(ctx, lf("(On Cup_1 Sink_1)"),
                                                           "lexicon", frozenset({"vr"})))
    lists = [[_item(0.0, *other), _item(1.0, *named)]] * 3
    assert "vr|throw|+On(d0,d1)" not in fit(lists, 1e-3, drop=("vr",)).names
    ranker = fit(lists, 1e-3)
    at = ranker.names.index("vr|throw|+On(d0,d1)")
    assert ranker.sparse[at] > 0 and ranker.without_verb("throw").sparse[at] == 0.0


def test_derived_roles_name_undescribed_objects_by_their_tie_to_a_described_one() -> None:
    """With ``derived``, an undescribed object of the role family is a part (``p``), the host
    (``h``), the support (``s``) or a namesake (``m``) of a described one; else ``o``."""
    from envlex.world.environment import Environment, ObjectInfo, atom

    env = Environment.make(
        [ObjectInfo(n) for n in ("Robot", "Stove", "StoveFire_2", "Pillow_1", "Pillow_2")]
        + [ObjectInfo(n) for n in ("Shelf_1", "Loveseat_1")],
        [atom("On", "Pillow_1", "Shelf_1")],
    )
    described = {"Pillow_1": "d0", "Stove": "d1"}
    ctx = rank_context(_clause("stash", "pillow", "stove"), None, env.atoms, described, True)
    post = "(On Pillow_2 StoveFire_2) & !(On Pillow_1 Shelf_1) & (Near Robot Loveseat_1)"
    names = indicators(ctx, lf(post), "search")
    assert {"rg|+On(m0,p1)", "rg|-On(d0,s0)", "rg|+Near(R,o)"} <= set(names)
    knob = rank_context(_clause("turn", "fire"), None, env.atoms, {"StoveFire_2": "d0"}, True)
    assert "rg|+Near(R,h0)" in indicators(knob, lf("(Near Robot Stove)"), "search")
    plain = rank_context(_clause("stash", "pillow", "stove"), None, env.atoms, described)
    assert "rg|+On(o,o)" in indicators(plain, lf(post), "search")  # without: all are ``o``


def test_word_indicators_pair_the_clause_words_with_state_names() -> None:
    """ws: each word of the clause but the verb and function words × a state literal's state
    name, and ``match`` when the state name holds one of the words (a particle the parse
    dropped is still in the clause's text)."""
    from envlex.model.indicators import clause_words, state_words

    turn = Clause("turn", (Description("TV", "TV"),), (), ". Turn on the TV")
    assert clause_words(turn) == ("on", "tv")
    assert state_words("TapIsOn") == {"tap", "on"} and state_words("Water") == {"water"}
    env = kitchen()
    ctx = rank_context(turn, None, env.atoms)
    names = indicators(ctx, lf("(state Cup_1 IsOn) & (On Cup_1 Sink_1)"), "search")
    ws = sorted(n for n in names if n.startswith("ws|"))
    assert ws == ["ws|match|+", "ws|on|+IsOn", "ws|tv|+IsOn"]  # state literals only
    assert sorted(n for n in names if n.startswith("wp|")) == ["wp|on|+On", "wp|tv|+On"]
    fill = Clause("fill", (Description("cup", "cup"), Description("water", "water")))
    names = indicators(rank_context(fill, None, env.atoms), lf("!(state Cup_1 Water)"), "search")
    assert "ws|water|-Water" in names and "ws|match|-" in names and "ws|cup|-Water" in names
    assert not any(n.startswith("ws|fill|") for n in names)  # never the verb itself


def _item(quality: float, *names: str, feat: float = 0.0) -> RankItem:
    feats = np.zeros(N_FEATURES)
    feats[0] = feat
    return RankItem(feats, names, quality)


def _lists() -> list[list[RankItem]]:
    # the demonstration is always the candidate that puts something in; its rivals walk
    return [
        [_item(0.0, "near|put"), _item(1.0, "va|put|+In(x,x)"), _item(0.2, "va|put|+Near(x)")]
        for _ in range(5)
    ] + [[_item(0.0, "va|take|+Near(x)"), _item(0.5, "va|take|+Grasping(Robot,x)")]]


def test_fit_puts_the_closest_candidate_first_and_is_deterministic() -> None:
    lists = _lists()
    ranker = fit(lists, l2=1e-3)
    assert top1_quality(lists, item_score(ranker)) == pytest.approx((5 * 1.0 + 0.5) / 6)
    zero = SparseRanker(np.zeros(N_FEATURES), (), np.zeros(0))
    assert top1_quality(lists, item_score(zero)) < 0.5  # ties keep the first (a walk)
    again = fit(lists, l2=1e-3)
    assert again.names == ranker.names and np.array_equal(again.sparse, ranker.sparse)
    assert ranker.sparse[ranker.index["va|put|+In(x,x)"]] > 0 > ranker.sparse[
        ranker.index["near|put"]
    ]


def test_a_soft_target_also_rewards_near_misses() -> None:
    """``target="soft"`` spreads each list's target ∝ Jaccard²: the walk with Jaccard 0.2,
    never a closest candidate, then ranks above the one with 0, which "closest" ignores."""
    lists = _lists()
    closest, soft = fit(lists, l2=1e-3), fit(lists, l2=1e-3, target="soft")
    assert soft.meta["target"] == "soft" and "target" not in closest.meta
    assert top1_quality(lists, item_score(soft)) == pytest.approx((5 * 1.0 + 0.5) / 6)
    w = soft.sparse[soft.index["va|put|+Near(x)"]] - soft.sparse[soft.index["near|put"]]
    assert w > 0
    assert not np.array_equal(soft.sparse, closest.sparse)
    with pytest.raises(ValueError, match="unknown ranker target"):
        fit(lists, l2=1e-3, target="best")


def _expected_jaccard(lists: list[list[RankItem]], ranker: SparseRanker) -> float:
    """Mean Σ p(c)·J(c) of the lists under the ranker's softmax."""
    out = []
    for items in lists:
        s = np.array([item_score(ranker)(it) for it in items])
        p = np.exp(s - s.max()) / np.exp(s - s.max()).sum()
        out.append(float(p @ [it.quality for it in items]))
    return float(np.mean(out))


def test_the_risk_target_maximizes_the_expected_jaccard_the_choice_uses() -> None:
    """``target="risk"`` starts from the closest-target weights and raises each list's
    expected Jaccard under the softmax (minimum-risk training), the penalty on the distance
    from where it started: it ends higher than the closest target and ranks the same first;
    deterministic."""
    lists = _lists()
    closest, risk = fit(lists, l2=1e-4), fit(lists, l2=1e-4, target="risk")
    assert risk.meta["target"] == "risk"
    assert _expected_jaccard(lists, risk) > _expected_jaccard(lists, closest)
    assert top1_quality(lists, item_score(risk)) == pytest.approx((5 * 1.0 + 0.5) / 6)
    again = fit(lists, l2=1e-4, target="risk")
    assert np.array_equal(again.sparse, risk.sparse)


def test_the_changes_target_counts_only_what_a_form_changes() -> None:
    """``changes``: a literal that holds already asks the plan for nothing, so the form with
    it (lower Jaccard as written) and the form without it are both the target, where
    ``closest`` puts only the shorter one first."""
    from envlex.world.environment import atom
    from envlex.world.outcome import changes, jaccard

    before = {atom("On", "Cup_1", "Sink_1")}
    gold = lf("(Grasping Robot Cup_1) & !(On Cup_1 Sink_1)").postcondition
    short = lf("(Grasping Robot Cup_1) & !(On Cup_1 Sink_1)").postcondition
    noop = lf("(Grasping Robot Cup_1) & !(On Cup_1 Sink_1) & !(On Cup_1 Table_1)").postcondition
    assert changes(noop, before) == short and changes(short, before) == short
    assert changes(lf("(On Cup_1 Sink_1)").postcondition, before) == frozenset()

    def item(name: str, post: frozenset[Literal]) -> RankItem:
        return RankItem(np.zeros(N_FEATURES), (name,), jaccard(post, gold), 0.0,
                        jaccard(changes(post, before), gold))  # fmt: skip

    lists = [[item("va|take|short", short), item("va|take|noop", noop),
              item("va|take|walk", lf("(Near Robot Cup_1)").postcondition)]] * 3  # fmt: skip
    closest, ch = fit(lists, l2=1e-3), fit(lists, l2=1e-3, target="changes")
    assert ch.meta["target"] == "changes"
    c, k = closest.index, ch.index
    assert closest.sparse[c["va|take|short"]] > closest.sparse[c["va|take|noop"]]
    assert ch.sparse[k["va|take|short"]] == pytest.approx(ch.sparse[k["va|take|noop"]])
    assert ch.sparse[k["va|take|noop"]] > ch.sparse[k["va|take|walk"]]


def test_lists_without_a_close_candidate_are_left_out() -> None:
    ranker = fit([[_item(0.0, "a"), _item(0.0, "b")]], l2=1e-3)
    assert ranker.meta["lists"] == 0 and ranker.names == ()


def test_without_verb_zeroes_exactly_the_indicators_naming_it() -> None:
    ranker = fit(_lists(), l2=1e-3)
    assert ranker.verbs == {"put", "take"}
    hidden = ranker.without_verb("put")
    assert hidden.verbs == {"take"}
    for name, before, after in zip(ranker.names, ranker.sparse, hidden.sparse, strict=True):
        names_put = name.split("|")[1] == "put"
        assert after == (0.0 if names_put else before)
    pv = SparseRanker(np.zeros(N_FEATURES), ("pv|put|take|a", "hc|put|Cup"), np.ones(2))
    assert list(pv.without_verb("take").sparse) == [0.0, 1.0]  # a head is not a verb


def test_json_round_trip_and_bad_lengths() -> None:
    ranker = fit(_lists(), l2=1e-3)
    back = SparseRanker.from_json(ranker.to_json())
    assert back.names == ranker.names and np.array_equal(back.sparse, ranker.sparse)
    data = ranker.to_json()
    data["sparse"] = data["sparse"][:-1]
    with pytest.raises(ValueError, match="match"):
        SparseRanker.from_json(data)
    data = ranker.to_json()
    data["dense"][0] = float("nan")
    with pytest.raises(ValueError, match="finite"):
        SparseRanker.from_json(data)


def test_reranker_reorders_a_known_verb_and_leaves_an_unknown_one() -> None:
    env = kitchen()
    walk, place = lf("(Near Robot Cup_1)"), lf("(On Cup_1 Table_1)")
    feats = np.zeros(N_FEATURES)
    ranked = [Scored(walk, "search", 2.0, feats), Scored(place, "search", 1.0, feats)]
    ranker = SparseRanker(np.zeros(N_FEATURES), ("va|put|+On(x,x)",), np.array([3.0]))
    out = Reranker(ranker)(_clause("put", "cup"), None, env, ranked)
    assert [c.form for c in out] == [place, walk] and out[0].score == pytest.approx(3.0)
    same = Reranker(ranker)(_clause("nuke", "cup"), None, env, ranked)
    assert same == ranked  # a verb without indicators keeps the CRF's order


def test_an_unknown_verb_is_ranked_by_the_unseen_verb_ranker_over_any_verb() -> None:
    env = kitchen()
    walk, place = lf("(Near Robot Cup_1)"), lf("(On Cup_1 Table_1)")
    feats = np.zeros(N_FEATURES)
    ranked = [Scored(walk, "search", 2.0, feats), Scored(place, "search", 1.0, feats)]
    unseen = SparseRanker(np.zeros(N_FEATURES), (f"near|{ANY_VERB}",), np.array([-4.0]))
    ranker = SparseRanker(
        np.zeros(N_FEATURES), ("va|put|+Near(Robot,x)",), np.array([5.0]), unseen=unseen
    )
    out = Reranker(ranker)(_clause("nuke", "cup"), None, env, ranked)
    assert [c.form for c in out] == [place, walk]  # "only walks up to it" learned as bad
    assert out[1].score == pytest.approx(-4.0)
    known = Reranker(ranker)(_clause("put", "cup"), None, env, ranked)
    assert [c.form for c in known] == [walk, place]  # a known verb: the main ranker
    entry = [Scored(walk, "lexicon", 2.0, feats), Scored(place, "search", 1.0, feats)]
    kept = Reranker(ranker)(_clause("nuke", "cup"), None, env, entry)
    assert kept == entry  # the lexicon has the verb: not the unseen-verb ranker's kind of list
    back = SparseRanker.from_json(ranker.to_json())
    assert back.unseen is not None and back.unseen.names == unseen.names
    assert np.array_equal(back.unseen.sparse, unseen.sparse)
    assert SparseRanker.from_json(unseen.to_json()).unseen is None


def test_fit_unseen_leaves_out_the_lists_of_the_excluded_verb() -> None:
    from envlex.model.ranker_train import fit_unseen

    star = ANY_VERB
    lists = [
        ("fill", [_item(0.0, f"near|{star}"), _item(1.0, f"va|{star}|+State(x,Water)")]),
        ("put", [_item(0.0, f"va|{star}|+State(x,Water)"), _item(1.0, f"va|{star}|+On(x,x)")]),
    ]
    both = fit_unseen(lists, 1e-3)
    assert set(both.names) == {f"near|{star}", f"va|{star}|+State(x,Water)", f"va|{star}|+On(x,x)"}
    without_fill = fit_unseen(lists, 1e-3, exclude="fill")
    assert f"near|{star}" not in without_fill.names  # only the fill list had it
    assert without_fill.meta["lists"] == 1 and without_fill.meta["excluded"] == "fill"


def test_families_dropped_by_the_switches() -> None:
    from envlex.model.ranker_families import ORDER, Families, dropped

    assert ORDER == ("rg", "ws", "wp", "lx", "rw", "vr", "pt", "nm", "rq", "dk")
    assert dropped(frozenset(ORDER)) == ()
    assert dropped(frozenset()) == ORDER
    assert dropped(frozenset(ORDER) - {"rq", "nm"}) == ("nm", "rq")  # in family order
    # each ranker reads only its own switches; wp has one switch for both
    fam = Families.from_switches({"roles": True, "unseen_words": True, "word_predicates": True})
    assert fam.main == {"rg", "wp"} and fam.unseen == {"rg", "ws", "wp"}  # unseen_roles: on
    assert Families.from_switches({"unseen_roles": False}).unseen == frozenset()
    # vr and rq are the main ranker's only, lx the unseen-verb ranker's only
    every = Families.from_switches({k: True for pair in _switch_keys() for k in pair})
    assert every.main == set(ORDER) - {"lx"} and every.unseen == set(ORDER) - {"vr", "rq"}
    assert every.dropped() == ("lx",) and every.dropped(unseen=True) == ("vr", "rq")


def test_families_round_trip_through_the_meta_and_come_from_the_config() -> None:
    from envlex.model.ranker_families import Families
    from envlex.model.train import TrainConfig

    tcfg = TrainConfig.from_config({"ranker_relations": True, "ranker_unseen_kinds": True})
    fam = Families.from_config(tcfg)
    assert "rw" in fam.main and "rw" not in fam.unseen and "dk" in fam.unseen
    assert fam.main == {"pt", "nm", "dk", "rw"}  # the defaults' main families, and rw
    assert Families.from_switches(fam.meta()) == fam
    assert "unseen_kinds" not in fam.meta(unseen=False) and fam.meta()["unseen_kinds"] is True


def _switch_keys() -> list[tuple[str, ...]]:
    from envlex.model.ranker_families import SWITCHES

    return [tuple(k for k in pair if k is not None) for pair in SWITCHES.values()]


def test_kind_indicators_pair_what_a_description_grounds_to_with_each_mapped_kind() -> None:
    """dk: the category of each described object × the category of each object a candidate
    maps, so that "the kettle", "the pot" and "it", grounded to one kettle, fire the same
    indicators where ``hc`` names their words; none when the ranker skips the family, and
    a category never counts as a verb when a protocol hides one."""
    env = kitchen()
    form = lf("(On Kettle StoveFire_3) & (Near Robot StoveFire_3)")
    fired = []
    for head in ("kettle", "pot", "it"):
        put = Clause("put", (Description(head, head), Description("stove", "stove")), (),
                     f"put the {head} on the stove")  # fmt: skip
        ctx = rank_context(put, None, env.atoms, {"Kettle": "d0", "Stove": "d1"})
        names = indicators(ctx, form, "search")
        fired.append(sorted(n for n in names if n.startswith("dk|")))
        assert f"hc|{head}|Kettle" in names
        assert not any(n.startswith("dk|") for n in indicators(ctx, form, "x", frozenset({"dk"})))
    assert fired[0] == fired[1] == fired[2]
    assert {"dk|Kettle|Kettle", "dk|Kettle|StoveFire", "dk|Stove|StoveFire"} <= set(fired[0])
    ranker = SparseRanker(np.zeros(N_FEATURES), ("dk|put|Cup", "va|put|x"), np.ones(2))
    assert list(ranker.without_verb("put").sparse) == [1.0, 0.0]
    from envlex.model.train import TrainConfig

    assert TrainConfig().ranker_kinds and not TrainConfig().ranker_unseen_kinds


def test_name_indicators_tell_apart_objects_of_one_kind_the_text_leaves_open() -> None:
    """nm: a literal over one of several objects of a kind no description names (a burner
    for "the stove") with the objects' names, so the ranker can learn which burner people
    use; none over an object named by its kind alone or of a described kind (which cup, the
    text says), and none when the ranker skips the family; both rankers weigh it."""
    env = kitchen()
    put = Clause("put", (Description("kettle", "kettle"), Description("stove", "stove")),
                 (), "put the kettle and the cup on the stove")  # fmt: skip
    ctx = rank_context(put, None, env.atoms, {"Kettle": "d0", "Stove": "d1", "Cup_1": "d2"})
    form = lf("(On Kettle StoveFire_3) & (Near Robot StoveFire_3) & !(On Cup_2 Sink)")
    nm = sorted(n for n in indicators(ctx, form, "search") if n.startswith("nm|"))
    assert nm == ["nm|+Near(Robot,StoveFire_3)", "nm|+On(Kettle,StoveFire_3)"]
    plain = indicators(ctx, lf("(state Kettle Water) & (Grasping Robot Cup_1)"), "search")
    assert not any(n.startswith("nm|") for n in plain)
    assert not any(n.startswith("nm|") for n in indicators(ctx, form, "x", frozenset({"nm"})))
    from envlex.model.train import TrainConfig

    assert TrainConfig().ranker_names and TrainConfig().ranker_unseen_names


def test_particle_indicators_pair_the_verbs_particle_with_what_changes() -> None:
    """pt: the particle (the parse's, or the word after the verb in the sentence when the
    corpus parse dropped it) × each literal's sign and predicate, a state literal's state
    name, ``match`` when the state name holds the particle, and ``power`` for "on" / "off"
    and a state that says an appliance runs (a burner's too, whose name holds no "on"):
    "turn on" and "turn off" differ in the sign, whatever the verb."""
    env = kitchen()
    on = Clause("turn", (Description("TV", "TV"),), (), ". Turn on the TV")
    ctx = rank_context(on, None, env.atoms)
    assert ctx.particles == ("on",)
    names = indicators(ctx, lf("(state Cup_1 IsOn) & !(On Cup_1 Sink_1)"), "search")
    assert sorted(n for n in names if n.startswith("pt|")) == [
        "pt|on|+IsOn",
        "pt|on|+match",
        "pt|on|+power",
        "pt|on|-On",
    ]
    off = Clause("switch", (Description("tap", "tap"),), (), "", particles=("off",))
    def pt(post: str) -> list[str]:
        names = indicators(rank_context(off, None, env.atoms), lf(post), "x")
        return sorted(n for n in names if n.startswith("pt|"))

    assert pt("!(state Cup_1 TapIsOn)") == ["pt|off|-TapIsOn", "pt|off|-power"]
    assert pt("!(state Cup_1 StoveFire2)") == ["pt|off|-StoveFire2", "pt|off|-power"]
    assert pt("!(state Cup_1 DoorIsOpen)") == ["pt|off|-DoorIsOpen"]  # a door: not power
    # no particle, or the family skipped: none
    put = Clause("put", (Description("cup", "cup"),), (), "put the cup on the sink")
    assert rank_context(put, None, env.atoms).particles == ()
    skipped = indicators(ctx, lf("(state Cup_1 IsOn)"), "search", frozenset({"pt"}))
    assert not any(n.startswith("pt|") for n in skipped)
    from envlex.model.train import TrainConfig

    # the main ranker weighs it, the unseen-verb ranker does not (docs/model.md)
    assert TrainConfig().ranker_particles and not TrainConfig().ranker_unseen_particles


def test_relation_indicators_name_each_literal_by_the_objects_a_relation_word_links() -> None:
    """rw: per relation word, each literal with the relation's two objects as L and T, the
    robot as R and any other object as o, a state literal without its state name; none for a
    clause without relations, and none when the ranker skips the family."""
    from envlex.world.instruction import Relation

    env = kitchen()
    zap = Clause("zap", (Description("cup", "cup"), Description("sink", "sink")),
                 (Relation(0, 1, "in"),))  # fmt: skip
    ctx = rank_context(zap, None, env.atoms, {"Cup_1": "d0", "Sink_1": "d1"})
    assert ctx.relations == (("in", 0, 1),)
    form = lf("(In Cup_1 Sink_1) & (state Sink_1 TapIsOn) & !(Grasping Robot Cup_1)")
    rw = {n for n in indicators(ctx, form, "search") if n.startswith("rw|")}
    assert rw == {"rw|in|+In(L,T)", "rw|in|+state(T)", "rw|in|-Grasping(R,L)"}
    back = rank_context(zap, None, env.atoms, {"Cup_1": "d1", "Sink_1": "d0"})
    assert "rw|in|+In(T,L)" in indicators(back, form, "search")  # the roles follow the word
    assert not any(n.startswith("rw|") for n in indicators(ctx, form, "search", frozenset({"rw"})))
    plain = rank_context(_clause("zap", "cup"), None, env.atoms, {"Cup_1": "d0"})
    assert not any(n.startswith("rw|") for n in indicators(plain, form, "search"))


def test_verb_class_indicators_pair_the_verbs_wordnet_class_with_role_literals() -> None:
    """lx: the lexicographer file of the verb's first WordNet sense × each role literal, the
    same for a verb no training text uses as for a known verb of its kind; none for a verb
    WordNet lacks."""
    from envlex.model.indicators import verb_classes

    assert verb_classes("grab") == ("verb.contact",) and verb_classes("xyzzy") == ()
    env = kitchen()
    form = lf("(On Cup_1 Sink_1)")
    snatch = rank_context(_clause("snatch", "cup"), None, env.atoms, {"Cup_1": "d0"})
    grab = rank_context(_clause("grab", "cup"), None, env.atoms, {"Cup_1": "d0"})
    names = indicators(snatch, form, "search")
    assert snatch.classes == ("verb.contact",) and "lx|verb.contact|+On(d0,o)" in names
    lx = [n for n in names if n.startswith("lx|")]
    assert lx == [n for n in indicators(grab, form, "search") if n.startswith("lx|")]
    skipped = indicators(snatch, form, "search", frozenset({"lx"}))
    assert not any(n.startswith("lx|") for n in skipped)
    odd = rank_context(_clause("xyzzy", "cup"), None, env.atoms)
    assert not any(n.startswith("lx|") for n in indicators(odd, form, "search"))


def test_fit_gives_no_weight_to_a_dropped_family() -> None:
    lists = [[_item(0.0, "near|put", "rg|+Near(R,d0)"), _item(1.0, "rg|+In(d0,d1)")]] * 3
    kept = fit(lists, 1e-3)
    assert "rg|+In(d0,d1)" in kept.names
    dropped = fit(lists, 1e-3, drop=("rg",))
    assert dropped.names == ("near|put",) and dropped.sparse[0] < 0
    assert dropped.score_names(["rg|+In(d0,d1)"], np.zeros(N_FEATURES)) == 0.0


def test_scoring_skips_the_families_a_ranker_was_fit_without() -> None:
    """A ranker fit without ws/wp does not make their names when scoring: the same score."""
    turn = Clause("turn", (Description("TV", "TV"),), (), ". Turn on the TV")
    ctx = rank_context(turn, None, kitchen().atoms)
    form = lf("(state Cup_1 IsOn) & (On Cup_1 Sink_1)")
    names = tuple(indicators(ctx, form, "search"))
    lists = [[_item(0.0, "near|turn"), RankItem(np.zeros(N_FEATURES), names, 1.0)]] * 3
    ranker = fit(lists, 1e-3, drop=("ws", "wp"))
    assert {"ws", "wp"} <= ranker.skipped and "rg" not in ranker.skipped
    feats = np.zeros(N_FEATURES)
    assert ranker.score(ctx, form, "search", feats) == ranker.score_names(names, feats)
    assert not any(n.startswith(("ws|", "wp|")) for n in indicators(ctx, form, "search",
                                                                     ranker.skipped))


def test_scores_and_fits_do_not_depend_on_the_order_of_the_indicators() -> None:
    """Indicators come from sets, whose order varies between runs (string hashing): a score
    is an exact sum, and the fit sees each candidate's indicators in vocabulary order, so two
    candidates with the same indicators tie exactly and two runs fit the same weights."""
    names = ("a|big", "b|one", "c|minus")
    ranker = SparseRanker(np.zeros(N_FEATURES), names, np.array([1e16, 1.0, -1e16]))
    feats = np.zeros(N_FEATURES)
    assert ranker.score_names(names, feats) == 1.0  # a plain left-to-right sum gives 0.0
    assert ranker.score_names(reversed(names), feats) == 1.0
    rng = np.random.default_rng(3)
    vocab = [f"va|put|{k}" for k in range(30)]

    def lists(order: int) -> list[list[RankItem]]:
        out = []
        for i in range(12):
            items = []
            for j in range(4):
                picked = [vocab[(i * 7 + j * 5 + k * 3) % 30] for k in range(9)]
                if order:
                    picked = picked[::-1]
                items.append(RankItem(rng_feats[i, j], tuple(picked), float(j == i % 4)))
            out.append(items)
        return out

    rng_feats = rng.random((12, 4, N_FEATURES))
    one, other = fit(lists(0), 1e-3), fit(lists(1), 1e-3)
    assert one.names == other.names
    assert np.array_equal(one.sparse, other.sparse) and np.array_equal(one.dense, other.dense)


def test_an_f2_target_prefers_the_candidate_that_holds_more_of_the_demonstration() -> None:
    """Demonstrated: grasp and open. A lone grasp has Jaccard 1/2 and F2 5/9; grasp and open
    with three literals more has Jaccard 2/5 and F2 10/13: "closest" puts the first first,
    "f2" the second (recall counts four times precision)."""
    from envlex.world.outcome import f_beta

    gold = {"grasp", "open"}
    short, long = {"grasp"}, {"grasp", "open", "near", "on", "in"}
    assert f_beta(short, gold, 2.0) == pytest.approx(5 / 9)
    assert f_beta(long, gold, 2.0) == pytest.approx(10 / 13)
    assert f_beta(set(), set(), 2.0) == 1.0 and f_beta({"near"}, gold, 2.0) == 0.0

    def item(name: str, cands: set[str]) -> RankItem:
        jac = len(cands & gold) / len(cands | gold)
        return RankItem(np.zeros(N_FEATURES), (name,), jac, f_beta(cands, gold, 2.0))

    lists = [[item("va|put|short", short), item("va|put|long", long)] for _ in range(4)]
    closest, f2 = fit(lists, l2=1e-3), fit(lists, l2=1e-3, target="f2")
    assert f2.meta["target"] == "f2"
    c, f = closest.index, f2.index
    assert closest.sparse[c["va|put|short"]] > closest.sparse[c["va|put|long"]]
    assert f2.sparse[f["va|put|long"]] > f2.sparse[f["va|put|short"]]


def test_an_unknown_ranker_target_in_the_configuration_fails_before_training() -> None:
    from envlex.errors import InputError
    from envlex.model.train import TrainConfig

    assert TrainConfig.from_config({"ranker_target": "soft"}).ranker_target == "soft"
    assert TrainConfig.from_config(None).ranker_target == "closest"
    one_of = "ranker_target must be one of: closest, soft, f2, risk, changes"
    with pytest.raises(InputError, match=one_of):
        TrainConfig.from_config({"ranker_target": "best"})
