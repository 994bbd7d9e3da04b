"""Verbs replaced by a relative (``envlex new-verbs --relatives``) on the bundled demo set."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from test_new_verbs import demo  # noqa: F401  (the fixture)

from envlex.cli.new_verbs_cmd import format_report
from envlex.errors import InputError
from envlex.evaluation.new_verbs import run_protocol, verb_cases
from envlex.evaluation.relatives import (
    RELATIVES_FILE,
    read_relatives,
    relative_cases,
    run_relatives,
    substituted,
    unseen_relatives,
)
from envlex.language.lexical import synsets
from envlex.model.components import InferenceConfig
from envlex.semantics.synonyms import SynonymReading
from envlex.world.instruction import Clause


def test_the_shipped_relatives_are_verbs_wordnet_knows() -> None:
    table = read_relatives(RELATIVES_FILE)
    assert "throw" in table and "toss" in table["throw"]
    for verb, rels in table.items():
        assert rels and verb not in rels
        assert synsets(verb, "v"), verb
        assert all(synsets(r, "v") for r in rels), rels


@pytest.mark.parametrize(
    "text, message",
    [
        ("[other]\nput = ['stow']\n", r"no \[relatives\] table"),
        ("[relatives]\nput = 'stow'\n", "must be a list of words"),
        ("[relatives]\nput = ['stow', '']\n", "must be a list of words"),
        ("[relatives\n", "invalid TOML"),
    ],
)
def test_a_bad_relatives_file_is_an_input_error(tmp_path: Path, text: str, message: str) -> None:
    path = tmp_path / "rel.toml"
    path.write_text(text)
    with pytest.raises(InputError, match=message):
        read_relatives(path)
    with pytest.raises(InputError, match="cannot read"):
        read_relatives(tmp_path / "missing.toml")


def test_a_relative_the_training_texts_use_is_skipped() -> None:
    pairs, skipped = unseen_relatives({"put": ("stow", "set"), "throw": ("toss",)}, {"set"})
    assert pairs == [("stow", "put"), ("toss", "throw")]
    assert skipped == ["set"]


def test_the_relative_replaces_the_verb_in_the_parse_and_the_text() -> None:
    clause = Clause("pick", sentence="Pick up the cup and", particles=("up",))
    said = substituted(clause, "pick", "pluck")
    assert said is not None
    assert (said.verb, said.sentence, said.particles) == ("pluck", "Pluck up the cup and", ("up",))
    # an inflected form is the verb too; only its first occurrence is replaced
    later = substituted(Clause("put", sentence="then puts it where I put it"), "put", "stow")
    assert later is not None and later.sentence == "then stow it where I put it"
    # without the verb in the text the relative would sit beside what it replaces
    assert substituted(Clause("put", sentence="the cup on the table"), "put", "stow") is None


def test_relative_report_has_the_control_of_the_new_verb_protocol(demo) -> None:  # noqa: ANN001, F811
    """Every relative's row is its verb's clauses said with it; the control is the verb as
    written, by the same model: the new-verb protocol's known side exactly."""
    fit, dev, model, comp = demo
    verbs = ("put", "take")
    cases = verb_cases(dev, verbs)
    pairs = [("stow", "put"), ("lay", "put"), ("haul", "take")]
    said, missing = relative_cases(cases, pairs)
    assert len(said) + missing == 2 * sum(c.verb == "put" for c in cases) + sum(
        c.verb == "take" for c in cases
    )
    args = (cases, pairs, model.lexicon, model.stats, model.weights, comp, InferenceConfig())
    first = run_relatives(*args).to_json()
    assert json.dumps(run_relatives(*args, jobs=2).to_json(), sort_keys=True) == json.dumps(
        first, sort_keys=True
    )
    assert list(first["per_verb"]) == ["stow/put", "lay/put", "haul/take"]
    assert first["overall"]["clauses"] == len(said)
    # a verb the lexicon never saw gets no entry of its own
    assert "lexicon" not in first["overall"]["hidden"]["sources"]
    protocol = run_protocol(
        cases, verbs, model.lexicon, model.stats, model.weights, comp, InferenceConfig(), fit
    ).to_json()["clauses"]
    known = {(c["example"], c["clause"]): c["known"] for c in protocol}
    for row in first["clauses"]:
        assert row["known"] == known[(row["example"], row["clause"])]
        assert row["text"].split("(")[0] == row["verb"].split("/")[0]
    # read as its WordNet synonym, "lay" takes the entries of "put" (both in put.v.01)
    read = run_relatives(*args, rewrite=SynonymReading(model.lexicon)).to_json()["clauses"]
    lay = [r for r in read if r["verb"] == "lay/put"]
    assert lay and all(r["hidden"]["source"] == "lexicon" for r in lay)
    meta = {
        "protocol": "relatives",
        "fit_texts": 1,
        "dev_texts": 1,
        "relatives": 3,
        "skipped_relatives": ["set"],
        "without_the_verb_in_text": missing,
        "verbs_without_dev_clauses": [],
    }
    table = format_report({**first, "meta": meta})
    assert "relative/verb" in table and "stow/put" in table and "set skipped" in table
