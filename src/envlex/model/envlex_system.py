"""The envlex system: the paper's full model plus what the corpus offers beyond it.

Each part is a switch of the ``[envlex]`` table, so its contribution can be measured alone
(the ablation rows of Table 3):

* ``realize`` — a chosen lexicon entry is carried out the way its training clause was
  demonstrated (:func:`envlex.planning.realize.realize`: the demonstration instantiated under
  the new mapping, simulated, used when it reaches the postcondition; else its longest valid
  prefix and a plan for the rest; else a plan);
* ``learned_style`` — plans are shaped by the plan style counted in the fit texts'
  demonstrations (:mod:`envlex.planning.style`) instead of the two hand-written rules;
* ``backoff`` — a verb without lexicon entries gets the entries of its nearest known verbs
  (:class:`envlex.semantics.backoff.VerbBackoff`, WordNet relations) beside the search;
* ``realign`` — the model is trained on re-aligned clause segments
  (:mod:`envlex.world.realign`), which is the ``[model] realign`` training switch;
* ``sparse_ranker`` — the candidates are ordered by the sparse ranker
  (:mod:`envlex.model.ranker`: the 16 features plus indicators of verb × literal, head ×
  category, ..., fit on the candidates of every training text) instead of the 16 CRF weights;
* ``mbr`` — with the sparse ranker, the candidate of highest expected Jaccard with the others
  under the ranker's softmax is tried first (:mod:`envlex.model.choice`), not the one of
  highest score;
* ``relation_first`` — then the candidates that hold what the clause's on/in words ask for
  come first (:func:`envlex.model.choice.relation_first`; off); ``relation_target``, looser,
  those with a literal over each object those words name
  (:func:`envlex.model.choice.target_first`; off: both lost on the development folds);
* ``skip_absent`` — a clause whose first description names a kind of thing the home lacks
  is not carried out (:class:`AbsentObject`; on);
* ``idle_verbs`` — a clause of a verb whose training clauses never changed anything ("wait")
  is carried out as nothing (:class:`IdleVerb`, :mod:`envlex.semantics.idle`; on);
* ``number_agreement`` — with the sparse ranker, candidates that involve more objects of a
  described kind than the text names go last (:func:`envlex.model.choice.number_agreement`;
  on: neutral on the development split, and "take the book" takes one book);
* ``singular_roles`` — with the sparse ranker, after that, candidates that do to another
  object what they do to the object of a singular description go last
  (:func:`envlex.model.choice.singular_roles`; on: neutral on the development split, and
  "wash the mug" washes the mug only);
* ``compounds`` — two descriptions joined by "of" that one object of the home is named by
  ("the bag of chips") are one description
  (:func:`envlex.language.compounds.compound_descriptions`; on: neutral on the development
  split and the new-verb protocol, and the text names one object).
* ``hold_described`` — with the sparse ranker, when the text describes a graspable object,
  candidates that end holding a graspable object of a kind no description names go last
  (:func:`envlex.model.choice.held_described`; on: "get the cup" takes the cup);
* ``verb_objects`` — a verb that names a place of the home ("bin the chips", "microwave
  it") has the search refer to that place and pair what would go in or on it with every
  other literal (``InferenceConfig.search_named``; the widened search of a verb the lexicon
  lacks refers to it in any case), and the forms that put the object there come first
  (:func:`envlex.model.choice.verb_named_first`; on);
* ``synonyms`` — a verb the lexicon lacks is read as a known verb WordNet puts in one of its
  main synsets ("nuke" as "microwave", "lay" as "put";
  :class:`envlex.semantics.synonyms.SynonymReading`; off: it lost on the development
  folds, docs/model.md);
* ``anaphora_mentions`` — after each clause, the objects its descriptions named come after
  the objects its plan touched in what an anaphor reads (``[model] mention_recency``), so
  "microwave it" after "fill it with water" means the cup, not the tap's knob (on);
* ``anaphora_switches`` — an anaphor of a clause that switches something on or off reads
  only things with a knob or button: "put the mug in the microwave and turn it on" switches
  the microwave, not the mug (on; ``[model] anaphora_switches``, :func:`envlex.model.recency.
  switchable`).

The defaults were chosen on the development split of the training texts (``envlex predict
--dev --variant KEY`` and ``envlex new-verbs [--backoff]``; docs/model.md): the learned style
and the sparse ranker on; back-off, realization and re-alignment off (each cost IED or END
there, back-off also on the new-verb protocol). The 16 CRF weights are the paper's full
model's; they still choose the mappings and steer the search when the sparse ranker orders
the candidates.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any, Protocol, runtime_checkable

from envlex.errors import InputError
from envlex.language.compounds import compound_descriptions
from envlex.model.components import ClauseSkip
from envlex.model.envlex_parts import (
    ABLATIONS,
    EnvlexParts,
    ablation_label,
    parts_for,
    training_config,
)
from envlex.model.ranker import reranker_of
from envlex.model.systems import ModelSystem, make_model_system
from envlex.model.train import Model
from envlex.planning.eliminate import ELIMINATE_ACTIONS
from envlex.planning.planners import PlanResult, PlanStatus
from envlex.planning.realize import DemonstrationIndex, How, realize
from envlex.planning.shaping import LEARNED_STYLE, RELEASE_UNASKED
from envlex.planning.solve import GoalSolver, PlanningConfig, Solution
from envlex.protocols import Grounder, Planner, Simulator
from envlex.semantics.backoff import BackoffEntries, VerbBackoff
from envlex.semantics.idle import idle_reason
from envlex.semantics.logical_form import LogicalForm
from envlex.semantics.synonyms import SynonymReading
from envlex.world.environment import Environment
from envlex.world.instruction import Clause, Description

__all__ = [
    "ABLATIONS",
    "BackoffEntries",
    "EnvlexParts",
    "Reading",
    "Realizer",
    "ablation_label",
    "demonstration_origin",
    "make_envlex_system",
    "parts_for",
    "training_config",
]


#: The training clause an entry's origin names (``train 12#3``), also at the end of a
#: back-off entry's origin (``verb 'nuke' backed off to 'microwave' (...), train 12#3``).
_TRAIN_ORIGIN = re.compile(r"train \d+#\d+$")


def demonstration_origin(origin: str) -> str:
    """The ``train N#M`` part of an entry origin, or ``""``."""
    m = _TRAIN_ORIGIN.search(origin)
    return m.group(0) if m else ""


