"""Building a trained :class:`Model` from the training texts.

The training ids are split by :func:`~envlex.world.veil.tuning_split` into a 90% *fit* part
and a 10% *tuning* part (same seed everywhere). From the fit part: the lexicon (Section 6),
the feature statistics and the grounder. From the tuning part: the CRF weights (Section 8).

Gold z for a tuning clause is extracted from its demonstration: the changed postcondition
of its aligned segment, generalized into an entry whose mapping names the demonstrated
objects. Its candidates are those inference would see (lexicon instantiations and search
forms) generated with a fixed *candidate-generation prior* (``PRIOR_WEIGHTS``, since θ is
still 0 then); every candidate grounding to the demonstrated postcondition counts as gold, and
when none does the gold form itself joins the candidates.
"""

from __future__ import annotations

import hashlib
import json
import sys
from collections.abc import Sequence
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from envlex.model import crf
from envlex.model.features import (
    FEATURE_NAMES,
    INDEX,
    N_FEATURES,
    ClauseContext,
    FeatureStats,
    env_mask,
    features,
)
from envlex.model.inference import (
    Components,
    InferenceConfig,
    Scored,
    candidates,
    recent_objects,
)

#: Steps tried by ``step = "auto"`` (the paper's 0.005 first).
STEP_CANDIDATES: tuple[float, ...] = (0.005, 0.05, 0.5, 5.0)

#: Exponent of the Jaccard index in the soft target of ``gold = "soft"``.
SOFT_POWER = 2.0

#: Gold modes tried by ``gold = "auto"`` (held-out choice on the tuning split).
GOLD_MODES: tuple[str, ...] = ("closest", "soft")

#: Bump when the model file format or training changes, so cached models are rebuilt.
MODEL_VERSION = 2

#: Weights used to rank candidates while θ is not learned yet (only for the tuning split).
PRIOR_WEIGHTS: dict[str, float] = {
    "obj_precision": 1.0,
    "obj_recall": 1.0,
    "p_atom_abs_verb": 1.0,
    "p_pair_abs_verb": 1.0,
    "anchor_similarity": 1.0,
    "relation_consistency": 1.0,
}


def prior_weights() -> np.ndarray:
    w = np.zeros(N_FEATURES)
    for k, v in PRIOR_WEIGHTS.items():
        w[INDEX[k]] = v
    return w


@dataclass(frozen=True)
class TrainConfig:
    """``[model]`` keys for training."""

    iterations: int = 300
    # "auto": the step of STEP_CANDIDATES whose top-ranked candidates are closest (Jaccard) to
    # the demonstrations of held-out tuning texts, in a 2-fold split by text of the tuning
    # split; a number: that step. The paper's learning rate 0.005/N on the summed objective
    # is step = 0.005 on the average.
    step: float | str = "auto"
    folds: int = 2
    # "closest", "exact", "soft", "outcome" (see build_instances) or "auto": the mode of
    # GOLD_MODES whose held-out score (as for step = "auto") is highest
    gold: str = "closest"
    # also tune on every clause as if its verb were new (see build_instances' hidden_stats)
    unseen_verbs: bool = False

    @classmethod
    def from_config(cls, cfg: dict[str, Any] | None) -> TrainConfig:
        cfg = cfg or {}
        known = {k: cfg[k] for k in cls.__dataclass_fields__ if k in cfg}
        return cls(**known)


@dataclass
class Model:
    """A trained model: lexicon, feature statistics and the CRF weights (with and without the
    environment features)."""

    lexicon: Any
    stats: FeatureStats
    weights: np.ndarray
    weights_no_env: np.ndarray
    meta: dict[str, Any] = field(default_factory=dict)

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
        }

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> Model:
        from envlex.semantics.lexicon import Lexicon

        if data.get("version") != MODEL_VERSION or data.get("features") != list(FEATURE_NAMES):
            raise ValueError("model file from another version")
        return cls(
            Lexicon.from_json(data["lexicon"]),
            FeatureStats.from_json(data["stats"]),
            np.asarray(data["weights"], dtype=float),
            np.asarray(data["weights_no_env"], dtype=float),
            dict(data.get("meta", {})),
        )


# --------------------------------------------------------------------------- tuning data


def gold_form(verb: str, post: frozenset) -> Any:
    """The gold logical form of a demonstrated postcondition (unanchored, mapped to its objects)."""
    from envlex.semantics.logical_form import LogicalForm

    return LogicalForm.from_postcondition(verb, post, anchored=False, source="search")


@dataclass(frozen=True)
class TuningClause:
    """One tuning clause with its candidates (the gold ones marked) before featurization."""

    example_id: int
    index: int
    cands: tuple[Scored, ...]
    gold: tuple[bool, ...]
    gold_added: bool


