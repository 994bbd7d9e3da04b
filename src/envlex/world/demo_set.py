"""The bundled demo household: environment files, its training set and its instructions.

``data/demo/`` holds environment files (``env-*.json``, the format of
:mod:`envlex.world.envfile`), ``train.json`` (short demonstrated instructions: text, clause
parse and the actions of each clause) and ``instructions.json`` (what the demo runs after
training, including verbs never seen in training). Nothing in it comes from VEIL-500.

The environments between actions are not stored: :func:`load_demo_examples` computes them
with the simulator from the start environment, so the training set always agrees with the
domain's physics (an action the domain does not allow is reported as a data error).
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from envlex.config import PROJECT_ROOT
from envlex.errors import FormatError, InputError
from envlex.protocols import Simulator
from envlex.world.action import Action
from envlex.world.envfile import read_environment_file
from envlex.world.environment import Environment
from envlex.world.instruction import Clause, Description, Relation
from envlex.world.veil import CorpusClause, Demonstration, Example

DEMO_DIR = PROJECT_ROOT / "data" / "demo"
SET_FORMAT = "envlex-demo-set"
SET_VERSION = 1


@dataclass(frozen=True)
class DemoInstruction:
    """One instruction the demo runs after training."""

    env_file: Path
    text: str
    note: str = ""
    #: the system that runs it (a key such as ``envlex-realize``); ``""``: the default one
    system: str = ""


def _read_json(path: Path) -> Any:
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise InputError(f"{path}: missing demo file") from None
    except json.JSONDecodeError as exc:
        raise FormatError(path, exc.lineno, f"invalid JSON: {exc.msg}") from None


def _actions(path: Path, where: str, raw: object) -> tuple[Action, ...]:
    if not isinstance(raw, list):
        raise FormatError(path, None, f"{where}: must be a list of actions")
    out = []
    for k, text in enumerate(raw):
        try:
            out.append(Action.parse(str(text)))
        except ValueError as exc:
            raise FormatError(path, None, f"{where}[{k}]: {exc}") from None
    return tuple(out)


def _clause(path: Path, where: str, raw: dict[str, Any]) -> Clause:
    descs = tuple(Description.from_text(str(d)) for d in raw.get("descriptions", []))
    texts = [d.text for d in descs]
    rels = []
    for k, triple in enumerate(raw.get("relations", [])):
        if not (isinstance(triple, list) and len(triple) == 3):
            raise FormatError(path, None, f"{where}.relations[{k}]: write [left, word, right]")
        left, word, right = (str(t) for t in triple)
        for side in (left, right):
            if side not in texts:
                raise FormatError(
                    path, None, f"{where}.relations[{k}]: {side!r} is not one of the descriptions"
                )
        rels.append(Relation(texts.index(left), texts.index(right), word))
    if not raw.get("verb"):
        raise FormatError(path, None, f"{where}: missing 'verb'")
    return Clause(str(raw["verb"]).lower(), descs, tuple(rels), str(raw.get("sent", "")))


def _simulate(
    path: Path, where: str, sim: Simulator, env: Environment, actions: Sequence[Action]
) -> list[Environment]:
    envs = [env]
    for k, act in enumerate(actions):
        step = sim.step(envs[-1], act)
        if not step.applicable:
            raise FormatError(
                path, None, f"{where}: action {k} ({act}) is not applicable: {step.reason}"
            )
        envs.append(step.env)
    return envs


def load_demo_examples(
    demo_dir: Path = DEMO_DIR, simulator: Simulator | None = None
) -> list[Example]:
    """The demo training set as corpus :class:`Example` objects (ids 0, 1, ...)."""
    if simulator is None:
        from envlex.world.simulator import default_simulator

        simulator = default_simulator()
    path = demo_dir / "train.json"
    doc = _read_json(path)
    if not isinstance(doc, dict) or doc.get("format") != SET_FORMAT:
        raise FormatError(path, None, f"format: expected {SET_FORMAT!r}")
    if doc.get("version") != SET_VERSION:
        raise FormatError(path, None, f"version: this envlex reads version {SET_VERSION}")
    envs: dict[str, Environment] = {}
    out = []
    for i, raw in enumerate(doc.get("examples", [])):
        where = f"examples[{i}]"
        name = str(raw.get("env", ""))
        if name not in envs:
            envs[name] = read_environment_file(demo_dir / name)
        start = _simulate(
            path,
            f"{where}.setup",
            simulator,
            envs[name],
            _actions(path, f"{where}.setup", raw.get("setup", [])),
        )[-1]
        clauses: list[CorpusClause] = []
        actions: list[Action] = []
        env_seq = [start]
        for j, rc in enumerate(raw.get("clauses", [])):
            cw = f"{where}.clauses[{j}]"
            acts = _actions(path, f"{cw}.actions", rc.get("actions", []))
            env_seq += _simulate(path, cw, simulator, env_seq[-1], acts)[1:]
            first = len(actions)
            actions.extend(acts)
            # VEIL alignment: steps first..last inclusive; last < first means no action.
            clauses.append(CorpusClause(_clause(path, cw, rc), first, len(actions) - 1))
        demo = Demonstration(start.objects, tuple(env_seq), tuple(actions))
        out.append(Example(i, str(raw.get("text", "")), tuple(clauses), demo))
    if not out:
        raise FormatError(path, None, "examples: empty")
    return out


def demo_instructions(demo_dir: Path = DEMO_DIR) -> list[DemoInstruction]:
    """The instructions the demo runs after training, in order."""
    path = demo_dir / "instructions.json"
    doc = _read_json(path)
    items = doc.get("instructions", []) if isinstance(doc, dict) else []
    if not items:
        raise FormatError(path, None, "instructions: missing or empty")
    return [
        DemoInstruction(
            demo_dir / str(it["env"]),
            str(it["text"]),
            str(it.get("note", "")),
            str(it.get("system", "")),
        )
        for it in items
    ]


@dataclass(frozen=True)
class DemoCorpus:
    """The demo training set with the part of the :class:`~envlex.world.veil.Corpus`
    interface training uses (``train_ids``, ``examples``, indexing)."""

    items: tuple[Example, ...]
    root: Path = DEMO_DIR

    @property
    def train_ids(self) -> tuple[int, ...]:
        return tuple(ex.id for ex in self.items)

    @property
    def test_ids(self) -> tuple[int, ...]:
        return ()

    @property
    def all_ids(self) -> tuple[int, ...]:
        return self.train_ids

    def __getitem__(self, example_id: int) -> Example:
        for ex in self.items:
            if ex.id == example_id:
                return ex
        raise InputError(f"no demo example {example_id} (ids 0..{len(self.items) - 1})")

    def examples(self, ids: Sequence[int] | None = None) -> list[Example]:
        return list(self.items) if ids is None else [self[i] for i in ids]

    def text_and_clauses(self, example_id: int) -> tuple[str, tuple[CorpusClause, ...]]:
        """An example's text and clauses (as :meth:`Corpus.text_and_clauses`)."""
        ex = self[example_id]
        return ex.text, ex.clauses


def demo_corpus(demo_dir: Path = DEMO_DIR, simulator: Simulator | None = None) -> DemoCorpus:
    """The demo training set as a corpus."""
    return DemoCorpus(tuple(load_demo_examples(demo_dir, simulator)), demo_dir)
