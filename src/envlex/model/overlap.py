"""Expected overlap of a postcondition with the training postconditions (features 4–11).

The eight logical-form probabilities of the CRF ask how likely a candidate postcondition is
given the training postconditions (of all verbs, or of the clause's verb), over single
literals and over pairs of literals, concrete (objects reduced to their category) or abstract
(objects replaced by variables). Averaging P(literal ∈ S) over the candidate's literals
measures only precision: the best-scored form is then always the single most frequent
literal, ``(Near Robot ?v0)`` ("walk up to it"), and adding a literal the verb always changes
lowers the score. Here the probability of a candidate z is estimated by its expected Jaccard
index with a training postcondition S of the same population,

    E_S[ |K(z) ∩ K(S)| / |K(z) ∪ K(S)| ],

K being the set of literal (or pair) keys. A form scores high when it holds what the verb's
postconditions hold *and* no more: a lone Near atom scores ¼ against a four-literal
postcondition that contains it. An index from key to postconditions makes one estimate a few
vector operations.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


class OverlapIndex:
    """Key sets of the training postconditions, with their verbs and object categories."""

    def __init__(
        self,
        sets: Sequence[frozenset[str]],
        verbs: Sequence[str],
        categories: Sequence[frozenset[str]],
    ) -> None:
        self.n = len(sets)
        self.sizes = np.array([len(s) for s in sets], dtype=float)
        inv: dict[str, list[int]] = {}
        for i, keys in enumerate(sets):
            for k in keys:
                inv.setdefault(k, []).append(i)
        self._inv = {k: np.array(v, dtype=np.int64) for k, v in inv.items()}
        by_verb: dict[str, list[int]] = {}
        for i, v in enumerate(verbs):
            by_verb.setdefault(v, []).append(i)
        self._by_verb = {v: np.array(ix, dtype=np.int64) for v, ix in by_verb.items()}
        by_cat: dict[str, list[int]] = {}
        for i, cats in enumerate(categories):
            for c in cats:
                by_cat.setdefault(c, []).append(i)
        self._by_cat = {c: np.array(ix, dtype=np.int64) for c, ix in by_cat.items()}
        # category x postcondition: the postconditions that mention one of a set of categories
        # in one `any`, instead of a sort of the concatenated lists per set
        self._cat_column = {c: i for i, c in enumerate(sorted(by_cat))}
        self._mentions = np.zeros((len(by_cat), self.n), dtype=bool)
        for c, ix in by_cat.items():
            self._mentions[self._cat_column[c], ix] = True
        self._all = np.arange(self.n, dtype=np.int64)
        self._rows: dict[tuple[str | None, frozenset[str] | None], np.ndarray] = {}
        self._last: tuple[frozenset[str], np.ndarray] | None = None

    def rows(self, verb: str | None = None, categories: frozenset[str] | None = None) -> np.ndarray:
        """Indices of the postconditions of ``verb`` (all when ``None``) that mention one of
        ``categories`` (no restriction when ``None``); remembered, since the candidates of a
        clause share their verb and mostly their categories."""
        key = (verb, categories)
        found = self._rows.get(key)
        if found is not None:
            return found
        rows = self._all if verb is None else self._by_verb.get(verb, self._all[:0])
        if categories is not None:
            cols = [self._cat_column[c] for c in sorted(categories) if c in self._cat_column]
            hit = np.flatnonzero(self._mentions[cols].any(axis=0)) if cols else self._all[:0]
            hit = hit.astype(np.int64, copy=False)
            # every postcondition (verb None): the sorted hits are the intersection already
            rows = hit if verb is None else np.intersect1d(rows, hit, assume_unique=True)
        self._rows[key] = rows
        return rows

    def _intersections(self, keys: frozenset[str]) -> np.ndarray:
        # |keys ∩ S| for every postcondition S; the last keys' vector is kept, since a form's
        # features ask for the same keys under two populations (all verbs, then its verb)
        last = self._last
        if last is not None and last[0] == keys:
            return last[1]
        # each key's postconditions counted in one pass (a key lists a postcondition once)
        hits = [ix for k in keys if (ix := self._inv.get(k)) is not None]
        if not hits:
            inter = np.zeros(self.n)
        else:
            flat = hits[0] if len(hits) == 1 else np.concatenate(hits)
            inter = np.bincount(flat, minlength=self.n).astype(float)
        self._last = (keys, inter)
        return inter

    def expected_jaccard(self, keys: frozenset[str], rows: np.ndarray) -> float:
        """Mean Jaccard index of ``keys`` with the key sets at ``rows`` (0 without rows)."""
        if not len(rows):
            return 0.0
        if keys and not any(k in self._inv for k in keys):
            return 0.0  # no intersection: every Jaccard is 0 (the sum below would be 0.0 too)
        i = self._intersections(keys)[rows]
        union = len(keys) + self.sizes[rows] - i
        if keys:  # then every union holds a key: no empty one to call 1 (both sets empty)
            jac = i / union
        else:
            jac = np.divide(i, union, out=np.ones_like(i), where=union > 0)
        # add.reduce / n is what mean() computes, without its per-call overhead (hot path)
        return float(np.add.reduce(jac) / len(rows))
