"""The household domain compiled once into plain data the simulator executes.

The ``pddl`` package parses ``domains/household.pddl``; :func:`compile_domain` translates its
formulas into tuples of strings (see the comment above :func:`_tr_term`), and the result is
kept as JSON in the domain cache (``[cache] domain``), keyed by the file's text, the ``pddl``
version and :data:`FORMAT`. JSON is data: a damaged or foreign cache file cannot run code, and
anything that does not check out is compiled again and replaced.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pddl
from pddl.logic.base import And, ExistsCondition, ForallCondition, Imply, Not, Or
from pddl.logic.effects import Forall, When
from pddl.logic.predicates import EqualTo, Predicate
from pddl.logic.terms import Variable

from envlex.files import write_atomic

#: Bump when the compiled form changes, so caches of the old form are rebuilt.
FORMAT = 1


@dataclass(frozen=True)
class Schema:
    """One action schema: parameters ``((?name, type), ...)``, precondition conjuncts as
    ``(readable text, condition)`` pairs, and the effect."""

    params: tuple[tuple[str, str], ...]
    pre: tuple[tuple[str, tuple], ...]
    eff: tuple


@dataclass(frozen=True)
class CompiledDomain:
    """Types, constants, fluent predicates and schemas of a domain, as plain data."""

    parents: Mapping[str, str | None]
    constants: tuple[tuple[str, str], ...]
    fluents: frozenset[str]
    schemas: Mapping[str, Schema]

    def to_json(self) -> dict[str, Any]:
        return {
            "format": FORMAT,
            "parents": dict(self.parents),
            "constants": [list(c) for c in self.constants],
            "fluents": sorted(self.fluents),
            "schemas": {
                n: {
                    "params": [list(p) for p in s.params],
                    "pre": [list(x) for x in s.pre],
                    "eff": s.eff,
                }
                for n, s in self.schemas.items()
            },
        }

    @classmethod
    def from_json(cls, data: Any) -> CompiledDomain:
        """Rebuild from :meth:`to_json`; ``ValueError`` when anything is out of shape."""
        if not isinstance(data, dict) or data.get("format") != FORMAT:
            raise ValueError("not a compiled domain of this envlex")
        parents = data["parents"]
        if not isinstance(parents, dict) or not all(
            isinstance(k, str) and (v is None or isinstance(v, str)) for k, v in parents.items()
        ):
            raise ValueError("bad types")
        schemas = {}
        for name, s in data["schemas"].items():
            params = tuple((str(v), str(t)) for v, t in s["params"])
            pre = tuple((str(text), _tuples(c)) for text, c in s["pre"])
            schemas[str(name)] = Schema(params, pre, _tuples(s["eff"]))
        constants = tuple((str(n), str(t)) for n, t in data["constants"])
        return cls(dict(parents), constants, frozenset(map(str, data["fluents"])), schemas)


def _tuples(x: Any) -> Any:
    # JSON has lists where the compiled form has tuples; strings, booleans and None stay.
    if isinstance(x, list):
        return tuple(_tuples(v) for v in x)
    if x is None or isinstance(x, str | bool):
        return x
    raise ValueError(f"unexpected value in a compiled domain: {x!r}")


def compile_domain(domain: Any) -> CompiledDomain:
    """Translate a ``pddl`` package domain into a :class:`CompiledDomain`."""
    fluents = frozenset(_effect_predicates(domain))
    schemas = {}
    for a in domain.actions:
        params = tuple(
            ("?" + str(p.name), str(next(iter(p.type_tags))) if p.type_tags else "object")
            for p in a.parameters
        )
        pre = tuple(
            (" ".join(str(c).split()), _tr_cond(c, fluents)) for c in _conjuncts(a.precondition)
        )
        schemas[str(a.name)] = Schema(params, pre, _tr_eff(a.effect, fluents))
    parents = {str(k): (str(v) if v else None) for k, v in domain.types.items()}
    constants = tuple(sorted((str(c.name), str(c.type_tag)) for c in domain.constants))
    return CompiledDomain(parents, constants, fluents, schemas)


def load_domain(path: Path, cache_dir: str | Path | None = None) -> CompiledDomain:
    """The compiled domain of ``path``, from the JSON cache in ``cache_dir`` when it is there
    and checks out, else parsed, compiled and stored (a read-only cache only costs the parse)."""
    if cache_dir is None:
        return compile_domain(pddl.parse_domain(str(path)))
    from envlex.versions import installed_version

    text = path.read_text(encoding="utf-8")
    key = f"{FORMAT}\0{installed_version('pddl')}\0{text}"
    key = hashlib.sha256(key.encode()).hexdigest()[:20]
    cached = Path(cache_dir, f"{path.stem}-{key}.json")
    try:
        return CompiledDomain.from_json(json.loads(cached.read_text(encoding="utf-8")))
    except (OSError, ValueError, KeyError, TypeError, AttributeError, RecursionError):
        pass
    compiled = compile_domain(pddl.parse_domain(str(path)))
    try:
        write_atomic(cached, json.dumps(compiled.to_json()))
    except OSError:
        pass
    return compiled


# --------------------------------------------------------------------------- translation


def _conjuncts(f: Any) -> list[Any]:
    if f is None:
        return []
    return list(f.operands) if isinstance(f, And) else [f]


def _effect_predicates(domain: Any) -> Iterable[str]:
    def walk(e: Any) -> Iterable[str]:
        if isinstance(e, Predicate):
            yield str(e.name)
        elif isinstance(e, Not):
            yield from walk(e.argument)
        elif isinstance(e, When | Forall):
            yield from walk(e.effect)
        else:
            for o in _operands(e):
                yield from walk(o)

    for a in domain.actions:
        yield from walk(a.effect)


def _operands(f: Any) -> Sequence[Any]:
    return f.operands if isinstance(f, And | Or) else ()


# The pddl package's formulas are translated into plain tuples:
#   conditions ("P", pred, terms, static) ("=", t1, t2) ("not", c) ("and", cs) ("or", cs)
#              ("all"|"any", vars, c);  effects ("lit", positive, pred, terms)
#   ("when", c, e) ("forall", vars, e, plan) ("and", es);  terms "?x" or a constant;
# vars ((name, type), ...). A forall's plan lists, per quantified variable, the static
# conjuncts of its condition that become decidable once that variable is bound, so the
# expansion is a pruned backtracking search rather than a full product.


def _tr_term(t: Any) -> str:
    return "?" + str(t.name) if isinstance(t, Variable) else str(t.name)


def _tr_vars(variables: Iterable[Variable]) -> tuple[tuple[str, str], ...]:
    vs = sorted(variables, key=lambda v: str(v.name))
    return tuple(
        ("?" + str(v.name), str(next(iter(v.type_tags))) if v.type_tags else "object") for v in vs
    )


def _tr_cond(f: Any, fluents: frozenset[str]) -> tuple:
    if f is None:
        return ("and", ())
    if isinstance(f, Predicate):
        name = str(f.name)
        terms = tuple(_tr_term(t) for t in f.terms)
        return ("P", name, terms, name not in fluents)
    if isinstance(f, EqualTo):
        return ("=", _tr_term(f.left), _tr_term(f.right))
    if isinstance(f, Not):
        return ("not", _tr_cond(f.argument, fluents))
    if isinstance(f, And):
        return ("and", tuple(_tr_cond(o, fluents) for o in f.operands))
    if isinstance(f, Or):
        return ("or", tuple(_tr_cond(o, fluents) for o in f.operands))
    if isinstance(f, Imply):
        return ("or", (("not", _tr_cond(f.operands[0], fluents)), _tr_cond(f.operands[1], fluents)))
    if isinstance(f, ForallCondition | ExistsCondition):
        kind = "all" if isinstance(f, ForallCondition) else "any"
        return (kind, _tr_vars(f.variables), _tr_cond(f.condition, fluents))
    raise ValueError(f"unsupported condition {f!r}")


def _tr_eff(e: Any, fluents: frozenset[str]) -> tuple:
    if e is None:
        return ("and", ())
    if isinstance(e, Predicate):
        return ("lit", True, str(e.name), tuple(_tr_term(t) for t in e.terms))
    if isinstance(e, Not):
        p = e.argument
        return ("lit", False, str(p.name), tuple(_tr_term(t) for t in p.terms))
    if isinstance(e, When):
        return ("when", _tr_cond(e.condition, fluents), _tr_eff(e.effect, fluents))
    if isinstance(e, Forall):
        vs = _tr_vars(e.variables)
        return ("forall", vs, _tr_eff(e.effect, fluents), _plan(vs, _tr_eff(e.effect, fluents)))
    if isinstance(e, And):
        return ("and", tuple(_tr_eff(o, fluents) for o in e.operands))
    raise ValueError(f"unsupported effect {e!r}")


def _free(c: tuple) -> set[str]:
    if c[0] == "P":
        return {t for t in c[2] if t.startswith("?")}
    if c[0] == "=":
        return {t for t in c[1:] if t.startswith("?")}
    if c[0] == "not":
        return _free(c[1])
    if c[0] in ("and", "or"):
        return set().union(*(_free(x) for x in c[1]))
    return _free(c[2]) - {v for v, _ in c[1]}


def _static(c: tuple) -> bool:
    if c[0] == "P":
        return c[3]
    if c[0] == "=":
        return True
    if c[0] == "not":
        return _static(c[1])
    return False


def _plan(vs: tuple[tuple[str, str], ...], body: tuple) -> tuple[tuple[tuple, ...], ...]:
    """Static conjuncts of a forall-when decidable after binding ``vs[:i+1]``, per ``i``."""
    plan: list[list[tuple]] = [[] for _ in vs]
    if body[0] != "when":
        return tuple(tuple(p) for p in plan)
    cond = body[1]
    conj = cond[1] if cond[0] == "and" else (cond,)
    names = [v for v, _ in vs]
    for c in conj:
        free = _free(c) & set(names)
        if free and _static(c):
            plan[max(names.index(v) for v in free)].append(c)
    return tuple(tuple(p) for p in plan)
