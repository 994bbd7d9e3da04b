"""Which burner a form lights: the one under the pot, not the one of the training clause.

A state atom names its state, and a stove's states name their burner by number:
``(state Stove StoveFire4)`` lights burner 4. A lexical entry keeps the state names of the
clause it was learned from, so every entry of "turn on the stove" lights the burner its
demonstrator happened to use, wherever the pot stands now; and an entry that puts the pot on
a burner and lights it, mapped to another burner, would light the old one.

:func:`follow_burners` rewrites a postcondition in an environment so that its burner states
follow the pot. The burners that matter are the ones the form puts something on, else the
ones holding something the text's actions so far have touched (``recent``; VEIL's homes keep
plates and bottles on cold burners, so merely holding something says little) that the form
does not take it off:

* a burner it lights that does not matter gives way to one that does and is not lit yet;
* a burner it turns off that is not lit gives way to one that is, those that matter first;
* walking up to a burner whose state moved (``Near Robot StoveFire_4``) moves with it;
* where the clause names a stove as a whole ("turn off the stove", not "the burner"), a
  form that turns one of its burners off and lights none of them turns off every one that
  burns: the stove is off when no burner burns, as conditions read it
  (:mod:`envlex.world.switches`).

Everything else is kept, so a form whose burners already fit (or a home without a stove, or
a text that has put nothing on one) is returned as it is.

The same rule applies to an entry before it is instantiated (:func:`instantiating`): the
entry of "turn off the stove" learned where burner 4 burned would otherwise ground, where
burner 1 burns, to a form that changes nothing, which instantiation discards; its burner
moves first, and its forms keep the entry they came from. An entry whose variables stand for
a burner (it put the pot on one) moves with its mapping, form by form, as above.
"""

from __future__ import annotations

from collections.abc import Callable, Collection, Iterable, Mapping
from dataclasses import dataclass, replace

from envlex.semantics.instantiate import InstantiationResult
from envlex.semantics.logical_form import LexicalEntry, LogicalForm, Postcondition, shared_literal
from envlex.world.environment import ROBOT, Atom, Environment, Literal
from envlex.world.instruction import Clause
from envlex.world.last import LastByIdentity
from envlex.world.switches import burners_of

_SUPPORTS = ("On", "In")


def _held(
    atoms: Iterable[Atom], burners: Mapping[str, object], by: Collection[str] | None = None
) -> set[str]:
    return {
        a.args[1]
        for a in atoms
        if a.pred in _SUPPORTS and a.args[1] in burners and (by is None or a.args[0] in by)
    }


def _pairs(old: Iterable[str], new: Iterable[str]) -> dict[str, str]:
    return dict(zip(sorted(old), new, strict=False))


def _with_post(
    entry: LexicalEntry, mapping: tuple[tuple[str, str], ...], post: Postcondition
) -> LogicalForm:
    """The form of ``entry`` under ``mapping`` whose postcondition is ``post`` (filled in,
    as instantiation fills the cached property of a form it grounded)."""
    form = LogicalForm(entry, mapping)
    form.__dict__["postcondition"] = post
    return form


