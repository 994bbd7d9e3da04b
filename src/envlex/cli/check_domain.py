"""``envlex check-domain``: replay every recorded VEIL-500 action in the simulator.

Each recorded action is applied to its recorded environment and the simulated next
environment is compared with the recorded one over the fluents state/Near/Grasping/On/In.
"""

from __future__ import annotations

import argparse
import json
import sys
from collections import Counter
from dataclasses import dataclass, field

from envlex.world.environment import Atom
from envlex.world.simulator import Simulator, default_simulator
from envlex.world.veil import Corpus, load_corpus

#: Mismatches shown on stderr per action name.
SHOWN_PER_ACTION = 3


@dataclass
class DomainCheck:
    """Counts of replayed and matched transitions, overall and per action name."""

    transitions: int = 0
    matched: int = 0
    by_action: dict[str, list[int]] = field(default_factory=dict)
    mismatches: list[str] = field(default_factory=list)

    def as_json(self) -> dict:
        return {
            "transitions": self.transitions,
            "matched": self.matched,
            "by_action": {
                k: {"transitions": v[0], "matched": v[1]} for k, v in sorted(self.by_action.items())
            },
        }


def _fmt(atoms: frozenset[Atom]) -> str:
    return " ".join(sorted(map(str, atoms))) or "-"


def check_domain(
    corpus: Corpus,
    ids: list[int] | None = None,
    sim: Simulator | None = None,
    progress: bool = False,
) -> DomainCheck:
    """Replay the recorded transitions of ``ids`` (default: all examples)."""
    sim = sim or default_simulator()
    out = DomainCheck()
    shown: Counter[str] = Counter()
    ids = list(corpus.all_ids if ids is None else ids)
    it = ids
    if progress:
        from tqdm import tqdm

        it = tqdm(ids, desc="check-domain", unit="example", file=sys.stderr)
    for eid in it:
        ex = corpus[eid]
        for i, (before, action, after) in enumerate(ex.demo.transitions()):
            r = sim.step(before, action)
            counts = out.by_action.setdefault(action.name, [0, 0])
            counts[0] += 1
            out.transitions += 1
            if r.env.atoms == after.atoms:
                counts[1] += 1
                out.matched += 1
            elif shown[action.name] < SHOWN_PER_ACTION:
                shown[action.name] += 1
                note = "" if r.applicable else f" [inapplicable: {r.reason}]"
                out.mismatches.append(
                    f"example {eid} step {i}: {action}{note}\n"
                    f"    expected only:  {_fmt(after.atoms - r.env.atoms)}\n"
                    f"    simulated only: {_fmt(r.env.atoms - after.atoms)}"
                )
    return out


def register(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "check-domain",
        help="replay the recorded VEIL-500 actions in the simulator and count matches",
        description="Apply every recorded action of the corpus to its recorded environment "
        "with the household domain and compare the simulated next environment with the "
        "recorded one (fluents state/Near/Grasping/On/In). The first mismatches per action "
        "go to stderr with both atom diffs.",
    )
    p.add_argument("--json", action="store_true", help="print one JSON object on stdout")
    p.add_argument("--corpus", metavar="DIR", help="VEIL-500 directory (default: lookup)")
    p.add_argument("--examples", type=int, metavar="N", help="only the first N examples")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    corpus = load_corpus(args.corpus)
    ids = list(corpus.all_ids)
    if args.examples is not None:
        ids = ids[: max(0, args.examples)]
    res = check_domain(corpus, ids, progress=not args.quiet and sys.stderr.isatty())
    for m in res.mismatches:
        print(m, file=sys.stderr)
    if args.json:
        print(json.dumps(res.as_json(), sort_keys=True))
    else:
        share = res.matched / res.transitions if res.transitions else 0.0
        print(f"matched {res.matched} / {res.transitions} transitions ({share:.2%})")
        for name, (n, m) in sorted(res.by_action.items()):
            print(f"  {name:8s} {m:5d} / {n:5d}")
    return 0
