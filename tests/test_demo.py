"""The bundled demo: its data agrees with the domain, teaches a dozen verbs, and runs."""

from __future__ import annotations

import json

from conftest import needs_veil

from envlex.language.lexical import verb_key
from envlex.pipeline.demo import (
    demo_footer,
    demo_header,
    demo_json,
    demo_verbs,
    format_step,
    run_demo,
)
from envlex.semantics.lexicon import training_instances
from envlex.world.demo_set import DEMO_DIR, demo_corpus, demo_instructions, load_demo_examples
from envlex.world.envfile import read_environment_file


def test_every_demonstrated_action_is_applicable_and_changes_something() -> None:
    # load_demo_examples raises FormatError on any action the domain does not allow.
    examples = load_demo_examples()
    assert len(examples) >= 30
    for ex in examples:
        assert len(ex.demo.environments) == len(ex.demo.actions) + 1
        for i in range(len(ex.clauses)):
            before, acts, after = ex.segment(i)
            assert acts, (ex.id, i)
            assert before.changed(after), f"example {ex.id} clause {i} changes nothing"


def test_the_demo_teaches_a_dozen_verbs_and_tests_unseen_ones() -> None:
    examples = load_demo_examples()
    verbs = demo_verbs(examples)
    assert len(verbs) >= 12
    # Each verb has at least one non-empty demonstrated postcondition to learn from.
    learned = {t.verb for t in training_instances(examples) if t.postcondition}
    assert set(verbs) <= learned
    instructions = demo_instructions()
    assert len(instructions) >= 3
    words = {verb_key(w.strip(".,").lower()) for ins in instructions for w in ins.text.split()}
    assert words & {"switch", "drizzle"} and not {"switch", "drizzle"} & set(verbs)
    for ins in instructions:
        read_environment_file(ins.env_file)  # valid, and present


def test_demo_corpus_interface() -> None:
    corpus = demo_corpus()
    assert corpus.train_ids == tuple(range(len(corpus.items)))
    assert corpus[3].text == corpus.items[3].text
    assert [e.id for e in corpus.examples([1, 2])] == [1, 2]


def test_run_demo_hands_out_each_step_as_it_is_done(demo_model_file) -> None:  # noqa: ANN001
    from envlex.model.store import load_model

    seen: list[int] = []
    started: list[int] = []
    run = run_demo(
        stored=load_model(demo_model_file),
        only=[2, 1],
        on_start=lambda r: started.append(r.asked),
        on_step=lambda s: seen.append(s.number),
    )
    assert started == [2] and seen == [1, 2]  # in instruction order, one call each
    assert [s.number for s in run.steps] == [1, 2] and run.asked == 2


def test_run_demo_end_to_end_on_unseen_verbs(demo_model_file) -> None:
    from envlex.model.store import load_model

    stored = load_model(demo_model_file)
    unseen = [
        k + 1
        for k, ins in enumerate(demo_instructions())
        if {"switch", "drizzle"} & {w.strip(".,").lower() for w in ins.text.split()}
    ]
    assert len(unseen) >= 2
    doc = json.loads(json.dumps(demo_json(run_demo(stored=stored, only=unseen))))
    assert len(doc["train"]["verbs"]) >= 12
    runs = doc["instructions"]
    assert len(runs) == len(unseen) and all(r["unseen_verbs"] for r in runs)
    # The search is what answers a verb never seen in training: each such clause consulted
    # it, and at least one got a postcondition from it whose plan runs and changes the world.
    clauses = [c for r in runs for c in r["clauses"]]
    assert all(c["explored"] > 0 for c in clauses)
    grounded = [c for c in clauses if c["grounded"]]
    assert grounded and all(c["source"] in ("search", "lexicon") for c in grounded)
    assert any(c["source"] == "search" and c["plan"] for c in grounded)
    assert all(r["inapplicable"] == 0 for r in runs)


def test_the_demo_nukes_the_ramen_in_the_microwave(demo_model_file) -> None:  # noqa: ANN001
    """*Nuke* is no demo verb; WordNet derives the microwave from it (a synonym of
    *microwave*), so the search puts the ramen in the microwave and switches it on."""
    from envlex.model.store import load_model

    texts = [ins.text for ins in demo_instructions()]
    number = texts.index("Nuke the ramen.") + 1
    doc = demo_json(run_demo(stored=load_model(demo_model_file), only=[number]))
    (run,) = doc["instructions"]
    assert run["unseen_verbs"] == ["nuke"]
    (clause,) = run["clauses"]
    assert clause["source"] == "search"
    assert "(In InstantRamen_1 Microwave)" in clause["postcondition"]
    assert "(state Microwave MicrowaveIsOn)" in clause["postcondition"]


def test_run_demo_text_output(demo_model_file) -> None:
    from envlex.model.store import load_model

    run = run_demo(stored=load_model(demo_model_file), only=[1])
    text = "\n".join([demo_header(run), *map(format_step, run.steps), demo_footer(run)])
    assert text.startswith("== envlex demo: trained on")
    assert "verbs learned" in text and "== instruction 1" in text and "net change" in text


@needs_veil
def test_nothing_of_veil500_is_in_the_demo(corpus) -> None:
    texts = {" ".join(corpus[i].text.lower().split()) for i in corpus.all_ids}
    demo = json.loads((DEMO_DIR / "train.json").read_text())
    for ex in demo["examples"]:
        assert " ".join(ex["text"].lower().split()) not in texts
    for ins in demo_instructions():
        assert " ".join(ins.text.lower().split()) not in texts
