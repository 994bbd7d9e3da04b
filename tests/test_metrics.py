"""IED and END on hand-computed cases."""

from __future__ import annotations

import pytest

from envlex.evaluation.metrics import TextScore, end, ied, jaccard, levenshtein, summarize
from envlex.world.action import Action
from envlex.world.environment import Environment, ObjectInfo, atom


def acts(*texts: str) -> tuple[Action, ...]:
    return tuple(Action.parse(t) for t in texts)


GOLD = acts("moveto Kettle", "grasp Kettle", "moveto Sink", "keep Kettle On Sink")


def test_levenshtein_classic() -> None:
    assert levenshtein("kitten", "sitting") == 3
    assert levenshtein("", "abc") == 3
    assert levenshtein("abc", "abc") == 0


def test_ied_identical_is_one() -> None:
    assert ied(GOLD, GOLD) == 1.0


def test_ied_both_empty_is_one() -> None:
    assert ied((), ()) == 1.0


def test_ied_empty_prediction_is_zero() -> None:
    assert ied((), GOLD) == 0.0
    assert ied(GOLD, ()) == 0.0


def test_ied_one_deletion() -> None:
    pred = acts("moveto Kettle", "grasp Kettle", "keep Kettle On Sink")
    assert ied(pred, GOLD) == pytest.approx(1 - 1 / 4)


def test_ied_argument_difference_is_a_substitution() -> None:
    pred = acts("moveto Kettle", "grasp Kettle", "moveto Sink", "keep Kettle On Stove")
    assert ied(pred, GOLD) == pytest.approx(0.75)


def test_ied_swap_costs_two() -> None:
    pred = acts("grasp Kettle", "moveto Kettle")
    assert ied(pred, GOLD[:2]) == 0.0


def test_ied_longer_prediction_normalised_by_its_length() -> None:
    pred = GOLD + acts("wait", "wait")
    assert ied(pred, GOLD) == pytest.approx(1 - 2 / 6)


OBJS = (ObjectInfo("Kettle"), ObjectInfo("Sink"), ObjectInfo("Robot"))
A = atom("On", "Kettle", "Sink")
B = atom("Near", "Robot", "Sink")
C = atom("Grasping", "Robot", "Kettle")


def env(*atoms) -> Environment:
    return Environment.make(OBJS, atoms)


def test_end_worked_example() -> None:
    initial = env(A, B)
    gold = env(A, C)  # changed: B (removed), C (added)
    pred = env(C)  # changed: A, B (removed), C (added)
    assert end(initial, pred, gold) == pytest.approx(2 / 3)


def test_end_no_change_on_both_sides_is_one() -> None:
    assert end(env(A), env(A), env(A)) == 1.0


def test_end_no_change_predicted_is_zero() -> None:
    assert end(env(A), env(A), env(A, C)) == 0.0


def test_end_removal_and_addition_both_count() -> None:
    # gold removes A; prediction adds C: disjoint changes.
    assert end(env(A), env(A, C), env()) == 0.0
    assert end(env(A), env(), env()) == 1.0


def test_jaccard() -> None:
    assert jaccard({1, 2}, {2, 3}) == pytest.approx(1 / 3)
    assert jaccard((), ()) == 1.0


def test_summarize_scales_and_averages() -> None:
    s = summarize([TextScore(1, 1.0, 0.5), TextScore(2, 0.5, 0.0)])
    assert (s.ied, s.end, s.texts) == (75.0, 25.0, 2)
    assert summarize([]).texts == 0


def test_docs_worked_example() -> None:
    """The example in docs/evaluation.md."""
    objs = (ObjectInfo("Kettle"), ObjectInfo("Sink"), ObjectInfo("Counter_1"), ObjectInfo("Robot"))
    on_counter, on_sink = atom("On", "Kettle", "Counter_1"), atom("On", "Kettle", "Sink")
    near_sink, near_kettle = atom("Near", "Robot", "Sink"), atom("Near", "Robot", "Kettle")
    grasping = atom("Grasping", "Robot", "Kettle")
    initial = Environment.make(objs, [on_counter])
    gold_final = Environment.make(objs, [on_sink, near_sink])
    pred_final = Environment.make(objs, [near_kettle, grasping])
    assert ied(acts("moveto Kettle", "grasp Kettle"), GOLD) == 0.5
    assert end(initial, pred_final, gold_final) == pytest.approx(1 / 5)
    s = summarize([TextScore(1, 0.5, 0.2), TextScore(2, 1.0, 1.0)])
    assert (round(s.ied, 1), round(s.end, 1)) == (75.0, 60.0)
