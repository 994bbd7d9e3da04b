"""What the two verb protocols share (:mod:`envlex.evaluation.new_verbs`,
:mod:`envlex.evaluation.relatives`): the dev model and its inference setup, the envlex
system's ranking and choice as they apply it, and the progress bar."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterable, Sized
from dataclasses import replace
from typing import Any

from envlex.model.components import Components, InferenceConfig
from envlex.model.envlex_parts import EnvlexParts
from envlex.model.ranker import Reranker, SparseRanker, reranker_of


def dev_setup(
    corpus: Any,
    config: dict[str, Any],
    comp_factory: Callable[[Any], Components],
    cache_dir: str | None,
    progress: bool,
    ranker: bool,
    variant_weights: str = "full",
) -> tuple[Any, Components, InferenceConfig, int, Any, Any, Any]:
    """The dev model (trained or read from the model cache) and what predicting with it
    needs: ``(model, components, inference config, seed, fit ids, dev ids, weights)``; with
    ``ranker``, the search a new verb gets is the sparse ranker's (as the envlex system's)."""
    from envlex.errors import InputError
    from envlex.model.dev import dev_split as split_of
    from envlex.model.dev import load_or_train_dev

    seed = int(config.get("seed", 13))
    fit, dev, _ = split_of(corpus.train_ids, seed)
    if set(dev) & set(corpus.test_ids):  # the protocol must never read a test text
        raise InputError("the development split overlaps the test ids")
    if not ranker:  # the paper's model needs no sparse ranker: not trained for it (faster)
        config = {**config, "model": {**(config.get("model") or {}), "ranker": False}}
    model, grounder, dev = load_or_train_dev(corpus, config, comp_factory, cache_dir, progress)
    cfg = InferenceConfig.from_config(config.get("model"))
    weights = model.weights if variant_weights == "full" else model.weights_no_env
    if ranker and model.ranker is None:
        raise InputError("the dev model has no sparse ranker (retrain it)")
    if ranker and model.ranker is not None:  # its lists, as make_envlex_system searches
        cfg = replace(
            cfg,
            search_expand=model.ranker.search_expand,
            follow_burners=model.ranker.follow_burners,
        )
    return model, comp_factory(grounder), cfg, seed, fit, dev, weights


def protocol_config(cfg: InferenceConfig, parts: EnvlexParts, ranker: bool) -> InferenceConfig:
    """The inference configuration the protocols predict with: ``cfg`` (:func:`dev_setup`'s,
    whose burners follow the pot as the ranker's lists did) with the burners following the
    pot as the envlex system's ``[envlex] follow_burners`` says (never without the ranker)."""
    return replace(cfg, follow_burners=ranker and parts.follow_burners)


def protocol_reranker(ranker: SparseRanker, parts: EnvlexParts) -> Reranker:
    """The envlex system's ranking and choice as the protocols apply them: ``ranker`` with
    its expected-Jaccard choice and the orderings of ``parts`` (not ``verb_objects``'
    ordering, ``relation_target`` or ``mbr_hypotheses``, which the protocols leave out)."""
    return reranker_of(ranker, parts, protocol=True)


def choice_meta(rerank: Reranker | None, parts: EnvlexParts, ranker: bool) -> dict[str, Any]:
    """What a report's meta says of the envlex parts it applied (all off without ranker)."""
    mbr = rerank is not None and rerank.mbr
    return {
        "mbr": mbr,
        "mbr_temperature": rerank.temperature if rerank is not None and mbr else None,
        "mbr_by_kind": rerank.by_kind if rerank is not None and mbr else None,
        "mbr_open_kinds": rerank.open_kinds if rerank is not None and mbr else None,
        "mbr_changes": rerank.changes_only if rerank is not None and mbr else None,
        "relative_ranking": rerank.relatives if rerank is not None else None,
        "relation_first": rerank is not None and rerank.relation_first,
        "number_agreement": rerank is not None and rerank.agree_number,
        "hold_described": rerank is not None and rerank.hold_described,
        "singular_roles": rerank is not None and rerank.singular_roles,
        "undone_last": rerank is not None and rerank.undone_last,
        "particle_last": rerank is not None and rerank.particle_last,
        "follow_burners": ranker and parts.follow_burners,
        "compounds": ranker and parts.compounds,
        "synonyms": synonym_score(parts, ranker),
    }


def protocol_meta(
    *,
    seed: int,
    fit: Sized,
    dev: Sized,
    weights: str,
    backoff: bool,
    ranker: bool,
    rerank: Reranker | None,
    parts: EnvlexParts,
    verbs: Iterable[str],
    clause_verbs: Iterable[str],
) -> dict[str, Any]:
    """The meta both verb protocols' reports share: the split, the model's variant and the
    envlex parts (:func:`choice_meta`), and the ``verbs`` no dev clause (of ``clause_verbs``)
    has."""
    seen = set(clause_verbs)
    return {
        "seed": seed,
        "fit_texts": len(fit),
        "dev_texts": len(dev),
        "weights": weights,
        "backoff": backoff,
        "ranker": ranker,
        **choice_meta(rerank, parts, ranker),
        "verbs_without_dev_clauses": [v for v in verbs if v not in seen],
    }


def synonym_score(parts: EnvlexParts, ranker: bool) -> float | None:
    """The least relatedness of a synonym a new verb is read as, or ``None`` (not read so:
    ``synonyms`` off, or no envlex ranker)."""
    return parts.synonym_min if ranker and parts.synonyms else None


def bar(items: Iterable[Any], total: int, desc: str = "new-verb clauses") -> Iterable[Any]:
    """A progress bar on standard error over ``total`` predictions."""
    from tqdm import tqdm

    return tqdm(items, total=total, desc=desc, unit="clause", file=sys.stderr)