@dataclass(frozen=True)
class Realizer:
    """Carries out a chosen form by its entry's demonstration (``Components.execute``)."""

    index: DemonstrationIndex
    solver: GoalSolver

    def __call__(self, env: Environment, form: LogicalForm) -> Solution:
        """The realization as a :class:`Solution` whose ``message`` says how it was made."""
        demo = self.index.get(demonstration_origin(form.entry.origin))
        subst = demo.substitution(dict(form.mapping)) if demo else {}
        r = realize(env, demo, subst, form.postcondition, self.solver)
        if r.how in (How.PLANNED, How.FAILED):
            assert r.solution is not None  # realize planned
            return replace(r.solution, message=r.solution.message or r.describe())
        result = (
            r.solution.result
            if r.solution is not None
            else PlanResult(PlanStatus.SOLVED, (), "realized", 0.0)
        )
        return Solution(
            PlanStatus.SOLVED,
            r.actions,
            result,
            r.solution.problem if r.solution is not None else "",
            verified=True,
            final=r.final,
            message=r.describe(),
        )


@runtime_checkable
class AbsenceTest(Protocol):
    """A grounder that can tell a description names a kind of thing the home lacks."""

    def absent(self, desc: Description, env: Environment) -> str | None:
        """The category ``desc`` names when no object of ``env`` matches it, else ``None``."""
        ...


@dataclass(frozen=True)
class AbsentObject:
    """``Components.skip``: a clause whose first description names a kind of thing that this
    home lacks ("grab the remote" where there is none) is not carried out; choosing among
    the other objects would only move something the text does not mention. Nor is one whose
    first description is an anaphor with nothing to refer to: no object touched or named
    before it (``recent``) and none held ("bring it to me" after "fill the mug", skipped in a
    home without a mug)."""

    grounder: AbsenceTest

    def __call__(self, clause: Clause, env: Environment, recent: Sequence[str] = ()) -> str:
        """Why ``clause`` is skipped in ``env`` after the objects ``recent``, or ``""``."""
        if not clause.descriptions:
            return ""
        first = clause.descriptions[0]
        if first.anaphor:
            if recent or env.held:
                return ""
            return f'"{first.text}" refers to nothing here (nothing touched, named or held before)'
        if self.grounder.absent(first, env) is None:
            return ""
        why = "no object's name, state or WordNet sense matches it"
        return f'there is no "{first.text}" here ({why})'


