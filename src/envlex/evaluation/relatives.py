"""Verbs replaced by a relative: a known verb's clauses said with a verb the lexicon never saw.

The new-verb protocol (:mod:`envlex.evaluation.new_verbs`) hides a verb: its entries and
statistics are gone, and its clauses must be mapped from the environment alone. A person who
says "snatch the remote" or "toss the bag in the bin" poses an easier question: the verb is
new, but a close relative ("grab", "throw") is known, with all it learned. This protocol asks
that question on the development split of the training texts (no test text is read):

* the relatives come from a file written by hand (``data/verb_relatives.toml``: a training verb
  and verbs an instruction could use instead, most of them WordNet synonyms); a listed verb
  that some training text uses as a verb is skipped (:func:`unseen_relatives`);
* every development clause of a listed verb (aligned, its segment changes something) is
  predicted once per relative, with the verb of its parse and the word in its text replaced
  by the relative (:func:`substituted`), by the whole dev model: the relative gets what any new
  verb gets (the search, the unseen-verb ranker, the verb reading or back-off when configured);
* the **control** is the same clause with its own verb, by the same model.

The report is a :class:`~envlex.evaluation.new_verbs.NewVerbReport` whose "hidden" side is
the relative's and whose rows are keyed ``relative/verb`` (``toss/throw``).
"""

from __future__ import annotations

import re
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import replace
from functools import partial
from pathlib import Path
from typing import Any

from envlex.config import PROJECT_ROOT, read_toml
from envlex.errors import InputError
from envlex.evaluation.new_verbs import (
    CaseResult,
    NewVerbReport,
    Outcome,
    VerbCase,
    compounded,
    predict_case,
    verb_cases,
)
from envlex.evaluation.protocol_setup import (
    bar,
    dev_setup,
    protocol_config,
    protocol_meta,
    protocol_reranker,
    synonym_score,
)
from envlex.language.lexical import verb_key
from envlex.model.components import Components, InferenceConfig
from envlex.model.envlex_parts import EnvlexParts
from envlex.model.features import FeatureStats
from envlex.protocols import Lexicon
from envlex.workers import ordered_map
from envlex.world.environment import Environment
from envlex.world.instruction import Clause

#: The relatives shipped with envlex.
RELATIVES_FILE = PROJECT_ROOT / "data" / "verb_relatives.toml"

#: A clause rewrite applied before prediction (the envlex system's verb reading).
Rewrite = Callable[[Clause, Environment], Clause]


def read_relatives(path: str | Path = RELATIVES_FILE) -> dict[str, tuple[str, ...]]:
    """``{training verb: its relatives}`` from the ``[relatives]`` table of a TOML file."""
    p = Path(path)
    data = read_toml(p, "the verb relatives")
    table = data.get("relatives")
    if not isinstance(table, dict) or not table:
        raise InputError(f'{p}: no [relatives] table (verb = ["relative", ...])')
    out: dict[str, tuple[str, ...]] = {}
    for verb, rels in sorted(table.items()):
        if not isinstance(rels, list) or not all(isinstance(r, str) and r.strip() for r in rels):
            raise InputError(f"{p}: relatives of {verb!r} must be a list of words, not {rels!r}")
        out[verb_key(verb)] = tuple(verb_key(r) for r in rels)
    return out


def unseen_relatives(
    relatives: Mapping[str, Sequence[str]], known: Iterable[str]
) -> tuple[list[tuple[str, str]], list[str]]:
    """The ``(relative, verb)`` pairs whose relative is not among ``known`` (sorted), and the
    relatives skipped because it is."""
    seen = set(known)
    pairs, skipped = [], []
    for verb, rels in sorted(relatives.items()):
        for rel in rels:
            if rel in seen or rel == verb:
                skipped.append(rel)
            else:
                pairs.append((rel, verb))
    return pairs, sorted(set(skipped))


def substituted(clause: Clause, verb: str, relative: str) -> Clause | None:
    """``clause`` said with ``relative`` instead of ``verb``: the parse's verb and the first
    word of its text whose verb lemma is ``verb`` (capitalised as it was); ``None`` when no
    word of the text is ``verb``, so the relative would sit beside the verb it replaces."""
    parts = re.split(r"([A-Za-z]+)", clause.sentence)
    for i, word in enumerate(parts):
        if word and word[0].isalpha() and verb_key(word) == verb:
            parts[i] = relative.capitalize() if word[0].isupper() else relative
            return replace(clause, verb=relative, sentence="".join(parts))
    return None


def relative_cases(
    cases: Sequence[VerbCase], pairs: Sequence[tuple[str, str]]
) -> tuple[list[tuple[int, VerbCase]], int]:
    """For each pair, the cases of its verb said with its relative, each with the index of its
    original in ``cases`` (``verb`` becomes ``relative/verb``), in pair then case order; and
    how many were left out because their text does not hold the verb."""
    out, missing = [], 0
    for rel, verb in pairs:
        for k, case in enumerate(cases):
            if case.verb != verb:
                continue
            said = substituted(case.clause, verb, rel)
            if said is None:
                missing += 1
                continue
            out.append((k, replace(case, verb=f"{rel}/{verb}", clause=said)))
    return out, missing


