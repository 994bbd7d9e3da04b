"""``envlex realize-eval``: plan style and realization from demonstrations on a dev split.

Every variant carries out each dev clause's *demonstrated* postcondition (an oracle for the
model's choice), clause by clause from the environment the previous clauses left, so the
figures measure only how postconditions become actions:

* ``planned+rules``: planned, shaped by the rules ``interleave_moves`` + ``open_containers``;
* ``planned+style``: planned, shaped by the style learned from the fit texts' demonstrations;
* ``realized+rules`` / ``realized+style``: realized from the demonstration of the fit entry
  that generalizes the postcondition, the rest planned with the rules' / the style's solver.

The split is :func:`envlex.model.dev.dev_split` of the training ids (fit, dev, tune) with the
configuration's seed: the lexicon, its demonstrations and the style come from the fit texts,
the scores from the dev texts. No test text is read.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Sequence
from dataclasses import replace
from typing import Any

from tqdm import tqdm

from envlex.evaluation.metrics import TextScore, end, ied, summarize
from envlex.evaluation.oracle_realized import OracleSystem
from envlex.model.dev import dev_split
from envlex.planning.planners import make_planner
from envlex.planning.shaping import LEARNED_STYLE
from envlex.planning.solve import GoalSolver, PlanningConfig
from envlex.planning.style import Style, learn_style
from envlex.protocols import Simulator, TextCorpus
from envlex.semantics.demonstrations import BodyIndex, clause_segments, demonstration_index
from envlex.semantics.lexicon import induce_lexicon, training_instances
from envlex.world.action import Action
from envlex.world.instruction import TextInput
from envlex.world.veil import Example

VARIANTS: tuple[str, ...] = ("planned+rules", "planned+style", "realized+rules", "realized+style")


def fit_style(corpus: TextCorpus, seed: int) -> Style:
    """The style learned from the fit texts of the dev split."""
    fit, _, _ = dev_split(corpus.train_ids, seed)
    return learn_style(clause_segments(corpus.examples(fit)))


def segments_ceiling(examples: Sequence[Example]) -> dict[str, float]:
    """IED (×100) of each text's own aligned segments replayed in order, and how many of its
    demonstrated actions lie in an aligned segment: what clause-level realization can reach."""
    if not examples:
        return {"ied": 0.0, "segment_actions_per_text": 0.0}
    total, inside = 0.0, 0
    for ex in examples:
        acts = [a for i in range(len(ex.clauses)) for a in ex.segment(i)[1]]
        total += ied(acts, ex.demo.actions)
        covered = {j for c in ex.clauses if c.aligned for j in range(c.start, c.end + 1)}
        inside += len(covered & set(range(len(ex.demo.actions))))
    n = len(examples)
    return {"ied": round(100 * total / n, 2), "segment_actions_per_text": round(inside / n, 2)}


def run_variant(
    system: OracleSystem, examples: Sequence[Example], simulator: Simulator, progress: bool
) -> dict[str, Any]:
    """IED/END (×100) of one system over ``examples``, with per-text scores and action counts."""
    scores, n_actions = [], 0
    per_clause: dict[str, list[tuple[float, int, int]]] = {}
    start = time.perf_counter()
    bar = tqdm(examples, desc=system.name, file=sys.stderr, leave=False, disable=not progress)
    for ex in bar:
        pred = system.predict(TextInput(ex.id, ex.text, (), ex.demo.initial))
        for i, tr in enumerate(pred.trace):
            if tr.postcondition:  # the clause's plan against its own demonstrated segment
                seg = ex.segment(i)[1]
                plan = [Action.parse(a) for a in tr.plan]
                row = (ied(plan, seg), len(plan), len(seg))
                per_clause.setdefault(str(tr.extra.get("how", "")), []).append(row)
        final = simulator.run(ex.demo.initial, pred.actions).env
        scores.append(
            TextScore(
                ex.id,
                ied(pred.actions, ex.demo.actions),
                end(ex.demo.initial, final, ex.demo.final),
            )
        )
        n_actions += len(pred.actions)
    s = summarize(scores)
    return {
        "ied": round(s.ied, 2),
        "end": round(s.end, 2),
        "texts": s.texts,
        "actions_per_text": round(n_actions / max(1, s.texts), 2),
        "clauses": dict(sorted(system.hows.items())),
        "per_clause": {
            how: {
                "clauses": len(rows),
                "ied": round(100 * sum(r[0] for r in rows) / len(rows), 2),
                "actions": round(sum(r[1] for r in rows) / len(rows), 2),
                "demonstrated": round(sum(r[2] for r in rows) / len(rows), 2),
            }
            for how, rows in sorted(per_clause.items())
        },
        "seconds": round(time.perf_counter() - start, 1),
        "per_text": {str(t.id): [round(100 * t.ied, 2), round(100 * t.end, 2)] for t in scores},
    }


def realize_eval(
    corpus: TextCorpus,
    config: dict[str, Any],
    simulator: Simulator,
    *,
    planner: str | None = None,
    limit: int | None = None,
    variants: Sequence[str] = VARIANTS,
    progress: bool = False,
) -> dict[str, Any]:
    """Every variant of the module docstring on the dev texts (the first ``limit``)."""
    unknown = [v for v in variants if v not in VARIANTS]
    if unknown:
        raise ValueError(f"unknown variant(s) {unknown}; known: {', '.join(VARIANTS)}")
    seed = int(config.get("seed", 13))
    fit, dev, _ = dev_split(corpus.train_ids, seed)
    dev = dev[:limit] if limit else dev
    fit_examples = corpus.examples(fit)
    instances = training_instances(fit_examples)
    forms, index = BodyIndex(induce_lexicon(instances)), demonstration_index(instances)
    style = learn_style(clause_segments(fit_examples))
    plan = make_planner(planner, config)
    planning = PlanningConfig.from_config(config)
    rules = GoalSolver(plan, simulator, planning)
    learned = GoalSolver(plan, simulator, replace(planning, shaping=(LEARNED_STYLE,)), style=style)
    by_id = {ex.id: ex for ex in corpus.examples(dev)}
    examples = list(by_id.values())
    out: dict[str, Any] = {
        "split": {"seed": seed, "fit": len(fit), "dev": len(dev), "dev_ids": list(dev)},
        "rules": list(rules.planning.shaping),
        "style": style.to_json(),
        "demonstrations": len(index),
        "segments_ceiling": segments_ceiling(examples),
        "demo_actions_per_text": round(
            sum(len(ex.demo.actions) for ex in examples) / max(1, len(examples)), 2
        ),
        "variants": {},
    }
    for name in variants:
        solver = learned if name.endswith("style") else rules
        realized = name.startswith("realized")
        system = OracleSystem(
            name, by_id, solver, forms if realized else None, index if realized else None
        )
        out["variants"][name] = run_variant(system, examples, simulator, progress)
    return out


def format_result(result: dict[str, Any]) -> str:
    """The figures for people: one line per variant."""
    sp = result["split"]
    lines = [
        f"dev split (seed {sp['seed']}): {sp['fit']} fit texts, {sp['dev']} dev texts; "
        f"rules = {', '.join(result['rules']) or 'none'}; "
        f"{result['demo_actions_per_text']} demonstrated actions per text",
        f"{'variant':<16} {'IED':>6} {'END':>6} {'actions/text':>13}  clauses",
    ]
    for name, v in result["variants"].items():
        hows = ", ".join(f"{k} {n}" for k, n in v["clauses"].items())
        lines.append(
            f"{name:<16} {v['ied']:>6.2f} {v['end']:>6.2f} {v['actions_per_text']:>13.2f}  {hows}"
        )
    ceil = result["segments_ceiling"]
    lines.append(
        f"the texts' own aligned segments replayed: IED {ceil['ied']:.2f}; "
        f"{ceil['segment_actions_per_text']} demonstrated actions per text inside a segment"
    )
    for name, v in result["variants"].items():
        for how, c in v["per_clause"].items():
            lines.append(
                f"  {name} {how}: {c['clauses']} clauses, per-clause IED {c['ied']:.2f}, "
                f"{c['actions']} actions (demonstrated {c['demonstrated']})"
            )
    return "\n".join(lines)
