"""A disk cache of finished results (one Table 3 row, one new-verb report).

A result is reused only when everything it was computed from is byte-identical: the
package's source files, the domain and the shipped data files (:func:`code_digest`), the
configuration, the corpus digest, the package versions and the caller's own key (the row,
its parser, the test ids, ...). Any edit to the code or the configuration computes the result
again, so a reused result is the one a fresh run would give (the runs are deterministic);
what it saves is the repetition of a run whose inputs did not change, and an interrupted
``make eval`` runs again only the rows it had not finished.

Entries are pickles, written atomically; an unreadable entry counts as a miss. Reading a
pickle runs code it names, so the directory is to be shared only as the code itself is.
"""

from __future__ import annotations

import hashlib
import json
import os
import pickle
import tempfile
from collections.abc import Iterable, Mapping
from functools import lru_cache
from pathlib import Path
from typing import Any

import envlex
from envlex.config import PROJECT_ROOT
from envlex.evaluation.tables import versions

#: Bumped when the layout of a stored entry changes.
FORMAT = 1


#: What a result is computed from besides its inputs: (label, folder, suffixes, folders to skip).
Tree = tuple[str, Path, tuple[str, ...], tuple[str, ...]]


def tree_digest(trees: Iterable[Tree]) -> str:
    """sha256 over the names (relative to their folder, under their label) and contents of
    the files of ``trees`` with one of the suffixes, in sorted order; a missing folder adds
    nothing."""
    h = hashlib.sha256()
    for label, root, suffixes, skip in trees:
        if not root.is_dir():
            continue
        for path in sorted(root.rglob("*")):
            rel = path.relative_to(root)
            if not path.is_file() or path.suffix not in suffixes:
                continue
            if any(part in skip for part in rel.parts):
                continue
            h.update(f"{label}/{rel.as_posix()}\0".encode())
            h.update(hashlib.sha256(path.read_bytes()).digest())
    return h.hexdigest()


@lru_cache(maxsize=1)
def code_digest() -> str:
    """:func:`tree_digest` of the package's ``.py`` files, the domains and the shipped
    ``data/`` files (not ``data/veil500/``: the corpus has its own digest)."""
    package = Path(envlex.__file__).resolve().parent
    return tree_digest(
        (
            ("envlex", package, (".py",), ("__pycache__",)),
            ("domains", PROJECT_ROOT / "domains", (".pddl",), ()),
            ("data", PROJECT_ROOT / "data", (".toml", ".json", ".jsonl", ".txt"), ("veil500",)),
        )
    )


def run_context(config: Mapping[str, Any], planner: str, corpus_digest: str) -> dict[str, Any]:
    """What every result of a run depends on besides the code and its own key: the
    configuration, the planner's name, the corpus digest and the package versions."""
    return {
        "configuration": config,
        "planner": planner,
        "corpus": corpus_digest,
        "versions": versions(),
    }


def result_key(context: Mapping[str, Any], **parts: Any) -> str:
    """The cache key of one result: sha256 of the code digest, ``context`` and ``parts``
    (JSON with sorted keys; values that are not JSON are written with ``str``)."""
    record = {"format": FORMAT, "code": code_digest(), "context": context, "parts": parts}
    text = json.dumps(record, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()


class ResultCache:
    """Finished results by key under ``directory`` (``None``: nothing is kept)."""

    def __init__(self, directory: str | Path | None) -> None:
        self.directory = Path(directory) if directory else None
        self.hits = 0
        self.misses = 0

    def get(self, key: str) -> Any | None:
        """The stored result of ``key``, or ``None``."""
        if self.directory is None:
            return None
        path = self.directory / f"{key}.pickle"
        try:
            with path.open("rb") as fh:
                value = pickle.load(fh)
        except Exception:  # missing, truncated or foreign: compute the result again
            value = None
        if value is None:
            self.misses += 1
        else:
            self.hits += 1
        return value

    def put(self, key: str, value: Any) -> None:
        """Store ``value`` under ``key`` (atomically: a reader sees all of it or nothing)."""
        if self.directory is None:
            return
        self.directory.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=self.directory, suffix=".tmp")
        try:
            with os.fdopen(fd, "wb") as fh:
                pickle.dump(value, fh, protocol=pickle.HIGHEST_PROTOCOL)
            os.replace(tmp, self.directory / f"{key}.pickle")
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
