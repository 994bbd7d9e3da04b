"""The shallow parser: control-flow graphs, reduction, robustness, and the corpus parse."""

from __future__ import annotations

import random
import string
import time

import pytest
from conftest import needs_veil

from envlex.errors import InputError
from envlex.evaluation.parse_eval import compare, unlabelled_figures
from envlex.language.conditions import default_condition_holds, parse_condition
from envlex.language.lexical import wordnet
from envlex.language.parse import clauses_for, parse, parse_graph, reduce_graph
from envlex.world.environment import Environment, ObjectInfo, atom
from envlex.world.instruction import Clause, Condition, Description


def verbs(clauses: list[Clause]) -> list[str]:
    return [c.verb for c in clauses]


def heads(clause: Clause) -> list[str]:
    return [d.head for d in clause.descriptions]


def tv_env(on: bool) -> Environment:
    atoms = [atom("state", "Tv_1", "IsOn")] if on else []
    return Environment.make([ObjectInfo("Tv_1"), ObjectInfo("Remote_1")], atoms)


# --------------------------------------------------------------------------- frames


def test_frames_verbs_lemmas_relations() -> None:
    out = parse("Fill the mug with water from the sink and put it into the microwave oven.")
    assert verbs(out) == ["fill", "put"]
    assert heads(out[0]) == ["mug", "water", "sink"]
    assert [(r.left, r.right, r.word) for r in out[0].relations] == [
        (0, 1, "with"), (0, 2, "from"), (1, 2, "from")]
    assert out[1].descriptions[1] == Description("microwave oven", "oven", ("microwave",))
    assert parse("Pouring the water into the mug")[0].verb == "pour"  # lemma via morphy


def test_particles_before_and_after_the_object() -> None:
    a, b = parse("Turn on the stove. Turn the stove off")
    assert (a.verb, heads(a), a.particles) == ("turn", ["stove"], ("on",))
    assert (b.verb, heads(b), b.particles) == ("turn", ["stove"], ("off",))
    (c,) = parse("pick up the game")
    assert heads(c) == ["game"] and c.particles == ("up",)


def test_relative_clause_and_modifiers() -> None:
    (c,) = parse("Take the big pot that already has some water in it")
    assert c.descriptions[0].head == "pot"
    assert c.descriptions[0].modifiers == ("big",)
    assert "water" in c.descriptions[0].relative


def test_duration() -> None:
    (c,) = parse("Turn on the oven for 10minutes")
    assert c.duration == 10.0 and heads(c) == ["oven"]
    (d,) = parse("microwave the cup for thirty seconds")
    assert d.duration == pytest.approx(0.5)


# --------------------------------------------------------------------------- conjunctions


def test_object_conjunction_is_split_into_frames() -> None:
    out = parse("take the cup and bowl from the table", split_conjunctions=True)
    assert [(c.verb, heads(c)) for c in out] == [
        ("take", ["cup", "table"]), ("take", ["bowl", "table"])]
    joined = reduce_graph(parse_graph("take the cup and bowl from the table",
                                      split_conjunctions=False))
    assert [(c.verb, heads(c)) for c in joined] == [("take", ["cup", "bowl", "table"])]


def test_verb_conjunction_and_lists() -> None:
    assert verbs(parse("Take the cup and place it on the table")) == ["take", "place"]
    out = parse(
        "Take all pots, cups, plates, and silverware and put them in the sink",
        split_conjunctions=True,
    )
    assert verbs(out) == ["take"] * 4 + ["put"]
    assert [heads(c)[0] for c in out[:4]] == ["pots", "cups", "plates", "silverware"]
    # A household noun that is also a WordNet verb stays a noun inside the list.
    assert verbs(parse("Get the bag of chips and bowl on the table", split_conjunctions=True)) == [
        "get"
    ]


def test_run_on_text_without_punctuation() -> None:
    assert verbs(parse("Boil water Add ramen noodles and cook until tender")) == [
        "boil", "add", "cook"]
    assert verbs(parse("Take the spoon scoop the ice cream")) == ["take", "scoop"]


# --------------------------------------------------------------------------- anaphora