@dataclass(frozen=True)
class StoveView:
    """What following the pot reads of an environment after actions that touched some
    objects, made once per clause: each burner with its state atom's arguments, the burners
    burning, and those holding something touched."""

    burners: Mapping[str, tuple[str, str]]
    #: a state atom's arguments (``("Stove", "StoveFire3")``) → its burner
    by_state: Mapping[tuple[str, ...], str]
    lit: frozenset[str]
    holding: frozenset[str]
    #: the stoves the clause names as a whole ("the stove"), whose burners turn off together
    whole: frozenset[str] = frozenset()

    @classmethod
    def of(
        cls, env: Environment, recent: Collection[str] = (), named: Collection[str] = ()
    ) -> StoveView:
        """The view of ``env`` after actions that touched ``recent``, for a clause whose
        descriptions name the objects ``named`` (argmax ρ)."""
        burners = burners_of(env)
        devices = {d for d, _ in burners.values()}
        return cls(
            burners,
            {args: b for b, args in burners.items()},
            frozenset(b for b, args in burners.items() if Atom("state", args) in env.atoms),
            frozenset(_held(env.atoms, burners, set(recent))) if burners else frozenset(),
            frozenset(o for o in named if o in devices),
        )

    def switched(self, post: Postcondition) -> set[tuple[bool, str]]:
        """``(lights, burner)`` for each of ``post``'s burner state literals."""
        return {
            (lit.positive, self.by_state[lit.atom.args])
            for lit in post
            if lit.atom.pred == "state" and lit.atom.args in self.by_state
        }

    def renaming(self, post: Postcondition) -> dict[str, str]:
        """The burners of ``post``'s state literals that :meth:`follow` moves, each to the
        burner it moves to (empty when ``post`` fits)."""
        switched = self.switched(post)
        if not switched:
            return {}
        placed = _held((lit.atom for lit in post if lit.positive), self.burners)
        emptied = _held((lit.atom for lit in post if not lit.positive), self.burners)
        wanted = placed or (self.holding - emptied)
        on = {b for positive, b in switched if positive}
        off = {b for positive, b in switched if not positive}
        out = _pairs(on - wanted, sorted(wanted - on - self.lit))
        lit_now = sorted(self.lit - off, key=lambda b: (b not in self.holding, b))
        out.update(_pairs(off - self.lit, lit_now))
        return out

    def follow(self, post: Postcondition) -> Postcondition:
        """``post`` with its burner states (and walks to those burners) moved to the burners
        that matter (module docstring); ``post`` itself when nothing moves."""
        moved = self.renaming(post)
        if not moved:
            return self._all_off(post)
        out: set[Literal] = set()
        for lit in post:
            a = lit.atom
            b = self.by_state.get(a.args) if a.pred == "state" else None
            if b in moved:
                out.add(shared_literal("state", self.burners[moved[b]], lit.positive))
            elif a.pred == "Near" and a.args[0] == ROBOT and a.args[1] in moved:
                out.add(shared_literal("Near", (ROBOT, moved[a.args[1]]), lit.positive))
            else:
                out.add(lit)
        return self._all_off(frozenset(out))

    def _all_off(self, post: Postcondition) -> Postcondition:
        """``post`` turning off every burning burner of a stove :attr:`whole` names, when it
        turns one of them off and lights none; ``post`` itself otherwise."""
        if not self.whole:
            return post
        stoves = {(lights, self.burners[b][0]) for lights, b in self.switched(post)}
        off = {d for lights, d in stoves if not lights and (True, d) not in stoves} & self.whole
        rest = {
            shared_literal("state", self.burners[b], False)
            for b in self.lit
            if self.burners[b][0] in off
        }
        return post if rest <= post else post | rest

    def form(self, form: LogicalForm) -> LogicalForm:
        """``form`` with the postcondition of :meth:`follow`: the same form when nothing
        moves; a lexicon form keeps its entry and mapping (what it was learned from and how
        it is mapped), a search form (unanchored) becomes the search's form of the new one."""
        post = form.postcondition
        new = self.follow(post)
        if new is post:
            return form
        if not form.entry.anchoring:  # the search's (and test-time) forms: a function of post
            return LogicalForm.from_postcondition(form.entry.verb, new, source=form.entry.source)
        return _with_post(form.entry, form.mapping, new)

    def entry(self, entry: LexicalEntry) -> LexicalEntry:
        """``entry`` with the state names of its burners moved as :meth:`follow` moves a
        postcondition's, when no variable of it stands for a burner (then ``entry`` itself)."""
        if not self.burners or any(o in self.burners for _, o in entry.anchoring):
            return entry
        args_of = {s: (d, s) for d, s in self.burners.values()}  # a state name → its args
        # the body's burner literals over the burners' own device, as a postcondition would say
        ground = frozenset(
            shared_literal("state", args_of[lit.atom.args[1]], lit.positive)
            for lit in entry.body
            if lit.atom.pred == "state" and lit.atom.args[1] in args_of
        )
        moved = self.renaming(ground) if ground else {}
        if not moved:
            return entry
        names = {self.burners[b][1]: self.burners[n][1] for b, n in moved.items()}
        body = frozenset(
            shared_literal("state", (lit.atom.args[0], names[lit.atom.args[1]]), lit.positive)
            if lit.atom.pred == "state" and lit.atom.args[1] in names
            else lit
            for lit in entry.body
        )
        return replace(entry, body=body)


def burner_renaming(
    post: Postcondition, env: Environment, recent: Collection[str] = ()
) -> dict[str, str]:
    """:meth:`StoveView.renaming` in ``env`` after actions that touched ``recent``."""
    return StoveView.of(env, recent).renaming(post)


def follow_burners(
    post: Postcondition, env: Environment, recent: Collection[str] = ()
) -> Postcondition:
    """:meth:`StoveView.follow` in ``env`` after actions that touched ``recent``."""
    return StoveView.of(env, recent).follow(post)


def form_following_burners(
    form: LogicalForm, env: Environment, recent: Collection[str] = ()
) -> LogicalForm:
    """:meth:`StoveView.form` in ``env`` after actions that touched ``recent``."""
    return StoveView.of(env, recent).form(form)


def entry_following_burners(
    entry: LexicalEntry, env: Environment, recent: Collection[str] = ()
) -> LexicalEntry:
    """:meth:`StoveView.entry` in ``env`` after actions that touched ``recent``."""
    return StoveView.of(env, recent).entry(entry)


#: :func:`envlex.semantics.instantiate.instantiate`'s signature.
Instantiate = Callable[..., InstantiationResult]


def instantiating(instantiate: Instantiate, recent: Collection[str] = ()) -> Instantiate:
    """``instantiate`` (:func:`envlex.semantics.instantiate.instantiate`'s signature) of the
    entry :meth:`StoveView.entry` gives, its forms given back the entry they came from (with
    their postconditions); the view is made once per environment."""
    views: LastByIdentity[StoveView] = LastByIdentity()

    def run(
        entry: LexicalEntry, clause: Clause, env: Environment, *args: object, **kw: object
    ) -> InstantiationResult:
        moved = views.get((env,), lambda: StoveView.of(env, recent)).entry(entry)
        res = instantiate(moved, clause, env, *args, **kw)
        if moved is entry:
            return res
        back = [_with_post(entry, f.mapping, f.postcondition) for f in res.forms]
        return replace(res, forms=back)

    return run
