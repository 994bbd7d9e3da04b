"""How alike two outcomes are: action sequences by edit distance, changes by Jaccard.

These are the measures behind the paper's metrics (:mod:`envlex.evaluation.metrics`) and
what training uses to pick the candidate closest to a demonstration, so they live low enough
for both.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable, Sequence
from collections.abc import Set as AbstractSet

from envlex.world.action import Action
from envlex.world.environment import Atom, Environment, Literal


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


def changes(post: Iterable[Literal], atoms: AbstractSet[Atom]) -> frozenset[Literal]:
    """The literals of a postcondition that do not hold yet in ``atoms``: what it changes
    (a literal that holds already asks the plan for nothing)."""
    return frozenset(lit for lit in post if (lit.atom in atoms) != lit.positive)


def f_beta(predicted: Iterable[Hashable], gold: Iterable[Hashable], beta: float) -> float:
    """F_β of ``predicted`` against ``gold`` (recall weighs β² times precision); 1 when both
    are empty, 0 when only one is."""
    sp, sg = set(predicted), set(gold)
    if not sp and not sg:
        return 1.0
    hit = len(sp & sg)
    if not hit:
        return 0.0
    precision, recall = hit / len(sp), hit / len(sg)
    b2 = beta * beta
    return (1 + b2) * precision * recall / (b2 * precision + recall)


def changed_atoms(initial: Environment, final: Environment) -> frozenset[Atom]:
    """Atoms whose truth value differs between two environments."""
    return initial.changed(final)


def end(initial: Environment, pred_final: Environment, gold_final: Environment) -> float:
    """Environment edit distance score: Jaccard of the atoms the prediction changed and the
    atoms the demonstration changed, both relative to ``initial``; two empty sets score 1."""
    return jaccard(changed_atoms(initial, pred_final), changed_atoms(initial, gold_final))