def build_instances(
    tune_examples: Sequence[Any],
    lexicon: Any,
    stats: FeatureStats,
    comp: Components,
    cfg: InferenceConfig,
    progress: bool = False,
    gold: str = "exact",
    jobs: int = 1,
    hidden_stats: Any = None,
) -> tuple[list[crf.PLInstance], dict[str, Any]]:
    """Pseudolikelihood instances of the tuning split, and counts describing them.

    ``gold="exact"``: the gold z is the demonstrated postcondition (joining the candidates
    when none of them grounds to it). ``gold="closest"``: when no candidate is exact, the
    candidates with the highest Jaccard index against the demonstration (if above 0) are gold.
    ``gold="outcome"``: the closest candidates are planned and the one whose simulated
    outcome is closest to the demonstrated segment's is gold (:func:`outcome_gold`).

    With ``jobs > 1`` the texts are shared among that many forked processes; the result is
    the same as with one (texts are merged in their order).

    ``hidden_stats(verb) -> FeatureStats`` (statistics counted without ``verb``), when given,
    adds for every clause whose verb has lexicon entries a second instance as if the verb
    were new: no entry of it, those statistics (so the CRF also learns to rank the search's
    forms for unseen verbs, which it otherwise sees little of).
    """
    examples = list(tune_examples)
    info: dict[str, Any] = {k: 0 for k in _COUNTS}
    info["groups"] = []
    _BUILD.update(
        lexicon=lexicon, stats=stats, comp=comp, cfg=cfg, gold=gold, hidden_stats=hidden_stats
    )
    try:
        if jobs > 1 and len(examples) > 1:
            import multiprocessing as mp

            with mp.get_context("fork").Pool(min(jobs, len(examples))) as pool:
                parts = list(
                    _progress_iter(
                        pool.imap(_text_instances, examples), len(examples), progress
                    )
                )
        else:
            parts = [_text_instances(ex) for ex in _progress(examples, "tuning", progress)]
    finally:
        _BUILD.clear()
    out: list[crf.PLInstance] = []
    for ex, (insts, counts) in zip(examples, parts, strict=True):
        out.extend(insts)
        for k, v in counts.items():
            info[k] += v
        info["groups"].extend([ex.id] * len(insts))
    return out, info


def train_jobs() -> int:
    """Processes that build the tuning instances: two when the machine has two CPUs (training
    runs before any system, so the second CPU is idle), else one."""
    import os

    try:
        cpus = len(os.sched_getaffinity(0))
    except AttributeError:
        cpus = os.cpu_count() or 1
    return min(2, cpus)


#: What the workers of :func:`build_instances` need (set before forking, inherited).
_BUILD: dict[str, Any] = {}


def _progress_iter(items: Any, total: int, enabled: bool) -> Any:
    if not enabled or not sys.stderr.isatty():
        return items
    from tqdm import tqdm

    return tqdm(items, total=total, desc="tuning candidates", file=sys.stderr, leave=False)


def _text_instances(ex: Any) -> tuple[list[crf.PLInstance], dict[str, float]]:
    """The instances of one tuning text and its counts (see :func:`build_instances`)."""
    from envlex.semantics.lexicon import Lexicon, training_instances, verb_key

    lexicon, stats, comp = _BUILD["lexicon"], _BUILD["stats"], _BUILD["comp"]
    cfg, gold = _BUILD["cfg"], _BUILD["gold"]
    out: list[crf.PLInstance] = []
    info: dict[str, float] = {k: 0 for k in _COUNTS}
    seq = [t for t in training_instances([ex]) if t.postcondition]
    golds = [gold_form(t.verb, t.postcondition) for t in seq]
    recents = [
        recent_objects(ex.demo.actions[: ex.clauses[t.clause_index].start], cfg.recent)
        for t in seq
    ]
    ctxs = [
        ClauseContext(
            t.clause, t.before, comp.grounder, _gctx(comp, r), verb_key(t.clause.verb)
        )
        for t, r in zip(seq, recents, strict=True)
    ]
    hidden_stats = _BUILD.get("hidden_stats")
    for i, t in enumerate(seq):
        versions = [(lexicon, stats, False)]
        if hidden_stats is not None and lexicon.entries(t.verb):
            # the same clause as if its verb were new: no entry of it (inference only reads
            # the entries of the clause's verb), statistics counted without it
            versions.append((Lexicon(), hidden_stats(t.verb), True))
        for lex, st, unseen in versions:
            out.append(
                _clause_instance(i, seq, golds, ctxs, recents, lex, st, comp, cfg, gold, info)
            )
            info["clauses"] += 1
            info["unseen_verb_clauses"] += unseen
    return out, info