def run_relatives(
    cases: Sequence[VerbCase],
    pairs: Sequence[tuple[str, str]],
    lexicon: Lexicon,
    stats: FeatureStats,
    weights: Any,
    comp: Components,
    cfg: InferenceConfig,
    rewrite: Rewrite | None = None,
    progress: Callable[[Iterable[Any], int], Iterable[Any]] | None = None,
    jobs: int = 1,
) -> NewVerbReport:
    """Predict each case of a pair's verb said with the relative (after ``rewrite``, when
    given) and as written (the control, once per case), by one model; ``jobs > 1`` shares the
    work among forked processes, with the same report."""
    cfg = replace(cfg, grow=False)  # every prediction starts from the same lexicon
    said, missing = relative_cases(cases, pairs)
    labels = tuple(dict.fromkeys(c.verb for _, c in said))
    controls = sorted({k for k, _ in said})
    _WORK.update(
        cases=cases,
        said=said,
        rewrite=rewrite,
        model=(lexicon, stats, weights, comp, cfg),
    )
    try:
        known: dict[int, Outcome] = dict(
            zip(controls, ordered_map(_predict_control, controls, jobs), strict=True)
        )
        done: Iterable[Outcome] = ordered_map(_predict_said, range(len(said)), jobs)
        if progress is not None:
            done = progress(done, len(said))
        outs = list(done)
    finally:
        _WORK.clear()
    report = NewVerbReport(labels)
    report.results.extend(
        CaseResult(case, out, known[k]) for (k, case), out in zip(said, outs, strict=True)
    )
    report.meta.update(relatives=len(pairs), without_the_verb_in_text=missing)
    return report


#: What the workers read (set before forking, inherited by them).
_WORK: dict[str, Any] = {}


def _predict_control(k: int) -> Outcome:
    case: VerbCase = _WORK["cases"][k]
    return predict_case(case, *_WORK["model"])


def _predict_said(k: int) -> Outcome:
    case: VerbCase = _WORK["said"][k][1]
    rewrite: Rewrite | None = _WORK["rewrite"]
    if rewrite is not None:
        case = replace(case, clause=rewrite(case.clause, case.before))
    return predict_case(case, *_WORK["model"])


def relative_report(
    corpus: Any,
    config: dict[str, Any],
    comp_factory: Callable[[Any], Components],
    relatives: Mapping[str, Sequence[str]],
    *,
    cache_dir: str | None = None,
    variant_weights: str = "full",
    progress: bool = False,
    jobs: int = 1,
    ranker: bool = False,
    parts: EnvlexParts | None = None,
    backoff: bool = False,
    backoff_penalty: float = 0.0,
) -> NewVerbReport:
    """The protocol on ``corpus``'s dev split (training texts only) with the dev model:
    the paper's full model, or with ``ranker`` the envlex system's ranking, choice
    (:func:`~envlex.evaluation.protocol_setup.protocol_reranker`) and readings of its
    ``parts`` (default: ``config``'s ``[envlex]`` table); ``backoff``: its verb back-off."""
    from envlex.semantics.backoff import BackoffEntries, VerbBackoff
    from envlex.semantics.synonyms import SynonymReading

    if parts is None:
        parts = EnvlexParts.from_config(config.get("envlex"))
    model, comp, cfg, seed, fit, dev, weights = dev_setup(
        corpus, config, comp_factory, cache_dir, progress, ranker, variant_weights
    )
    known = {
        verb_key(cc.clause.verb) for ex in corpus.examples(corpus.train_ids) for cc in ex.clauses
    }
    pairs, skipped = unseen_relatives(relatives, known)
    cases = verb_cases(corpus.examples(dev), relatives, cfg.recent)
    if ranker and parts.compounds:
        cases = [compounded(c) for c in cases]
    rerank = protocol_reranker(model.ranker, parts) if ranker and model.ranker else None
    cfg = protocol_config(cfg, parts, ranker)  # as the system
    if rerank is not None:
        comp = replace(comp, rerank=rerank)
    if backoff:
        entries = BackoffEntries(VerbBackoff(model.lexicon), backoff_penalty)
        comp = replace(comp, extra_entries=entries)
    least = synonym_score(parts, ranker)
    report = run_relatives(
        cases,
        pairs,
        model.lexicon,
        model.stats,
        weights,
        comp,
        cfg,
        SynonymReading(model.lexicon, least) if least is not None else None,
        partial(bar, desc="relative-verb clauses") if progress and sys.stderr.isatty() else None,
        jobs,
    )
    report.meta.update(
        protocol="relatives",
        skipped_relatives=skipped,
        **protocol_meta(
            seed=seed, fit=fit, dev=dev, weights=variant_weights, backoff=backoff,
            ranker=ranker, rerank=rerank, parts=parts, verbs=relatives,
            clause_verbs=(c.verb for c in cases),
        ),
    )  # fmt: skip
    return report
