"""The new-verb protocol on the bundled demo set (a fake planner; the real model otherwise)."""

from __future__ import annotations

import json

import pytest
from fakes import Run
from test_inference import FakePlanner

from envlex.cli.new_verbs_cmd import format_report
from envlex.evaluation.new_verbs import (
    MAPPED_JACCARD,
    Outcome,
    hide_verb,
    protocol_verbs,
    run_protocol,
    verb_cases,
)
from envlex.language.grounding import Grounder
from envlex.model.components import Components, InferenceConfig
from envlex.model.dev import dev_split
from envlex.model.features import FeatureStats
from envlex.model.train import train_model
from envlex.semantics.lexicon import induce_lexicon, training_instances


class Simulator:
    """The fake planner's actions by their goals, demonstrated actions by the real simulator."""

    def __init__(self, planner: FakePlanner) -> None:
        from envlex.world.simulator import default_simulator

        self.planner, self.real = planner, default_simulator()

    def run(self, env, actions):  # noqa: ANN001, ANN201
        for a in actions:
            goal = self.planner.effects.get(a)
            if goal is None:
                env = self.real.step(env, a).env
                continue
            env = env.apply(
                [x.atom for x in goal if x.positive], [x.atom for x in goal if not x.positive]
            )
        return Run(env, 0, ())


@pytest.fixture(scope="module")
def demo():  # type: ignore[no-untyped-def]
    from envlex.world.demo_set import demo_corpus

    corpus = demo_corpus()
    fit, dev, tune = dev_split(corpus.train_ids, 13)
    fit_ex, dev_ex = corpus.examples(fit), corpus.examples(dev)
    grounder = Grounder.fit(fit_ex, seed=13)
    planner = FakePlanner()
    comp = Components(grounder, None, Simulator(planner), solve=planner.solve)
    model = train_model(fit_ex, corpus.examples(tune), comp, {"step": 0.5})
    return fit_ex, dev_ex, model, comp


def test_hiding_a_verb_removes_its_entries_and_every_count_of_its_clauses(demo) -> None:  # noqa: ANN001
    fit, _, model, _ = demo
    verb = "put"
    lex, stats = hide_verb(model.lexicon, model.stats, fit, verb)
    assert model.lexicon.entries(verb) and not lex.entries(verb)
    assert len(lex) == len(model.lexicon) - len(model.lexicon.entries(verb))
    assert stats.n_verb.get(verb, 0) == 0 and model.stats.n_verb[verb] > 0
    assert not any(k.startswith(verb + "\t") for k in stats.atom_v)
    assert all(v != verb for v, _ in stats.posts)
    n_put = sum(1 for v, _ in model.stats.posts if v == verb)
    assert stats.n == model.stats.n - n_put
    # the other verbs keep their counts
    assert stats.n_verb["take"] == model.stats.n_verb["take"]
    assert model.stats.states == stats.states
    # the original model is untouched
    assert FeatureStats.from_json(model.stats.to_json()).n == model.stats.n


def test_hiding_verbs_one_after_another_counts_each_time_as_from_scratch(demo) -> None:  # noqa: ANN001
    """``without_verb`` given the texts' instances, derived once and reused verb after verb
    (as the protocol and the unseen-verb ranker's lists do), gives the statistics a fresh
    count gives."""
    from envlex.model.stats import instances_from_examples

    fit, dev, model, _ = demo
    derived = {id(fit): instances_from_examples(fit), id(dev): instances_from_examples(dev)}
    asked = [(fit, "put"), (fit, "take"), (dev, "put"), (fit, "put")]
    for texts, verb in asked:
        remembered = FeatureStats.without_verb(
            texts, verb, model.stats.states, instances=derived[id(texts)]
        )
        fresh = FeatureStats.without_verb(texts, verb, model.stats.states)
        assert remembered.to_json() == fresh.to_json()
    assert FeatureStats.without_verb(dev, "put").n != FeatureStats.without_verb(fit, "put").n


