"""Re-alignment: give unaligned corpus clauses the demonstrated actions no clause covers.

In VEIL-500's training texts 46 % of the clauses are *unaligned* (``end < start``: no
segment), and only 56 % of the demonstrated actions lie inside an aligned segment. An
unaligned clause keeps an ``end``, and its ``start`` is (almost always) ``end + 1``: the
actions right before it that no clause covers (the *gap*) are very often its work (``put all
the pillows back on the top shelf`` with start 9, end 8, after a clause ending at 1: actions
2..8 move the pillows). The rule, applied to one example at a time (:func:`realign`):

1. **Gap.** Clauses are taken in text order. A *group* is a maximal run of consecutive
   unaligned clauses with the same ``end`` e. Its region is the maximal run of actions ending
   at e that no aligned segment covers and no earlier group has taken.
2. **Tail.** When a group holds the text's last clause and e is the largest ``end`` of the
   text, the actions after e (which no clause covers) join its region. Actions after the last
   clause stay unassigned when that clause is aligned, and so do actions before the first
   clause's segment that no group claims.
3. **Split.** The region is split into consecutive parts, one per clause of the group in text
   order (a part may be empty), at the cut points that maximize the number of actions naming
   an object (or a part of one: ``Tv_1PowerButton`` of ``Tv_1``) of their own clause's
   ``arg mapping`` (the corpus' own grounding of the clause's descriptions); among equally
   good splits, the one with the fewest parts holding none of their clause's objects, then
   the one giving earlier clauses more (so a group with no mapped object in its region gives
   it all to its first clause). A clause with a non-empty part gets that part as its segment;
   the others stay unaligned.

Aligned clauses are never changed. Why these choices (measured on the fit texts of the dev
split, ``envlex realign-eval --json``, "evidence"): object-bearing actions of a gap name the
unaligned clause's mapped objects far more often than the neighbouring aligned clauses'
(like an aligned segment's own actions, only less often); the actions after an unaligned last
clause name its objects almost as often as a gap's do, those after an aligned last clause
hardly more often than a neighbouring clause's; and in a region several clauses share, the
first or the last clause alone matches hardly more often than an unrelated clause, the
clauses together about as often as a lone clause matches its gap.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING

from envlex.world.action import Action
from envlex.world.environment import ROBOT, part_of
from envlex.world.veil import CorpusClause, Example

if TYPE_CHECKING:
    from envlex.protocols import TextCorpus


def mapped_objects(clause: CorpusClause) -> frozenset[str]:
    """The objects the corpus' ``arg mapping`` grounds the clause's descriptions to."""
    return frozenset(obj for _, obj in clause.arg_mapping)


def touches(action: Action, objects: Iterable[str]) -> bool:
    """Whether ``action`` names one of ``objects`` or a part of one (the Robot aside)."""
    objs = tuple(objects)
    return any(o == m or part_of(o, m) for o in action.objects if o != ROBOT for m in objs)


def covered(example: Example) -> list[bool]:
    """Per demonstrated action: whether an aligned clause segment holds it."""
    n = len(example.demo.actions)
    out = [False] * n
    for c in example.clauses:
        if c.aligned:
            for j in range(max(0, c.start), min(c.end, n - 1) + 1):
                out[j] = True
    return out


def split_region(
    actions: Sequence[Action], objects: Sequence[Iterable[str]]
) -> list[tuple[int, int]]:
    """Consecutive parts ``[(start, stop), ...]`` of ``actions``, one per object set in order,
    covering them all, that maximize the actions naming an object of their own part's set;
    among those, the fewest non-empty parts without any such action, then earlier parts
    longest. Returns ``[]`` when ``objects`` is empty."""
    m, n = len(objects), len(actions)
    if m == 0:
        return []
    # prefix[q][j]: actions among the first j that name an object of set q
    prefix = []
    for objs in objects:
        kept = tuple(objs)
        row = [0]
        for a in actions:
            row.append(row[-1] + touches(a, kept))
        prefix.append(row)
    # best[q][j]: (matches, -parts without a match) of the first j actions in q parts
    best: list[list[tuple[int, int] | None]] = [[None] * (n + 1) for _ in range(m + 1)]
    cut = [[0] * (n + 1) for _ in range(m + 1)]
    best[0][0] = (0, 0)
    for q in range(1, m + 1):
        for j in range(n + 1):
            for i in range(j + 1):  # part q-1 is actions[i:j]
                prev = best[q - 1][i]
                if prev is None:
                    continue
                hits = prefix[q - 1][j] - prefix[q - 1][i]
                score = (prev[0] + hits, prev[1] - (j > i and hits == 0))
                cur = best[q][j]
                if cur is None or score >= cur:  # ">=": the largest i, later parts get less
                    best[q][j], cut[q][j] = score, i
    parts: list[tuple[int, int]] = []
    j = n
    for q in range(m, 0, -1):
        i = cut[q][j]
        parts.append((i, j))
        j = i
    return parts[::-1]


@dataclass(frozen=True)
class Group:
    """Consecutive unaligned clauses ``clauses`` sharing one ``end``, and the actions
    ``start..stop - 1`` they claim (``tail``: of them, those after every clause's end)."""

    clauses: tuple[int, ...]
    start: int
    stop: int
    tail: int


def groups(example: Example) -> list[Group]:
    """The groups of unaligned clauses of ``example`` and their regions (steps 1-2 of the
    module docstring), in text order; a group that claims nothing has an empty region."""
    clauses = example.clauses
    n = len(example.demo.actions)
    taken = covered(example)
    last_end = max((c.end for c in clauses), default=-1)
    out = []
    k = 0
    while k < len(clauses):
        if clauses[k].aligned:
            k += 1
            continue
        r = k
        while (
            r + 1 < len(clauses)
            and not clauses[r + 1].aligned
            and clauses[r + 1].end == clauses[k].end
        ):
            r += 1
        e = max(-1, min(clauses[k].end, n - 1))
        lo = e + 1
        while lo > 0 and not taken[lo - 1]:
            lo -= 1
        hi = e
        if r == len(clauses) - 1 and clauses[k].end >= last_end:  # the tail
            while hi + 1 < n and not taken[hi + 1]:
                hi += 1
        for t in range(lo, hi + 1):
            taken[t] = True
        out.append(Group(tuple(range(k, r + 1)), lo, max(lo, hi + 1), max(0, hi - e)))
        k = r + 1
    return out


def realign(example: Example) -> Example:
    """``example`` with its unaligned clauses given segments by the rule of the module
    docstring (same text, demonstration and aligned clauses)."""
    clauses = list(example.clauses)
    actions = example.demo.actions
    for g in groups(example):
        if g.start == g.stop:
            continue
        objs = [mapped_objects(clauses[q]) for q in g.clauses]
        for q, (i, j) in zip(g.clauses, split_region(actions[g.start : g.stop], objs), strict=True):
            if i < j:
                clauses[q] = replace(clauses[q], start=g.start + i, end=g.start + j - 1)
    return replace(example, clauses=tuple(clauses))


@dataclass(frozen=True)
class Coverage:
    """How much of the demonstrations the clause segments cover."""

    texts: int
    actions: int
    covered: int
    clauses: int
    aligned: int

    @property
    def action_share(self) -> float:
        """Share of the demonstrated actions inside a clause segment."""
        return self.covered / self.actions if self.actions else 0.0

    @property
    def clause_share(self) -> float:
        """Share of the clauses with a segment."""
        return self.aligned / self.clauses if self.clauses else 0.0

    def to_json(self) -> dict[str, float | int]:
        return {
            "texts": self.texts,
            "actions": self.actions,
            "covered": self.covered,
            "action_share": round(self.action_share, 4),
            "clauses": self.clauses,
            "aligned": self.aligned,
            "clause_share": round(self.clause_share, 4),
        }


def coverage(examples: Iterable[Example]) -> Coverage:
    """Actions inside a segment and clauses with one, over ``examples``."""
    texts = actions = inside = clauses = aligned = 0
    for ex in examples:
        texts += 1
        actions += len(ex.demo.actions)
        inside += sum(covered(ex))
        clauses += len(ex.clauses)
        aligned += sum(c.aligned for c in ex.clauses)
    return Coverage(texts, actions, inside, clauses, aligned)


@dataclass(frozen=True)
class RealignedCorpus:
    """A corpus whose examples are :func:`realign`-ed on first use (the same ids and splits):
    what training reads when ``[model] realign = true``. Scores are unaffected (the
    demonstrations are the same); only what each clause covers changes."""

    base: TextCorpus
    _cache: dict[int, Example] = field(default_factory=dict, compare=False, repr=False)

    @property
    def train_ids(self) -> tuple[int, ...]:
        return tuple(self.base.train_ids)

    @property
    def test_ids(self) -> tuple[int, ...]:
        return tuple(getattr(self.base, "test_ids", ()))

    @property
    def all_ids(self) -> tuple[int, ...]:
        ids = getattr(self.base, "all_ids", None)
        return tuple(ids) if ids is not None else tuple(sorted({*self.train_ids, *self.test_ids}))

    def __getitem__(self, example_id: int) -> Example:
        if example_id not in self._cache:
            self._cache[example_id] = realign(self.base[example_id])
        return self._cache[example_id]

    def examples(self, ids: Sequence[int] | None = None) -> list[Example]:
        """The re-aligned examples of ``ids`` (all when ``None``), in that order."""
        if ids is None:
            return [self._keep(ex) for ex in self.base.examples(None)]
        return [self[i] for i in ids]

    def _keep(self, ex: Example) -> Example:
        if ex.id not in self._cache:
            self._cache[ex.id] = realign(ex)
        return self._cache[ex.id]


#: ``[model] realign`` values and the training parts each re-aligns: ``(fit, tune)``.
REALIGN_PARTS: dict[object, tuple[bool, bool]] = {
    False: (False, False),
    True: (True, True),
    "fit": (True, False),
    "tune": (False, True),
}


def realign_parts(value: object) -> tuple[bool, bool]:
    """Whether the fit part (lexicon, statistics, grounder) and the tuning part (CRF) are
    re-aligned for ``[model] realign = value`` (false, true, "fit" or "tune")."""
    if isinstance(value, bool) or value in ("fit", "tune"):
        return REALIGN_PARTS[value]
    from envlex.errors import InputError

    raise InputError(f'[model] realign must be true, false, "fit" or "tune", not {value!r}')


def realigned(corpus: TextCorpus, enabled: bool) -> TextCorpus:
    """``corpus`` seen through :class:`RealignedCorpus` when ``enabled``, else itself."""
    return RealignedCorpus(corpus) if enabled else corpus