@dataclass(frozen=True)
class IdleVerb:
    """``Components.skip``: a clause whose verb the training texts never carried out with a
    change (:func:`envlex.semantics.idle.idle_reason`) is carried out as nothing."""

    counts: Mapping[str, int]

    def __call__(self, clause: Clause, env: Environment, recent: Sequence[str] = ()) -> str:
        """Why ``clause`` is skipped, or ``""``."""
        return idle_reason(clause.verb, self.counts)


@dataclass(frozen=True)
class FirstSkip:
    """``Components.skip`` of several tests: the reason of the first that gives one."""

    tests: tuple[ClauseSkip, ...]

    def __call__(self, clause: Clause, env: Environment, recent: Sequence[str] = ()) -> str:
        """Why ``clause`` is skipped in ``env`` after the objects ``recent``, or ``""``."""
        return next((why for test in self.tests if (why := test(clause, env, recent))), "")


def learned_shaping(configured: tuple[str, ...]) -> tuple[str, ...]:
    """The envlex system's plan shaping: the learned style in place of the hand steps, after
    :data:`~envlex.planning.eliminate.ELIMINATE_ACTIONS` and before
    :data:`~envlex.planning.shaping.RELEASE_UNASKED` when the configuration names them."""
    first = tuple(s for s in configured if s == ELIMINATE_ACTIONS)
    return (*first, LEARNED_STYLE, *(s for s in configured if s == RELEASE_UNASKED))


@dataclass(frozen=True)
class Reading:
    """``ModelSystem.rewrite``: the envlex system's reading of a clause, compound
    descriptions first (``compounds``), then the verb's known synonym (``synonyms``)."""

    compounds: bool
    synonyms: SynonymReading | None

    def __call__(self, clause: Clause, env: Environment) -> Clause:
        read = compound_descriptions(clause, env) if self.compounds else clause
        return self.synonyms(read, env) if self.synonyms is not None else read


def make_envlex_system(
    key: str,
    model: Model,
    planner: Planner,
    simulator: Simulator,
    grounder: Grounder,
    config: Mapping[str, Any] | None = None,
    *,
    planning: PlanningConfig | None = None,
    parts: EnvlexParts | None = None,
) -> ModelSystem:
    """The envlex system ``key`` (:data:`ABLATIONS`) around a model trained with
    :func:`training_config` of the same parts; ``config`` is the ``[model]`` table."""
    chosen = parts_for(key, parts or EnvlexParts())
    planning = planning or PlanningConfig()
    style = model.style if chosen.learned_style else None
    if chosen.learned_style:
        if style is None:
            raise InputError("the model has no learned plan style (retrain it)")
        planning = replace(planning, shaping=learned_shaping(planning.shaping))
    solver = GoalSolver(planner, simulator, planning, style=style)
    extra: dict[str, Any] = {"solve": solver}
    if chosen.realize:
        if model.demos is None:
            raise InputError("the model has no demonstrations to realize (retrain it)")
        extra["execute"] = Realizer(model.demos, solver)
    system = make_model_system(
        "full", model, planner, simulator, grounder, config, planning=planning, **extra
    )
    if chosen.sparse_ranker:
        if model.ranker is None:
            raise InputError("the model has no sparse ranker (retrain it)")
        system.comp.rerank = reranker_of(model.ranker, chosen)
        # a new verb's search as the ranker's unseen-verb lists were made
        system.config = replace(system.config, search_expand=model.ranker.search_expand)
    if chosen.verb_objects:
        system.config = replace(system.config, search_named=True)
    if chosen.anaphora_mentions:
        system.config = replace(system.config, mention_recency=True)
    if chosen.anaphora_switches:
        system.config = replace(system.config, anaphora_switches=True)
    if chosen.follow_burners:
        system.config = replace(system.config, follow_burners=True)
    skips: list[ClauseSkip] = []  # the absence first: its reason names what is missing
    if chosen.skip_absent and isinstance(grounder, AbsenceTest):
        skips.append(AbsentObject(grounder))
    if chosen.idle_verbs:
        skips.append(IdleVerb(dict(model.meta.get("idle_verbs") or {})))
    if skips:
        system.comp.skip = skips[0] if len(skips) == 1 else FirstSkip(tuple(skips))
    reading = SynonymReading(system.lexicon, chosen.synonym_min) if chosen.synonyms else None
    if chosen.compounds or reading is not None:
        system.rewrite = Reading(chosen.compounds, reading)
    if chosen.backoff:
        system.comp.extra_entries = BackoffEntries(
            VerbBackoff(system.lexicon), chosen.backoff_penalty
        )
    system.name = key
    return system
