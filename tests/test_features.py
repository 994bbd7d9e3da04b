"""The 16 CRF features on a small hand-made kitchen with a fake grounder."""

from __future__ import annotations

import numpy as np
from fakes import HeadGrounder

from envlex.model.features import (
    ENV_FEATURES,
    FEATURE_NAMES,
    INDEX,
    ClauseContext,
    env_mask,
    features,
)
from envlex.model.stats import (
    FeatureStats,
    PostInstance,
    abstract_key,
    abstract_pair_key,
    concrete_key,
)
from envlex.semantics.logical_form import LexicalEntry, LogicalForm, parse_postcondition
from envlex.world.environment import Environment, ObjectInfo, atom
from envlex.world.instruction import Clause, Description, Relation


def kitchen() -> Environment:
    objs = [
        ObjectInfo("Robot"),
        ObjectInfo("Cup_1", frozenset({"IsGraspable"})),
        ObjectInfo("Table_1", frozenset({"IsPlaceableOn"})),
        ObjectInfo("Sink_1", frozenset({"IsPlaceableOn"})),
        ObjectInfo("Mug_1", frozenset({"IsGraspable"})),
    ]
    return Environment.make(objs, [atom("On", "Cup_1", "Sink_1"), atom("Near", "Robot", "Sink_1")])


def form(post: str, verb: str = "put", anchoring: tuple = ()) -> LogicalForm:
    lf = LogicalForm.from_postcondition(verb, parse_postcondition(post))
    if anchoring:
        lf = LogicalForm(LexicalEntry(lf.entry.verb, lf.entry.body, anchoring), lf.mapping)
    return lf


def stats() -> FeatureStats:
    seqs = [
        [
            PostInstance("put", parse_postcondition("(On Cup_1 Table_1) & !(On Cup_1 Sink_1)")),
            PostInstance("take", parse_postcondition("(Grasping Robot Mug_1)")),
        ],
        [PostInstance("put", parse_postcondition("(On Mug_2 Table_1)"))],
    ]
    objs = [
        ObjectInfo("Cup_1", frozenset({"IsGraspable"})),
        ObjectInfo("Mug_2", frozenset({"IsGraspable"})),
    ]
    return FeatureStats.build(seqs, objs, verb_key=str.lower)


def test_sixteen_named_features_and_env_subset() -> None:
    assert len(FEATURE_NAMES) == 16 == len(set(FEATURE_NAMES))
    assert set(ENV_FEATURES) <= set(FEATURE_NAMES)
    mask = env_mask()
    assert mask.sum() == 16 - len(ENV_FEATURES) and all(mask[INDEX[n]] == 0 for n in ENV_FEATURES)


def test_keys_reduce_objects() -> None:
    lit = next(iter(parse_postcondition("(On Cup_1 Table_2)")))
    assert concrete_key(lit) == "(On Cup Table)"
    assert abstract_key(lit) == "(On ?0 ?1)"
    a, b = sorted(parse_postcondition("(On Cup_1 Table_1) & (Grasping Robot Cup_1)"))
    assert abstract_pair_key(a, b) == abstract_pair_key(b, a)
    assert "Robot" in abstract_pair_key(a, b)


def test_probabilities_from_counts() -> None:
    st = stats()
    assert st.n == 3 and st.n_verb["put"] == 2
    assert st.prob("atom_abs", "(On ?0 ?1)") == 2 / 3
    assert st.prob("atom_abs", "(On ?0 ?1)", "put") == 1.0
    assert st.prob("atom", "(On Mug Table)", "take") == 0.0
    # an unseen verb with no WordNet relative among the known verbs: the all-verb share
    assert st.prob("atom", "(On Cup Table)", "unknown-verb") == st.prob("atom", "(On Cup Table)")
    # the transition (On ?0 ?1) -> (Grasping Robot ?0) was seen once, after 1 occurrence of the prev
    assert st.transition("(On ?0 ?1)", "(Grasping Robot ?0)") == 1 / 2