def test_anaphora() -> None:
    out = parse("Pick up the mug and put it in the sink, then fill them with water")
    assert out[1].descriptions[0].head == "it" and out[1].descriptions[0].anaphor
    assert out[2].descriptions[0].anaphor
    assert not out[0].descriptions[0].anaphor


# --------------------------------------------------------------------------- conditionals


def test_if_node_has_two_successors_and_is_reduced_on_the_environment() -> None:
    text = "If the tv is on, turn it off. Bring the remote"
    g = parse_graph(text)
    (cond,) = [n for n, d in g.nodes(data=True) if d["kind"] == "if"]
    labels = {d["label"]: v for _, v, d in g.out_edges(cond, data=True)}
    assert set(labels) == {"true", "false"}
    assert g.nodes[labels["true"]]["clause"].verb == "turn"
    assert g.nodes[labels["false"]]["clause"].verb == "bring"
    c = g.nodes[cond]["condition"]
    assert (c.kind, c.subject.head, c.predicate) == ("if", "tv", "on")
    assert c.postcondition() == "exists ?x:tv. (on ?x)"
    assert verbs(reduce_graph(g, tv_env(True))) == ["turn", "bring"]
    assert verbs(reduce_graph(g, tv_env(False))) == ["bring"]
    assert verbs(reduce_graph(g)) == ["turn", "bring"]  # no environment: branch taken
    assert reduce_graph(g)[0].condition == c


def test_deferred_branches_guard_their_clauses_and_anaphors_take_the_subject() -> None:
    # decided where the clauses are reached (envlex run), not on the start environment
    text = "If the tv is on, turn it off and dry it. Bring the remote"
    out = parse(text, tv_env(False), defer=True)
    assert verbs(out) == ["turn", "dry", "bring"]
    cond = out[0].condition
    assert cond is not None and cond.subject.head == "tv"
    assert [c.guards for c in out] == [(cond,), (cond,), ()]
    assert [c.opens for c in out] == [1, 0, 0]
    assert heads(out[0]) == ["tv"] and heads(out[1]) == ["tv"]  # "it" is the tv
    assert verbs(parse(text, tv_env(False))) == ["bring"]  # decided on the start: skipped
    assert all(not c.guards for c in parse(text, tv_env(True)))
    # an anaphor after the branch has named something else is left to grounding
    later = parse("If the cup is dirty, take the spoon and wash it", defer=True)
    assert heads(later[1]) == ["it"]
    # after its frame, a condition's subject is not what the frame's anaphor points back to;
    # nor is an action ("after cleaning the plates")
    back = parse("Get the ramen and put it in the pot when the water is boiling", defer=True)
    assert heads(back[1])[0] == "it" and back[1].guards
    done = parse("After cleaning the plates, put them near the kettle", defer=True)
    assert heads(done[0])[0] == "them"


def test_a_condition_after_its_frame_asks_about_what_the_frame_names() -> None:
    (out,) = parse("turn off the tv if it is on", defer=True)
    (guard,) = out.guards
    assert guard.subject is not None and guard.subject.head == "tv"
    assert verbs(parse("turn off the tv if it is on", tv_env(True))) == ["turn"]
    assert parse("turn off the tv if it is on", tv_env(False)) == []


@pytest.mark.parametrize(
    ("text", "descriptions"),
    [
        ("Bring me the remote", ["remote"]),
        ("Get us a coke from the fridge", ["coke", "fridge"]),
        ("give him some food", ["food"]),
        ("put them on the table", ["them", "table"]),  # the object, not a recipient
        ("collect them all into a neat stack", ["them", "neat stack"]),
        ("turn on the tv for me", ["tv"]),  # the speaker, after "for" or "to"
        ("bring it to me", ["it"]),
        ("put enough food for us on the table", ["enough food", "table"]),
        ("bring the cup to the table", ["cup", "table"]),
    ],
)
def test_a_recipient_pronoun_is_no_object(text: str, descriptions: list[str]) -> None:
    (out,) = parse(text)
    assert [d.text for d in out.descriptions] == descriptions


