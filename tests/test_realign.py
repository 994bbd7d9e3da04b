"""Re-alignment of unaligned clauses (envlex.world.realign) and its corpus view."""

from __future__ import annotations

import types
from dataclasses import replace

import pytest
from conftest import needs_veil

from envlex.errors import InputError
from envlex.world.action import Action
from envlex.world.environment import Environment, ObjectInfo
from envlex.world.instruction import Clause, Description
from envlex.world.realign import (
    RealignedCorpus,
    coverage,
    covered,
    realign,
    realign_parts,
    realigned,
    split_region,
    touches,
)
from envlex.world.veil import CorpusClause, Demonstration, Example

NAMES = ("Robot", "Tv_1", "Cup_1", "Plate_1", "Table_1", "Bin_1", "Box_1", "Box_10")
OBJECTS = tuple(ObjectInfo(n) for n in NAMES)


def _example(actions: list[str], clauses: list[tuple[str, int, int, tuple[str, ...]]]) -> Example:
    """An example whose environments are all alike (the rule never reads them)."""
    acts = tuple(Action.parse(a) for a in actions)
    env = Environment.make(OBJECTS, ())
    demo = Demonstration(OBJECTS, (env,) * (len(acts) + 1), acts)
    cls = tuple(
        CorpusClause(
            Clause(verb, (Description.from_text("it"),)),
            start,
            end,
            tuple(("it", o) for o in objs),
        )
        for verb, start, end, objs in clauses
    )
    return Example(1, "a text", cls, demo)


def _spans(ex: Example) -> list[tuple[int, int]]:
    return [(c.start, c.end) for c in ex.clauses]


PILLOWS = [
    "moveto Tv_1",  # 0 turn off the TV
    "press Tv_1PowerButton",  # 1
    "moveto Cup_1",  # 2 put the cup on the table (unaligned, start 5, end 4)
    "grasp Cup_1",  # 3
    "keep Cup_1 On Table_1",  # 4
    "moveto Plate_1",  # 5 take the plate (aligned 5..6)
    "grasp Plate_1",  # 6
]


def test_gap_before_an_unaligned_clause_becomes_its_segment() -> None:
    ex = _example(
        PILLOWS,
        [("turn", 0, 1, ("Tv_1",)), ("put", 5, 4, ("Cup_1",)), ("take", 5, 6, ("Plate_1",))],
    )
    out = realign(ex)
    assert _spans(out) == [(0, 1), (2, 4), (5, 6)]
    assert out.segment(1)[1] == tuple(Action.parse(a) for a in PILLOWS[2:5])
    assert out.demo is ex.demo and out.text == ex.text
    assert out.clauses[0] is ex.clauses[0] and out.clauses[2] is ex.clauses[2]


def test_no_gap_leaves_the_clause_unaligned() -> None:
    ex = _example(
        PILLOWS,
        [("turn", 0, 4, ("Tv_1",)), ("put", 5, 4, ("Cup_1",)), ("take", 5, 6, ("Plate_1",))],
    )
    assert _spans(realign(ex)) == _spans(ex)


def test_a_shared_gap_is_split_by_the_clauses_objects() -> None:
    acts = ["moveto Cup_1", "grasp Cup_1", "wait", "moveto Plate_1", "grasp Plate_1", "wait"]
    ex = _example(acts, [("get", 6, 5, ("Cup_1",)), ("take", 6, 5, ("Plate_1",))])
    # "wait" names nothing: on a tie the earlier clause gets it
    assert _spans(realign(ex)) == [(0, 2), (3, 5)]


def test_a_shared_gap_without_mapped_objects_goes_to_the_first_clause() -> None:
    ex = _example(["moveto Cup_1", "grasp Cup_1"], [("get", 2, 1, ()), ("hold", 2, 1, ())])
    assert _spans(realign(ex)) == [(0, 1), (2, 1)]


def test_a_clause_gets_no_part_in_which_none_of_its_objects_appears() -> None:
    acts = ["wait", "moveto Cup_1", "grasp Cup_1"]
    ex = _example(acts, [("clean", 3, 2, ("Plate_1",)), ("get", 3, 2, ("Cup_1",))])
    assert _spans(realign(ex)) == [(3, 2), (0, 2)]


def test_the_tail_goes_to_an_unaligned_last_clause() -> None:
    ex = _example(PILLOWS, [("turn", 0, 1, ("Tv_1",)), ("put", 4, 3, ("Cup_1",))])
    # gap 2..3 before its end, then the tail 4..6
    assert _spans(realign(ex)) == [(0, 1), (2, 6)]
    only = _example(PILLOWS, [("serve", 0, -1, ())])
    assert _spans(realign(only)) == [(0, 6)]


def test_the_tail_after_an_aligned_last_clause_stays_unassigned() -> None:
    ex = _example(PILLOWS, [("put", 1, 0, ("Tv_1",)), ("turn", 1, 3, ("Tv_1",))])
    out = realign(ex)
    assert _spans(out) == [(0, 0), (1, 3)]
    assert covered(out) == [True] * 4 + [False] * 3


