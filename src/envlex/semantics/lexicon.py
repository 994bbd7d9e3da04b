"""Lexicon induction from demonstrations (the paper's Section 6).

Every training clause aligned to a demonstrated segment yields one lexical entry
``[verb ⇒ (λv.S, ξ)]``: S is the set of atoms false before the segment and true after it,
plus the negations of atoms true before and false after; every object is replaced by a
variable and the anchoring ξ remembers which object each variable stood for. Identical
entries (same verb, body and anchoring) merge and are counted.

Decisions (see ``docs/semantics.md``):

* clauses aligned to no action (``end env < start env``) give no training instance: there
  is no demonstrated change to learn from;
* aligned clauses whose segment changes nothing give an instance with an empty
  postcondition (the model may use it, e.g. as a gold "no-op"), but no lexical entry: an
  empty body would ground to ``true``, which the planner satisfies without acting;
* verbs are keyed by their WordNet verb lemma (:func:`verb_key`), so *puts*, *put* and
  *Put* share entries.
"""

from __future__ import annotations

from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

from envlex.errors import InputError
from envlex.language.clause import Clause
from envlex.language.lexical import lemma
from envlex.semantics.logical_form import (
    LexicalEntry,
    Postcondition,
    changed_postcondition,
    format_postcondition,
    parse_postcondition,
)
from envlex.world.action import Action
from envlex.world.environment import Environment, category_of
from envlex.world.veil import Example


def verb_key(verb: str) -> str:
    """The lexicon key of a verb: its WordNet verb lemma, lower case (``Takes`` → ``take``)."""
    w = " ".join(verb.lower().split())
    return lemma(w, "v") if w else w


@dataclass(frozen=True)
class TrainingInstance:
    """One training clause with its demonstrated segment and the change it made."""

    example_id: int
    clause_index: int
    clause: Clause
    before: Environment
    after: Environment
    actions: tuple[Action, ...]
    postcondition: Postcondition

    @property
    def verb(self) -> str:
        """The lexicon key of the clause's verb."""
        return verb_key(self.clause.verb)

    @property
    def origin(self) -> str:
        """A short name for people: ``train 12#3`` (example 12, clause 3)."""
        return f"train {self.example_id}#{self.clause_index}"


def training_instances(examples: Sequence[Example]) -> list[TrainingInstance]:
    """The clauses of ``examples`` aligned to at least one action, in corpus order.

    Unaligned clauses are left out; instances whose segment changed nothing are kept with
    an empty postcondition (:func:`induce_lexicon` skips them).
    """
    out = []
    for ex in examples:
        for i, cc in enumerate(ex.clauses):
            before, actions, after = ex.segment(i)
            if not actions:
                continue
            post = changed_postcondition(before.atoms, after.atoms)
            out.append(TrainingInstance(ex.id, i, cc.clause, before, after, actions, post))
    return out


