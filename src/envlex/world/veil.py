"""Readers for the VEIL-500 corpus: ``N.instenv``, ``N.clauses`` and ``test_ids.txt``.

Every malformed input raises :class:`~envlex.errors.FormatError` naming the file and line.
The corpus is never copied into the project: it is found with :func:`find_corpus`.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

from envlex.errors import FormatError, InputError
from envlex.world.action import Action
from envlex.world.environment import FLUENTS, Atom, Environment, ObjectInfo
from envlex.world.instruction import Clause, Description, Relation

ENV_VAR = "VEIL500_DIR"
_PROJECT_ROOT = Path(__file__).resolve().parents[3]


def corpus_candidates() -> list[Path]:
    """Where the corpus is looked for: ``$VEIL500_DIR``, ``data/veil500``, ``../shared/veil500``."""
    out = []
    if os.environ.get(ENV_VAR):
        out.append(Path(os.environ[ENV_VAR]))
    out += [_PROJECT_ROOT / "data" / "veil500", _PROJECT_ROOT.parent / "shared" / "veil500"]
    return out


def find_corpus(explicit: str | Path | None = None) -> Path | None:
    """The first directory holding ``examples/`` and ``test_ids.txt``, or ``None``."""
    for cand in [Path(explicit)] if explicit else corpus_candidates():
        if (cand / "examples").is_dir() and (cand / "test_ids.txt").is_file():
            return cand
    return None


def missing_corpus_message() -> str:
    """The message shown when VEIL-500 is not found, naming the places looked in."""
    return (
        "VEIL-500 not found. Looked in: $VEIL500_DIR"
        + (f" (= {os.environ[ENV_VAR]})" if os.environ.get(ENV_VAR) else " (unset)")
        + ", data/veil500/, ../shared/veil500/ (relative to the project). "
        "Set VEIL500_DIR to the directory holding examples/ and test_ids.txt."
    )


def require_corpus(explicit: str | Path | None = None) -> Path:
    """Like :func:`find_corpus`, but raises :class:`InputError` with the lookup message."""
    root = find_corpus(explicit)
    if root is None:
        if explicit:
            raise InputError(
                f"{explicit}: not a VEIL-500 directory (needs examples/ and test_ids.txt)"
            )
        raise InputError(missing_corpus_message())
    return root


# --------------------------------------------------------------------------- instenv

_OBJ_RE = re.compile(r"\(([^():\s]+):([^()]*)\)")
_ATOM_TEXT_RE = re.compile(r"\(([^()]*)\)")


@dataclass(frozen=True)
class Demonstration:
    """A demonstrated action sequence with the environment before each action.

    ``environments[i]`` holds before ``actions[i]``; ``environments[-1]`` is the final one.
    """

    objects: tuple[ObjectInfo, ...]
    environments: tuple[Environment, ...]
    actions: tuple[Action, ...]

    @property
    def initial(self) -> Environment:
        return self.environments[0]

    @property
    def final(self) -> Environment:
        return self.environments[-1]

    def transitions(self) -> Iterator[tuple[Environment, Action, Environment]]:
        """``(before, action, after)`` for every recorded step."""
        for i, act in enumerate(self.actions):
            yield self.environments[i], act, self.environments[i + 1]


def _parse_atoms(text: str, path: Path, line: int) -> list[Atom]:
    if text.count("(") != text.count(")"):
        raise FormatError(path, line, "unbalanced parentheses in atom list")
    atoms = []
    for m in _ATOM_TEXT_RE.finditer(text):
        words = m.group(1).split()
        if len(words) < 2:
            raise FormatError(path, line, f"malformed atom ({m.group(1)})")
        atoms.append(Atom(words[0], tuple(words[1:])))
    rest = _ATOM_TEXT_RE.sub("", text).replace(",", "").strip()
    if rest:
        raise FormatError(path, line, f"unexpected text outside atoms: {rest[:40]!r}")
    return atoms


def read_instenv(path: str | Path) -> Demonstration:
    """Read an ``N.instenv`` file."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise FormatError(path, None, f"cannot read: {exc.strerror}") from None
    if not lines or not lines[0].startswith("Obj list:"):
        raise FormatError(path, 1, "first line must start with 'Obj list:'")
    header = lines[0][len("Obj list:") :]
    if header.count("(") != header.count(")"):
        raise FormatError(path, 1, "unbalanced parentheses in object list")
    affs: dict[str, set[str]] = {}
    for m in _OBJ_RE.finditer(header):
        affs.setdefault(m.group(1), set()).update(a for a in m.group(2).split(",") if a)
    if not affs:
        raise FormatError(path, 1, "empty object list")

    steps: list[tuple[int, list[Atom], str | None, int]] = []  # (step, atoms, instruction, line)
    cur_step: int | None = None
    env_atoms: list[Atom] | None = None
    instr: str | None = None
    start_line = 0
    for no, raw in enumerate(lines[1:], start=2):
        line = raw.strip()
        if not line:
            continue
        if line.startswith("<start step"):
            head = re.match(r"<start step\s*>\s*(\d+)", line)
            if not head:
                raise FormatError(path, no, f"malformed step header {line!r}")
            cur_step, env_atoms, instr, start_line = int(head.group(1)), None, None, no
        elif line.startswith("Env:"):
            if cur_step is None:
                raise FormatError(path, no, "'Env:' outside a step")
            env_atoms = _parse_atoms(line[4:], path, no)
        elif line.startswith("Instruction:"):
            if cur_step is None:
                raise FormatError(path, no, "'Instruction:' outside a step")
            instr = line[len("Instruction:") :].strip()
            if instr:
                try:
                    act = Action.parse(instr)
                except ValueError as exc:
                    raise FormatError(path, no, str(exc)) from None
                for obj in act.objects:
                    if obj not in affs:
                        raise FormatError(
                            path, no, f"action {instr!r} names {obj!r}, not in the object list"
                        )
        elif line.startswith("<end step"):
            if cur_step is None:
                raise FormatError(path, no, "'<end step>' without a start")
            if env_atoms is None:
                raise FormatError(path, start_line, f"step {cur_step} has no 'Env:' line")
            steps.append((cur_step, env_atoms, instr, start_line))
            cur_step = None
        else:
            raise FormatError(path, no, f"unexpected line {line[:40]!r}")
    if cur_step is not None:
        raise FormatError(path, start_line, f"step {cur_step} is not closed by '<end step>'")
    if not steps:
        raise FormatError(path, None, "no steps")

    # Affordance atoms in the Env lines are static facts about objects: fold them in.
    for _, atoms, _, _ in steps[:1]:
        for a in atoms:
            if a.pred not in FLUENTS and len(a.args) == 1 and a.args[0] in affs:
                affs[a.args[0]].add(a.pred)
    objects = tuple(
        sorted((ObjectInfo(n, frozenset(s)) for n, s in affs.items()), key=lambda o: o.name)
    )
    envs, actions = [], []
    for i, (_, atoms, ins, line_no) in enumerate(steps):
        envs.append(Environment(objects, frozenset(a for a in atoms if a.pred in FLUENTS)))
        last = i == len(steps) - 1
        if not last:
            if not ins:
                raise FormatError(path, line_no, "a step before the last has no instruction")
            actions.append(Action.parse(ins))
        elif ins:
            raise FormatError(path, line_no, "the last step must have an empty instruction")
    return Demonstration(objects, tuple(envs), tuple(actions))