def test_feature_values_on_a_hand_made_clause() -> None:
    env = kitchen()
    clause = Clause(
        "put",
        (Description.from_text("cup"), Description.from_text("table")),
        (Relation(0, 1, "on"),),
    )
    cc = ClauseContext(clause, env, HeadGrounder(), None, "put")
    st = stats()
    good = form("(On Cup_1 Table_1)", anchoring=(("?v0", "Cup_1"), ("?v1", "Table_1")))
    bad = form("(On Mug_1 Sink_1)", anchoring=(("?v0", "Cup_1"), ("?v1", "Table_1")))
    fg, fb = features(good, cc, st), features(bad, cc, st, source="search")
    assert fg.shape == (16,)
    assert fg[INDEX["obj_precision"]] == 1.0 and fg[INDEX["obj_recall"]] == 1.0
    assert fb[INDEX["obj_precision"]] == 0.0
    assert fg[INDEX["relation_consistency"]] == 1.0 and fb[INDEX["relation_consistency"]] == 0.0
    assert fg[INDEX["anchor_similarity"]] == 1.0
    # Mug vs Cup: different category, same affordances in the statistics -> half credit
    assert 0 < fb[INDEX["anchor_similarity"]] < 1
    assert fg[INDEX["source_search"]] == 0.0 and fb[INDEX["source_search"]] == 1.0
    assert fg[INDEX["p_atom"]] == 1 / 3 and fg[INDEX["p_atom_verb"]] == 1 / 2
    assert fg[INDEX["p_atom_abs_verb"]] == 1.0
    # already true now -> a no-op: env features say so
    noop = form("(On Cup_1 Sink_1)")
    fn = features(noop, cc, st)
    assert fn[INDEX["env_false_share"]] == 0.0 and fn[INDEX["env_object_change"]] == 0.0
    assert fg[INDEX["env_false_share"]] == 1.0 and fg[INDEX["env_object_change"]] == 1.0
    # walking up to the cup changes neither described object
    near = features(form("(Near Robot Cup_1)"), cc, st, source="search")
    assert near[INDEX["env_false_share"]] == 1.0 and near[INDEX["env_object_change"]] == 0.0


def test_transition_feature_uses_previous_form() -> None:
    env = kitchen()
    cc = ClauseContext(
        Clause("take", (Description.from_text("mug"),)), env, HeadGrounder(), None, "take"
    )
    st = stats()
    prev = form("(On Cup_1 Table_1) & !(On Cup_1 Sink_1)")
    cur = form("(Grasping Robot Mug_1)", verb="take")
    with_prev = features(cur, cc, st, prev=prev)
    without = features(cur, cc, st)
    assert without[INDEX["transition"]] == 0.0 < with_prev[INDEX["transition"]]
    np.testing.assert_array_equal(
        np.delete(with_prev, INDEX["transition"]), np.delete(without, INDEX["transition"])
    )


def test_stats_round_trip_json() -> None:
    st = stats()
    back = FeatureStats.from_json(st.to_json())
    assert back.to_json() == st.to_json()