@pytest.mark.parametrize(
    ("text", "verb", "sentence"),
    [
        ("Could you please put the syrup in the fridge?", "put", "put the syrup in the fridge"),
        ("Can u open the fridge", "open", "open the fridge"),
        ("Please could you open the fridge", "open", "open the fridge"),
        ("Would you mind turning on the tv?", "turn", "turning on the tv"),
        ("Could you kindly fill the kettle", "fill", "fill the kettle"),
        ("You should be able to open the fridge", "open", "open the fridge"),
    ],
)
def test_a_request_is_read_as_its_verb(text: str, verb: str, sentence: str) -> None:
    (out,) = parse(text)
    assert (out.verb, out.sentence) == (verb, sentence)


def test_an_ordinal_numbering_a_step_is_no_frame() -> None:
    text = "First, fill the mug with water. Second, microwave it. Third put it on the table"
    assert verbs(parse(text)) == ["fill", "microwave", "put"]
    (take,) = parse("Take the second cup")  # in a noun phrase it is no step
    assert take.verb == "take"


@pytest.mark.parametrize(
    ("text", "verb", "particles", "heads_"),
    [
        ("Make sure the tv is off", "turn", ("off",), ["tv"]),
        ("make sure the TV is turned on", "turn", ("on",), ["tv"]),
        ("Ensure that the fridge is closed", "close", (), ["fridge"]),
        ("make sure the stove is not on", "turn", ("off",), ["stove"]),
        ("Make sure the mug is in the sink", "put", (), ["mug", "sink"]),
    ],
)
def test_make_sure_is_the_action_that_brings_the_state_about(
    text: str, verb: str, particles: tuple[str, ...], heads_: list[str]
) -> None:
    (out,) = parse(text, defer=True)
    assert (out.verb, out.particles, heads(out)) == (verb, particles, heads_)
    (guard,) = out.guards
    assert guard.kind == "unless" and out.opens == 1 and out.sentence == text


def test_make_sure_is_skipped_when_the_state_holds_already() -> None:
    from envlex.language.conditions import skip_reason

    (clause,) = parse("Make sure the tv is off", defer=True)
    assert skip_reason(clause, tv_env(True))[0] == ""
    assert skip_reason(clause, tv_env(False))[0] == (
        '"the tv is off" holds already when it is reached'
    )
    assert parse("Make sure the tv is off", tv_env(False)) == []
    assert verbs(parse("Make sure the tv is off", tv_env(True))) == ["turn"]
    # an action, not a state: its own frame; "make sure" alone is no frame
    assert verbs(parse("Make sure you take the remote")) == ["take"]
    assert verbs(parse("Make sure to close the fridge")) == ["close"]
    assert verbs(parse("Make the bed")) == ["make"]


def test_unless_takes_its_branch_when_the_condition_does_not_hold() -> None:
    assert verbs(parse("Unless the tv is on, turn it on", tv_env(False))) == ["turn"]
    assert parse("Unless the tv is on, turn it on", tv_env(True)) == []


def test_skip_reason_decides_guards_on_the_environment_given() -> None:
    from envlex.language.conditions import skip_reason

    (clause,) = parse("If the tv is on, turn it off", defer=True)
    assert clause.opens == 1
    assert skip_reason(clause, tv_env(True)) == ("", (True,))
    assert skip_reason(clause, tv_env(False)) == (
        'the condition "the tv is on" does not hold when it is reached',
        (False,),
    )
    (unknown,) = parse("When the water is boiling, add the ramen", defer=True)
    assert skip_reason(unknown, tv_env(False)) == ("", (True,))  # undecidable: carried out
    (never,) = parse("Never open the fridge", defer=True)
    assert skip_reason(never, tv_env(True))[0].startswith("the text says not to")
    # a branch's later clause keeps the decision made where the branch opened
    first, later = parse("If the tv is off, turn it on, then bring the remote", defer=True)
    assert (first.opens, later.opens) == (1, 0) and later.guards == first.guards
    why, decided = skip_reason(first, tv_env(False))
    assert not why and decided == (True,)
    assert skip_reason(later, tv_env(True), decided) == ("", (True,))  # the TV is on by then


@pytest.mark.parametrize(
    "text",
    ["Don't open the fridge", "do not open the fridge", "Please never open the fridge"],
)
def test_a_negated_frame_is_marked(text: str) -> None:
    (out,) = parse(text)
    assert out.negated and out.verb == "open" and heads(out) == ["fridge"]
    said = out.sentence.lower().split()
    assert {"don't", "not", "never"} & set(said)  # the negation stays in the clause's text