# --------------------------------------------------------------------------- clauses

_REL_RE = re.compile(r"\{([^{}]*?)\s+x\s+([^{}]*?)\s*->\s*([^{}]*?)\}")


def _parse_dscr(text: str, path: Path, line: int) -> tuple[str, list[Description], list[Relation]]:
    m = re.match(r"^(.*?)\[(.*)\]\s*$", text.strip(), re.S)
    if not m:
        raise FormatError(path, line, "clause dscr must look like 'verb [ a | b | relation: ... ]'")
    verb = m.group(1).strip()
    parts = [p.strip() for p in m.group(2).split("|")]
    rel_part = ""
    if parts and parts[-1].startswith("relation:"):
        rel_part = parts.pop()[len("relation:") :]
    descs = [Description.from_text(p) for p in parts if p]
    texts = [d.text for d in descs]
    rels = []
    for a, b, w in _REL_RE.findall(rel_part):
        a, b = " ".join(a.split()), " ".join(b.split())
        if a in texts and b in texts:
            rels.append(Relation(texts.index(a), texts.index(b), w.strip().lower()))
    return verb, descs, rels


@dataclass(frozen=True)
class CorpusClause:
    """A clause of the corpus parse with its alignment to demonstrated steps."""

    clause: Clause
    start: int
    end: int
    arg_mapping: tuple[tuple[str, str], ...] = ()

    @property
    def aligned(self) -> bool:
        """Whether the clause covers at least one action (``end < start`` means none)."""
        return self.end >= self.start


