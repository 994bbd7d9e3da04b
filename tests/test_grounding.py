"""Tests of grounding (ρ) and word alignments, on tiny hand-made environments and corpora."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from conftest import needs_veil

from envlex.cli import main
from envlex.errors import InputError
from envlex.language.alignment import WordAlignment, alignment_pairs, train_alignment
from envlex.language.grounding import (
    SOURCES,
    Grounder,
    GroundingContext,
    GroundingTrainer,
    grounding_items,
    item_table,
)
from envlex.language.lexical import hypernym_paths, import_nltk, wordnet, wup_similarity
from envlex.language.name_match import name_words, wordnet_similarity
from envlex.world.environment import Environment, ObjectInfo, atom
from envlex.world.instruction import Description
from envlex.world.veil import load_corpus, tuning_split


def env_of(*names: str, states: tuple[tuple[str, str], ...] = ()) -> Environment:
    return Environment.make(
        [ObjectInfo("Robot"), *(ObjectInfo(n) for n in names)],
        [atom("state", o, s) for o, s in states],
    )


D = Description.from_text


# --------------------------------------------------------------------------- the sources


def test_name_words_split_camel_case_and_of() -> None:
    assert name_words("BagOfChips_1").words == ("bag", "of", "chips")
    assert name_words("BagOfChips_1").heads == {"bag", "chips"}
    assert name_words("StoveFire_2").words == ("stove", "fire")
    assert name_words("Tv_1PowerButton").words == ("tv", "power", "button")
    assert name_words("Counter1_1").words == ("counter",)


def test_category_match_chips_to_bag_of_chips() -> None:
    env = env_of("BagOfChips_1", "Bowl_1", "CoffeeTable_1", "Beer_1")
    g = Grounder.untrained(sources={"category"})
    assert g.best(D("chips"), env) == "BagOfChips_1"
    assert g.best(D("table"), env) == "CoffeeTable_1"
    ranked = g.rank(D("chips"), env)
    assert [n for n, _ in ranked][0] == "BagOfChips_1"
    assert sorted(n for n, _ in ranked) == sorted(env.names)  # every object, once
    assert all(0.0 <= r <= 1.0 for _, r in ranked)
    assert g.best(D("spaceship"), env) is None


def test_category_prefers_the_object_over_its_parts() -> None:
    env = env_of("Tv_1", "Tv_1PowerButton", "TvTable_1")
    g = Grounder.untrained()
    ranked = g.rank(D("tv"), env)
    assert ranked[0][0] == "Tv_1"
    assert ranked[0][1] > ranked[1][1] > 0
    assert g.best(D("tv table"), env) == "TvTable_1"
    assert g.best(D("power button"), env) == "Tv_1PowerButton"


def test_state_metonymy() -> None:
    env = env_of("Mug_1", "Glass_1", "Kettle", states=(("Mug_1", "Coffee"), ("Kettle", "Water")))
    g = Grounder.untrained()
    assert g.best(D("coffee"), env) == "Mug_1"
    assert g.best(D("water"), env) == "Kettle"
    assert g.without("state").best(D("coffee"), env) is None
    # the same description in an environment where the mug is empty
    assert g.best(D("coffee"), env_of("Mug_1", "Glass_1")) is None


def test_category_beats_state_when_both_apply() -> None:
    env = env_of("BagOfChips_1", "Bowl_1", states=(("Bowl_1", "HasChips"),))
    assert Grounder.untrained().best(D("chips"), env) == "BagOfChips_1"


def test_wordnet_synonymy_and_hyponymy() -> None:
    env = env_of("Loveseat_1", "Pillow_1", "Tv_1", "Kettle", "Sink")
    g = Grounder.untrained()
    assert g.best(D("couch"), env) == "Loveseat_1"
    assert g.best(D("television"), env) == "Tv_1"
    assert g.best(D("pot"), env) == "Kettle"
    assert Grounder.untrained(sources={"category"}).best(D("couch"), env) is None
    assert wordnet_similarity("couch", "loveseat") > wordnet_similarity("couch", "armchair") > 0
    assert wordnet_similarity("couch", "pillow") == 0.0
    assert wordnet_similarity("television", "tv") == 1.0


def test_wup_similarity_is_nltks_wu_palmer() -> None:
    # every pair of senses of household nouns, and of the first senses of household verbs
    # (whose hierarchies nltk joins under a simulated root), both orders: the kept tables
    # must give nltk's score to the last bit, since ρ and the verb neighbours depend on it
    nouns = "cup mug kettle pot stove fridge sink faucet couch sofa pillow tv book bag chips"
    verbs = "take grab put place fill pour boil heat microwave nuke turn switch open wash throw"
    # (envlex's reader and nltk's on the same files: the synsets are matched by name)
    import warnings

    import_nltk()
    from nltk.corpus.reader.wordnet import WordNetCorpusReader

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        theirs = WordNetCorpusReader(str(wordnet().root), None)
    senses = [s for w in nouns.split() for s in wordnet().synsets(w, "n")]
    senses += [s for w in verbs.split() for s in wordnet().synsets(w, "v")[:4]]
    nltk_of = {s: theirs.synset(s.name()) for s in senses}
    pairs = [(x, y) for x in senses for y in senses]
    assert len(pairs) > 10000
    ours = [wup_similarity(x, y) for x, y in pairs]
    assert ours == [nltk_of[x].wup_similarity(nltk_of[y]) or 0.0 for x, y in pairs]
    for s in senses:  # the kept tables are nltk's least hypernym distances
        least: dict = {}
        for a, d in nltk_of[s].hypernym_distances():
            least[a.name()] = min(d, least.get(a.name(), d))
        assert {a.name(): d for a, d in hypernym_paths(s).items()} == least


def test_pronoun_prefers_recently_used_objects() -> None:
    env = env_of("Cup_1", "Bowl_1", "Plate_1", "Spoon_1")
    ctx = GroundingContext(("Cup_1", "Bowl_1", "Cup_1", "Plate_1"))
    assert ctx.recency == {"Cup_1": 0.75, "Bowl_1": 0.5, "Plate_1": 1.0}
    g = Grounder.untrained()
    ranked = g.rank(D("it"), env, ctx)
    assert [n for n, _ in ranked[:3]] == ["Plate_1", "Cup_1", "Bowl_1"]
    assert ranked[3][1] == 0.0
    assert g.best(D("it"), env) is None  # nothing used yet
    assert g.without("recency").best(D("it"), env, ctx) is None
    # nouns are grounded by their words first, recency only breaks ties
    env2 = env_of("Cup_1", "Cup_2")
    assert g.best(D("cup"), env2) == "Cup_1"
    assert g.best(D("cup"), env2, GroundingContext(("Cup_2",))) == "Cup_2"


def test_context_from_actions_leaves_out_the_robot() -> None:
    from envlex.world.action import Action

    ctx = GroundingContext.from_actions(
        [Action.parse("moveto Kettle"), Action.parse("keep Kettle On Sink")]
    )
    assert ctx.recent == ("Kettle", "Kettle", "Sink")


# --------------------------------------------------------------------------- alignments

PAIRS = [
    (("pot", "burner"), ("Kettle", "StoveFire")),
    (("pot",), ("Kettle", "Sink")),
    (("pot",), ("Kettle",)),
    (("burner",), ("StoveFire",)),
    (("mug", "counter"), ("Mug", "Counter")),
    (("mug",), ("Mug",)),
    (("burner", "mug"), ("StoveFire", "Mug")),
]


def test_ibm_alignment_learns_from_a_tiny_parallel_set() -> None:
    al = train_alignment(PAIRS, iterations=10)
    assert al.top("pot", 1)[0][0] == "Kettle"
    assert al.top("burner", 1)[0][0] == "StoveFire"
    assert al.prob("burner", "StoveFire") > 0.5 > al.prob("burner", "Kettle")
    assert al.normalized("burner", "StoveFire") == 1.0
    assert al.prob("unseen", "Kettle") == al.normalized("unseen", "Kettle") == 0.0
    al2 = train_alignment(PAIRS, model="ibm2", iterations=5)
    assert al2.top("burner", 1)[0][0] == "StoveFire"


def test_alignment_is_deterministic_and_serializable() -> None:
    a, b = train_alignment(PAIRS), train_alignment(list(PAIRS))
    assert a.to_json() == b.to_json()
    assert WordAlignment.from_json(json.loads(json.dumps(a.to_json()))).table == a.table
    with pytest.raises(InputError):
        train_alignment(PAIRS, model="giza")
    with pytest.raises(InputError):
        WordAlignment.from_json({"table": 3})


# --------------------------------------------------------------------------- a synthetic corpus

OBJECTS = ["Robot", "Kettle", "StoveFire_1", "StoveFire_2", "Sink", "Counter_1", "Mug_1"]

# (text, [(verb, descriptions, actions)])
SCRIPTS = [
    (
        "take pot to burner",
        [
            (
                "take",
                ["pot", "burner"],
                [
                    "moveto Kettle",
                    "grasp Kettle",
                    "moveto StoveFire_1",
                    "keep Kettle On StoveFire_1",
                    "release Kettle",
                ],
            )
        ],
    ),
    ("fill pot", [("fill", ["pot"], ["moveto Sink", "grasp Kettle", "keep Kettle On Sink"])]),
    ("turn on burner", [("turn", ["burner"], ["moveto StoveFire_2", "turn StoveFire_2"])]),
    (
        "put mug on counter",
        [("put", ["mug", "counter"], ["grasp Mug_1", "keep Mug_1 On Counter_1"])],
    ),
    (
        "heat mug on burner",
        [("heat", ["mug", "burner"], ["grasp Mug_1", "keep Mug_1 On StoveFire_2"])],
    ),
    (
        "take pot, put it on burner",
        [
            ("take", ["pot"], ["moveto Kettle", "grasp Kettle"]),
            ("put", ["it", "burner"], ["keep Kettle On StoveFire_1"]),
        ],
    ),
    ("grab pot", [("grab", ["pot"], ["moveto Kettle", "grasp Kettle"])]),
    ("light burner", [("light", ["burner"], ["turn StoveFire_1"])]),
]


def write_corpus(root: Path, scripts: list = SCRIPTS, test_ids: tuple[int, ...] = (6, 7)) -> Path:
    ex = root / "examples"
    ex.mkdir(parents=True)
    objs = " ".join(f"({o}:)" for o in OBJECTS)
    for n, (text, clauses) in enumerate(scripts):
        actions = [a for _, _, acts in clauses for a in acts]
        steps = [
            f"<start step >{i}\nEnv: (state Mug_1 Coffee)\nInstruction: {a}\n<end step >{i}\n"
            for i, a in enumerate(actions)
        ]
        last = len(actions)
        steps.append(
            f"<start step >{last}\nEnv: (state Mug_1 Coffee)\nInstruction:\n<end step >{last}\n"
        )
        (ex / f"{n}.instenv").write_text(f"Obj list: {objs}\n\n" + "\n".join(steps))
        blocks, start = [], 0
        for verb, descs, acts in clauses:
            end = start + len(acts) - 1
            blocks.append(
                f"<start clause>\nstart env: {start}\nend env: {end}\nsent: {text}\n"
                f"clause dscr: {verb} [ {' | '.join(descs)} | relation: Null ]\n"
                f"words: {verb} {' '.join(descs)}\nverb: {verb}\narg mapping: \n<end clause>\n"
            )
            start = end + 1
        (ex / f"{n}.clauses").write_text(f"entire sentence: {text}\n\n" + "\n".join(blocks))
    (root / "test_ids.txt").write_text("".join(f"{i}\n" for i in test_ids))
    return root


def test_grounding_items_of_a_synthetic_corpus(tmp_path: Path) -> None:
    corpus = load_corpus(write_corpus(tmp_path / "veil"))
    items = grounding_items(corpus.examples([0, 5]))
    assert [it.desc.text for it in items] == ["pot", "burner", "pot", "it", "burner"]
    assert items[0].touched == {"Kettle", "StoveFire_1"}
    assert items[3].ctx.recent == ("Kettle", "Kettle")  # the actions before the second clause
    assert items[3].touched == {"Kettle", "StoveFire_1"}
    pairs = alignment_pairs(corpus.examples([5]))
    assert pairs == [(("pot",), ("Kettle",)), (("burner",), ("Kettle", "StoveFire"))]


def test_fit_learns_burner_from_alignments_and_is_deterministic(tmp_path: Path) -> None:
    corpus = load_corpus(write_corpus(tmp_path / "veil"))
    train = corpus.examples(corpus.train_ids)
    g = Grounder.fit(train, seed=3)
    env = env_of("Kettle", "StoveFire_1", "Sink", "Mug_1")
    assert Grounder.untrained().best(D("burner"), env) is None  # no word of the name matches
    assert g.best(D("burner"), env) == "StoveFire_1"
    assert g.without("alignment").best(D("burner"), env) is None
    assert g.sources == frozenset(SOURCES)
    assert g.without("state").sources == frozenset(SOURCES) - {"state"}
    again = Grounder.fit(train, seed=3)
    assert again.to_json() == g.to_json()
    loaded = Grounder.from_json(json.loads(json.dumps(g.to_json())))
    for desc in (D("burner"), D("pot"), D("it"), D("mug")):
        ctx = GroundingContext(("Mug_1", "Kettle"))
        assert loaded.rank(desc, env, ctx) == g.rank(desc, env, ctx)
    only = Grounder.fit(train, seed=3, sources={"category", "recency"})
    assert only.sources == {"category", "recency"}
    assert only.best(D("burner"), env) is None


def test_weights_tuned_on_the_objects_the_argument_mapping_names(tmp_path: Path) -> None:
    """With ``gold="mapped"`` only arguments whose corpus mapping names a touched object are
    tuned on, and only those objects count as right: "counter" of "put mug on counter" is
    then right at the counter, not at the mug the segment also touches."""
    from envlex.language.grounding import grounding_gold

    root = write_corpus(tmp_path / "veil")
    path = root / "examples" / "3.clauses"
    both = "mapping: (mug,Mug_1) (counter,Counter_1)"
    path.write_text(path.read_text().replace("mapping: ", both))
    corpus = load_corpus(root)
    train = corpus.examples(corpus.train_ids)
    touched = GroundingTrainer(train, seed=3)
    named = GroundingTrainer(train, seed=3, gold="mapped")
    assert len(touched.table) > len(named.table) == 2  # the mug and the counter of text 3
    assert named.table.gold.sum(axis=1).tolist() == [1, 1]  # one named object each
    assert touched.table.gold.sum() > named.table.gold.sum()
    g = Grounder.fit(train, seed=3, gold="mapped")
    assert g.to_json() == Grounder.fit(train, seed=3, gold="mapped").to_json()
    with pytest.raises(InputError, match="grounding gold"):
        GroundingTrainer(train, gold="named")
    assert grounding_gold({}) == "touched"
    assert grounding_gold({"model": {"grounding_gold": "mapped"}}) == "mapped"
    with pytest.raises(InputError, match="grounding_gold"):
        grounding_gold({"model": {"grounding_gold": "all"}})


def test_bad_sources_and_json_are_input_errors() -> None:
    g = Grounder.untrained()
    with pytest.raises(InputError):
        g.without("telepathy")
    with pytest.raises(InputError):
        Grounder.untrained(sources={"category", "smell"})
    with pytest.raises(InputError):
        Grounder.from_json({"weights": {}})


def test_ground_eval_command_on_a_synthetic_corpus(tmp_path: Path, capsys) -> None:
    root = write_corpus(tmp_path / "veil")
    assert main(["ground-eval", "--json", "--quiet", "--corpus", str(root)]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["arguments"] == 2  # example 6: "pot"; example 7: "burner"
    assert res["test_texts"] == 2 and res["train_texts"] == 6
    assert set(res["ablation"]) == set(res["ablation_fixed_weights"]) == {f"-{s}" for s in SOURCES}
    assert set(res["alone"]) == set(SOURCES)
    assert res["top1"] == 1.0 and res["top3"] == 1.0
    assert res["ablation"]["-alignment"]["top1"] == 0.5  # "burner" needs the alignments
    assert main(["ground-eval", "--corpus", str(tmp_path / "nothing")]) == 2


# --------------------------------------------------------------------------- the real corpus


@needs_veil
def test_grounding_on_training_texts_beats_chance(corpus) -> None:
    # fit and measure on disjoint parts of the training texts (the test texts are not used)
    fit_ids, tune_ids = tuning_split(corpus.train_ids, seed=13, fraction=0.25)
    trainer = GroundingTrainer(corpus.examples(fit_ids[:80]), seed=13)
    g = trainer.grounder()
    items = grounding_items(corpus.examples(tune_ids[:40]))
    table = item_table(g, items)
    import numpy as np

    from envlex.language.grounding import FEATURES

    sc = table.scores(np.array([g.weights[f] for f in FEATURES]))
    chance = float(np.mean([len(it.touched) / len(it.env.names) for it in items]))
    assert sc.arguments == len(items) > 50
    assert sc.top1 > 4 * chance and sc.top1 > 0.45
    assert sc.top3 >= sc.top1
    # the table's top-1 agrees with Grounder.best on the same items
    hits = sum(g.best(it.desc, it.env, it.ctx) in it.touched for it in items)
    assert hits == round(sc.top1 * len(items))
