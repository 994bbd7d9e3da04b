"""The envlex system: its switches, back-off candidates, realization and the Table 3 rows."""

from __future__ import annotations

import pytest
from conftest import needs_veil
from test_inference import FakePlanner, comps, kitchen, text, weights

from envlex.errors import InputError
from envlex.evaluation.rows import ENVLEX_ROWS, ROW_KEYS, select_rows
from envlex.model.components import InferenceConfig
from envlex.model.envlex_system import (
    ABLATIONS,
    EnvlexParts,
    ablation_label,
    demonstration_origin,
    parts_for,
    training_config,
)
from envlex.model.features import FeatureStats
from envlex.model.inference import infer
from envlex.semantics.lexicon import Lexicon
from envlex.semantics.logical_form import LexicalEntry, parse_postcondition
from envlex.world.instruction import Clause, Description


def test_parts_from_config_refuse_unknown_keys_and_non_booleans() -> None:
    assert EnvlexParts.from_config(None) == EnvlexParts()
    assert EnvlexParts.from_config({"realize": True}).realize
    with pytest.raises(InputError, match="unknown key"):
        EnvlexParts.from_config({"realise": True})
    with pytest.raises(InputError, match="true or false"):
        EnvlexParts.from_config({"backoff": "yes"})
    assert EnvlexParts.from_config({"backoff_penalty": 2}).backoff_penalty == 2.0
    for bad in (-1, True, "2", float("nan")):
        with pytest.raises(InputError, match="backoff_penalty"):
            EnvlexParts.from_config({"backoff_penalty": bad})
    assert EnvlexParts.from_config({"mbr_temperature": 2}).mbr_temperature == 2.0
    for bad in (0, -1.0, True, "1", float("nan")):
        with pytest.raises(InputError, match="mbr_temperature"):
            EnvlexParts.from_config({"mbr_temperature": bad})
    assert EnvlexParts.from_config({"mbr_hypotheses": 10}).mbr_hypotheses == 10
    for bad in (-1, 2.5, True, "10"):
        with pytest.raises(InputError, match="mbr_hypotheses"):
            EnvlexParts.from_config({"mbr_hypotheses": bad})
    assert EnvlexParts.from_config({"relative_ranking": 0.5}).relative_ranking == 0.5
    for bad in (-0.1, True, "1", float("nan")):
        with pytest.raises(InputError, match="relative_ranking"):
            EnvlexParts.from_config({"relative_ranking": bad})


def test_each_ablation_flips_one_part_and_is_a_row() -> None:
    base = EnvlexParts()
    assert parts_for("envlex", base) == base
    for key, part in ABLATIONS.items():
        assert key in ROW_KEYS and key in ENVLEX_ROWS
        if part is None:
            continue
        flipped = parts_for(key, base)
        assert getattr(flipped, part) != getattr(base, part)
        assert [f for f in vars(base) if getattr(base, f) != getattr(flipped, f)] == [part]
        assert select_rows(key)[0].label == ablation_label(key, base)
    with pytest.raises(InputError):
        parts_for("envlex-nothing", base)


def test_training_config_sets_realign_only_when_it_differs() -> None:
    cfg = {"seed": 13, "model": {"beam": 1}}
    assert training_config(cfg, EnvlexParts(realign=False)) == cfg  # the paper's model, shared
    trained = training_config(cfg, EnvlexParts(realign=True))
    # a model trained for re-alignment alone has no unseen-verb ranker (make eval's time)
    assert trained["model"] == {"beam": 1, "realign": True, "ranker_unseen": False}
    assert cfg["model"] == {"beam": 1}


def test_demonstration_origin_reads_plain_and_backoff_origins() -> None:
    assert demonstration_origin("train 12#3") == "train 12#3"
    tagged = "verb 'nuke' backed off to 'microwave' (WordNet: synonym), train 3#1"
    assert demonstration_origin(tagged) == "train 3#1"
    assert demonstration_origin("test 4#0") == ""


def test_backoff_entries_are_candidates_only_for_a_verb_without_entries() -> None:
    """A clause whose verb the lexicon lacks is offered the extra entries (source
    ``backoff``); a verb with entries of its own is not."""
    grab = LexicalEntry.from_postcondition("take", parse_postcondition("(Grasping Robot Cup_1)"))
    offered: list[str] = []

    def extra(clause: Clause) -> list[tuple[LexicalEntry, float]]:
        offered.append(clause.verb)
        return [(grab, 0.0)]

    lexicon = Lexicon()
    lexicon.add(LexicalEntry.from_postcondition("put", parse_postcondition("(On Cup_1 Table_1)")))
    planner = FakePlanner()
    snatch = Clause("snatch", (Description.from_text("cup"),))
    put = Clause("put", (Description.from_text("cup"), Description.from_text("table")))
    cfg = InferenceConfig(use_search=False, grow=False)
    pred = infer(
        text([snatch, put], kitchen()),
        lexicon,
        FeatureStats(),
        weights(obj_precision=1.0),
        comps(planner, extra_entries=extra),
        cfg,
    )
    assert offered == ["snatch"]
    assert pred.trace[0].source == "backoff"
    assert pred.trace[0].postcondition == "(Grasping Robot Cup_1)"
    assert pred.trace[1].source == "lexicon"