#: The counts :func:`build_instances` reports.
_COUNTS: tuple[str, ...] = (
    "clauses",
    "gold_in_candidates",
    "candidates",
    "best_jaccard_sum",
    "outcome_gold",
    "unseen_verb_clauses",
)


def _clause_instance(
    i: int,
    seq: Sequence[Any],
    golds: Sequence[Any],
    ctxs: Sequence[ClauseContext],
    recents: Sequence[tuple[str, ...]],
    lexicon: Any,
    stats: FeatureStats,
    comp: Components,
    cfg: InferenceConfig,
    gold: str,
    info: dict[str, float],
) -> crf.PLInstance:
    """The instance of tuning clause ``i`` of a text, given lexicon and statistics."""
    from envlex.evaluation.metrics import jaccard

    t = seq[i]
    prev_gold = golds[i - 1] if i else None
    prev_clause = seq[i - 1].clause if i else None
    ranked, _, _ = candidates(
        t.clause,
        prev_clause,
        t.before,
        prev_gold,
        lexicon,
        stats,
        prior_weights(),
        comp,
        cfg,
        recents[i],
    )
    forms = [(c.form, c.source) for c in ranked]
    quality = [jaccard(f.postcondition, t.postcondition) for f, _ in forms]
    best = max(quality, default=0.0)
    outcome = (
        outcome_gold(t, forms, quality, comp, cfg)
        if gold == "outcome" and best > 0.0
        else None
    )
    if best == 1.0:
        info["gold_in_candidates"] += 1
    if outcome is not None:
        info["outcome_gold"] += 1
        gold_mask = outcome
    elif best == 1.0:
        gold_mask = [q == 1.0 for q in quality]
    elif gold in ("closest", "outcome") and best > 0.0:
        # the candidates nearest the demonstration stand in for it
        gold_mask = [q == best for q in quality]
    else:
        forms.append((golds[i], "search"))
        quality.append(1.0)
        gold_mask = [False] * (len(forms) - 1) + [True]
    info["best_jaccard_sum"] += best
    info["candidates"] += len(forms)
    rows = []
    for f, source in forms:
        vec = features(f, ctxs[i], stats, prev_gold, source)
        if i + 1 < len(seq):  # the next clause's features see this candidate as z_{i-1}
            vec = vec + features(golds[i + 1], ctxs[i + 1], stats, f, "search")
        rows.append(vec)
    qa = np.asarray(quality)
    return crf.PLInstance(
        np.vstack(rows),
        np.asarray(gold_mask, dtype=bool),
        qa,
        np.asarray([k < len(ranked) for k in range(len(forms))]),
        # soft target (gold="soft"): every candidate in proportion to its
        # Jaccard with the demonstration, squared to favour the closest
        qa**SOFT_POWER if gold == "soft" else None,
    )


#: Candidates planned per tuning clause by ``gold = "outcome"`` (the closest by Jaccard).
OUTCOME_CANDIDATES = 3


def outcome_gold(
    inst: Any,
    forms: Sequence[tuple[Any, str]],
    quality: Sequence[float],
    comp: Components,
    cfg: InferenceConfig,
) -> list[bool] | None:
    """Gold mask of ``gold = "outcome"``: among the :data:`OUTCOME_CANDIDATES` candidates
    closest to the demonstrated postcondition, the ones whose *planned and simulated* outcome
    is closest to the demonstrated segment's (Jaccard of the atoms each changes, as END
    counts them; ties by postcondition Jaccard). What is scored is what inference would
    execute: the planner's plan, shaped as inference shapes it. ``None`` without a planner or
    when no such candidate can be planned.
    """
    from envlex.model.execute import shaped_plan

    def jaccard(a: frozenset, b: frozenset) -> float:
        return len(a & b) / len(a | b) if a | b else 1.0

    if comp.planner is None:
        return None
    order = sorted(
        (k for k, q in enumerate(quality) if q > 0.0), key=lambda k: (-quality[k], k)
    )[:OUTCOME_CANDIDATES]
    demo = inst.before.changed(comp.simulator.run(inst.before, inst.actions).env)
    scored: dict[int, tuple[float, float]] = {}
    for k in order:
        done = shaped_plan(inst.before, forms[k][0].postcondition, comp, cfg)
        if done.solved:
            scored[k] = (jaccard(inst.before.changed(done.env), demo), quality[k])
    if not scored:
        return None
    top = max(scored.values())
    return [scored.get(k) == top for k in range(len(forms))]


def _gctx(comp: Components, recent: tuple[str, ...]) -> Any:
    return comp.grounding_context(recent=recent)  # type: ignore[misc]


def _progress(items: Sequence[Any], desc: str, enabled: bool) -> Any:
    if not enabled or not sys.stderr.isatty():
        return items
    from tqdm import tqdm

    return tqdm(items, desc=desc, file=sys.stderr, leave=False)


# --------------------------------------------------------------------------- training


