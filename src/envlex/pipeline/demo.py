"""The bundled demo: train on the demo household's set, then carry out its instructions.

:func:`run_demo` returns a :class:`DemoRun` (and hands each instruction's report to
``on_step`` as soon as it is done, so a front end can print as it goes); :func:`demo_header`,
:func:`format_step`, :func:`demo_footer` and :func:`demo_json` say it for people or programs.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from envlex.config import PROJECT_ROOT
from envlex.language.lexical import verb_key
from envlex.model.store import StoredModel
from envlex.pipeline.core import Pipeline
from envlex.pipeline.models import train_stored
from envlex.pipeline.report import RunReport, format_report, report_json
from envlex.protocols import Planner
from envlex.world.demo_set import DemoInstruction, demo_corpus, demo_instructions
from envlex.world.envfile import read_environment_file
from envlex.world.veil import Example


def demo_verbs(examples: Sequence[Example]) -> list[str]:
    """The verbs of the training set's aligned clauses (lexicon keys), sorted."""
    return sorted({verb_key(c.clause.verb) for ex in examples for c in ex.clauses if c.aligned})


@dataclass(frozen=True)
class DemoStep:
    """One demo instruction carried out: its number (from 1), its report, its unseen verbs."""

    number: int
    instruction: DemoInstruction
    report: RunReport
    unseen: tuple[str, ...]

    @property
    def fully_grounded(self) -> bool:
        return bool(self.report.clauses) and self.report.grounded == len(self.report.clauses)


@dataclass(frozen=True)
class DemoRun:
    """The demo's training figures and its instructions' reports."""

    texts: int
    clauses: int
    actions: int
    verbs: tuple[str, ...]
    lexicon_entries: int
    tune_texts: object
    train_seconds: float
    steps: tuple[DemoStep, ...] = field(default=())
    seconds: float = 0.0
    asked: int = 0

    @property
    def fully_grounded(self) -> int:
        return sum(s.fully_grounded for s in self.steps)


def run_demo(
    config: Mapping[str, Any] | None = None,
    *,
    planner: str | Planner | None = None,
    stored: StoredModel | None = None,
    only: Sequence[int] | None = None,
    progress: bool = False,
    on_start: Callable[[DemoRun], None] | None = None,
    on_step: Callable[[DemoStep], None] | None = None,
) -> DemoRun:
    """Train on ``data/demo`` (fresh, unless ``stored`` is a model trained on it), then run
    each demo instruction in order with one system (entries the search finds for a new verb
    join its lexicon, so a later instruction can reuse them). ``only`` runs the instructions
    with these 1-based numbers."""
    t0 = time.perf_counter()
    pipe = Pipeline.from_config(config, planner=planner)
    corpus = demo_corpus(simulator=pipe.simulator)
    trained_on = {"corpus": "demo", "texts": len(corpus.train_ids)}
    if stored is None:
        stored, _ = train_stored(
            corpus,
            trained_on,
            pipe.config,
            cache=False,
            progress=progress,
            simulator=pipe.simulator,
        )
    pipe = pipe.with_model(stored)
    verbs = demo_verbs(corpus.items)
    meta = stored.model.meta or {}
    instructions = demo_instructions()
    run = DemoRun(
        texts=len(corpus.items),
        clauses=sum(len(e.clauses) for e in corpus.items),
        actions=sum(len(e.demo.actions) for e in corpus.items),
        verbs=tuple(verbs),
        lexicon_entries=len(stored.model.lexicon),
        tune_texts=meta.get("tune_texts", "?"),
        train_seconds=time.perf_counter() - t0,
        asked=len(instructions) if only is None else len(set(only)),
    )
    if on_start:
        on_start(run)
    # the default system runs every instruction that names none (its lexicon grows across
    # them); an instruction may name another one, e.g. to show a part that is off by default
    systems = {"": pipe.system()}
    steps = []
    for k, ins in enumerate(instructions):
        if only is not None and k + 1 not in only:
            continue
        if ins.system not in systems:
            systems[ins.system] = pipe.system(ins.system)
        env = read_environment_file(ins.env_file)
        t = time.perf_counter()
        rep = pipe.run(
            ins.text,
            env,
            env_source=shown_path(ins.env_file),
            system=systems[ins.system],
            model_label="demo training set",
            text_id=f"demo-{k + 1}",
        )
        rep.timings["total_s"] = time.perf_counter() - t
        unseen = sorted({verb_key(c.clause.verb) for c in rep.clauses} - set(verbs))
        step = DemoStep(k + 1, ins, rep, tuple(unseen))
        steps.append(step)
        if on_step:
            on_step(step)
    return DemoRun(
        run.texts,
        run.clauses,
        run.actions,
        run.verbs,
        run.lexicon_entries,
        run.tune_texts,
        run.train_seconds,
        tuple(steps),
        time.perf_counter() - t0,
        run.asked,
    )


def demo_header(run: DemoRun) -> str:
    """The demo's first lines: what it trained on and what it learned."""
    return (
        f"== envlex demo: trained on {run.texts} demonstrated instructions "
        f"({run.clauses} clauses, {run.actions} actions) in {run.train_seconds:.1f} s\n"
        f"   verbs learned ({len(run.verbs)}): {', '.join(run.verbs)}\n"
        f"   lexicon: {run.lexicon_entries} entries; CRF weights fit on "
        f"{run.tune_texts} held-out texts"
    )


def format_step(step: DemoStep) -> str:
    """One instruction's heading and report."""
    lines = [f"\n== instruction {step.number}: {step.instruction.note}"]
    if step.unseen:
        lines.append(f"   (verb never seen in training: {', '.join(step.unseen)})")
    if step.instruction.system:
        lines.append(f"   (system: {step.instruction.system})")
    lines.append(format_report(step.report))
    return "\n".join(lines)


def demo_footer(run: DemoRun) -> str:
    """The demo's last line."""
    return (
        f"\n== demo done: {run.fully_grounded} of {run.asked} instructions had every "
        f"clause grounded; {run.seconds:.1f} s"
    )


def demo_json(run: DemoRun) -> dict[str, Any]:
    """The whole demo as one JSON-ready object."""
    docs = []
    for step in run.steps:
        doc = report_json(step.report)
        doc["note"] = step.instruction.note
        doc["unseen_verbs"] = list(step.unseen)
        docs.append(doc)
    return {
        "train": {
            "texts": run.texts,
            "verbs": list(run.verbs),
            "lexicon_entries": run.lexicon_entries,
            "seconds": round(run.train_seconds, 3),
        },
        "instructions": docs,
        "fully_grounded": run.fully_grounded,
        "seconds": round(run.seconds, 3),
    }


def shown_path(path: Path) -> str:
    """A path relative to the working directory (or the project) when it is inside it."""
    for base in (Path.cwd(), PROJECT_ROOT):
        try:
            return str(path.resolve().relative_to(base.resolve()))
        except ValueError:
            continue
    return str(path)
