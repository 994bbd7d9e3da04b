"""Which optional indicator families each of the sparse ranker's two rankers weighs.

Every optional family (:data:`~envlex.model.indicators.OPTIONAL_FAMILIES`) has a ``[model]``
switch per ranker: ``ranker_<key>`` for the main ranker and ``ranker_<unseen key>`` for the
unseen-verb one (:data:`SWITCHES`). A family without a switch for a ranker is never weighed by
it: the verb × role family ``vr`` and the asked-for family ``rq`` name the verb or need its
lexicon entries, so only the main ranker has them; the verb-class family ``lx`` is the
unseen-verb ranker's only. The model's ``meta["ranker"]`` records each switch under its key
(``roles``, ``unseen_roles``, ...), which :func:`Families.from_switches` reads back.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

from envlex.model.indicators import FAMILIES, OPTIONAL_FAMILIES

if TYPE_CHECKING:  # model.train imports the ranker's training, which imports this module
    from envlex.model.train import TrainConfig

#: family → (its main ranker's switch, its unseen-verb ranker's switch); ``None``: that
#: ranker never weighs it. ``wp`` has one switch for both.
SWITCHES: Mapping[str, tuple[str | None, str | None]] = {
    "rg": ("roles", "unseen_roles"),
    "ws": ("words", "unseen_words"),
    "wp": ("word_predicates", "word_predicates"),
    "lx": (None, "unseen_classes"),
    "rw": ("relations", "unseen_relations"),
    "vr": ("verb_roles", None),
    "pt": ("particles", "unseen_particles"),
    "nm": ("names", "unseen_names"),
    "rq": ("asks", None),
    "dk": ("kinds", "unseen_kinds"),
}

#: The optional families in the order of :data:`~envlex.model.indicators.FAMILIES`.
ORDER: tuple[str, ...] = tuple(f for f in FAMILIES if f in OPTIONAL_FAMILIES)

#: A switch a model file may lack (written before the switch existed) and that was on then.
_ON_WHEN_MISSING: frozenset[str] = frozenset({"unseen_roles"})


def dropped(keep: frozenset[str]) -> tuple[str, ...]:
    """The optional families a ranker weighing ``keep`` is fit without, in family order."""
    return tuple(f for f in ORDER if f not in keep)


@dataclass(frozen=True)
class Families:
    """The optional families the main ranker (``main``) and the unseen-verb ranker
    (``unseen``) weigh."""

    main: frozenset[str]
    unseen: frozenset[str]

    @classmethod
    def from_switches(cls, on: Mapping[str, Any]) -> Families:
        """The families whose switch ``on`` (a trained ranker's ``meta``, say) holds as true
        (a missing switch is off, but see :data:`_ON_WHEN_MISSING`)."""

        def keep(side: int) -> frozenset[str]:
            out = set()
            for family, keys in SWITCHES.items():
                key = keys[side]
                if key is not None and bool(on.get(key, key in _ON_WHEN_MISSING)):
                    out.add(family)
            return frozenset(out)

        return cls(keep(0), keep(1))

    @classmethod
    def from_config(cls, tcfg: TrainConfig) -> Families:
        """From a :class:`~envlex.model.train.TrainConfig`'s ``ranker_*`` switches."""
        keys = {k for pair in SWITCHES.values() for k in pair if k is not None}
        return cls.from_switches({k: getattr(tcfg, f"ranker_{k}") for k in keys})

    def dropped(self, unseen: bool = False) -> tuple[str, ...]:
        """The families the main (or, with ``unseen``, the unseen-verb) ranker is fit without."""
        return dropped(self.unseen if unseen else self.main)

    def meta(self, unseen: bool = True) -> dict[str, bool]:
        """Each switch by its key, as a model's ranker meta records it (the unseen-verb
        ranker's only with ``unseen``)."""
        out: dict[str, bool] = {}
        for family, (main_key, unseen_key) in SWITCHES.items():
            if main_key is not None:
                out[main_key] = family in self.main
            if unseen and unseen_key is not None and unseen_key != main_key:
                out[unseen_key] = family in self.unseen
        return out


#: What the two rankers weigh when nothing says otherwise (``ranker_train.train_ranker``'s default):
#: the role and word × state families, in the unseen-verb ranker only.
DEFAULT_FAMILIES = Families(frozenset(), frozenset({"rg", "ws"}))