def test_probability_features_ignore_literal_order_and_memo() -> None:
    """Same literals built in another order, with or without a memo: identical values; the
    single-literal features are the means of the literal probabilities, the pair features the
    mean Jaccard of the form's pairs with each training postcondition's pairs."""
    import itertools
    import statistics

    from envlex.model.features import _literal_probs, _prob_features
    from envlex.model.stats import _category, concrete_pair_key
    from envlex.world.environment import Literal

    st = stats()
    text = ["(On Cup_1 Table_1)", "!(On Cup_1 Sink_1)", "(Near Robot Table_1)", "(On Mug_1 Sink_1)"]
    forward = frozenset(parse_postcondition(" & ".join(text)))
    backward = frozenset(reversed(list(parse_postcondition(" & ".join(reversed(text))))))
    memo: dict = {}
    plain = _prob_features(forward, "put", st)
    assert plain == _prob_features(backward, "put", st) == _prob_features(forward, "put", st, memo)
    assert _prob_features(backward, "put", st, memo) == plain  # memo hits, other order
    lits: list[Literal] = sorted(forward)
    singles = [_literal_probs(x, "put", st) for x in lits]
    assert np.allclose(plain[:4], [statistics.fmean(c) for c in zip(*singles, strict=True)])

    def pairs(post):  # noqa: ANN001, ANN202
        return {concrete_pair_key(a, b) for a, b in itertools.combinations(sorted(post), 2)}

    def jac(a, b):  # noqa: ANN001, ANN202
        return len(a & b) / len(a | b) if a | b else 1.0

    mine = pairs(forward)
    cats = {_category(o) for lit in forward for o in lit.atom.args if o != "Robot"}
    shared = [
        p
        for _, p in st.posts
        if cats & {_category(o) for lit in p for o in lit.atom.args if o != "Robot"}
    ]
    put = [p for v, p in st.posts if v == "put"]
    assert plain[4] == statistics.fmean(jac(mine, pairs(p)) for p in shared)
    assert plain[5] == statistics.fmean(jac(mine, pairs(p)) for p in put)
    assert 0 < plain[5] < 1


def test_abstract_keys_of_an_entry_body_are_those_of_its_groundings() -> None:
    from envlex.model.features import _body_keys
    from envlex.model.stats import family_keys as _family_keys

    lf = form("(On Cup_1 Table_1) & !(On Cup_1 Sink_1) & (Near Robot Table_1)")
    for fam in ("a1", "a2"):
        assert _body_keys(fam, lf.entry.body) == _family_keys(fam, lf.postcondition)
    assert _body_keys("c2", lf.entry.body) != _family_keys("c2", lf.postcondition)


def test_a_lone_near_atom_has_no_pair_overlap() -> None:
    """The search's old failure: a single frequent literal scored its mean probability on the
    pair features too. Now a one-literal form overlaps only with one-literal postconditions."""
    seqs = [
        [
            PostInstance(
                "put",
                parse_postcondition(
                    "(On Cup_1 Table_1) & (Near Robot Table_1) & !(Grasping Robot Cup_1)"
                ),
            )
        ]
        for _ in range(3)
    ]
    st = FeatureStats.build(seqs, verb_key=str.lower)
    env = kitchen()
    clause = Clause("put", (Description.from_text("cup"), Description.from_text("table")))
    cc = ClauseContext(clause, env, HeadGrounder(), None, "put")
    lone = features(form("(Near Robot Table_1)"), cc, st, source="search")
    full = features(
        form("(On Cup_1 Table_1) & (Near Robot Table_1) & !(Grasping Robot Cup_1)"),
        cc,
        st,
        source="search",
    )
    for name in ("p_pair", "p_pair_verb", "p_pair_abs", "p_pair_abs_verb"):
        assert lone[INDEX[name]] == 0.0 and full[INDEX[name]] == 1.0, name
    assert lone[INDEX["p_atom_abs_verb"]] == full[INDEX["p_atom_abs_verb"]] == 1.0


def test_an_unseen_verb_borrows_from_its_wordnet_neighbours() -> None:
    from envlex.language.verb_neighbours import neighbours

    st = stats()
    near = dict(neighbours("place", ["put", "take"]))
    assert near.get("put", 0.0) > 0.5 > near.get("take", 0.0)
    borrowed = st.prob("atom_abs", "(On ?0 ?1)", "place")
    # between the all-verb share (2/3) and put's (1.0)
    assert st.prob("atom_abs", "(On ?0 ?1)") < borrowed < st.prob("atom_abs", "(On ?0 ?1)", "put")