def test_a_negated_frame_after_but_is_its_own_clause() -> None:
    out = parse("Take the cup but do not open the fridge")
    assert [(c.verb, heads(c), c.negated) for c in out] == [
        ("take", ["cup"], False),
        ("open", ["fridge"], True),
    ]
    assert not any(c.negated for c in parse("Do the dishes and open the fridge"))


def test_condition_test_callback_and_unknown_default() -> None:
    g = parse_graph("When the water is boiling, add the ramen and stir it. Serve it")
    assert verbs(reduce_graph(g, tv_env(True), lambda c, e: False)) == ["serve"]
    assert verbs(reduce_graph(g, tv_env(True), lambda c, e: True)) == ["add", "stir", "serve"]
    # The default evaluator cannot tell whether water boils here: the branch is taken.
    assert verbs(reduce_graph(g, tv_env(False))) == ["add", "stir", "serve"]


def test_postposed_when_governs_the_frame_before_it() -> None:
    g = parse_graph("Put the pot on the stove and turn off the stove when the water is boiling")
    assert verbs(reduce_graph(g, tv_env(True), lambda c, e: False)) == ["put"]
    out = reduce_graph(g)
    assert verbs(out) == ["put", "turn"]
    assert out[1].condition is not None and out[1].condition.subject.head == "water"


def test_after_and_once_are_branching() -> None:
    out = parse("After the water boils, add the ramen")
    assert verbs(out) == ["add"] and out[0].condition.kind == "after"
    g = parse_graph("Once it is boiling, open the lid")
    assert any(d["kind"] == "if" for _, d in g.nodes(data=True))


def test_until_is_temporal() -> None:
    g = parse_graph("Pour the coffee into the mug until it is full, then add syrup")
    (u,) = [n for n, d in g.nodes(data=True) if d["kind"] == "until"]
    assert any(d["label"] == "repeat" for _, _, d in g.out_edges(u, data=True))
    out = reduce_graph(g, tv_env(False), lambda c, e: False)  # until never branches
    assert verbs(out) == ["pour", "add"]
    assert out[0].condition.temporal and out[0].condition.predicate == "full"
    assert out[1].condition is None


def test_condition_without_comma_before_its_main_clause() -> None:
    out = parse("Look for books and if you find any put them on the table")
    assert verbs(out) == ["look", "put"]
    assert out[1].condition is not None and out[1].condition.subject is None


def test_a_state_word_after_the_copula_ends_a_condition_without_comma() -> None:
    """"on", "off", "open" after "is" name the state; the verb after them starts the main
    clause, as a comma would have it."""
    for cond, main in (("the tv is off", "turn it on"), ("the tv is not on", "turn it on"),
                       ("the fridge is open", "close it")):  # fmt: skip
        plain = parse(f"if {cond} {main}")
        assert len(plain) == 1 and plain[0].condition is not None, cond
        assert plain == parse(f"if {cond}, {main}"), cond
        assert plain[0].condition.text == cond


def test_parse_condition_patterns() -> None:
    c = parse_condition("if", "there is water in the mug".split())
    assert (c.subject.head, c.relation, c.obj.head) == ("water", "in", "mug")
    c = parse_condition("until", "it reaches the top".split())
    assert (c.subject.head, c.predicate) == ("it", "reach")
    c = parse_condition("if", "the fridge is not open".split())
    assert c.negated and c.postcondition() == "!(open ?x)".join(["exists ?x:fridge. ", ""])
    assert parse_condition("if", []).predicate == ""


def test_default_condition_holds() -> None:
    env = Environment.make([ObjectInfo("Fridge_1")], [atom("state", "Fridge_1", "IsOpen")])
    closed = Environment.make([ObjectInfo("Fridge_1")], [])
    c = Condition("if", "the fridge is open", Description("fridge", "fridge"), "open")
    assert default_condition_holds(c, env) is True
    assert default_condition_holds(c, closed) is False
    unknown = Condition("if", "the cat sleeps", Description("cat", "cat"), "sleep")
    assert default_condition_holds(unknown, env) is None


