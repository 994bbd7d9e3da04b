"""The real systems of Table 3 and their test texts, built from VEIL-500.

One :class:`CorpusSetup` per evaluation: it trains (or reads from the cache) what the rows
need, once, and hands :func:`~envlex.evaluation.runner.run_experiment` a fresh system per row
and the prepared test texts. Planner and simulator are injected (the pipeline makes them from
the configuration), so every row plans with the same ones.
"""

from __future__ import annotations

import json
import time
from collections.abc import Iterable, Mapping, Sequence
from functools import cached_property
from pathlib import Path
from typing import Any

from envlex.evaluation import baselines as b
from envlex.evaluation.rows import ENVLEX_ROWS, MODEL_VARIANTS, Row
from envlex.evaluation.runner import EvalText
from envlex.language.grounding import Grounder, GroundingContext, grounding_gold
from envlex.language.lexical import verb_key
from envlex.language.parse import clauses_for
from envlex.model.candidate_memo import CandidateMemo
from envlex.model.components import Components
from envlex.model.envlex_parts import EnvlexParts, parts_for, training_config
from envlex.model.envlex_system import make_envlex_system
from envlex.model.systems import make_model_system
from envlex.model.train import Model, load_or_train
from envlex.planning.solve import GoalSolver, PlanningConfig, memo_stats
from envlex.protocols import Planner, Simulator, System
from envlex.semantics.lexicon import TrainingInstance, training_instances
from envlex.ubl.learn import UBLModel
from envlex.ubl.store import load_or_train as load_ubl
from envlex.ubl.system import UBLSystem
from envlex.workers import pool_worker_init
from envlex.world.instruction import Clause, TextInput
from envlex.world.veil import Corpus, Example, tuning_split