def train_model(
    fit_examples: Sequence[Any],
    tune_examples: Sequence[Any],
    comp: Components,
    config: dict[str, Any] | None = None,
    progress: bool = False,
) -> Model:
    """Lexicon and statistics from ``fit_examples``, CRF weights from ``tune_examples``.

    ``comp.grounder`` must already be fit (on the fit split). ``config`` is the ``[model]``
    table.
    """
    from envlex.semantics.lexicon import induce_lexicon, training_instances

    icfg = InferenceConfig.from_config(config)
    tcfg = TrainConfig.from_config(config)
    instances = training_instances(list(fit_examples))
    lexicon = induce_lexicon(instances)
    stats = FeatureStats.from_examples(list(fit_examples))
    modes = GOLD_MODES if tcfg.gold == "auto" else (tcfg.gold,)
    base = {("exact",): "exact", ("outcome",): "outcome"}.get(modes, "closest")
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
    return Model(lexicon, stats, full.weights, no_env.weights, meta)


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


#: ``[model]`` keys that only act after training (plan post-processing, planner budget of
#: inference): left out of the cache key, so changing them does not retrain.
INFERENCE_ONLY: frozenset[str] = frozenset(
    {"interleave_moves", "open_containers", "beam", "max_planner_calls"}
)


def _code_digest() -> str:
    """A hash of the code and domain a trained model depends on, so edits invalidate the cache."""
    from envlex.config import DOMAIN_FILE

    root = Path(__file__).resolve().parents[1]
    h = hashlib.sha256(DOMAIN_FILE.read_bytes())
    for sub in ("language", "semantics", "model", "planning", "world"):
        for path in sorted((root / sub).glob("*.py")):
            h.update(path.name.encode())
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
            "code": _code_digest(),
        },
        sort_keys=True,
        default=str,
    )
    return hashlib.sha256(blob.encode()).hexdigest()[:16]


def load_or_train(
    corpus: Any,
    config: dict[str, Any],
    comp_factory: Any,
    cache_dir: str | Path | None = ".cache/model",
    progress: bool = False,
) -> tuple[Model, Any]:
    """A model for ``corpus`` (read from ``cache_dir`` when there), and the fit grounder.

    ``comp_factory(grounder) -> Components`` supplies planner and simulator (not needed to
    train, but the components bundle the grounder for candidate generation).
    """
    from envlex.world.veil import tuning_split

    seed = int(config.get("seed", 13))
    fit_ids, tune_ids = tuning_split(corpus.train_ids, seed)
    path = model_path(corpus, config, cache_dir)
    return train_cached(corpus, fit_ids, tune_ids, config, comp_factory, path, progress)


def model_path(corpus: Any, config: dict[str, Any], cache_dir: str | Path | None) -> Path | None:
    """The cache file :func:`load_or_train` reads and writes (``None`` without a cache)."""
    from envlex.world.veil import tuning_split

    if not cache_dir:
        return None
    seed = int(config.get("seed", 13))
    fit_ids, tune_ids = tuning_split(corpus.train_ids, seed)
    split = corpus_split(fit_ids, tune_ids, getattr(corpus, "test_ids", ()))
    return Path(cache_dir) / f"model-{model_key(config, seed, split=split)}.json"


def train_cached(
    corpus: Any,
    fit_ids: Sequence[int],
    tune_ids: Sequence[int],
    config: dict[str, Any],
    comp_factory: Any,
    path: Path | None,
    progress: bool = False,
) -> tuple[Model, Any]:
    """Train on ``fit_ids`` (lexicon, statistics, grounder) and ``tune_ids`` (CRF), reading
    the model from ``path`` when a valid copy is there and writing it there otherwise.

    A cached model trained on another corpus split (its stored fit, tune or test ids differ
    from these) is retrained, not reused."""
    from envlex.language.grounding import Grounder

    split = corpus_split(fit_ids, tune_ids, getattr(corpus, "test_ids", ()))
    if path is not None and path.is_file():
        try:
            data = json.loads(path.read_text(encoding="utf-8"))
            model = Model.from_json(data["model"])
            if model.meta.get("split") == split:
                return model, Grounder.from_json(data["grounder"])
        except (OSError, ValueError, KeyError, TypeError):
            pass  # a stale or damaged cache file is rebuilt
    fit = corpus.examples(fit_ids)
    grounder = Grounder.fit(fit, seed=int(config.get("seed", 13)))
    comp = comp_factory(grounder)
    model = train_model(fit, corpus.examples(tune_ids), comp, config.get("model", {}), progress)
    model.meta["split"] = split
    if path is not None:
        from envlex.files import write_atomic

        write_atomic(path, json.dumps({"model": model.to_json(), "grounder": grounder.to_json()}))
    return model, grounder