def test_protocol_verbs_and_cases_are_sorted_and_counted(demo) -> None:  # noqa: ANN001
    fit, dev, _, _ = demo
    verbs = protocol_verbs(fit, 3)
    counts: dict[str, int] = {}
    for t in training_instances(fit):
        counts[t.verb] = counts.get(t.verb, 0) + 1
    assert list(verbs) == sorted(v for v, n in counts.items() if n >= 3)
    cases = verb_cases(dev, verbs)
    assert cases and all(c.verb in verbs and c.gold for c in cases)
    assert [(c.verb, c.example, c.index) for c in cases] == sorted(
        (c.verb, c.example, c.index) for c in cases
    )
    # z_{i-1} is the demonstrated postcondition of the clause before, when there is one
    later = [c for c in cases if c.index > 0]
    assert later and all(c.prev_form is not None and c.prev_clause is not None for c in later)


def test_protocol_report_is_deterministic_and_has_the_control(demo) -> None:  # noqa: ANN001
    fit, dev, model, comp = demo
    verbs = protocol_verbs(fit, 3)
    cases = verb_cases(dev, verbs)[:8]
    args = (cases, verbs, model.lexicon, model.stats, model.weights, comp, InferenceConfig(), fit)
    first = run_protocol(*args).to_json()
    second = run_protocol(*args).to_json()
    assert json.dumps(first, sort_keys=True) == json.dumps(second, sort_keys=True)
    shared = run_protocol(*args, jobs=2).to_json()  # two forked processes: the same report
    assert json.dumps(shared, sort_keys=True) == json.dumps(first, sort_keys=True)
    overall = first["overall"]
    assert overall["clauses"] == len(cases)
    for side in ("hidden", "known"):
        assert 0.0 <= overall[side]["mapped"] <= 1.0 and 0.0 <= overall[side]["end"] <= 1.0
        assert overall[side]["exact"] <= overall[side]["mapped"]
    # with the verb hidden, nothing can come from the lexicon entries of that verb
    assert "lexicon" not in overall["hidden"]["sources"]
    assert sum(f["clauses"] for f in first["per_verb"].values()) == len(cases)
    table = format_report(
        {
            **first,
            "meta": {
                "fit_texts": 1,
                "dev_texts": 1,
                "min_clauses": 3,
                "verbs_without_dev_clauses": [],
            },
        }
    )
    assert "overall" in table and "known" in table


def test_a_hidden_verb_with_a_known_synonym_is_read_as_it(demo) -> None:  # noqa: ANN001
    """With ``synonyms``, hidden *put* is read as *place* (both in put.v.01) and takes its
    lexicon entries; a hidden verb without such a synonym is predicted as before; the control
    never changes."""
    fit, dev, model, comp = demo
    verbs = protocol_verbs(fit, 3)
    cases = [c for c in verb_cases(dev, verbs) if c.verb in ("put", "bring", "fill")]
    assert {c.verb for c in cases} == {"put", "bring", "fill"}
    args = (cases, verbs, model.lexicon, model.stats, model.weights, comp, InferenceConfig(), fit)
    plain = run_protocol(*args).to_json()["clauses"]
    read = run_protocol(*args, synonyms=0.7).to_json()["clauses"]
    for a, b in zip(plain, read, strict=True):
        assert a["known"] == b["known"]
        if a["verb"] == "put":
            assert b["hidden"]["source"] == "lexicon" and a["hidden"]["source"] != "lexicon"
        else:
            assert a["hidden"] == b["hidden"]


def test_mapped_is_the_papers_threshold() -> None:
    assert Outcome("", "search", MAPPED_JACCARD, False, 0.0, 0).mapped
    assert not Outcome("", "search", MAPPED_JACCARD - 0.01, False, 0.0, 0).mapped


def test_hidden_lexicon_from_induction_matches_dropping_the_verb(demo) -> None:  # noqa: ANN001
    fit, _, model, _ = demo
    lex, _ = hide_verb(model.lexicon, model.stats, fit, "take")
    direct = induce_lexicon(t for t in training_instances(fit) if t.verb != "take")
    assert lex.to_json() == direct.to_json()