def test_anchor_similarity_counts_an_object_the_text_names() -> None:
    """An entry anchored to a cup, instantiated with the mug the text asks for: the text's
    support (ρ = 1 for "mug") makes up for the other category; an undescribed mug gets only
    the affordance credit."""
    env = kitchen()
    st = stats()
    anchored = form("(On Mug_1 Table_1)", anchoring=(("?v0", "Cup_1"), ("?v1", "Table_1")))
    named = ClauseContext(
        Clause("put", (Description.from_text("mug"), Description.from_text("table"))),
        env,
        HeadGrounder(),
        None,
        "put",
    )
    unnamed = ClauseContext(
        Clause("put", (Description.from_text("it"), Description.from_text("table"))),
        env,
        HeadGrounder(),
        None,
        "put",
    )
    a_named = features(anchored, named, st)[INDEX["anchor_similarity"]]
    a_unnamed = features(anchored, unnamed, st)[INDEX["anchor_similarity"]]
    assert a_named == 1.0
    assert 0.5 < a_unnamed < 1.0  # the table matches, the mug gets half of the affordance share
    unanchored = form("(On Mug_1 Table_1)")
    assert features(unanchored, named, st)[INDEX["anchor_similarity"]] == 0.0


def test_shared_probability_features_equal_a_fresh_computation() -> None:
    """The memo that shares features 4–11 between forms of one body whose objects have the
    same categories gives what each form computes on its own (no memo), for a second object
    of the same category, for another category, and for a body the memo cannot key (a
    non-injective mapping), which takes the direct path."""
    from envlex.model.features import _category_key, _prob_features

    env = Environment.make(
        [
            ObjectInfo("Robot"),
            ObjectInfo("Cup_1", frozenset({"IsGraspable"})),
            ObjectInfo("Cup_2", frozenset({"IsGraspable"})),
            ObjectInfo("Mug_1", frozenset({"IsGraspable"})),
            ObjectInfo("Table_1", frozenset({"IsPlaceableOn"})),
            ObjectInfo("Sink_1", frozenset({"IsPlaceableOn"})),
        ],
        [],
    )
    clause = Clause("put", (Description.from_text("cup"), Description.from_text("table")))
    entry = form("(On Cup_1 Table_1) & !(On Cup_1 Sink_1) & (Near Robot Table_1)").entry
    mappings = [
        ("Cup_1", "Table_1", "Sink_1"),
        ("Cup_2", "Table_1", "Sink_1"),  # same categories as the first: a memo hit
        ("Mug_1", "Table_1", "Sink_1"),
        ("Cup_1", "Sink_1", "Table_1"),
    ]
    st = stats()
    cc = ClauseContext(clause, env, HeadGrounder(), verb="put")
    for objs in mappings:
        mapping = dict(zip(entry.variables, objs, strict=True))
        lf = LogicalForm.of(entry, mapping)
        fresh = _prob_features(lf.postcondition, "put", stats(), None, entry.body)
        assert _category_key(lf) is not None
        assert features(lf, cc, st)[3:11].tolist() == fresh
    clash = LogicalForm(entry, (("?v0", "Cup_1"), ("?v1", "Cup_1"), ("?v2", "Sink_1")))
    assert _category_key(clash) is None
    assert features(clash, cc, st)[3:11].tolist() == _prob_features(
        clash.postcondition, "put", stats(), None, entry.body
    )


def test_features_without_the_environment_give_the_masked_score() -> None:
    """``with_env=False`` zeroes exactly the environment features, so a score whose weights
    mask them (how mappings are chosen) is the same as with every feature computed."""
    env = kitchen()
    clause = Clause("put", (Description.from_text("cup"), Description.from_text("table")))
    cc = ClauseContext(clause, env, HeadGrounder(), verb="put")
    lf = form("(On Cup_1 Table_1) & !(On Cup_1 Sink_1)")
    full, bare = features(lf, cc, stats()), features(lf, cc, stats(), with_env=False)
    env_ix = [INDEX[n] for n in ENV_FEATURES]
    assert all(full[i] > 0 for i in env_ix) and not bare[env_ix].any()
    others = [i for i in range(len(FEATURE_NAMES)) if i not in env_ix]
    assert full[others].tolist() == bare[others].tolist()
    w = np.linspace(-1.0, 1.0, len(FEATURE_NAMES)) * env_mask()
    assert float(full @ w) == float(bare @ w)


