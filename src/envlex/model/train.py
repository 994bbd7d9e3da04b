"""Building a trained :class:`Model` from the training texts.

The training ids are split by :func:`~envlex.world.veil.tuning_split` into a 90% *fit* part
and a 10% *tuning* part (same seed everywhere). From the fit part: the lexicon (Section 6),
the feature statistics and the grounder. From the tuning part: the CRF weights (Section 8),
from the instances :mod:`envlex.model.tuning` builds. Then, for the envlex system, the sparse
ranker from the candidates of every training text (:mod:`envlex.model.ranker_train`).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from envlex.errors import InputError
from envlex.language.grounding import Grounder, grounding_gold
from envlex.model import crf
from envlex.model.components import Components, InferenceConfig
from envlex.model.features import FEATURE_NAMES, N_FEATURES, FeatureStats, env_mask
from envlex.model.ranker import TARGETS, SparseRanker
from envlex.model.tuning import (
    PRIOR_WEIGHTS,
    SOFT_POWER,
    TuningClause,
    build_instances,
    gold_form,
    outcome_gold,
    prior_weights,
    train_jobs,
)
from envlex.planning.realize import DemonstrationIndex
from envlex.planning.style import Style, learn_style
from envlex.protocols import TextCorpus
from envlex.semantics.demonstrations import clause_segments, demonstration_index
from envlex.semantics.idle import idle_counts
from envlex.semantics.lexicon import Lexicon as CountedLexicon
from envlex.world.realign import realign_parts, realigned
from envlex.world.veil import Example

#: Builds the inference collaborators around a fitted grounder.
ComponentsFactory = Callable[[Grounder], Components]

__all__ = [
    "PRIOR_WEIGHTS",
    "SOFT_POWER",
    "ComponentsFactory",
    "Model",
    "TrainConfig",
    "TuningClause",
    "build_instances",
    "gold_form",
    "load_or_train",
    "model_key",
    "outcome_gold",
    "prior_weights",
    "train_cached",
    "train_model",
]

#: Steps tried by ``step = "auto"`` (the paper's 0.005 first).
STEP_CANDIDATES: tuple[float, ...] = (0.005, 0.05, 0.5, 5.0)
#: Gold modes tried by ``gold = "auto"`` (held-out choice on the tuning split).
GOLD_MODES: tuple[str, ...] = ("closest", "soft")

#: Bump when the model file format or training changes, so cached models are rebuilt.
MODEL_VERSION = 9


@dataclass(frozen=True)
class TrainConfig:
    """``[model]`` keys for training."""

    iterations: int = 300
    # "auto": the STEP_CANDIDATES step whose first candidates are closest (Jaccard) to held-out
    # tuning texts' demonstrations (2 folds by text); a number: that step (paper: 0.005).
    step: float | str = "auto"
    folds: int = 2
    # "closest", "exact", "soft", "outcome" (build_instances) or "auto": GOLD_MODES' best
    gold: str = "closest"
    unseen_verbs: bool = False  # also tune on every clause as if its verb were new (hidden_stats)
    realign: bool | str = False  # train on world.realign's corpus ("fit"/"tune": that part)
    # K > 1: also tune on the fit texts, cross-fitted (each of K folds gets its candidates from
    # the other folds' lexicon and statistics); 0 or 1: the tuning split only
    crossfit: int = 0
    ranker: bool = True  # the sparse ranker (model.ranker); its lists' folds, its L2 penalty
    ranker_folds: int = 3
    ranker_l2: float = 3e-3  # chosen on the dev split (docs/model.md, "The sparse ranker")
    ranker_unseen: bool = True  # its unseen-verb ranker (lists with each clause's verb hidden)
    ranker_unseen_l2: float = 1e-3  # chosen on the new-verb protocol (docs/model.md)
    # indicator families, main / unseen-verb ranker: rg, ws; wp in both (docs/model.md)
    ranker_roles: bool = False
    ranker_unseen_roles: bool = True
    ranker_words: bool = False
    ranker_unseen_words: bool = True
    ranker_word_predicates: bool = False
    ranker_search_expand: bool = True  # lists and the envlex search: InferenceConfig.search_expand
    ranker_derived_roles: bool = False  # rg: roles of undescribed objects (tried, docs/model.md)
    ranker_unseen_classes: bool = False  # lx: the verb's WordNet class × role, unseen ranker
    ranker_relations: bool = False  # rw: relation word × literal, main / unseen (tried)
    ranker_unseen_relations: bool = False
    ranker_verb_roles: bool = False  # vr: verb × role literal, main ranker only (tried)
    ranker_unseen_backoff: bool = False  # unseen-verb lists with verb back-off's entries
    ranker_target: str = "closest"  # what the rankers' fits put first (ranker.TARGETS)
    ranker_particles: bool = True  # pt: verb particle × literal, main / unseen ranker
    ranker_unseen_particles: bool = False
    ranker_names: bool = True  # nm: which of several alike objects, main / unseen ranker
    ranker_unseen_names: bool = True
    ranker_asks: bool = False  # rq: does what the on/in words and descriptions ask (main)
    ranker_burners: bool = True  # its lists' burner states follow the pot (follow_burners)
    ranker_kinds: bool = True  # dk: described kind × object kind, main / unseen ranker
    ranker_unseen_kinds: bool = False  # tried: lost on the new-verb protocol (docs/model.md)

    @classmethod
    def from_config(cls, cfg: dict[str, Any] | None) -> TrainConfig:
        known = {k: v for k, v in (cfg or {}).items() if k in cls.__dataclass_fields__}
        if known.get("ranker_target", "closest") not in TARGETS:
            raise InputError(f"[model] ranker_target must be one of: {', '.join(TARGETS)}")
        return cls(**known)


@dataclass
class Model:
    """A trained model: lexicon, feature statistics and the CRF weights (with and without the
    environment features); ``demos`` (each entry's demonstrated actions, by entry origin) and
    ``style`` (the plan style counted in the fit texts' demonstrations) and ``ranker`` (the
    sparse ranker) serve the envlex system's realization, learned plan style and ranking."""

    lexicon: CountedLexicon
    stats: FeatureStats
    weights: np.ndarray
    weights_no_env: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)
    demos: DemonstrationIndex | None = None
    style: Style | None = None
    ranker: SparseRanker | None = None

    @property
    def train_verbs(self) -> frozenset[str]:
        return frozenset(self.meta.get("train_verbs", ()))

    def to_json(self) -> dict[str, Any]:
        return {
            "version": MODEL_VERSION,
            "features": list(FEATURE_NAMES),
            "weights": [float(x) for x in self.weights],
            "weights_no_env": [float(x) for x in self.weights_no_env],
            "lexicon": self.lexicon.to_json(),
            "stats": self.stats.to_json(),
            "meta": self.meta,
            "demos": self.demos.to_json() if self.demos is not None else None,
            "style": self.style.to_json() if self.style is not None else None,
            "ranker": self.ranker.to_json() if self.ranker is not None else None,
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Model:
        """Inverse of :meth:`to_json`. Raises ``ValueError`` for another version, and
        ``ValueError``/``KeyError``/``TypeError`` (with what is wrong) for a malformed one:
        weight vectors must hold one finite number per feature."""
        if not isinstance(data, dict):
            raise TypeError(f"the model must be a JSON object, not {type(data).__name__}")
        if data.get("version") != MODEL_VERSION or data.get("features") != list(FEATURE_NAMES):
            raise ValueError("model file from another version")
        if not isinstance(data["stats"], dict) or not isinstance(data["lexicon"], list):
            raise TypeError("'stats' must be an object and 'lexicon' a list")
        return cls(
            CountedLexicon.from_json(data["lexicon"]),
            FeatureStats.from_json(data["stats"]),
            _weights(data, "weights"),
            _weights(data, "weights_no_env"),
            dict(data.get("meta", {})),
            DemonstrationIndex.from_json(data["demos"]) if data.get("demos") else None,
            Style.from_json(data["style"]) if data.get("style") else None,
            SparseRanker.from_json(data["ranker"]) if data.get("ranker") else None,
        )


def _weights(data: dict[str, Any], key: str) -> np.ndarray:
    raw = data[key]
    if not isinstance(raw, list) or len(raw) != N_FEATURES:
        raise TypeError(f"{key!r} must be a list of {N_FEATURES} numbers")
    vec = np.asarray(raw, dtype=float)
    if not np.all(np.isfinite(vec)):
        raise TypeError(f"{key!r} holds a number that is not finite (NaN or infinity)")
    return vec


# --------------------------------------------------------------------------- training


def train_model(
    fit_examples: Sequence[Example],
    tune_examples: Sequence[Example],
    comp: Components,
    config: dict[str, Any] | None = None,
    progress: bool = False,
) -> Model:
    """Lexicon and statistics from ``fit_examples``, CRF weights from ``tune_examples``.

    ``comp.grounder`` must already be fit (on the fit split); ``config``: the ``[model]`` table.
    """
    from envlex.semantics.lexicon import induce_lexicon, training_instances

    icfg = InferenceConfig.from_config(config)
    tcfg = TrainConfig.from_config(config)
    instances = training_instances(list(fit_examples))
    lexicon = induce_lexicon(instances)
    stats = FeatureStats.from_examples(list(fit_examples))
    modes: tuple[str, ...] = GOLD_MODES if tcfg.gold == "auto" else (tcfg.gold,)
    base = modes[0] if modes in (("exact",), ("outcome",)) else "closest"
    hidden: dict[str, FeatureStats] = {}

    def hidden_stats(verb: str) -> FeatureStats:
        if verb not in hidden:
            hidden[verb] = FeatureStats.without_verb(list(fit_examples), verb, stats.states)
        return hidden[verb]

    if tcfg.unseen_verbs:  # computed before forking, so the workers share them
        for ex in tune_examples:
            for t in training_instances([ex]):
                if t.postcondition and lexicon.entries(t.verb):
                    hidden_stats(t.verb)
    pl, info = build_instances(
        tune_examples,
        lexicon,
        stats,
        comp,
        icfg,
        progress,
        base,
        jobs=train_jobs(),
        hidden_stats=hidden_stats if tcfg.unseen_verbs else None,
    )
    groups = info.pop("groups")
    if tcfg.crossfit > 1:
        more, more_groups, crossfit_info = crossfit_instances(
            list(fit_examples), tcfg.crossfit, comp, icfg, base, progress
        )
        pl, groups = list(pl) + more, list(groups) + more_groups
        info["crossfit"] = crossfit_info
    steps = STEP_CANDIDATES if tcfg.step == "auto" else (float(tcfg.step),)
    selection: dict[str, float] = {}
    best_key: tuple[float, int] | None = None
    chosen = (modes[0], steps[0], pl)
    for k, mode in enumerate(modes):
        inst = _with_gold(pl, mode)
        step, sel = choose_step(inst, groups, tcfg.iterations, tcfg.folds, steps)
        selection.update({f"{mode}:{s}": v for s, v in sel.items()})
        key = (sel[str(step)], -k)
        if best_key is None or key > best_key:
            best_key, chosen = key, (mode, step, inst)
    gold_mode, step, pl = chosen
    full = crf.train(pl, N_FEATURES, tcfg.iterations, step)
    no_env = crf.train(pl, N_FEATURES, tcfg.iterations, step, mask=env_mask())
    meta = {
        "fit_texts": len(fit_examples),
        "tune_texts": len(tune_examples),
        "fit_ids": [int(e.id) for e in fit_examples],
        "tune_ids": [int(e.id) for e in tune_examples],
        "train_verbs": sorted({t.verb for t in instances}),
        "idle_verbs": idle_counts(fit_examples),  # for the envlex system's [envlex] idle_verbs
        "lexicon_entries": len(lexicon),
        "tuning": info,
        "log_pl_start": crf.log_pl(np.zeros(N_FEATURES), pl),
        "log_pl_end": full.history[-1] if full.history else None,
        "log_pl_end_no_env": no_env.history[-1] if no_env.history else None,
        "gold": gold_mode,
        "top1_jaccard_prior": crf.top1_quality(prior_weights(), pl),
        "top1_jaccard_train": crf.top1_quality(full.weights, pl),
        "iterations": tcfg.iterations,
        "step": step,
        "step_selection": selection,
    }
    demos = demonstration_index(instances)
    style = learn_style(clause_segments(list(fit_examples)))
    ranker = None
    if tcfg.ranker:
        from envlex.model.ranker_train import ranker_options, train_ranker
        ranker = train_ranker(
            fit_examples, tune_examples, lexicon, stats, full.weights, comp, icfg,
            jobs=train_jobs(), progress=progress, **ranker_options(tcfg),
        )  # fmt: skip
        meta["ranker"] = dict(ranker.meta)
    return Model(lexicon, stats, full.weights, no_env.weights, meta, demos, style, ranker)


def crossfit_instances(
    fit_examples: Sequence[Example],
    k: int,
    comp: Components,
    cfg: InferenceConfig,
    gold: str,
    progress: bool = False,
) -> tuple[list[crf.PLInstance], list[Any], dict[str, Any]]:
    """Tuning instances of the fit texts themselves: fold ``j`` of ``k`` (texts dealt in id
    order) gets its candidates from a lexicon and statistics induced from the other folds.

    The grounder stays the one fit on all fit texts (its ρ has seen these texts' alignments);
    everything the candidates and the probability features are built from has not.
    """
    from envlex.semantics.lexicon import induce_lexicon, training_instances

    ordered = sorted(fit_examples, key=lambda ex: ex.id)
    out: list[crf.PLInstance] = []
    groups: list[Any] = []
    counts: dict[str, Any] = {"folds": k, "clauses": 0, "gold_in_candidates": 0}
    for j in range(k):
        held = [ex for n, ex in enumerate(ordered) if n % k == j]
        rest = [ex for n, ex in enumerate(ordered) if n % k != j]
        lexicon = induce_lexicon(training_instances(rest))
        stats = FeatureStats.from_examples(rest)
        pl, info = build_instances(held, lexicon, stats, comp, cfg, progress, gold, train_jobs())
        out.extend(pl)
        # fold texts are their own groups for the step choice (ids are unique across folds)
        groups.extend(info.pop("groups"))
        counts["clauses"] += info["clauses"]
        counts["gold_in_candidates"] += info["gold_in_candidates"]
    return out, groups, counts


def _with_gold(instances: Sequence[crf.PLInstance], mode: str) -> list[crf.PLInstance]:
    """The instances (built with ``gold="closest"``) under gold mode ``mode``."""
    from dataclasses import replace

    if mode in ("closest", "exact", "outcome"):
        return list(instances)
    if mode == "soft":
        return [
            replace(x, target=(x.quality if x.quality is not None else x.gold) ** SOFT_POWER)
            for x in instances
        ]
    raise ValueError(f"gold mode {mode!r} needs build_instances(gold={mode!r})")


def choose_step(
    instances: Sequence[crf.PLInstance],
    groups: Sequence[Any],
    iterations: int,
    folds: int = 2,
    steps: Sequence[float] = STEP_CANDIDATES,
) -> tuple[float, dict[str, float]]:
    """The step whose weights, trained on the other folds, rank first the candidates closest
    to the demonstrations of each held-out fold (mean Jaccard, :func:`crf.top1_quality`).

    Tuning texts are dealt to ``folds`` folds in sorted order, so the choice is deterministic.
    Returns the step and each step's held-out score.
    """
    texts = sorted(set(groups))
    fold_of = {t: k % folds for k, t in enumerate(texts)}
    scores: dict[str, float] = {}
    for step in steps:
        total, n = 0.0, 0
        for k in range(folds):
            train = [x for x, g in zip(instances, groups, strict=True) if fold_of[g] != k]
            held = [x for x, g in zip(instances, groups, strict=True) if fold_of[g] == k]
            if not train or not held:
                continue
            res = crf.train(train, N_FEATURES, iterations, step)
            total += crf.top1_quality(res.weights, held) * len(held)
            n += len(held)
        scores[str(step)] = round(total / n, 4) if n else float("-inf")
    best = max(steps, key=lambda s: (scores[str(s)], -s))
    return best, scores


#: ``[model]`` keys that only act after training (the planner budget of inference): left out
#: of the cache key, so changing them does not retrain.
INFERENCE_ONLY = frozenset({"beam", "max_planner_calls", "mention_recency", "anaphora_switches"})


def code_digest() -> str:
    """A hash of the code and domain a trained model depends on, so edits invalidate the cache."""
    from envlex.config import DOMAIN_FILE

    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256(DOMAIN_FILE.read_bytes())
    for sub in ("language", "semantics", "model", "planning", "world"):
        for path in sorted((root / sub).rglob("*.py")):
            h.update(str(path.relative_to(root)).encode())
            h.update(path.read_bytes())
    return h.hexdigest()


def corpus_split(
    fit_ids: Sequence[int], tune_ids: Sequence[int], test_ids: Sequence[int] = ()
) -> dict[str, list[int]]:
    """The corpus split a model is trained on, as stored in its ``meta`` and its cache key."""
    return {
        "fit": sorted(int(i) for i in fit_ids),
        "tune": sorted(int(i) for i in tune_ids),
        "test": sorted(int(i) for i in test_ids),
    }


def model_key(
    config: dict[str, Any],
    seed: int,
    grounder_name: str = "",
    split: dict[str, list[int]] | None = None,
) -> str:
    """A short hash of everything a trained model depends on (for the on-disk cache),
    the corpus split (fit, tune and test ids) included."""
    table = {k: v for k, v in config.get("model", {}).items() if k not in INFERENCE_ONLY}
    inference = {
        k: v
        for k, v in asdict(InferenceConfig.from_config(table)).items()
        if k not in INFERENCE_ONLY
    }
    blob = json.dumps(
        {
            "v": MODEL_VERSION,
            "model": table,
            "inference": inference,
            "train": asdict(TrainConfig.from_config(config.get("model", {}))),
            "seed": seed,
            "grounder": grounder_name,
            "split": split,
            "code": code_digest(),
        },
        sort_keys=True,
        default=str,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def load_or_train(
    corpus: TextCorpus,
    config: dict[str, Any],
    comp_factory: ComponentsFactory,
    cache_dir: str | Path | None = None,
    progress: bool = False,
) -> tuple[Model, Grounder]:
    """A model for ``corpus`` (read from ``cache_dir`` when there), and the fit grounder.

    ``comp_factory(grounder) -> Components`` supplies planner and simulator (not needed to
    train, but the components bundle the grounder for candidate generation).
    """
    from envlex.world.veil import tuning_split

    seed = int(config.get("seed", 13))
    fit_ids, tune_ids = tuning_split(corpus.train_ids, seed)
    path = model_path(corpus, config, cache_dir)
    return train_cached(corpus, fit_ids, tune_ids, config, comp_factory, path, progress)


def model_path(
    corpus: TextCorpus, config: dict[str, Any], cache_dir: str | Path | None
) -> Path | None:
    """The cache file :func:`load_or_train` reads and writes (``None`` without a cache)."""
    from envlex.world.veil import tuning_split

    if not cache_dir:
        return None
    seed = int(config.get("seed", 13))
    fit_ids, tune_ids = tuning_split(corpus.train_ids, seed)
    split = corpus_split(fit_ids, tune_ids, getattr(corpus, "test_ids", ()))
    return Path(cache_dir) / f"model-{model_key(config, seed, split=split)}.json"


def train_cached(
    corpus: TextCorpus,
    fit_ids: Sequence[int],
    tune_ids: Sequence[int],
    config: dict[str, Any],
    comp_factory: ComponentsFactory,
    path: Path | None,
    progress: bool = False,
) -> tuple[Model, Grounder]:
    """Train on ``fit_ids`` (lexicon, statistics, grounder) and ``tune_ids`` (CRF), reading
    the model from ``path`` when a valid copy is there and writing it there otherwise.

    A cached model trained on another corpus split (its stored fit, tune or test ids differ
    from these) is retrained, not reused."""
    split = corpus_split(fit_ids, tune_ids, getattr(corpus, "test_ids", ()))
    if path is not None and path.is_file():
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            model = Model.from_json(data["model"])
            if model.meta.get("split") == split:
                return model, Grounder.from_json(data["grounder"])
        except (OSError, ValueError, KeyError, TypeError, AttributeError, InputError):
            pass  # a stale or damaged cache file is rebuilt (InputError: a bad lexicon entry)
    fit_on, tune_on = realign_parts(TrainConfig.from_config(config.get("model", {})).realign)
    fit = realigned(corpus, fit_on).examples(fit_ids)
    grounder = Grounder.fit(fit, seed=int(config.get("seed", 13)), gold=grounding_gold(config))
    comp = comp_factory(grounder)
    tune = realigned(corpus, tune_on).examples(tune_ids)
    model = train_model(fit, tune, comp, config.get("model", {}), progress)
    model.meta["split"] = split
    if path is not None:
        from envlex.files import write_atomic

        write_atomic(path, json.dumps({"model": model.to_json(), "grounder": grounder.to_json()}))
    return model, grounder