def test_backoff_entries_take_a_penalty_by_their_relatedness() -> None:
    """A borrowed entry scores ``penalty × (1 − relatedness)`` less; the entry itself is the
    known verb's, tagged with where it came from."""
    from envlex.semantics.backoff import BackoffEntries, VerbBackoff

    lexicon = Lexicon()
    put = LexicalEntry.from_postcondition("put", parse_postcondition("(On Cup_1 Table_1)"))
    for _ in range(3):
        lexicon.add(put)
    clause = Clause("place", (Description.from_text("cup"), Description.from_text("table")))
    plain = BackoffEntries(VerbBackoff(lexicon))(clause)
    assert plain and all(off == 0.0 for _, off in plain)
    entry, _ = plain[0]
    assert entry == put and entry.source == "backoff" and "backed off to 'put'" in entry.origin
    rel = VerbBackoff(lexicon).entries(clause)[0].score
    penalized = BackoffEntries(VerbBackoff(lexicon), 4.0)(clause)
    assert penalized[0][1] == pytest.approx(-4.0 * (1.0 - rel))


@needs_veil
def test_envlex_rows_on_a_test_text(corpus) -> None:  # noqa: ANN001
    """The setup builds every envlex row around a model that carries its demonstrations and
    style; with realization on, a test text's clauses say how their actions were made."""
    from envlex.config import load_config
    from envlex.evaluation.corpus_setup import CorpusSetup
    from envlex.planning.planners import make_planner
    from envlex.world.instruction import TextInput
    from envlex.world.simulator import default_simulator

    config = load_config(None)
    setup = CorpusSetup(
        corpus, config, make_planner(None, config), default_simulator(), limit=1
    )
    model, _ = setup.envlex_model(setup.envlex_parts)
    assert model.demos is not None and len(model.demos) > 0 and model.style is not None
    ex = setup.test_examples[0]
    inp = TextInput(ex.id, ex.text, tuple(c.clause for c in ex.clauses), ex.demo.initial)
    realizing = setup.system(select_rows("envlex-realize")[0])
    assert realizing.name == "envlex-realize" and realizing.comp.execute is not None
    assert realizing.comp.extra_entries is None  # back-off stays off, as by default
    pred = realizing.predict(inp)
    hows = [t.extra.get("how", "") for t in pred.trace if t.postcondition]
    assert hows and all(
        h.startswith(("actions realized from training example", "planned"))
        or "realized from training example" in h
        for h in hows
    )
    backoff = setup.system(select_rows("envlex-backoff")[0])
    assert backoff.comp.extra_entries is not None and backoff.comp.execute is None
    default = setup.system(select_rows("envlex")[0])
    assert default.comp.extra_entries is None and default.comp.execute is None
    assert default.comp.planning.shaping == ("eliminate_actions", "learned_style")
    assert default.comp.rerank is not None and model.ranker is not None
    assert model.ranker.meta["lists"] > 0 and model.ranker.verbs
    assert setup.system(select_rows("envlex-ranker")[0]).comp.rerank is None


def test_shipped_configuration_states_the_defaults() -> None:
    """data/envlex.toml spells out the [envlex] parts and [run] system the code defaults to."""
    import tomllib

    from envlex.config import PROJECT_ROOT
    from envlex.pipeline.core import run_system

    data = tomllib.loads((PROJECT_ROOT / "data" / "envlex.toml").read_text(encoding="utf-8"))
    assert EnvlexParts.from_config(data["envlex"]) == EnvlexParts()
    assert run_system(data) == run_system({}) == "envlex"
    assert run_system({"run": {"system": "paper"}}) == "full"
    with pytest.raises(InputError, match="run\\] system"):
        run_system({"run": {"system": "fancy"}})


def test_a_bad_envlex_table_fails_before_anything_slow() -> None:
    """Pipeline.from_config checks [envlex] and [run] system before a model is trained."""
    from envlex.config import load_config
    from envlex.pipeline.core import Pipeline

    config = load_config(None)
    with pytest.raises(InputError, match="realise"):
        Pipeline.from_config({**config, "envlex": {"realise": True}})
    with pytest.raises(InputError, match="run\\] system"):
        Pipeline.from_config({**config, "run": {"system": "fancy"}})
