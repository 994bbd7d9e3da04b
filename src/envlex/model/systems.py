"""The model rows of Table 3 as :class:`~envlex.protocols.System` objects.

=============  ==================================================================  =======
variant        what it is                                                          grows
=============  ==================================================================  =======
``full``       lexicon from training + environment-driven search, all features     yes
``train-only`` only the training lexicon (no search, so nothing new is learned)    no
``test-only``  no training entries: the search, plus entries it adds at test time  yes
``no-env``     as ``full``, with the environment features switched off             yes
               (CRF weights trained with ``ENV_FEATURES`` held at 0)
=============  ==================================================================  =======

A growing system adds entries to its own lexicon across texts, so texts must run in order
in one process; each system works on its own copy of the model's lexicon.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from envlex.errors import InputError
from envlex.model.components import Components, InferenceConfig
from envlex.model.inference import infer
from envlex.model.stats import FeatureStats
from envlex.model.train import Model
from envlex.planning.solve import PlanningConfig
from envlex.protocols import Grounder, Lexicon, Planner, Simulator
from envlex.semantics.lexicon import Lexicon as CountedLexicon
from envlex.world.environment import Environment
from envlex.world.instruction import Clause, TextInput, TextPrediction

VARIANTS: tuple[str, ...] = ("full", "train-only", "test-only", "no-env")

#: A clause as a system reads it in the text's start environment.
ClauseRewrite = Callable[[Clause, Environment], Clause]


@dataclass
class ModelSystem:
    """One model variant: a lexicon (grown in place), weights and the collaborators."""

    name: str
    lexicon: Lexicon
    stats: FeatureStats
    weights: np.ndarray
    comp: Components
    config: InferenceConfig
    grows: bool = field(init=False)
    # systems with the same ``share`` read one candidate memo (``comp.candidate_memo``), so
    # the evaluation runs them in one process
    share: str | None = None
    # what the system makes of each clause before choosing (the envlex system's compounds)
    rewrite: ClauseRewrite | None = None

    def __post_init__(self) -> None:
        self.grows = self.config.grow

    def predict(self, inp: TextInput) -> TextPrediction:
        """Carry out one text (the lexicon may grow, see the module docstring)."""
        rewrite = self.rewrite
        if rewrite is not None:
            inp = replace(inp, clauses=tuple(rewrite(c, inp.initial) for c in inp.clauses))
        pred = infer(inp, self.lexicon, self.stats, self.weights, self.comp, self.config)
        return pred if rewrite is None else replace(pred, read=inp.clauses)


def make_model_system(
    variant: str,
    model: Model,
    planner: Planner | None,
    simulator: Simulator,
    grounder: Grounder,
    config: Mapping[str, Any] | None = None,
    *,
    planning: PlanningConfig | None = None,
    **components: Any,
) -> ModelSystem:
    """The Table 3 system ``variant`` (one of :data:`VARIANTS`) around a trained model.

    ``config`` is the ``[model]`` table (defaults: :class:`InferenceConfig`); ``planning`` how
    to plan (``[planning]``: shaping steps, pruning; default its defaults); ``components`` may
    replace ``instantiate``,
    ``search``, ``solve``... (see :class:`Components`).
    """
    if variant not in VARIANTS:
        raise InputError(f"unknown model variant {variant!r}; known: {', '.join(VARIANTS)}")
    base = InferenceConfig.from_config(config or model.meta.get("inference", {}))
    comp = Components(
        grounder, planner, simulator, planning=planning or PlanningConfig(), **components
    )
    weights, lexicon = model.weights, model.lexicon.copy()
    if variant == "train-only":
        cfg = _replace(base, use_search=False, grow=False)
    elif variant == "test-only":
        cfg = _replace(base, use_search=True, grow=True)
        lexicon = CountedLexicon()
    elif variant == "no-env":
        cfg = _replace(base, grow=True)
        weights = model.weights_no_env
    else:
        cfg = _replace(base, grow=True)
    return ModelSystem(variant, lexicon, model.stats, np.asarray(weights, dtype=float), comp, cfg)


def _replace(cfg: InferenceConfig, **kw: Any) -> InferenceConfig:
    return replace(cfg, **kw)
