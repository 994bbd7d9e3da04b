"""The switches of the envlex system (``[envlex]``) and its Table 3 rows, as plain data.

Kept apart from :mod:`envlex.model.envlex_system` (which builds the systems) so the table of
rows and the configuration checks read them without importing the model.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, fields, replace
from typing import Any

from envlex.errors import InputError


@dataclass(frozen=True)
class EnvlexParts:
    """The switches of the envlex system (``[envlex]`` table)."""

    realize: bool = False
    learned_style: bool = True
    backoff: bool = False
    realign: bool = False
    sparse_ranker: bool = True
    # with the sparse ranker: choose by expected Jaccard under its softmax (model/choice.py)
    mbr: bool = True
    # the softmax's temperature for it: 1 is the distribution the ranker was fit as
    mbr_temperature: float = 1.0
    # for it: objects of one category count as the same object (the kettle on any burner)
    mbr_by_kind: bool = False
    # for it: only objects of a kind no description names count as one (which burner of
    # "the stove"; which book of "the book", the text says)
    mbr_open_kinds: bool = True
    # for it: candidates compared by what they change (a literal that holds already left out)
    mbr_changes: bool = False
    # for it: only the K candidates of highest score are choices (the others still count as
    # evidence); 0: every candidate is one
    mbr_hypotheses: int = 0
    # score taken off a back-off form per unit of missing relatedness (see BackoffEntries)
    backoff_penalty: float = 0.0
    # candidates that do what the clause's on/in words say (put X *in* Y: (In X Y)) first
    relation_first: bool = False
    # looser: candidates that change something about what the on/in words name come first
    relation_target: bool = False
    # a clause whose object is a kind of thing this home lacks ("grab the remote") is skipped
    skip_absent: bool = True
    # a verb whose training clauses never changed anything ("wait") is carried out as nothing
    idle_verbs: bool = True
    # candidates with more objects of a described kind than the text names ("take the book":
    # both books) last
    number_agreement: bool = True
    # candidates that do to another object what they do to a singularly described one last
    # ("wash the mug" with the entry of "wash the dishes": not the glass and the kettle too)
    singular_roles: bool = True
    # "the bag of chips" as one description when one object is named by both words
    compounds: bool = True
    # candidates that end holding a graspable object the text does not name last
    hold_described: bool = True
    # candidates that undo what the on/in words ask ("put the ice cream in the fridge":
    # take it out) last
    undone_last: bool = True
    # a form's burner states follow the pot: "turn on the stove" lights the burner the text
    # put the kettle on (semantics/burners.py)
    follow_burners: bool = True
    # candidates that switch an appliance the other way than "on" / "off" says last ("turn
    # off the stove": lighting a burner)
    particle_last: bool = False
    # a verb that names a place ("bin the chips", "microwave it"): the search looks there,
    # and forms putting the object there come first
    verb_objects: bool = True
    # an anaphor reads what the previous clause named as newer than what its plan touched
    # (the ``[model] mention_recency`` reading, for the envlex rows)
    anaphora_mentions: bool = True
    # an anaphor of a clause that switches something on or off ("turn it on") reads only
    # things with a knob or button (model/recency.py, switchable)
    anaphora_switches: bool = True
    # a verb the lexicon lacks is read as a known WordNet synonym of at least this score
    # ("nuke" as "microwave"; semantics/synonyms.py)
    synonyms: bool = False
    synonym_min: float = 0.7
    # β > 0: a new verb's candidates also score what the main ranker learned of its nearest
    # known WordNet relatives, β times (model/ranker.py, Reranker.relative_scores)
    relative_ranking: float = 0.0

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any] | None) -> EnvlexParts:
        """Read the ``[envlex]`` table; an unknown key, a switch that is not a boolean or a
        penalty that is not a number >= 0 is an error."""
        cfg = dict(cfg or {})
        names = sorted(f.name for f in fields(cls))
        unknown = sorted(set(cfg) - set(names))
        if unknown:
            raise InputError(
                f"[envlex]: unknown key(s) {', '.join(unknown)}; known: {', '.join(names)}"
            )
        penalty = _number(cfg.pop("backoff_penalty", 0.0), "backoff_penalty", 0.0, True)
        temp = _number(cfg.pop("mbr_temperature", 1.0), "mbr_temperature", 0.0, False)
        least = _number(cfg.pop("synonym_min", 0.7), "synonym_min", 0.0, False)
        beta = _number(cfg.pop("relative_ranking", 0.0), "relative_ranking", 0.0, True)
        k = cfg.pop("mbr_hypotheses", 0)
        if isinstance(k, bool) or not isinstance(k, int) or k < 0:
            raise InputError("[envlex] mbr_hypotheses must be a whole number >= 0")
        bad = sorted(k for k, v in cfg.items() if not isinstance(v, bool))
        if bad:
            raise InputError(f"[envlex] {', '.join(bad)} must be true or false")
        return cls(
            **cfg,
            backoff_penalty=penalty,
            mbr_temperature=temp,
            synonym_min=least,
            mbr_hypotheses=k,
            relative_ranking=beta,
        )


def _number(value: object, key: str, low: float, inclusive: bool) -> float:
    """``value`` as a float above ``low`` (or equal to it when ``inclusive``), else an error
    naming ``[envlex] key`` (a boolean or NaN is no number)."""
    x = float(value) if isinstance(value, int | float) and not isinstance(value, bool) else None
    if x is None or not (x >= low if inclusive else x > low):
        bound = f">= {low:g}" if inclusive else f"> {low:g}"
        raise InputError(f"[envlex] {key} must be a number {bound}, not {value!r}")
    return x


#: The envlex system and its ablations: system key -> the part it flips from the configured
#: parts (``None``: as configured).
ABLATIONS: Mapping[str, str | None] = {
    "envlex": None,
    "envlex-style": "learned_style",
    "envlex-backoff": "backoff",
    "envlex-realize": "realize",
    "envlex-realign": "realign",
    "envlex-ranker": "sparse_ranker",
    "envlex-mbr": "mbr",
    "envlex-open-kinds": "mbr_open_kinds",
    "envlex-absent": "skip_absent",
    "envlex-idle": "idle_verbs",
    "envlex-number": "number_agreement",
    "envlex-singular": "singular_roles",
    "envlex-compounds": "compounds",
    "envlex-hold": "hold_described",
    "envlex-undone": "undone_last",
    "envlex-burners": "follow_burners",
    "envlex-verb-objects": "verb_objects",
    "envlex-anaphora": "anaphora_mentions",
    "envlex-switches": "anaphora_switches",
    "envlex-synonyms": "synonyms",
}


def parts_for(key: str, base: EnvlexParts) -> EnvlexParts:
    """The parts of system ``key`` (one of :data:`ABLATIONS`): ``base`` with one part flipped."""
    if key not in ABLATIONS:
        raise InputError(f"unknown envlex system {key!r}; known: {', '.join(ABLATIONS)}")
    flip = ABLATIONS[key]
    return replace(base, **{flip: not getattr(base, flip)}) if flip else base


def ablation_label(key: str, base: EnvlexParts) -> str:
    """``envlex without learned style``, ``envlex with realization``, ... for a Table 3 row."""
    flip = ABLATIONS[key]
    if flip is None:
        return "envlex (this project)"
    names = {
        "learned_style": "learned plan style",
        "backoff": "verb back-off",
        "realize": "realization from demonstrations",
        "realign": "re-aligned training clauses",
        "sparse_ranker": "the sparse ranker (16 features only)",
        "mbr": "the expected-Jaccard choice",
        "mbr_open_kinds": "alike objects the text leaves open as one",
        "skip_absent": "skipping what the home lacks",
        "idle_verbs": "doing nothing for verbs never demonstrated with a change",
        "number_agreement": "number agreement",
        "singular_roles": "one object for a singular description",
        "compounds": "compound descriptions",
        "hold_described": "holding only what the text names",
        "undone_last": "undoing what the words ask last",
        "follow_burners": "burners that follow the pot",
        "verb_objects": "verbs that name a place",
        "anaphora_mentions": "anaphora by mention",
        "anaphora_switches": "anaphora of what switches",
        "synonyms": "reading a new verb as its synonym",
    }
    return f"envlex {'without' if getattr(base, flip) else 'with'} {names[flip]}"


def training_config(config: Mapping[str, Any], parts: EnvlexParts) -> dict[str, Any]:
    """The configuration the envlex model is trained with: ``[model] realign`` from the parts
    (left as it is when it already agrees, so the paper's model is shared when it can be).

    A model trained only for re-alignment (the configuration says otherwise) has no
    unseen-verb ranker: its hidden-verb lists would add about 45 s to a cold ``make eval``,
    beyond 10 minutes, for the few test clauses whose verb is new (they keep the CRF's
    order in that row)."""
    model = dict(config.get("model") or {})
    if bool(model.get("realign", False)) == parts.realign:
        return dict(config)
    return {**dict(config), "model": {**model, "realign": parts.realign, "ranker_unseen": False}}