class Lexicon:
    """Counted lexical entries grouped by verb key.

    The container is mutable (test-time entries join it), the entries are immutable.
    :meth:`entries` is deterministic: most frequent first, then by the entry's text.
    """

    def __init__(self) -> None:
        self._counts: dict[LexicalEntry, int] = {}
        self._by_verb: dict[str, dict[LexicalEntry, None]] = {}
        self._sorted: dict[str, list[LexicalEntry]] = {}

    @staticmethod
    def _normal(entry: LexicalEntry) -> LexicalEntry:
        key = verb_key(entry.verb)
        return entry if key == entry.verb else replace(entry, verb=key)

    def add(self, entry: LexicalEntry, count: int = 1) -> None:
        """Add ``count`` occurrences of ``entry`` (its verb is normalized by :func:`verb_key`)."""
        if count < 1:
            raise ValueError(f"count must be positive, got {count}")
        entry = self._normal(entry)
        self._counts[entry] = self._counts.get(entry, 0) + count
        self._by_verb.setdefault(entry.verb, {})[entry] = None
        self._sorted.pop(entry.verb, None)

    def entries(self, verb: str) -> list[LexicalEntry]:
        """The entries for ``verb`` (any inflection), most frequent first; ``[]`` if unknown."""
        key = verb_key(verb)
        if key not in self._sorted:
            group = self._by_verb.get(key, {})
            self._sorted[key] = sorted(group, key=lambda e: (-self._counts[e], str(e)))
        return list(self._sorted[key])

    def count(self, entry: LexicalEntry) -> int:
        """How many times ``entry`` was added (0 if never)."""
        return self._counts.get(self._normal(entry), 0)

    def verb_count(self, verb: str) -> int:
        """Total count of the entries of ``verb``."""
        return sum(self._counts[e] for e in self._by_verb.get(verb_key(verb), {}))

    def verbs(self) -> set[str]:
        """The verb keys that have at least one entry."""
        return set(self._by_verb)

    def __len__(self) -> int:
        return len(self._counts)

    def __contains__(self, entry: object) -> bool:
        return isinstance(entry, LexicalEntry) and self._normal(entry) in self._counts

    def __iter__(self) -> Iterator[LexicalEntry]:
        """Every entry, verbs in alphabetical order, each verb's entries as :meth:`entries`."""
        for verb in sorted(self._by_verb):
            yield from self.entries(verb)

    def copy(self) -> Lexicon:
        """An independent copy (entries are shared: they are immutable)."""
        new = Lexicon()
        new._counts = dict(self._counts)
        new._by_verb = {v: dict(g) for v, g in self._by_verb.items()}
        return new

    def state_names(self) -> dict[str, frozenset[str]]:
        """Category → state names used by anchored entries (from the anchor's category)."""
        out: dict[str, set[str]] = {}
        for entry in self._counts:
            anchor = entry.anchor
            for lit in entry.body:
                if lit.atom.pred == "state" and lit.atom.args[0] in anchor:
                    cat = category_of(anchor[lit.atom.args[0]])
                    out.setdefault(cat, set()).add(lit.atom.args[1])
        return {c: frozenset(s) for c, s in out.items()}

    def to_json(self) -> list[dict[str, Any]]:
        """A JSON-ready list, one dict per entry, in :meth:`__iter__` order."""
        return [
            {
                "verb": e.verb,
                "body": format_postcondition(e.body),
                "anchoring": [[v, o] for v, o in e.anchoring],
                "count": self._counts[e],
                "source": e.source,
                "origin": e.origin,
            }
            for e in self
        ]

    @classmethod
    def from_json(cls, data: Iterable[Mapping[str, Any]]) -> Lexicon:
        """Rebuild a lexicon written by :meth:`to_json`; raises ``InputError`` if malformed."""
        lex = cls()
        for k, item in enumerate(data):
            try:
                body = parse_postcondition(str(item["body"]))
                anchoring = tuple(sorted((str(v), str(o)) for v, o in item.get("anchoring", [])))
                entry = LexicalEntry(
                    str(item["verb"]),
                    body,
                    anchoring,
                    str(item.get("source", "train")),
                    str(item.get("origin", "")),
                )
                count = int(item.get("count", 1))
                lex.add(entry, count)
            except (KeyError, TypeError, ValueError) as exc:
                raise InputError(f"lexicon entry {k}: malformed ({exc})") from None
        return lex


def induce_lexicon(instances: Iterable[TrainingInstance]) -> Lexicon:
    """Section 6: one anchored entry per instance with a non-empty postcondition."""
    lex = Lexicon()
    for inst in instances:
        if not inst.postcondition:
            continue
        entry = LexicalEntry.from_postcondition(
            inst.verb, inst.postcondition, anchored=True, source="train", origin=inst.origin
        )
        lex.add(entry)
    return lex


def state_catalog(
    environments: Iterable[Environment], base: Mapping[str, Iterable[str]] | None = None
) -> dict[str, frozenset[str]]:
    """Category → the state names seen true of an object of that category in any environment.

    The search proposes ``(state o S)`` only for names in this table (plus the states true of
    ``o`` now), since the environment itself lists only true atoms.
    """
    out: dict[str, set[str]] = {c: set(s) for c, s in (base or {}).items()}
    for env in environments:
        for a in env.atoms:
            if a.pred == "state" and len(a.args) == 2:
                out.setdefault(category_of(a.args[0]), set()).add(a.args[1])
    return {c: frozenset(s) for c, s in out.items()}