def test_an_unseen_verbs_overlap_does_not_depend_on_what_was_asked_before() -> None:
    # an unseen verb borrows from all verbs, whose concrete families count only postconditions
    # sharing a category: the memo must keep one value per category set, not the first one
    from envlex.model.stats import family_keys, post_categories
    from envlex.semantics.lexicon import training_instances
    from envlex.world.demo_set import load_demo_examples

    examples = load_demo_examples()
    posts = [t.postcondition for t in training_instances(examples) if t.postcondition]
    first = posts[0]
    other = next(p for p in posts if post_categories(p) != post_categories(first))
    keys = family_keys("c2", first)

    def asked(order: list[frozenset]) -> dict[frozenset, float]:
        st = FeatureStats.from_examples(examples)
        return {
            post_categories(p): st.overlap("c2", keys, post_categories(p), "frobnicate")
            for p in order
        }

    assert asked([first, other]) == asked([other, first])


def test_an_unanchored_forms_features_depend_only_on_its_postcondition() -> None:
    """Inference keeps one φ per postcondition for unanchored forms (the search scores quick
    forms and returns canonical ones): every numbering of the variables of the same ground
    postcondition, after each of several previous forms, gets the same vector."""
    import itertools

    from envlex.semantics.logical_form import substitute

    env = kitchen()
    clause = Clause("put", (Description.from_text("cup"), Description.from_text("table")))
    post = parse_postcondition("(On Cup_1 Table_1) & !(On Cup_1 Sink_1) & (Near Robot Table_1)")
    objs = ["Cup_1", "Sink_1", "Table_1"]
    for prev in (None, form("(Grasping Robot Cup_1)", "take")):
        vectors = set()
        for order in itertools.permutations(objs):
            numbering = {o: f"?v{k}" for k, o in enumerate(order)}
            body = substitute(post, numbering)
            entry = LexicalEntry("put", body, (), "search")
            lf = LogicalForm(entry, tuple(sorted((v, o) for o, v in numbering.items())))
            assert lf.postcondition == post
            for source in ("search", "lexicon"):
                cc = ClauseContext(clause, env, HeadGrounder(), verb="put")
                vectors.add((source, tuple(features(lf, cc, stats(), prev, source).tolist())))
        assert len(vectors) == 2  # one per source, whatever the numbering


def test_overlap_index_answers_as_a_loop_over_the_postconditions() -> None:
    """``rows`` and ``expected_jaccard`` against a plain loop over random key sets, verbs and
    categories (keys no set holds included: their Jaccard is 0)."""
    import random

    import pytest

    from envlex.model.overlap import OverlapIndex

    rng = random.Random(7)
    keys = [f"k{i}" for i in range(12)]
    cats = [f"C{i}" for i in range(6)]
    n = 60
    sets = [frozenset(rng.sample(keys, rng.randint(1, 4))) for _ in range(n)]
    verbs = [rng.choice(["put", "take", "fill"]) for _ in range(n)]
    categories = [frozenset(rng.sample(cats[:5], rng.randint(0, 2))) for _ in range(n)]
    index = OverlapIndex(sets, verbs, categories)
    for _ in range(200):
        verb = rng.choice([None, "put", "take", "wash"])
        want = rng.choice([None, frozenset(rng.sample(cats, rng.randint(0, 3)))])
        rows = index.rows(verb, want)
        loop = [
            i
            for i in range(n)
            if (verb is None or verbs[i] == verb) and (want is None or categories[i] & want)
        ]
        assert rows.tolist() == loop
        form = frozenset(rng.sample(keys + ["absent"], rng.randint(1, 3)))
        jac = [len(form & sets[i]) / len(form | sets[i]) for i in loop]
        assert index.expected_jaccard(form, rows) == pytest.approx(
            sum(jac) / len(jac) if jac else 0.0, abs=1e-12
        )
        # the same keys again under another population reuse their intersections: the same
        # answer as an index that never saw them
        other = index.rows(rng.choice([None, "put", "fill"]))
        fresh = OverlapIndex(sets, verbs, categories)
        assert index.expected_jaccard(form, other) == fresh.expected_jaccard(form, other)
