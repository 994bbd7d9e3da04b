"""One object for a singular description: "wash the mug" with the entry of "wash the dishes"
must not fill the glass and the kettle too (``[envlex] singular_roles``,
:func:`envlex.model.choice.singular_roles`)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
from test_choice import _scored
from test_what_is_held import home

from envlex.evaluation.protocol_setup import choice_meta, protocol_reranker
from envlex.model.choice import singular_roles
from envlex.model.envlex_parts import ABLATIONS, EnvlexParts, ablation_label
from envlex.model.features import N_FEATURES
from envlex.model.ranker import Reranker, SparseRanker
from envlex.world.environment import atom
from envlex.world.instruction import Clause, Description


def clause(verb: str, *heads: str) -> Clause:
    descs = tuple(Description(h, h, ()) for h in heads)
    return Clause(verb, descs, (), f"{verb} the {' and the '.join(heads)}")


def test_doing_to_another_object_what_is_done_to_the_described_one_goes_last() -> None:
    ranked = [
        _scored("(On Glass_1 GarbageBin_1) & (On InstantRamen_1 GarbageBin_1)", 1.0),
        _scored("(On Glass_1 GarbageBin_1) & (On Glass_2 GarbageBin_1)", 0.9),  # one kind
        _scored("(On Glass_1 GarbageBin_1) & !(On InstantRamen_1 Counter_1)", 0.8),
        _scored("(On Glass_1 GarbageBin_1) & (Near Robot InstantRamen_1)", 0.5),
    ]
    out = singular_roles(ranked, clause("bin", "glass"), home(), {"Glass_1": "d0"})
    assert [c.form for c in out] == [ranked[i].form for i in (2, 3, 0, 1)]  # stable
    # the ramen described too, or a plural description, or an anaphor: any number
    both = singular_roles(
        ranked, clause("bin", "glass", "ramen"), home(), {"Glass_1": "d0", "InstantRamen_1": "d1"}
    )
    assert [c.form for c in both] == [ranked[i].form for i in (0, 2, 3, 1)]
    for many in (clause("bin", "glasses"), clause("bin", "them")):
        assert singular_roles(ranked, many, home(), {"Glass_1": "d0"}) == ranked
    assert singular_roles(ranked, clause("bin", "glass"), home(), {}) == ranked


def test_what_holds_already_is_not_done() -> None:
    env = home().apply([atom("On", "InstantRamen_1", "GarbageBin_1")], [])
    ranked = [
        _scored("(On Glass_1 GarbageBin_1) & (On InstantRamen_1 GarbageBin_1)", 1.0),
        _scored("(On Glass_1 GarbageBin_1)", 0.5),
    ]
    assert singular_roles(ranked, clause("bin", "glass"), env, {"Glass_1": "d0"}) == ranked


def test_the_reranker_applies_it_only_when_asked() -> None:
    ranked = [
        replace(_scored("(On Glass_1 GarbageBin_1) & (On InstantRamen_1 GarbageBin_1)", 1.0),
                source="lexicon"),  # fmt: skip
        replace(_scored("(On Glass_1 GarbageBin_1)", 0.5), source="lexicon"),
    ]
    ranker = SparseRanker(np.zeros(N_FEATURES), ("va|put|+On(x,y)",), np.array([1.0]))
    wash = clause("wash", "glass")  # a verb the ranker has no indicator of: the CRF order
    on = Reranker(ranker, singular_roles=True)(wash, None, home(), ranked, {"Glass_1": "d0"})
    off = Reranker(ranker)(wash, None, home(), ranked, {"Glass_1": "d0"})
    assert on[0].form == ranked[1].form and off[0].form == ranked[0].form


def test_the_switch_reaches_the_protocols_and_its_table_row() -> None:
    parts = EnvlexParts.from_config({"singular_roles": True})
    assert parts.singular_roles and EnvlexParts().singular_roles  # the default
    assert not EnvlexParts.from_config({"singular_roles": False}).singular_roles
    ranker = SparseRanker(np.zeros(N_FEATURES), (), np.array([]))
    rerank = protocol_reranker(ranker, parts)
    assert rerank.singular_roles
    assert choice_meta(rerank, parts, True)["singular_roles"] is True
    assert ABLATIONS["envlex-singular"] == "singular_roles"
    assert ablation_label("envlex-singular", EnvlexParts()) == (
        "envlex without one object for a singular description"
    )
