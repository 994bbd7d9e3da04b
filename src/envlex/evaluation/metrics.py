"""The paper's two metrics: IED over action sequences and END over environment changes.

Both are per-text scores in [0, 1]; :func:`summarize` averages them over texts and scales by
100, as in Table 3. Averages use :func:`math.fsum`, so the figure does not depend on the order
in which texts were scored (parallel runs merge results in any order).
"""

from __future__ import annotations

import math
from collections.abc import Hashable, Iterable, Sequence
from dataclasses import dataclass

from envlex.world.action import Action
from envlex.world.environment import Atom, Environment


def levenshtein(a: Sequence[Hashable], b: Sequence[Hashable]) -> int:
    """Edit distance (insertions, deletions, substitutions of whole tokens) between sequences."""
    if len(a) < len(b):
        a, b = b, a
    prev = list(range(len(b) + 1))
    for i, x in enumerate(a, start=1):
        cur = [i]
        for j, y in enumerate(b, start=1):
            cur.append(min(prev[j] + 1, cur[j - 1] + 1, prev[j - 1] + (x != y)))
        prev = cur
    return prev[-1]


def ied(pred: Sequence[Action], gold: Sequence[Action]) -> float:
    """Instruction edit distance score: 1 − Levenshtein(pred, gold) / max(len(pred), len(gold)).

    Actions are whole tokens: ``keep Kettle On Sink`` equals only an action with the same name
    and the same arguments. Two empty sequences score 1.
    """
    longest = max(len(pred), len(gold))
    if longest == 0:
        return 1.0
    return 1.0 - levenshtein(tuple(pred), tuple(gold)) / longest


def jaccard(a: Iterable[Hashable], b: Iterable[Hashable]) -> float:
    """|A ∩ B| / |A ∪ B|; two empty sets count as 1."""
    sa, sb = set(a), set(b)
    union = sa | sb
    if not union:
        return 1.0
    return len(sa & sb) / len(union)


def changed_atoms(initial: Environment, final: Environment) -> frozenset[Atom]:
    """Atoms whose truth value differs between two environments."""
    return initial.changed(final)


def end(initial: Environment, pred_final: Environment, gold_final: Environment) -> float:
    """Environment edit distance score: Jaccard of the atoms the prediction changed and the
    atoms the demonstration changed, both relative to ``initial``; two empty sets score 1."""
    return jaccard(changed_atoms(initial, pred_final), changed_atoms(initial, gold_final))


@dataclass(frozen=True)
class TextScore:
    """IED and END of one text, each in [0, 1]."""

    id: int | str
    ied: float
    end: float


@dataclass(frozen=True)
class Summary:
    """Average IED and END over texts, ×100 (Table 3's figures)."""

    ied: float
    end: float
    texts: int


def summarize(scores: Iterable[TextScore]) -> Summary:
    """Average the per-text scores and scale by 100; no texts gives 0/0 over 0 texts."""
    scores = list(scores)
    if not scores:
        return Summary(0.0, 0.0, 0)
    n = len(scores)
    return Summary(
        100.0 * math.fsum(s.ied for s in scores) / n,
        100.0 * math.fsum(s.end for s in scores) / n,
        n,
    )