def test_actions_before_the_first_clause_stay_unassigned() -> None:
    ex = _example(PILLOWS, [("take", 5, 6, ("Plate_1",))])
    assert _spans(realign(ex)) == [(5, 6)]


def test_an_unaligned_clause_in_the_middle_takes_nothing_a_later_segment_holds() -> None:
    ex = _example(
        PILLOWS,
        [
            ("a", 0, 1, ()),
            ("b", 3, 2, ("Cup_1",)),
            ("c", 3, 4, ()),
            ("d", 6, 5, ()),
            ("e", 6, 6, ()),
        ],
    )
    assert _spans(realign(ex)) == [(0, 1), (2, 2), (3, 4), (5, 5), (6, 6)]


def test_realign_is_idempotent_and_segments_never_overlap() -> None:
    acts = PILLOWS + ["wait", "moveto Bin_1", "grasp Cup_1"]
    ex = _example(
        acts,
        [
            ("put", 3, 2, ("Cup_1",)),
            ("x", 3, 2, ("Bin_1",)),
            ("turn", 3, 4, ()),
            ("take", 8, 7, ("Plate_1",)),
            ("y", 8, 7, ("Bin_1",)),
        ],
    )
    once = realign(ex)
    assert realign(once) == once
    seen: set[int] = set()
    for c in once.clauses:
        if c.aligned:
            span = set(range(c.start, c.end + 1))
            assert not span & seen
            seen |= span


def test_split_region_covers_the_region_in_order() -> None:
    acts = [Action.parse(a) for a in ("grasp Box_1", "grasp Box_10", "wait", "grasp Box_1")]
    parts = split_region(acts, [{"Box_10"}, {"Box_1"}, set()])
    assert parts[0][0] == 0 and parts[-1][1] == 4
    assert all(a[1] == b[0] for a, b in zip(parts, parts[1:], strict=False))
    assert parts == [(0, 3), (3, 4), (4, 4)]  # ties: earlier parts longer
    assert split_region(acts, []) == []


def test_touches_counts_parts_of_an_object_but_not_other_numbers() -> None:
    assert touches(Action.parse("press Tv_1PowerButton"), ["Tv_1"])
    assert not touches(Action.parse("grasp Box_10"), ["Box_1"])
    assert not touches(Action.parse("moveto Robot"), ["Robot"])
    assert touches(Action.parse("keep Cup_1 On Table_1"), ["Table_1"])


def test_coverage_counts_actions_in_segments_and_aligned_clauses() -> None:
    ex = _example(
        PILLOWS,
        [("turn", 0, 1, ("Tv_1",)), ("put", 5, 4, ("Cup_1",)), ("take", 5, 6, ("Plate_1",))],
    )
    before, after = coverage([ex]), coverage([realign(ex)])
    assert (before.actions, before.covered, before.clauses, before.aligned) == (7, 4, 3, 2)
    assert (after.covered, after.aligned) == (7, 3)
    assert after.action_share == 1.0 and before.clause_share == pytest.approx(2 / 3)


class _Corpus:
    """A two-text corpus with the TextCorpus interface."""

    def __init__(self, items: list[Example]) -> None:
        self.items = {ex.id: ex for ex in items}
        self.reads = 0

    @property
    def train_ids(self) -> tuple[int, ...]:
        return (1,)

    @property
    def test_ids(self) -> tuple[int, ...]:
        return (2,)

    def __getitem__(self, example_id: int) -> Example:
        self.reads += 1
        return self.items[example_id]

    def examples(self, ids=None):  # type: ignore[no-untyped-def]
        return [self[i] for i in (ids if ids is not None else sorted(self.items))]


def _two_texts() -> _Corpus:
    ex = _example(PILLOWS, [("turn", 0, 1, ("Tv_1",)), ("put", 7, 6, ("Cup_1",))])
    return _Corpus([ex, replace(ex, id=2)])


def test_the_corpus_view_realigns_with_the_same_ids() -> None:
    base = _two_texts()
    view = RealignedCorpus(base)
    assert view.train_ids == (1,) and view.test_ids == (2,) and view.all_ids == (1, 2)
    assert _spans(view[1]) == [(0, 1), (2, 6)]
    assert view.examples([1]) == [view[1]] and [e.id for e in view.examples()] == [1, 2]
    reads = base.reads
    view[1]
    assert base.reads == reads  # cached
    assert _spans(base[1]) == [(0, 1), (7, 6)]  # the base corpus is unchanged


def test_realigned_switch() -> None:
    base = _two_texts()
    assert realigned(base, False) is base
    assert isinstance(realigned(base, True), RealignedCorpus)
    assert [realign_parts(v) for v in (False, True, "fit", "tune")] == [
        (False, False),
        (True, True),
        (True, False),
        (False, True),
    ]
    for bad in ("yes", 1, None):
        with pytest.raises(InputError, match=r"\[model\] realign"):
            realign_parts(bad)


