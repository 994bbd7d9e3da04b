"""What inference is configured with and works through: :class:`InferenceConfig` (the
``[model]`` keys of inference), :class:`Components` (the injected planner, simulator,
grounder and semantics) and the callables that plug into them.

Kept apart from :mod:`envlex.model.inference` (the clause-by-clause loop itself) so the
systems, training and the evaluation build them without reading the loop.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, replace
from typing import Any

from envlex.errors import InputError
from envlex.language.grounding import GroundingContext
from envlex.language.lexical import verb_key
from envlex.model.candidate_memo import CandidateMemo
from envlex.model.features import ClauseContext
from envlex.model.recency import switchable
from envlex.model.scored import Scored
from envlex.planning.planners import PlanStatus
from envlex.planning.solve import GoalSolver, PlanningConfig, Solution
from envlex.protocols import Grounder, Planner, Simulator
from envlex.semantics.instantiate import InstantiationResult, instantiate
from envlex.semantics.logical_form import LexicalEntry, LogicalForm
from envlex.semantics.search import SearchResult, search
from envlex.world.environment import Environment, Literal
from envlex.world.instruction import Clause


@dataclass(frozen=True)
class InferenceConfig:
    """Switches and limits of inference (``[model]`` keys of the configuration)."""

    use_lexicon: bool = True
    use_search: bool = True
    grow: bool = True
    beam: int = 1
    max_planner_calls: int = 3
    keep_per_entry: int = 3  # best mappings kept per lexicon entry
    domain_top_k: int = 4  # objects per variable when instantiation must approximate
    # mappings enumerated exactly per entry; more: approximate (500 before; docs/speed.md)
    exact_limit: int = 50
    search_beam: int = 200
    search_rounds: int = 3
    search_max_candidates: int = 300  # conjunctions scored per search round (time budget)
    # the search of a verb without lexicon entries also refers to plural descriptions' other
    # objects, parts, hosts and supports (semantics.search.expand_objects; the envlex system's
    # when its ranker was trained so, not the paper's)
    search_expand: bool = False
    # any verb's search also refers to the places it names (semantics.search.verb_named)
    search_named: bool = False
    max_entries: int = 40  # most frequent lexicon entries instantiated per verb
    # a verb back-off form keeps only its literals about an object the clause describes
    # ("described", or true: argmax ρ per description) or that the search refers to
    # ("referred"); an entry borrowed whole also brings what its clause did to other objects
    backoff_trim: bool | str = False
    # a lexicon form also as a candidate "trimmed" to its literals about the described objects
    # (argmax ρ per description): an entry brings what its clause did to other objects too
    lexicon_trim: bool = False
    recent: int = 40  # action-object occurrences remembered for anaphora (oldest first)
    # after a clause, the objects its descriptions named (and its form involves) count as
    # the most recent, its first description's last: "grab a glass, fill it" means the glass
    # even when the chosen entry also grasped a plate after it
    mention_recency: bool = False
    anaphora_switches: bool = False  # "turn it on": a thing with a knob or button (recency.py)
    # a form's burner states follow the pot (semantics.burners; the envlex system's
    # [envlex] follow_burners, not the paper's)
    follow_burners: bool = False

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any] | None) -> InferenceConfig:
        """Read the ``[model]`` table (unknown keys, e.g. training ones, are ignored)."""
        cfg = cfg or {}
        moved = sorted(k for k in ("interleave_moves", "open_containers") if k in cfg)
        if moved:
            raise InputError(
                f"[model] {', '.join(moved)}: plan shaping is a planning step now; list the "
                'steps in [planning] shaping, e.g. ["interleave_moves", "open_containers"]'
            )
        known = {k: cfg[k] for k in cls.__dataclass_fields__ if k in cfg}
        if known.get("backoff_trim", False) not in (False, True, "described", "referred"):
            raise InputError('[model] backoff_trim must be false, true, "described" or "referred"')
        return cls(**known)


#: A clause's candidates before re-ranking: (ranked, explored, approximated, each
#: description's object).
Found = tuple[tuple[Scored, ...], int, int, tuple[str | None, ...]]
#: Plans a postcondition from an environment (a :class:`~envlex.planning.solve.GoalSolver`).
GoalSolve = Callable[[Environment, frozenset[Literal]], Solution]
#: Carries out a chosen logical form from an environment (e.g. realized from its entry's
#: demonstration); by default its postcondition is planned by ``Components.solve``.
FormExecute = Callable[[Environment, LogicalForm], Solution]
#: Extra lexical entries for a clause whose verb has none (verb back-off), each with an offset
#: added to the score of the forms instantiated from it (e.g. a penalty for a weak relation).
ExtraEntries = Callable[[Clause], Sequence[tuple[LexicalEntry, float]]]
#: Re-scores a clause's ranked candidates ``(clause, previous clause, e_i, ranked,
#: described)`` and returns them re-ranked (the envlex system's sparse ranker,
#: :mod:`envlex.model.ranker`); ``described`` is :func:`described_objects`'s answer.
Rerank = Callable[
    [Clause, Clause | None, Environment, list[Scored], Mapping[str, str]], list[Scored]
]
#: Why a clause is not carried out in e_i, after the objects ``recent`` (what an anaphor reads),
#: beyond what its text says (``""``: it is).
ClauseSkip = Callable[[Clause, Environment, Sequence[str]], str]


def clause_context(
    clause: Clause,
    env: Environment,
    comp: Components,
    recent: Sequence[str] = (),
    switches: bool = False,
) -> ClauseContext:
    """The :class:`ClauseContext` of ``clause`` in ``env`` (``switches``: :func:`switchable`)."""
    gctx = comp.grounding_context(recent=tuple(recent))  # type: ignore[misc]
    if switches and (only := switchable(clause, env, recent)):
        gctx = replace(gctx, anaphor_objects=only)
    return ClauseContext(clause, env, comp.grounder, gctx, verb_of(clause))


@dataclass
class Components:
    """The collaborators of inference; defaults are the project's real modules.

    ``solve`` plans a candidate's postcondition; by default a
    :class:`~envlex.planning.solve.GoalSolver` over ``planner`` and ``simulator`` with the
    ``planning`` configuration (it stays ``None`` without a planner, as when training).
    ``execute``, when given, carries out a chosen form instead (realization from
    demonstrations); ``extra_entries``, when given, offers entries for a verb the lexicon
    lacks (verb back-off), instantiated like the verb's own with the source ``"backoff"``;
    ``rerank``, when given, orders the candidates instead of the 16 weights (which still
    choose the mappings and steer the search).
    """

    grounder: Grounder
    planner: Planner | None
    simulator: Simulator
    instantiate: Callable[..., InstantiationResult] | None = None
    search: Callable[..., SearchResult] | None = None
    solve: GoalSolve | None = None
    grounding_context: Callable[..., GroundingContext] | None = None
    solved: PlanStatus = PlanStatus.SOLVED  # the status meaning "a plan was found"
    planning: PlanningConfig = PlanningConfig(shaping=(), prune=False)
    execute: FormExecute | None = None
    extra_entries: ExtraEntries | None = None
    rerank: Rerank | None = None
    candidate_memo: CandidateMemo[Found] | None = None
    skip: ClauseSkip | None = None

    def __post_init__(self) -> None:
        if self.instantiate is None:
            self.instantiate = instantiate
        if self.search is None:
            self.search = search
        if self.solve is None and self.planner is not None:
            self.solve = GoalSolver(self.planner, self.simulator, self.planning)
        if self.grounding_context is None:
            self.grounding_context = GroundingContext


def verb_of(clause: Clause) -> str:
    """The lexicon key of the clause's verb."""
    return verb_key(clause.verb)
