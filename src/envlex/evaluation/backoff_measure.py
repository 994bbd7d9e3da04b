"""Candidate recall of verb back-off, the search and the verb's own entries (training texts only).

The measurement behind ``python -m envlex.evaluation.backoff_eval``. A verb is *hidden*: its
lexicon entries and its statistics are removed, as if the training texts had never used it.
For each clause of that verb (aligned, with a non-empty demonstrated postcondition, in its
demonstrated start environment) three candidate sets are made:

* ``search``: the environment-driven search, called as inference calls it;
* ``backoff``: the entries :class:`~envlex.semantics.backoff.VerbBackoff` proposes, each
  instantiated as inference instantiates the clause's own entries;
* ``control``: the verb's own entries (the verb known, its statistics kept).

Each candidate's postcondition is compared with the demonstrated one by Jaccard; a clause
counts as recalled at 0.5 when some candidate reaches 0.5, exactly when one equals it. The
score that picks the mappings is the model's features times its prior weights (the weights
candidates are generated with before θ is learned), environment features off, as in
inference; the verb-conditioned features read the back-off verb's statistics for back-off
entries and nothing for the hidden verb. Instantiations are cached per clause and entry, so
several back-off settings are compared at the cost of one.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, replace

import numpy as np

from envlex.language.grounding import GroundingContext
from envlex.language.lexical import verb_key
from envlex.language.verbs import VerbParams
from envlex.model.components import InferenceConfig
from envlex.model.features import ClauseContext, env_mask, features
from envlex.model.stats import FeatureStats, PostInstance, instances_from_examples
from envlex.model.train import prior_weights
from envlex.protocols import Grounder
from envlex.semantics.backoff import BackoffEntry, BackoffParams, VerbBackoff
from envlex.semantics.instantiate import instantiate
from envlex.semantics.lexicon import (
    Lexicon,
    induce_lexicon,
    instance_environments,
    state_catalog,
    training_instances,
)
from envlex.semantics.logical_form import LexicalEntry, LogicalForm, Postcondition
from envlex.semantics.search import search
from envlex.world.environment import Environment
from envlex.world.instruction import Clause
from envlex.world.outcome import jaccard
from envlex.world.veil import Example


@dataclass(frozen=True)
class DevClause:
    """One measured clause: ``verb`` is the verb as the measurement sees it (hidden or
    substituted), ``own_verb`` the verb whose entries are the control."""

    example: int
    index: int
    verb: str
    own_verb: str
    clause: Clause
    prev: Clause | None
    before: Environment
    ctx: GroundingContext
    gold: Postcondition
    hidden: bool  # True: own_verb's entries and statistics are removed

    @property
    def key(self) -> str:
        return f"{self.example}#{self.index}:{self.verb}"


def dev_clauses(examples: Sequence[Example], verbs: Iterable[str] | None) -> list[DevClause]:
    """The aligned clauses with a non-empty demonstrated change whose verb key is in ``verbs``
    (all when ``None``), each with its own verb hidden, in corpus order."""
    wanted = None if verbs is None else set(verbs)
    by_id = {e.id: e for e in examples}
    out = []
    for inst in training_instances(examples):
        if not inst.postcondition or (wanted is not None and inst.verb not in wanted):
            continue
        ex = by_id[inst.example_id]
        i = inst.clause_index
        prev = ex.clauses[i - 1].clause if i > 0 else None
        start = min(ex.clauses[i].start, len(ex.demo.actions))
        ctx = GroundingContext.from_actions(ex.demo.actions[:start])
        gold = inst.postcondition
        v = inst.verb
        out.append(DevClause(ex.id, i, v, v, inst.clause, prev, inst.before, ctx, gold, True))
    return out


def substituted(dc: DevClause, new_verb: str) -> DevClause:
    """``dc`` with its verb replaced by ``new_verb`` (in the sentence too, so particles are read
    as before); the old verb stays known: the control is its entries."""
    old = dc.clause.verb
    sentence = re.sub(rf"\b{re.escape(old)}\b", new_verb, dc.clause.sentence, flags=re.I)
    clause = replace(dc.clause, verb=new_verb, sentence=sentence)
    return replace(dc, verb=verb_key(new_verb), clause=clause, hidden=False)


@dataclass(frozen=True)
class Outcome:
    """The Jaccards of one candidate set with the demonstration, and its size."""

    jaccards: tuple[float, ...]
    entries: int = 0  # lexicon entries instantiated (0 for the search)
    ms: float = 0.0

    @property
    def best(self) -> float:
        return max(self.jaccards, default=0.0)

    def __or__(self, other: Outcome) -> Outcome:
        js = self.jaccards + other.jaccards
        return Outcome(js, self.entries + other.entries, self.ms + other.ms)


class BackoffMeasure:
    """Lexicons, statistics and cached candidate sets for hiding verbs of the fit part."""

    def __init__(
        self, fit: Sequence[Example], grounder: Grounder, cfg: InferenceConfig | None = None
    ) -> None:
        self.grounder = grounder
        self.cfg = cfg or InferenceConfig()
        self.instances = training_instances(fit)
        self.lexicon = induce_lexicon(self.instances)
        self.states = state_catalog(instance_environments(self.instances))
        self._sequences = instances_from_examples(fit)
        self._objects = [o for ex in fit for o in ex.demo.objects]
        self.stats = self._stats(None)
        self.weights = prior_weights() * env_mask()
        self._hidden: dict[str, tuple[Lexicon, FeatureStats]] = {}
        self._entry_cache: dict[tuple[str, LexicalEntry, str], Outcome] = {}
        self._backoffs: dict[tuple[str, BackoffParams, VerbParams], VerbBackoff] = {}

    def _stats(self, hidden: str | None) -> FeatureStats:
        def keep(seq: Sequence[PostInstance]) -> list[PostInstance]:
            return [p for p in seq if hidden is None or verb_key(p.verb) != hidden]

        st = FeatureStats.build((keep(s) for s in self._sequences), self._objects)
        st.states = dict(self.states)
        return st

    def setting(self, dc: DevClause) -> tuple[Lexicon, FeatureStats]:
        """The lexicon and statistics the clause is measured with (its verb hidden or not)."""
        if not dc.hidden:
            return self.lexicon, self.stats
        v = dc.own_verb
        if v not in self._hidden:
            lex = induce_lexicon(i for i in self.instances if i.verb != v)
            self._hidden[v] = (lex, self._stats(v))
        return self._hidden[v]

    def backoff(self, dc: DevClause, params: BackoffParams, verb_params: VerbParams) -> VerbBackoff:
        """The back-off of the clause's setting under ``params`` (cached)."""
        key = (dc.own_verb if dc.hidden else "", params, verb_params)
        if key not in self._backoffs:
            lex, _ = self.setting(dc)
            self._backoffs[key] = VerbBackoff(lex, params, verb_params)
        return self._backoffs[key]

    def _scorer(
        self, dc: DevClause, stats: FeatureStats, verb: str, source: str
    ) -> Callable[[LogicalForm], float]:
        cc = ClauseContext(dc.clause, dc.before, self.grounder, dc.ctx, verb)
        w = self.weights

        def score(lf: LogicalForm) -> float:
            return float(np.dot(features(lf, cc, stats, None, source), w))

        return score

    def entry_outcome(self, dc: DevClause, entry: LexicalEntry, score_verb: str) -> Outcome:
        """The instantiations of ``entry`` in the clause's start environment (cached)."""
        import time

        key = (dc.key, entry, score_verb)
        found = self._entry_cache.get(key)
        if found is None:
            _, stats = self.setting(dc)
            t0 = time.perf_counter()
            res = instantiate(
                entry,
                dc.clause,
                dc.before,
                self.grounder,
                self._scorer(dc, stats, score_verb, "lexicon"),
                top_k=self.cfg.domain_top_k,
                exact_limit=self.cfg.exact_limit,
                keep=self.cfg.keep_per_entry,
                ctx=dc.ctx,
                states=stats.states or None,
            )
            ms = (time.perf_counter() - t0) * 1000
            js = tuple(jaccard(f.postcondition, dc.gold) for f in res.forms)
            found = self._entry_cache[key] = Outcome(js, 1, ms)
        return found

    def entries_outcome(
        self, dc: DevClause, entries: Iterable[tuple[LexicalEntry, str]]
    ) -> Outcome:
        """The union of :meth:`entry_outcome` over ``(entry, score verb)`` pairs."""
        out = Outcome(())
        for entry, verb in entries:
            out = out | self.entry_outcome(dc, entry, verb)
        return out

    def control(self, dc: DevClause) -> Outcome:
        """The verb's own entries (at most ``max_entries``, as inference), the verb known."""
        own = self.lexicon.entries(dc.own_verb)[: self.cfg.max_entries]
        if dc.hidden:  # measured with the full statistics: a clause of a known verb
            known = replace(dc, hidden=False)
            return self.entries_outcome(known, ((e, dc.own_verb) for e in own))
        return self.entries_outcome(dc, ((e, dc.own_verb) for e in own))

    def search(self, dc: DevClause) -> Outcome:
        """The environment-driven search as inference calls it, the clause's verb as it is."""
        import time

        _, stats = self.setting(dc)
        t0 = time.perf_counter()
        res = search(
            dc.clause,
            dc.prev,
            dc.before,
            self.grounder,
            self._scorer(dc, stats, dc.verb, "search"),
            dc.verb,
            beam=self.cfg.search_beam,
            max_rounds=self.cfg.search_rounds,
            max_candidates=self.cfg.search_max_candidates,
            ctx=dc.ctx,
            states=stats.states or None,
        )
        ms = (time.perf_counter() - t0) * 1000
        return Outcome(tuple(jaccard(f.postcondition, dc.gold) for f in res.forms), 0, ms)

    def backoff_outcome(
        self, dc: DevClause, params: BackoffParams, verb_params: VerbParams
    ) -> tuple[Outcome, list[BackoffEntry]]:
        """The back-off entries of the clause under the given parameters, instantiated."""
        bo = self.backoff(dc, params, verb_params)
        entries = bo.entries(dc.clause)
        return self.entries_outcome(dc, ((b.entry, b.verb) for b in entries)), entries