class CorpusSetup:
    """Builds the texts and the real systems of Table 3 from VEIL-500, lazily.

    The grounder is fit on the fit part of :func:`~envlex.world.veil.tuning_split` (as the
    model's own), so the baselines use the same ρ whichever rows are asked for.
    """

    def __init__(
        self,
        corpus: Corpus,
        config: Mapping[str, Any],
        planner: Planner,
        simulator: Simulator,
        *,
        model_cache: str | Path | None = None,
        progress: bool = False,
        limit: int | None = None,
    ) -> None:
        self.corpus = corpus
        self.config = dict(config)
        self.planner = planner
        self.simulator = simulator
        self.model_cache = model_cache
        self.progress = progress
        self.limit = limit
        self.seed = int(self.config.get("seed", 13))
        self.planning = PlanningConfig.from_config(self.config)
        self.timings: dict[str, float] = {}
        self._envlex_models: dict[str, tuple[Model, Grounder]] = {}
        self._memos: dict[str, CandidateMemo] = {}

    # ---------------------------------------------------------------- data

    @cached_property
    def train_examples(self) -> list[Example]:
        return self.corpus.examples(self.corpus.train_ids)

    @cached_property
    def test_ids(self) -> tuple[int, ...]:
        ids = tuple(self.corpus.test_ids)
        return ids[: self.limit] if self.limit else ids

    @cached_property
    def test_examples(self) -> list[Example]:
        return self.corpus.examples(self.test_ids)

    @cached_property
    def test_by_id(self) -> dict[int, Example]:
        """The test examples by id (what the oracle rows read their demonstrations from)."""
        return {ex.id: ex for ex in self.test_examples}

    @cached_property
    def train_instances(self) -> list[TrainingInstance]:
        return training_instances(self.train_examples)

    @cached_property
    def train_verbs(self) -> frozenset[str]:
        return frozenset(verb_key(c.clause.verb) for ex in self.train_examples for c in ex.clauses)

    @cached_property
    def fit_examples(self) -> list[Example]:
        fit, _ = tuning_split(self.corpus.train_ids, self.seed)
        return self.corpus.examples(fit)

    # ---------------------------------------------------------------- components

    def planner_stats(self) -> Mapping[str, Any]:
        """Planner calls, disk-cache hits and misses, and the in-process plan memo's counts."""
        fn = getattr(self.planner, "stats", None)
        out = dict(fn()) if callable(fn) else {}
        memo = memo_stats()
        out.update(memo_hits=memo.get("hits", 0), memo_misses=memo.get("misses", 0))
        return out

    @cached_property
    def _model_and_grounder(self) -> tuple[Model, Grounder]:
        start = time.perf_counter()
        out = load_or_train(
            self.corpus,
            self.config,
            lambda g: Components(g, self.planner, self.simulator),
            cache_dir=self.model_cache,
            progress=self.progress,
        )
        self.timings["train_model"] = round(time.perf_counter() - start, 2)
        self.__dict__.setdefault("grounder", out[1])
        return out

    @cached_property
    def grounder(self) -> Grounder:
        start = time.perf_counter()
        g = Grounder.fit(self.fit_examples, seed=self.seed, gold=grounding_gold(self.config))
        self.timings["fit_grounder"] = round(time.perf_counter() - start, 2)
        return g

    @cached_property
    def model(self) -> Model:
        return self._model_and_grounder[0]

    def envlex_model(self, parts: EnvlexParts) -> tuple[Model, Grounder]:
        """The model of the envlex systems with these parts (trained with ``[model] realign``
        as they say, cached like the paper's model) and its grounder."""
        key = f"envlex_model_realign_{parts.realign}"
        if key not in self._envlex_models:
            start = time.perf_counter()
            self._envlex_models[key] = load_or_train(
                self.corpus,
                training_config(self.config, parts),
                lambda g: Components(g, self.planner, self.simulator),
                cache_dir=self.model_cache,
                progress=self.progress,
            )
            self.timings[f"train_{key}"] = round(time.perf_counter() - start, 2)
        return self._envlex_models[key]

    @cached_property
    def envlex_parts(self) -> EnvlexParts:
        return EnvlexParts.from_config(self.config.get("envlex"))

    @cached_property
    def ubl_model(self) -> UBLModel:
        """UBL trained on the fit split, passes and rate chosen on the tuning split (cached
        in a ``ubl`` folder beside the model cache; ``model_cache=None`` retrains)."""
        fit, tune = tuning_split(self.corpus.train_ids, self.seed)
        cache = None if self.model_cache is None else Path(self.model_cache).parent / "ubl"
        start = time.perf_counter()
        model, cached = load_ubl(
            self.corpus,
            fit,
            tune,
            lambda: self.grounder,
            self.config.get("ubl"),
            self.seed,
            cache,
            self.progress,
        )
        self.timings["train_ubl"] = round(time.perf_counter() - start, 2)
        self.timings["train_ubl_cached"] = cached
        return model

    @cached_property
    def binder(self) -> b.GrounderBinder:
        return b.GrounderBinder(
            self.grounder, lambda clause, env, used: GroundingContext(tuple(used))
        )

    @cached_property
    def goal_solver(self) -> GoalSolver:
        # Every row that plans plans alike: the same checks, pruning and plan shaping.
        return GoalSolver(self.planner, self.simulator, self.planning)

    @cached_property
    def solver(self) -> b.Solver:
        return b.planner_solver(self.goal_solver)

    def prepare(self, rows: Sequence[Row], jobs: int = 1) -> None:
        """Train what the rows need before any system runs (the model fixes the grounder).

        With ``jobs > 1``, UBL (one process) trains in a forked process while the models
        train here: their tuning keeps two processes busy only part of the time."""
        models = any(r.key in MODEL_VARIANTS for r in rows)
        ubl = any(r.key == "ubl" for r in rows)
        background = None
        if ubl and jobs > 1 and "ubl_model" not in self.__dict__ and self._same_grounder(models):
            background = _UBLInBackground(self)
        try:
            if models:
                _ = self.model
            _ = self.grounder
            for r in rows:
                if r.key in ENVLEX_ROWS:
                    self.envlex_model(parts_for(r.key, self.envlex_parts))
                elif r.key == "oracle-realized":
                    self.envlex_model(self.envlex_parts)
            if background is not None:
                model, seconds = background.result()
                self.__dict__["ubl_model"] = model
                self.timings.update(train_ubl=seconds, train_ubl_background=True)
            elif ubl:
                _ = self.ubl_model
        finally:
            if background is not None:
                background.close()

    def _same_grounder(self, models: bool) -> bool:
        # UBL uses the model's grounder when the model is trained; a forked process fits
        # one on the fit texts, the same unless the model is trained on re-aligned ones.
        if not models or "grounder" in self.__dict__:
            return True
        return not (self.config.get("model") or {}).get("realign", False)

    # ---------------------------------------------------------------- texts

    def texts(self, parsers: Iterable[str]) -> list[EvalText]:
        """The test texts in ``test_ids.txt`` order, with an input per parser."""
        parsers = sorted(set(parsers))
        out = []
        for ex in self.test_examples:
            initial = ex.demo.initial
            gold = tuple(ex.demo.actions)
            final = self.simulator.run(initial, gold).env
            inputs = tuple(
                (p, TextInput(ex.id, ex.text, self.clauses(ex, p), initial)) for p in parsers
            )
            out.append(EvalText(ex.id, ex.text, initial, gold, final, inputs))
        return out

    @staticmethod
    def clauses(example: Example, parser: str) -> tuple[Clause, ...]:
        if parser == "corpus":
            return tuple(c.clause for c in example.clauses)
        return tuple(clauses_for(example, parser))

    # ---------------------------------------------------------------- systems

    def system(self, row: Row) -> System:
        """A fresh system for a row (each model variant works on its own copy of the
        lexicon, so growing ones do not leak entries into each other)."""
        if row.key == "chance":
            return b.ChanceSystem(
                b.training_bodies(self.train_instances),
                self.binder,
                self.solver,
                self.simulator,
                self.seed,
            )
        if row.key == "templates":
            return b.TemplateSystem(b.load_templates(), self.binder, self.solver, self.simulator)
        if row.key == "ubl":
            return UBLSystem(self.ubl_model, self.grounder, self.solver, self.simulator)
        if row.key == "veil":
            return b.VeilSystem(
                b.veil_templates(self.train_instances, self.binder), self.binder, self.simulator
            )
        if row.key in ENVLEX_ROWS:
            parts = parts_for(row.key, self.envlex_parts)
            model, grounder = self.envlex_model(parts)
            system = make_envlex_system(
                row.key,
                model,
                self.planner,
                self.simulator,
                grounder,
                self.config.get("model") or None,
                planning=self.planning,
                parts=self.envlex_parts,
            )
            if parts.sparse_ranker:
                # The rows of one model with the sparse ranker make the same candidates
                # wherever their histories agree (those without it search differently).
                system.share = f"envlex_model_realign_{parts.realign}"
                system.comp.candidate_memo = self._memos.setdefault(
                    system.share, CandidateMemo()
                )
            return system
        if row.key == "oracle-realized":
            from envlex.evaluation.oracle_realized import OracleSystem
            from envlex.semantics.demonstrations import BodyIndex

            model, _ = self.envlex_model(self.envlex_parts)
            if model.demos is None:
                raise ValueError("the envlex model carries no demonstrations")
            return OracleSystem(
                "oracle-realized",
                self.test_by_id,
                self.goal_solver,
                forms=BodyIndex(model.lexicon),
                index=model.demos,
            )
        if row.key == "oracle":
            from envlex.evaluation.oracle_realized import OracleSystem

            return OracleSystem("oracle", self.test_by_id, self.goal_solver)
        if row.key in MODEL_VARIANTS:
            return make_model_system(
                MODEL_VARIANTS[row.key],
                self.model,
                self.planner,
                self.simulator,
                self.grounder,
                self.config.get("model") or None,
                planning=self.planning,
            )
        raise KeyError(f"no system for row {row.key!r}")


#: The setup a forked UBL process trains from (set before forking, inherited).
_BACKGROUND: dict[str, CorpusSetup] = {}


def _train_ubl_forked() -> tuple[str, float]:
    setup = _BACKGROUND["setup"]
    setup.progress = False  # the models' bars are the parent's
    start = time.perf_counter()
    model = setup.ubl_model
    return json.dumps(model.to_json()), round(time.perf_counter() - start, 2)


class _UBLInBackground:
    """UBL trained (or read from its cache) in one forked process; ``result()`` waits."""

    def __init__(self, setup: CorpusSetup) -> None:
        import multiprocessing as mp

        _BACKGROUND["setup"] = setup
        self.pool = mp.get_context("fork").Pool(1, initializer=pool_worker_init)
        self.pending = self.pool.apply_async(_train_ubl_forked)

    def result(self) -> tuple[UBLModel, float]:
        text, seconds = self.pending.get()  # re-raises the child's exception here
        return UBLModel.from_json(json.loads(text)), seconds

    def close(self) -> None:
        self.pool.terminate()
        self.pool.join()
        _BACKGROUND.clear()
