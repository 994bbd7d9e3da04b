"""``python -m envlex.ubl.speed``: why UBL has its own λ-terms rather than ``nltk.sem.logic``.

Times the operations the chart repeats most (β-reducing a two-argument function, a
higher-order application, hashing and comparing the result) with envlex.ubl.terms and with
nltk.sem.logic, and nltk.ccg's forward application on categories alone. Besides speed,
nltk's conjunctions are binary trees, so ``A & B`` and ``B & A`` are different expressions,
while a postcondition is a set.
"""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable, Sequence
from typing import cast


def _time(fn: Callable[[], object], n: int) -> float:
    start = time.perf_counter()
    for _ in range(n):
        fn()
    return (time.perf_counter() - start) / n * 1e6


def measure(n: int = 5000) -> dict[str, float]:
    """Microseconds per operation."""
    from envlex.language.lexical import import_nltk

    import_nltk()
    from nltk.ccg import combinator as cb
    from nltk.ccg.api import Direction, FunctionalCategory, PrimitiveCategory
    from nltk.sem.logic import ApplicationExpression, Expression

    from envlex.ubl.terms import ENTITY, Ent, Lam, Lit, Term, apply

    read = Expression.fromstring
    nf = read(r"\x y.(On(x,y) & Near(Robot,y) & -Grasping(Robot,x))")
    na, nb = read("kettle"), read("sink")
    ng, nh = read(r"\P x.(P(x) & Near(Robot,x))"), read(r"\y.On(kettle,y)")
    r1 = ApplicationExpression(ApplicationExpression(nf, na), nb).simplify()
    r2 = ApplicationExpression(ng, nh).simplify()

    lits: set[Lit] = {
        (True, "On", (0, 1)),
        (True, "Near", ("Robot", 1)),
        (False, "Grasping", ("Robot", 0)),
    }
    f = Lam((ENTITY, ENTITY), frozenset(lits))
    a, b = Ent("Kettle"), Ent("Sink")
    g = Lam((1, ENTITY), frozenset({(True, "Near", ("Robot", 1))}), frozenset({(0, (1,))}))
    h = Lam((ENTITY,), frozenset({(True, "On", ("Kettle", 0))}))
    fa = apply(f, a)
    assert fa is not None
    o1, o2 = apply(fa, b), apply(g, h)

    s, np_ = PrimitiveCategory("S"), PrimitiveCategory("NP")
    fw = Direction("/", [])
    cat = FunctionalCategory(FunctionalCategory(s, np_, fw), np_, fw)
    return {
        "envlex apply, 2 arguments": _time(lambda: apply(cast(Term, apply(f, a)), b), n),
        "nltk apply + simplify, 2 arguments": _time(
            lambda: ApplicationExpression(ApplicationExpression(nf, na), nb).simplify(), n
        ),
        "envlex higher-order apply": _time(lambda: apply(g, h), n),
        "nltk higher-order apply + simplify": _time(
            lambda: ApplicationExpression(ng, nh).simplify(), n
        ),
        "envlex hash + equality": _time(lambda: (hash(o1), o1 == o2), n),
        "nltk hash + equality": _time(lambda: (hash(r1), r1 == r2), n),
        "nltk.ccg forward application (categories only)": _time(
            lambda: list(cb.ForwardApplication.combine(cat, np_)), n
        ),
    }


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m envlex.ubl.speed", description=__doc__)
    ap.add_argument("-n", type=int, default=5000, help="repetitions per operation")
    args = ap.parse_args(argv)
    for name, us in measure(args.n).items():
        print(f"{us:8.2f} µs  {name}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
