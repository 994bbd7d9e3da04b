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
* walking up to a burner whose state moved (``Near Robot StoveFire_4``) moves with it.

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
from dataclasses import replace

from envlex.semantics.instantiate import InstantiationResult
from envlex.semantics.logical_form import LexicalEntry, LogicalForm, Postcondition, shared_literal
from envlex.world.environment import ROBOT, Atom, Environment, Literal
from envlex.world.instruction import Clause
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


def _by_state(burners: Mapping[str, tuple[str, str]]) -> dict[tuple[str, ...], str]:
    """:func:`~envlex.world.switches.burners_of`'s map turned round: a state atom's
    arguments (``("Stove", "StoveFire3")``) → its burner."""
    return {args: b for b, args in burners.items()}


def _pairs(old: Iterable[str], new: Iterable[str]) -> dict[str, str]:
    return dict(zip(sorted(old), new, strict=False))


def burner_renaming(
    post: Postcondition, env: Environment, recent: Collection[str] = ()
) -> dict[str, str]:
    """The burners of ``post``'s state literals that :func:`follow_burners` moves, each to
    the burner it moves to (empty when ``post`` fits)."""
    burners = burners_of(env)
    if not burners:
        return {}
    lit_env = {b for b, args in burners.items() if Atom("state", args) in env.atoms}
    by_state = _by_state(burners)
    switched = {
        (lit.positive, by_state[lit.atom.args])
        for lit in post
        if lit.atom.pred == "state" and lit.atom.args in by_state
    }
    if not switched:
        return {}
    placed = _held((lit.atom for lit in post if lit.positive), burners)
    emptied = _held((lit.atom for lit in post if not lit.positive), burners)
    holding = _held(env.atoms, burners, set(recent))
    wanted = placed or (holding - emptied)
    on = {b for positive, b in switched if positive}
    off = {b for positive, b in switched if not positive}
    out = _pairs(on - wanted, sorted(wanted - on - lit_env))
    lit_now = sorted(lit_env - off, key=lambda b: (b not in holding, b))
    out.update(_pairs(off - lit_env, lit_now))
    return out


def follow_burners(
    post: Postcondition, env: Environment, recent: Collection[str] = ()
) -> Postcondition:
    """``post`` with its burner states (and walks to those burners) moved to the burners that
    matter in ``env`` after actions that touched ``recent`` (module docstring); ``post``
    itself when nothing moves."""
    moved = burner_renaming(post, env, recent)
    if not moved:
        return post
    burners = burners_of(env)
    by_state = _by_state(burners)
    out: set[Literal] = set()
    for lit in post:
        a = lit.atom
        b = by_state.get(a.args) if a.pred == "state" else None
        if b in moved:
            out.add(shared_literal("state", burners[moved[b]], lit.positive))
            continue
        if a.pred == "Near" and a.args[0] == ROBOT and a.args[1] in moved:
            out.add(shared_literal("Near", (ROBOT, moved[a.args[1]]), lit.positive))
            continue
        out.add(lit)
    return frozenset(out)


def form_following_burners(
    form: LogicalForm, env: Environment, recent: Collection[str] = ()
) -> LogicalForm:
    """``form`` with the postcondition of :func:`follow_burners`: the same form when nothing
    moves; a lexicon form keeps its entry and mapping (what it was learned from and how it
    is mapped), a search form (unanchored) becomes the search's form of the new one."""
    post = form.postcondition
    new = follow_burners(post, env, recent)
    if new is post:
        return form
    if not form.entry.anchoring:  # the search's (and test-time) forms: a function of post
        return LogicalForm.from_postcondition(form.entry.verb, new, source=form.entry.source)
    moved = LogicalForm(form.entry, form.mapping)
    moved.__dict__["postcondition"] = new  # the cached property, as instantiation fills it
    return moved


def entry_following_burners(
    entry: LexicalEntry, env: Environment, recent: Collection[str] = ()
) -> LexicalEntry:
    """``entry`` with the state names of its burners moved as :func:`follow_burners` moves a
    postcondition's, when no variable of it stands for a burner (then ``entry`` itself)."""
    burners = burners_of(env)
    if not burners or any(o in burners for _, o in entry.anchoring):
        return entry
    args_of = {s: (d, s) for d, s in burners.values()}  # a state name → its atom's arguments
    # the body's burner literals over the burners' own device, as a postcondition would say
    ground = frozenset(
        shared_literal("state", args_of[lit.atom.args[1]], lit.positive)
        for lit in entry.body
        if lit.atom.pred == "state" and lit.atom.args[1] in args_of
    )
    moved = burner_renaming(ground, env, recent) if ground else {}
    if not moved:
        return entry
    names = {burners[b][1]: burners[n][1] for b, n in moved.items()}
    body = frozenset(
        shared_literal("state", (lit.atom.args[0], names[lit.atom.args[1]]), lit.positive)
        if lit.atom.pred == "state" and lit.atom.args[1] in names
        else lit
        for lit in entry.body
    )
    return replace(entry, body=body)


#: :func:`envlex.semantics.instantiate.instantiate`'s signature.
Instantiate = Callable[..., InstantiationResult]


def instantiating(instantiate: Instantiate, recent: Collection[str] = ()) -> Instantiate:
    """``instantiate`` (:func:`envlex.semantics.instantiate.instantiate`'s signature) of the
    entry :func:`entry_following_burners` gives, its forms given back the entry they came
    from (with their postconditions)."""

    def run(
        entry: LexicalEntry, clause: Clause, env: Environment, *args: object, **kw: object
    ) -> InstantiationResult:
        moved = entry_following_burners(entry, env, recent)
        res = instantiate(moved, clause, env, *args, **kw)
        if moved is entry:
            return res
        forms = []
        for f in res.forms:
            back = LogicalForm(entry, f.mapping)
            back.__dict__["postcondition"] = f.postcondition
            forms.append(back)
        return replace(res, forms=forms)

    return run

