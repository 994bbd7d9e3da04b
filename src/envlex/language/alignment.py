"""Word alignments between description words and object categories (IBM models, nltk).

The paper aligned words to objects with GIZA++. Here each aligned clause of a training
text gives one "sentence pair": the lemmas of its description heads (source side) and the
categories of the objects its demonstrated segment touches (target side). An IBM model
from :mod:`nltk.translate` learns ``P(category | word)`` from these pairs by EM, from a
uniform start and for a fixed number of iterations, so training is deterministic.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

from envlex.errors import InputError
from envlex.language.lexical import import_nltk, lemma, words
from envlex.world.environment import ROBOT, category_of
from envlex.world.instruction import Description
from envlex.world.veil import Example

#: IBM models this module can train.
MODELS: tuple[str, ...] = ("ibm1", "ibm2")

#: Probabilities below this are not kept (nltk's floor is 1e-12; they carry no signal).
_KEEP = 1e-6

Pair = tuple[tuple[str, ...], tuple[str, ...]]


def description_key(desc: Description) -> str:
    """The word a description is aligned by: the lemma of its head (digits stripped).

    ``cup2`` -> ``cup``, ``pillows`` -> ``pillow``; an empty string when the head has no letters.
    """
    ws = words(desc.head)
    return lemma(ws[0]) if ws else ""


def touched_objects(example: Example, i: int) -> tuple[str, ...]:
    """Objects named by the actions of clause ``i``'s segment, in first-use order, no Robot."""
    _, actions, _ = example.segment(i)
    seen: dict[str, None] = {}
    for act in actions:
        for obj in act.objects:
            if obj != ROBOT:
                seen.setdefault(obj, None)
    return tuple(seen)


def alignment_pairs(examples: Iterable[Example]) -> list[Pair]:
    """``(description head lemmas, touched categories)`` for every aligned clause.

    Anaphors (it, them, ...) are left out of the source side: they refer to whatever was
    used last, so aligning them to categories would only add noise. Clauses with no
    non-anaphoric description or no touched object give no pair.
    """
    out: list[Pair] = []
    for ex in examples:
        for i, cc in enumerate(ex.clauses):
            src = tuple(
                k for d in cc.clause.descriptions if not d.anaphor and (k := description_key(d))
            )
            trg: dict[str, None] = {}
            for obj in touched_objects(ex, i):
                trg.setdefault(category_of(obj), None)
            if src and trg:
                out.append((src, tuple(trg)))
    return out


@dataclass(frozen=True)
class WordAlignment:
    """A learned table ``P(category | word)`` with helpers for grounding."""

    table: Mapping[str, Mapping[str, float]]  # word -> {category: P(category | word)}
    model: str = "ibm1"
    iterations: int = 10
    _best: dict[str, float] = field(default_factory=dict, compare=False, repr=False)

    @cached_property
    def vocabulary(self) -> frozenset[str]:
        """The source words seen in training."""
        return frozenset(self.table)

    def prob(self, word: str, category: str) -> float:
        """``P(category | word)``; 0 for an unseen word or category."""
        return self.table.get(word, {}).get(category, 0.0)

    def normalized(self, word: str, category: str) -> float:
        """``P(category | word)`` divided by the word's best category: 1 for its top category."""
        row = self.table.get(word)
        if not row:
            return 0.0
        best = self._best.get(word)
        if best is None:
            best = self._best[word] = max(row.values())
        return row.get(category, 0.0) / best if best > 0 else 0.0

    def top(self, word: str, n: int = 5) -> list[tuple[str, float]]:
        """The ``n`` most probable categories for ``word`` (ties by name)."""
        row = self.table.get(word, {})
        return sorted(row.items(), key=lambda kv: (-kv[1], kv[0]))[:n]

    def to_json(self) -> dict[str, Any]:
        """A JSON-able dict (rows and columns sorted)."""
        return {
            "model": self.model,
            "iterations": self.iterations,
            "table": {w: dict(sorted(r.items())) for w, r in sorted(self.table.items())},
        }

    @classmethod
    def from_json(cls, d: Mapping[str, Any]) -> WordAlignment:
        """Inverse of :meth:`to_json`; raises :class:`InputError` on a malformed dict."""
        try:
            table = {
                str(w): {str(c): float(p) for c, p in row.items()} for w, row in d["table"].items()
            }
            return cls(table, str(d.get("model", "ibm1")), int(d.get("iterations", 10)))
        except (KeyError, AttributeError, TypeError, ValueError) as exc:
            raise InputError(f"malformed word alignment: {exc}") from None


def train_alignment(
    pairs: Sequence[Pair], *, model: str = "ibm1", iterations: int = 10
) -> WordAlignment:
    """Train an IBM model on ``(source words, target categories)`` pairs.

    The result is rounded to 10 decimals so that the float summation order inside nltk
    (which iterates over sets) cannot change it between runs.
    """
    import_nltk()  # without the scipy modules nltk's package import loads for nothing here
    from nltk.translate import AlignedSent, IBMModel1, IBMModel2

    if model not in MODELS:
        raise InputError(f"unknown alignment model {model!r} (known: {', '.join(MODELS)})")
    if iterations < 1:
        raise InputError("alignment iterations must be at least 1")
    if not pairs:
        return WordAlignment({}, model, iterations)
    # nltk translates from ``mots`` to ``words``: the categories are the "translation".
    bitext = [AlignedSent(list(trg), list(src)) for src, trg in pairs]
    cls = IBMModel1 if model == "ibm1" else IBMModel2
    ibm = cls(bitext, iterations)
    src_vocab = sorted({w for src, _ in pairs for w in src})
    trg_vocab = sorted({c for _, trg in pairs for c in trg})
    tt = ibm.translation_table
    table: dict[str, dict[str, float]] = {}
    for w in src_vocab:
        row = {c: round(tt[c][w], 10) for c in trg_vocab}
        table[w] = {c: p for c, p in row.items() if p >= _KEEP}
    return WordAlignment(table, model, iterations)
