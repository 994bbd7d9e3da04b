"""Lexical entries and their demonstrations: the index a model carries, and realizing a form.

Every entry learned in training names its training clause (``origin``, ``train 12#3``); the
:class:`~envlex.planning.realize.DemonstrationIndex` built here from the training instances
maps that origin to the clause's demonstrated actions and the entry's anchoring ξ, so a
chosen logical form can be carried out the way it was demonstrated
(:func:`realize_form`, around :func:`envlex.planning.realize.realize`).
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

from envlex.language.lexical import verb_key
from envlex.planning.realize import DemonstrationIndex, Realization, realize
from envlex.planning.solve import GoalSolver
from envlex.semantics.lexicon import Lexicon, TrainingInstance
from envlex.semantics.logical_form import LexicalEntry, LogicalForm, Postcondition, generalize
from envlex.world.action import Action
from envlex.world.environment import Environment
from envlex.world.veil import Example


def clause_segments(examples: Sequence[Example]) -> list[list[tuple[Environment, Action]]]:
    """The demonstrated segment of every aligned clause: ``(environment before, action)``
    pairs (what :func:`envlex.planning.style.learn_style` counts)."""
    out = []
    for ex in examples:
        envs = ex.demo.environments
        for i, cc in enumerate(ex.clauses):
            _, actions, _ = ex.segment(i)
            start = min(cc.start, len(envs) - 1)
            out.append([(envs[start + j], a) for j, a in enumerate(actions)])
    return [s for s in out if s]


def demonstration_index(instances: Iterable[TrainingInstance]) -> DemonstrationIndex:
    """The demonstrations of the instances that yield lexical entries, by entry origin.

    The anchoring stored is the one :func:`envlex.semantics.lexicon.induce_lexicon` gives the
    entry (the same canonical generalization), so an entry's variables index it directly.
    """
    return DemonstrationIndex.build(
        (inst.origin, inst.before, inst.actions, generalize(inst.postcondition)[1])
        for inst in instances
        if inst.postcondition
    )


def realize_form(
    env: Environment, form: LogicalForm, index: DemonstrationIndex, solver: GoalSolver
) -> Realization:
    """Carry out ``form``'s postcondition in ``env`` by its entry's demonstration when the index
    has one (entries born at test time have none: they are planned)."""
    demo = index.get(form.entry.origin) if form.entry.origin else None
    subst = demo.substitution(dict(form.mapping)) if demo else {}
    return realize(env, demo, subst, form.postcondition, solver)


class BodyIndex:
    """The entries of a lexicon by body, to find the entry that generalizes a postcondition."""

    def __init__(self, lexicon: Lexicon) -> None:
        self._by_body: dict[frozenset, list[tuple[int, str, LexicalEntry]]] = {}
        for e in lexicon:
            self._by_body.setdefault(e.body, []).append((lexicon.count(e), str(e), e))

    def form_for(self, verb: str, post: Postcondition) -> LogicalForm | None:
        """A form that grounds to ``post``: the most frequent entry of ``verb`` whose body is
        ``post`` generalized, else the most frequent such entry of any verb; ``None`` if none."""
        gold = LexicalEntry.from_postcondition(verb, post)
        cands = self._by_body.get(gold.body, [])
        if not cands:
            return None
        key = verb_key(verb)
        same = [c for c in cands if c[2].verb == key]
        best = min(same or cands, key=lambda c: (-c[0], c[1]))[2]
        form = LogicalForm.of(best, dict(gold.anchoring))
        assert form.postcondition == frozenset(post)
        return form