def read_clauses(path: str | Path) -> tuple[str, tuple[CorpusClause, ...]]:
    """Read an ``N.clauses`` file: ``(text, clauses)``."""
    path = Path(path)
    try:
        lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    except OSError as exc:
        raise FormatError(path, None, f"cannot read: {exc.strerror}") from None
    if not lines or not lines[0].startswith("entire sentence:"):
        raise FormatError(path, 1, "first line must start with 'entire sentence:'")
    text_parts = [lines[0][len("entire sentence:") :]]
    out: list[CorpusClause] = []
    block: dict[str, str] | None = None
    last_key = ""
    start_line = 0
    for no, raw in enumerate(lines[1:], start=2):
        line = raw.strip()
        if line == "<start clause>":
            if block is not None:
                raise FormatError(path, no, "'<start clause>' inside an open clause")
            block, last_key, start_line = {}, "", no
            continue
        if block is None:
            if line and out:
                raise FormatError(path, no, f"text outside a clause block: {line[:40]!r}")
            text_parts.append(raw)  # the text may run on over several lines
            continue
        if line == "<end clause>":
            out.append(_make_clause(block, path, start_line))
            block = None
            continue
        m = re.match(r"^(start env|end env|sent|clause dscr|words|verb|arg mapping):(.*)$", raw)
        if m:
            last_key = m.group(1)
            block[last_key] = m.group(2)
        elif last_key == "sent":  # the sentence may run on over several lines
            block["sent"] += " " + raw
        elif line:
            raise FormatError(path, no, f"unexpected line in clause: {line[:40]!r}")
    if block is not None:
        raise FormatError(path, start_line, "clause not closed by '<end clause>'")
    return clean_text(" ".join(text_parts)), tuple(out)


def _make_clause(block: dict[str, str], path: Path, line: int) -> CorpusClause:
    for key in ("start env", "end env", "clause dscr"):
        if key not in block:
            raise FormatError(path, line, f"clause has no '{key}:' line")
    try:
        start, end = int(block["start env"]), int(block["end env"])
    except ValueError:
        raise FormatError(path, line, "'start env'/'end env' must be integers") from None
    verb, descs, rels = _parse_dscr(block["clause dscr"], path, line)
    verb = (block.get("verb", "").strip() or verb).lower()
    mapping = tuple(
        (" ".join(a.split()), b.strip())
        for a, b in re.findall(r"\(([^(),]+),([^()]+)\)", block.get("arg mapping", ""))
    )
    clause = Clause(verb, tuple(descs), tuple(rels), " ".join(block.get("sent", "").split()))
    return CorpusClause(clause, start, end, mapping)


def clean_text(text: str) -> str:
    """The instruction text without the corpus' stray commas and spaces."""
    words = [w for w in text.replace(" ,", " , ").split()]
    out: list[str] = []
    for w in words:
        if w == "," and (not out or out[-1] in {",", "."}):
            continue
        out.append(w)
    while out and out[-1] == ",":
        out.pop()
    return " ".join(out).replace(" ,", ",")


# --------------------------------------------------------------------------- examples