def test_sentence_ends_join_to_the_next_sentence() -> None:
    g = parse_graph("Take the cup. Put it in the sink! Wash the plate")
    frames = sorted(n for n, d in g.nodes(data=True) if d["kind"] == "frame")
    assert [g.nodes[n]["sentence"] for n in frames] == [0, 1, 2]
    assert all(g.has_edge(a, b) for a, b in zip(frames, frames[1:], strict=False))
    assert g.graph["entry"] == frames[0]


# --------------------------------------------------------------------------- robustness


@pytest.mark.parametrize("text", ["", "   ", "\n\t", ".", "!!!,,,...???", "|||", "()[]{}",
                                  "... -- ;; :: ''", "1 2 3 4"])
def test_empty_and_punctuation_only_texts(text: str) -> None:
    g = parse_graph(text)
    assert reduce_graph(g) == [] and "entry" not in g.graph


def test_non_ascii_text() -> None:
    out = parse("Mettez la tasse ☕ sur la table, put the crème brûlée in the fridge — naïve café")
    put = [c for c in out if c.verb == "put"]
    assert put and heads(put[0])[:2] == ["brûlée", "fridge"]
    assert put[0].descriptions[0].text == "crème brûlée"
    assert parse("把杯子放在桌子上") == []  # one unknown "word": no frame


def test_non_string_input_does_not_raise() -> None:
    assert reduce_graph(parse_graph(None)) == []  # type: ignore[arg-type]


def test_random_garbage_never_raises() -> None:
    rng = random.Random(7)
    alphabet = string.printable + "éü☕—“”’\u200b"
    for _ in range(200):
        text = "".join(rng.choice(alphabet) for _ in range(rng.randint(0, 80)))
        assert isinstance(parse(text), list)


def test_very_long_text_is_fast() -> None:
    wordnet()  # loading WordNet once is not the parser's time
    rng = random.Random(3)
    vocab = ("take the cup and bowl from table , put it in sink . if tv is on turn off until "
             "full then pour water for 5 minutes grab xbox controller near couch bring "
             "me chips scoop ice cream into mug").split()
    text = " ".join(rng.choice(vocab) for _ in range(10_000))
    start = time.perf_counter()
    out = parse(text)
    assert time.perf_counter() - start < 3.0
    assert len(out) > 100


# --------------------------------------------------------------------------- corpus


def test_compare_counts_multisets() -> None:
    def cl(verb: str, word: str) -> Clause:
        return Clause(verb, (Description.from_text(word),))

    gold = [cl("Take", "cup"), cl("put", "it")]
    same = compare([cl("take", "cup"), cl("put", "it")], gold)
    assert same.summary()["verb_f1"] == 1.0 and same.exact == 1
    half = compare([cl("put", "cups")], gold)
    s = half.summary()
    assert s["verb_precision"] == 1.0 and s["verb_recall"] == 0.5 and half.exact == 0
    assert s["argument_head_f1"] == round(2 * 1 / 3, 4)  # "cups" matches "cup" by lemma


@needs_veil
def test_clauses_for_both_parsers(corpus) -> None:
    ex = corpus[0]
    assert clauses_for(ex, "corpus") == tuple(c.clause for c in ex.clauses)
    mine = clauses_for(ex, "envlex")
    assert [c.verb for c in mine][:4] == ["take", "fill", "place", "turn"]
    with pytest.raises(InputError):
        clauses_for(ex, "stanford")


@needs_veil
def test_agreement_on_a_training_sample(corpus) -> None:
    from envlex.world.veil import tuning_split

    _, tune = tuning_split(corpus.train_ids, seed=13)
    total = None
    for i in tune[:20]:
        ex = corpus[i]
        a = compare(parse(ex.text), [c.clause for c in ex.clauses])
        total = a if total is None else total + a
    assert total is not None and total.summary()["verb_recall"] > 0.7


@needs_veil
def test_unlabelled_texts_parse_without_exception(corpus) -> None:
    figures = unlabelled_figures(corpus.root)
    assert figures["texts"] == 650 and figures["exceptions"] == 0
    assert figures["share_with_clause"] >= 0.95