def test_training_reads_the_realigned_corpus_when_switched_on(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    from envlex.model import train

    seen: dict[str, list[Example]] = {}

    class _G:
        @classmethod
        def fit(cls, examples, seed=13, gold="touched"):  # type: ignore[no-untyped-def]
            seen["grounder"] = list(examples)
            return cls()

    def fake_train(fit, tune, comp, cfg, progress=False):  # type: ignore[no-untyped-def]
        seen["fit"], seen["tune"] = list(fit), list(tune)
        return types.SimpleNamespace(meta={})

    monkeypatch.setattr(train, "Grounder", _G)
    monkeypatch.setattr(train, "train_model", fake_train)
    new, old = [(0, 1), (2, 6)], [(0, 1), (7, 6)]
    for flag, fit, tune in (
        (True, new, new),
        (False, old, old),
        ("fit", new, old),
        ("tune", old, new),
    ):
        cfg = {"model": {"realign": flag}}
        train.train_cached(_two_texts(), [1], [2], cfg, lambda g: None, None)  # type: ignore[arg-type]
        assert [_spans(e) for e in seen["fit"] + seen["grounder"]] == [fit, fit]
        assert [_spans(e) for e in seen["tune"]] == [tune]
    assert train.model_key({"model": {"realign": True}}, 13) != train.model_key({}, 13)


@needs_veil
def test_realign_on_the_training_texts(corpus) -> None:  # type: ignore[no-untyped-def]
    view = RealignedCorpus(corpus)
    ids = corpus.train_ids
    before, after = coverage(corpus.examples(ids)), coverage(view.examples(ids))
    assert after.actions == before.actions and after.clauses == before.clauses
    assert after.covered > before.covered and after.aligned > before.aligned
    for old, new in zip(corpus.examples(ids), view.examples(ids), strict=True):
        assert new.demo is old.demo and new.text == old.text
        spans: list[set[int]] = []
        for a, b in zip(old.clauses, new.clauses, strict=True):
            if a.aligned:
                assert b == a  # aligned clauses are never changed
            elif b.aligned:
                assert 0 <= b.start <= b.end < len(new.demo.actions)
                spans.append(set(range(b.start, b.end + 1)))
        old_cov = {j for j, c in enumerate(covered(old)) if c}
        for k, s in enumerate(spans):  # new segments take only uncovered actions, once
            assert not s & old_cov
            assert all(not s & t for t in spans[k + 1 :])


def test_realign_eval_rejects_bad_options(capsys: pytest.CaptureFixture[str]) -> None:
    from envlex.cli import main

    assert main(["realign-eval", "--limit", "0"]) == 2
    assert "--limit must be positive" in capsys.readouterr().err
    assert main(["realign-eval", "--models", "original,magic"]) == 2
    assert "unknown magic" in capsys.readouterr().err


@needs_veil
def test_the_evidence_and_coverage_figures(corpus) -> None:  # type: ignore[no-untyped-def]
    from envlex.evaluation.realign_oracle import EVIDENCE, coverage_figures, evidence
    from envlex.model.dev import dev_split

    fit, dev, _ = dev_split(corpus.train_ids, 13)
    ev = evidence(corpus.examples(fit[:60]))
    assert list(ev) == list(EVIDENCE)
    assert all(0 <= e["matching"] <= e["actions"] for e in ev.values())
    assert ev["segment:own"]["actions"] > 0 and ev["gap:own"]["actions"] > 0
    cov = coverage_figures(corpus, dev)
    a, b = cov["original"], cov["realigned"]
    assert a["actions"] == b["actions"] and b["covered"] > a["covered"]
    assert sum(cov["uncovered_realigned"].values()) == b["actions"] - b["covered"]


@needs_veil
def test_realign_eval_oracle_on_one_dev_text(capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from envlex.cli import main

    assert main(["realign-eval", "--limit", "1", "--models", "", "--json", "--quiet"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert "model" not in out and out["split"]["dev"] == 1
    orig, new = out["oracle"]["original"], out["oracle"]["realigned"]
    assert orig["texts"] == new["texts"] == 1
    assert sum(new["clauses"].values()) >= sum(orig["clauses"].values())


@needs_veil
def test_realize_eval_reads_the_realigned_corpus(capsys: pytest.CaptureFixture[str]) -> None:
    import json

    from envlex.cli import main

    args = ["realize-eval", "--limit", "1", "--variants", "planned+rules", "--json", "--quiet"]
    assert main(args) == 0
    before = json.loads(capsys.readouterr().out)["segments_ceiling"]
    assert main([*args, "--realign"]) == 0
    after = json.loads(capsys.readouterr().out)["segments_ceiling"]
    assert after["segment_actions_per_text"] >= before["segment_actions_per_text"]