@dataclass(frozen=True)
class Example:
    """One VEIL-500 example: text, corpus parse with alignments, and the demonstration."""

    id: int
    text: str
    clauses: tuple[CorpusClause, ...]
    demo: Demonstration

    def segment(self, i: int) -> tuple[Environment, tuple[Action, ...], Environment]:
        """``(before, actions, after)`` of clause ``i``'s aligned segment (empty if unaligned)."""
        c = self.clauses[i]
        envs = self.demo.environments
        start = min(c.start, len(envs) - 1)
        if not c.aligned:
            return envs[start], (), envs[start]
        end = min(c.end + 1, len(envs) - 1)
        return envs[start], self.demo.actions[start:end], envs[end]


def read_test_ids(path: str | Path) -> tuple[int, ...]:
    """Read ``test_ids.txt``: one integer per line (blank lines ignored)."""
    path = Path(path)
    ids = []
    for no, raw in enumerate(path.read_text(encoding="utf-8").splitlines(), start=1):
        if raw.strip():
            try:
                ids.append(int(raw.strip()))
            except ValueError:
                raise FormatError(path, no, f"not an example id: {raw.strip()[:20]!r}") from None
    return tuple(ids)


def read_example(root: str | Path, example_id: int) -> Example:
    """Read example ``example_id`` from a corpus directory."""
    ex = Path(root) / "examples"
    inst, cl = ex / f"{example_id}.instenv", ex / f"{example_id}.clauses"
    if not inst.is_file():
        raise InputError(f"{inst}: no such example")
    demo = read_instenv(inst)
    text, clauses = read_clauses(cl)
    return Example(example_id, text, clauses, demo)


@dataclass(frozen=True)
class Corpus:
    """The whole corpus; examples are read on first use and kept."""

    root: Path
    test_ids: tuple[int, ...]
    all_ids: tuple[int, ...]
    _cache: dict[int, Example] = field(default_factory=dict, compare=False, repr=False)

    @cached_property
    def train_ids(self) -> tuple[int, ...]:
        test = set(self.test_ids)
        return tuple(i for i in self.all_ids if i not in test)

    def __getitem__(self, example_id: int) -> Example:
        if example_id not in self._cache:
            self._known(example_id)
            self._cache[example_id] = read_example(self.root, example_id)
        return self._cache[example_id]

    def _known(self, example_id: int) -> None:
        if example_id not in set(self.all_ids):
            raise InputError(f"no example {example_id} in {self.root} (ids 0..{max(self.all_ids)})")

    def examples(self, ids: Iterable[int] | None = None) -> list[Example]:
        return [self[i] for i in (self.all_ids if ids is None else ids)]

    def text_and_clauses(self, example_id: int) -> tuple[str, tuple[CorpusClause, ...]]:
        """An example's text and clauses, read without its environment and demonstration
        (naming the training clause a lexicon entry came from needs only them)."""
        if example_id in self._cache:
            ex = self._cache[example_id]
            return ex.text, ex.clauses
        self._known(example_id)
        return read_clauses(self.root / "examples" / f"{example_id}.clauses")

    @property
    def by_id(self) -> Mapping[int, Example]:
        return {i: self[i] for i in self.all_ids}


def load_corpus(root: str | Path | None = None) -> Corpus:
    """Open the corpus at ``root`` (or the first of :func:`corpus_candidates`)."""
    base = require_corpus(root)
    ids = sorted(int(p.stem) for p in (base / "examples").glob("*.instenv") if p.stem.isdigit())
    test = read_test_ids(base / "test_ids.txt")
    unknown = sorted(set(test) - set(ids))
    if unknown:
        raise FormatError(base / "test_ids.txt", None, f"test ids without examples: {unknown[:5]}")
    return Corpus(base, test, tuple(ids))


def tuning_split(
    train_ids: Iterable[int], seed: int, fraction: float = 0.1
) -> tuple[tuple[int, ...], tuple[int, ...]]:
    """Split training ids into ``(fit, tune)``: the paper holds out 10% for parameter estimation.

    The split depends only on the ids and the seed, so every component agrees on it.
    """
    import random

    ids = sorted(train_ids)
    rng = random.Random(seed)
    tune = sorted(rng.sample(ids, max(1, round(len(ids) * fraction)))) if ids else []
    held = set(tune)
    return tuple(i for i in ids if i not in held), tuple(tune)