def instance_environments(instances: Iterable[TrainingInstance]) -> Iterable[Environment]:
    """The before and after environments of the instances (input for :func:`state_catalog`)."""
    for inst in instances:
        yield inst.before
        yield inst.after


# --------------------------------------------------------------------------- measurement


def _percentiles(xs: Sequence[float]) -> str:
    if not xs:
        return "n=0"
    s = sorted(xs)

    def q(p: float) -> float:
        return s[min(len(s) - 1, round(p * (len(s) - 1)))]

    return f"n={len(s)} min={s[0]:g} median={q(0.5):g} p90={q(0.9):g} max={s[-1]:g}"


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m envlex.semantics.lexicon``: lexicon size and training-like usage figures.

    Induces the lexicon from the fit part of ``tuning_split(train_ids, seed)``, then, for each
    aligned clause of the tuning part (in its demonstrated environment), instantiates the
    entries of its verb and runs the search, scoring with the model's prior weights when the
    model package is available (else a ρ-based stand-in). ``--compare-limit`` also
    instantiates with another ``exact_limit`` and reports how often the clause's best form
    agrees. Test texts are never read.
    """
    import argparse
    import sys
    import time

    from tqdm import tqdm

    from envlex.language.grounding import GroundingContext, GroundingTrainer
    from envlex.semantics import instantiate as inst_mod
    from envlex.semantics.search import search
    from envlex.world.veil import load_corpus, tuning_split

    ap = argparse.ArgumentParser(
        prog="python -m envlex.semantics.lexicon", description=main.__doc__
    )
    ap.add_argument("--corpus", help="VEIL-500 directory (default: the usual lookup)")
    ap.add_argument("--seed", type=int, default=13)
    ap.add_argument("--max-entries", type=int, default=60, help="entries instantiated per verb")
    ap.add_argument("--exact-limit", type=int, default=500)
    ap.add_argument("--compare-limit", type=int, default=0, help="second exact_limit to compare")
    ap.add_argument("--top-k", type=int, default=4)
    ap.add_argument("--quiet", action="store_true")
    args = ap.parse_args(argv)

    corpus = load_corpus(args.corpus)
    fit_ids, tune_ids = tuning_split(corpus.train_ids, args.seed)
    fit = corpus.examples(fit_ids)
    insts = training_instances(fit)
    lex = induce_lexicon(insts)
    states = state_catalog(instance_environments(insts))
    per_verb = sorted(((len(lex.entries(v)), v) for v in lex.verbs()), reverse=True)
    print(f"fit split: {len(fit_ids)} texts, {len(insts)} aligned clauses, "
          f"{sum(1 for i in insts if not i.postcondition)} with no change")
    print(f"lexicon: {len(lex)} entries, {len(lex.verbs())} verbs; most entries: "
          + ", ".join(f"{v} {n}" for n, v in per_verb[:8]))
    print("variables per entry: " + _percentiles([len(e.variables) for e in lex]))

    grounder = GroundingTrainer(fit, seed=args.seed).grounder()
    score_for = _ScoreFactory(fit, grounder)
    tune = corpus.examples(tune_ids)
    work = [(ex, i) for ex in tune for i, cc in enumerate(ex.clauses) if cc.aligned]
    spaces: list[float] = []
    explored_i, times_i, explored_s, times_s, rounds = [], [], [], [], []
    found = unseen = agree = compared = 0
    cmp_times: list[float] = []
    calls = approx = empty = 0

    def instantiate_all(clause, env, ctx, score, verb, limit):  # type: ignore[no-untyped-def]
        out = []
        for entry in lex.entries(verb)[: args.max_entries]:
            out.append(inst_mod.instantiate(entry, clause, env, grounder, score, ctx=ctx,
                                            top_k=args.top_k, exact_limit=limit, states=states))
        return out

    def best_post(results, score):  # type: ignore[no-untyped-def]
        forms = [(score(f), str(f), f) for r in results for f in r.forms]
        return min(forms, key=lambda t: (-t[0], t[1]))[2].postcondition if forms else None

    bar = tqdm(work, desc="clauses", disable=args.quiet or not sys.stderr.isatty())
    for ex, i in bar:
        before, actions, after = ex.segment(i)
        clause = ex.clauses[i].clause
        prev = ex.clauses[i - 1].clause if i > 0 else None
        start = min(ex.clauses[i].start, len(ex.demo.actions))
        ctx = GroundingContext.from_actions(ex.demo.actions[:start])
        verb = verb_key(clause.verb)
        score = score_for(clause, before, ctx, verb)
        if lex.entries(verb):
            inst_mod.reset_stats()
            t0 = time.perf_counter()
            results = instantiate_all(clause, before, ctx, score, verb, args.exact_limit)
            times_i.append(round((time.perf_counter() - t0) * 1000, 1))
            calls += inst_mod.STATS["calls"]
            approx += inst_mod.STATS["approximated"]
            empty += inst_mod.STATS["empty"]
            spaces += [r.space for r in results]
            explored_i.append(sum(r.explored for r in results))
            if args.compare_limit:
                t0 = time.perf_counter()
                other = instantiate_all(clause, before, ctx, score, verb, args.compare_limit)
                cmp_times.append(round((time.perf_counter() - t0) * 1000, 1))
                compared += 1
                agree += best_post(results, score) == best_post(other, score)
        else:
            unseen += 1
        t0 = time.perf_counter()
        sres = search(clause, prev, before, grounder, score, verb, ctx=ctx, states=states)
        times_s.append(round((time.perf_counter() - t0) * 1000, 1))
        explored_s.append(sres.explored)
        rounds.append(sres.rounds)
        gold = changed_postcondition(before.atoms, after.atoms)
        found += any(f.postcondition == gold for f in sres.forms)
    print(f"tuning split: {len(tune_ids)} texts, {len(work)} aligned clauses, "
          f"{unseen} with a verb not in the lexicon; score: {score_for.name}")
    print(f"instantiate (exact_limit={args.exact_limit}, top_k={args.top_k}, "
          f"max {args.max_entries} entries/verb): {calls} calls, approximated {approx} "
          f"({approx / max(1, calls):.1%}), no valid mapping {empty}")
    print("  candidate space per entry: " + _percentiles(spaces))
    print("  forms scored per clause: " + _percentiles(explored_i))
    print("  ms per clause (all entries): " + _percentiles(times_i))
    if compared:
        print(f"  exact_limit={args.compare_limit}: same best postcondition for {agree}/{compared}"
              " clauses; ms per clause: " + _percentiles(cmp_times))
    print("search: forms explored per clause: " + _percentiles(explored_s))
    print("  conjunction rounds: " + _percentiles(rounds))
    print("  ms per clause: " + _percentiles(times_s))
    print(f"  demonstrated postcondition among the returned forms: {found}/{len(explored_s)}")
    return 0


class _ScoreFactory:
    """Builds the score callback of a clause: the model's prior φ·θ, or a ρ stand-in."""

    def __init__(self, fit: Sequence[Example], grounder: Any) -> None:
        self.grounder = grounder
        try:
            from envlex.model.features import ClauseContext, FeatureStats, features
            from envlex.model.train import prior_weights

            stats = FeatureStats.from_examples(fit)
            self._model = (ClauseContext, stats, features, prior_weights())
            self.name = "model features x prior weights"
        except Exception:  # noqa: BLE001 - the model package is optional for this report
            self._model = None
            self.name = "sum of rho of the mapped objects"

    def __call__(self, clause: Clause, env: Environment, ctx: Any, verb: str) -> Any:
        if self._model is not None:
            cc_cls, stats, feats, weights = self._model
            cc = cc_cls(clause, env, self.grounder, ctx, verb)
            return lambda lf: float(feats(lf, cc, stats, None, "lexicon") @ weights)
        g = self.grounder

        def rho_score(lf: Any) -> float:
            return sum(
                max((g.rho(d, o, env, ctx) for d in clause.descriptions), default=0.0)
                for o in lf.objects
            )

        return rho_score


if __name__ == "__main__":
    raise SystemExit(main())
