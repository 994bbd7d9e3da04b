"""A new verb's candidates scored by what the main ranker learned of its WordNet relatives
(``[envlex] relative_ranking``, :meth:`envlex.model.ranker.Reranker.relative_scores`)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from test_inference import kitchen, lf

from envlex.model.features import N_FEATURES
from envlex.model.indicators import indicators, rank_context
from envlex.model.ranker import Reranker, SparseRanker
from envlex.model.scored import Scored
from envlex.world.instruction import Clause, Description

FEATS = np.zeros(N_FEATURES)
DESCRIBED = {"Cup_1": "d0", "Sink_1": "d1"}


def _rankers() -> tuple[SparseRanker, Scored, Scored]:
    """A main ranker that learned one thing of *throw* (it puts its object on something) and
    knows no *hurl*; an unseen-verb ranker that cannot tell the two candidates apart."""
    env = kitchen()
    place = Scored(lf("(On Cup_1 Table_1)"), "search", 0.0, FEATS)
    hold = Scored(lf("(Grasping Robot Cup_1)"), "search", 0.0, FEATS)
    ctx = rank_context(Clause("throw", (Description("cup", "cup"),)), None, env.atoms, DESCRIBED)
    names = tuple(n for n in indicators(ctx, place.form, "search") if n.startswith("va|throw|"))
    assert names
    unseen = SparseRanker(FEATS, ("rg|+Grasping(R,d0)",), np.zeros(1))
    main = SparseRanker(FEATS, names, np.ones(len(names)), unseen=unseen)
    return main, place, hold


def test_a_new_verb_borrows_what_its_relative_taught_the_main_ranker() -> None:
    main, place, hold = _rankers()
    env = kitchen()
    hurl = Clause("hurl", (Description("cup", "cup"),), sentence="hurl the cup")
    plain = Reranker(main)(hurl, None, env, [hold, place], DESCRIBED)
    assert [c.form for c in plain] == [hold.form, place.form]  # a tie: the order it came in
    with_relatives = Reranker(main, relatives=1.0)
    assert "throw" in {r.verb for r in with_relatives.relatedness.nearest("hurl")}
    out = with_relatives(hurl, None, env, [hold, place], DESCRIBED)
    assert out[0].form == place.form
    # hurl is a way to throw (WordNet: hypernym): the borrowed score is relatedness × weights
    rel = next(r for r in with_relatives.relatedness.nearest("hurl") if r.verb == "throw")
    ctx = replace(rank_context(hurl, None, env.atoms, DESCRIBED), verb="*")
    scores = with_relatives.relative_scores(ctx, hurl, [hold, place])
    assert scores[0] == pytest.approx(0.0)
    assert scores[1] == pytest.approx(rel.score * len(main.names))


def test_a_verb_the_ranker_knows_and_a_verb_without_relatives_are_ranked_as_before() -> None:
    main, place, hold = _rankers()
    env = kitchen()
    ranker = Reranker(main, relatives=1.0)
    # the main ranker knows throw: its own indicators rank, nothing is borrowed
    throw = Clause("throw", (Description("cup", "cup"),))
    assert ranker(throw, None, env, [hold, place], DESCRIBED)[0].form == place.form
    assert Reranker(main)(throw, None, env, [hold, place], DESCRIBED)[0].form == place.form
    # a word WordNet does not know as a verb has no relatives: the unseen-verb ranker alone
    blick = Clause("blick", (Description("cup", "cup"),))
    out = ranker(blick, None, env, [hold, place], DESCRIBED)
    assert [c.form for c in out] == [hold.form, place.form]
