"""A model file's loaded form, kept so that the next run with the same file skips the JSON.

``envlex run --model FILE`` built the model from its JSON document on every run: parsing
the file (about 2 MB for VEIL-500's training texts), then the lexicon's postconditions, the
demonstrations' actions and, at the first candidate, the overlap index of the training
postconditions. The loaded model (with that index built) is pickled into a cache directory
(``[cache] model_files``) under a key made of the file's sha256, the digest of the code it
was built by and the interpreter's version, and the next run unpickles it. A file is only
ever pickled after it was read and checked, so a loaded form stands for a checked file; one
that does not unpickle is read from the JSON again. The directory is the user's own, like
the plan cache: a pickle is code, so nothing from elsewhere belongs there. A directory
keeps the :data:`KEEP` loaded forms used last: any change of the code makes every older one
stale, and each is a few megabytes.
"""

from __future__ import annotations

import hashlib
import os
import pickle
import sys
from functools import lru_cache
from pathlib import Path

from envlex.files import write_atomic
from envlex.model.store import StoredModel
from envlex.model.train import code_digest
from envlex.versions import installed_version

#: How many loaded forms a directory keeps; writing one more removes the least recently used.
KEEP = 8


def loaded_path(model_file: str | Path, directory: str | Path) -> Path | None:
    """Where the loaded form of ``model_file`` is kept in ``directory`` (None when the file
    cannot be read: the JSON route then says why)."""
    try:
        st = os.stat(model_file)
    except OSError:
        return None
    key = _key(os.path.abspath(model_file), st.st_size, st.st_mtime_ns)
    return None if key is None else Path(directory, f"model-{key}.pickle")


@lru_cache(maxsize=8)
def _key(path: str, size: int, mtime_ns: int) -> str | None:
    # size and mtime only key this memo (a rewritten file is hashed again); the content decides
    try:
        data = Path(path).read_bytes()
    except OSError:
        return None
    h = hashlib.sha256(data)
    for part in (code_digest(), sys.version, installed_version("numpy") or ""):
        h.update(b"\0" + part.encode())
    return h.hexdigest()[:32]


def read_loaded(model_file: str | Path, directory: str | Path) -> StoredModel | None:
    """The loaded form of ``model_file`` kept in ``directory``, or None when there is none
    (or it does not unpickle)."""
    where = loaded_path(model_file, directory)
    if where is None or not where.is_file():
        return None
    try:
        stored = pickle.loads(where.read_bytes())
    except Exception:  # noqa: BLE001 -- any failure: the JSON route rebuilds it
        return None
    if not isinstance(stored, StoredModel):
        return None
    try:
        os.utime(where)  # used now: the last to be pruned
    except OSError:
        pass
    stored.path = str(model_file)
    return stored


def write_loaded(stored: StoredModel, model_file: str | Path, directory: str | Path) -> None:
    """Keep the loaded form of ``model_file`` (``stored``, just built from it) in
    ``directory``, with what every run builds next (the overlap index, the sparse ranker's
    name index); a model that does not pickle, or a directory that cannot be written, is
    left alone."""
    where = loaded_path(model_file, directory)
    if where is None:
        return
    stored.model.stats.prepare()
    if stored.model.ranker is not None:
        stored.model.ranker.prepare()
    try:
        data = pickle.dumps(stored, protocol=pickle.HIGHEST_PROTOCOL)
    except (pickle.PicklingError, TypeError, AttributeError, RecursionError):
        return  # a part that does not pickle: every run reads the JSON, as before
    try:
        write_atomic(where, data)
    except OSError:
        return
    prune(where.parent, KEEP)


def prune(directory: Path, keep: int) -> list[Path]:
    """Remove all but the ``keep`` loaded forms of ``directory`` used (or written) last;
    the removed paths. A file another run removes first is no error."""

    def used(p: Path) -> float:
        try:
            return p.stat().st_mtime
        except OSError:
            return float("-inf")

    forms = sorted(directory.glob("model-*.pickle"), key=used, reverse=True)
    gone = forms[max(0, keep) :]
    for old in gone:
        old.unlink(missing_ok=True)
    return gone
