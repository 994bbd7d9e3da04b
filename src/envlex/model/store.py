"""Trained models on disk: one plain, versioned JSON file.

Layout (``"format"`` and ``"version"`` first, so a person or a script can check them)::

    {"format": "envlex-model", "version": 1,
     "created": "2026-01-01T12:00:00Z", "envlex": "0.1.0",
     "trained_on": {"corpus": "veil500" | "demo", "texts": 378, ...},
     "model_version": 1, "features": [...16 names...],
     "weights": [...], "weights_no_env": [...],
     "lexicon": [{"verb": ..., "body": ..., "anchoring": ..., "count": ...}, ...],
     "stats": {...feature statistics...}, "meta": {...training figures...},
     "grounder": {...weights and word alignments of ρ...}}

The model part is :meth:`envlex.model.train.Model.to_json` (its own ``version`` renamed to
``model_version``) and the grounder :meth:`envlex.language.grounding.Grounder.to_json`. A
file of another format version, or one whose features differ from this envlex's, fails
with a message saying what to do (retrain with ``envlex train``).
"""

from __future__ import annotations

import json
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from envlex.errors import FormatError, InputError, read_json_file
from envlex.files import write_atomic
from envlex.language.grounding import Grounder
from envlex.model.train import Model

FORMAT = "envlex-model"
VERSION = 1

_RETRAIN = "retrain it with `envlex train -o FILE` (or `--demo` for the bundled demo set)"


@dataclass
class StoredModel:
    """A loaded model file: the model, its grounder and where it was trained."""

    model: Model
    grounder: Grounder
    trained_on: dict[str, Any] = field(default_factory=dict)
    path: str = ""

    @property
    def description(self) -> str:
        """One line for people: what it was trained on and how big it is."""
        t = self.trained_on
        what = {"veil500": "VEIL-500 training texts", "demo": "the demo training set"}.get(
            str(t.get("corpus")), str(t.get("corpus", "unknown data"))
        )
        meta = getattr(self.model, "meta", {}) or {}
        verbs = len(meta.get("train_verbs", ()))
        entries = len(getattr(self.model, "lexicon", ()) or ())
        texts = t.get("texts")
        size = f"{texts} texts, " if texts is not None else ""
        return f"{what} ({size}{verbs} verbs, {entries} lexicon entries)"


def _envlex_version() -> str:
    from envlex.versions import installed_version

    return installed_version("envlex") or "unknown"


def model_document(
    model: Model, grounder: Grounder, trained_on: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """The JSON document of a trained model and its grounder."""
    body = dict(model.to_json())
    doc: dict[str, Any] = {
        "format": FORMAT,
        "version": VERSION,
        "created": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        "envlex": _envlex_version(),
        "trained_on": dict(trained_on or {}),
        "model_version": body.pop("version", None),
    }
    doc.update(body)
    doc["grounder"] = grounder.to_json()
    return doc


def save_model(
    model: Model, grounder: Grounder, path: str | Path, trained_on: Mapping[str, Any] | None = None
) -> Path:
    """Write the model file atomically (a crash never leaves half a file) and return its path."""
    path = Path(path)
    doc = model_document(model, grounder, trained_on)
    text = json.dumps(doc, indent=1, sort_keys=False) + "\n"
    try:
        write_atomic(path, text)
    except OSError as exc:
        raise InputError(f"{path}: cannot write the model: {exc.strerror}") from None
    return path


def check_document(doc: object, path: str | Path) -> dict[str, Any]:
    """The document if its format and version are the ones this envlex reads."""
    if not isinstance(doc, dict) or doc.get("format") != FORMAT:
        found = doc.get("format") if isinstance(doc, dict) else type(doc).__name__
        raise FormatError(
            path, None, f"not an envlex model file (format {found!r}, expected {FORMAT!r})"
        )
    version = doc.get("version")
    if version != VERSION:
        raise FormatError(
            path,
            None,
            f"model file version {version!r}, but this envlex reads version {VERSION}: {_RETRAIN}",
        )
    return doc


def read_document(path: str | Path) -> dict[str, Any]:
    """Read and check a model file without building the model."""
    path = Path(path)
    doc = read_json_file(
        path,
        missing=f"{path}: no such model file ({_RETRAIN})",
        invalid=lambda exc: f"not a model file: invalid JSON ({exc.msg})",
    )
    return check_document(doc, path)


def model_from_document(doc: Mapping[str, Any], path: str | Path = "<model>") -> StoredModel:
    """Build model and grounder from a checked document."""
    body = {k: v for k, v in doc.items() if k not in ("format", "version", "grounder")}
    body["version"] = body.pop("model_version", None)
    try:
        model = Model.from_json(body)
    except ValueError as exc:
        raise FormatError(
            path, None, f"the model was written by another envlex ({exc}): {_RETRAIN}"
        ) from None
    except (KeyError, TypeError, AttributeError, InputError) as exc:
        msg = f"malformed model file (missing or bad {exc}): {_RETRAIN}"
        raise FormatError(path, None, msg) from None
    if "grounder" not in doc:
        raise FormatError(path, None, f"malformed model file: no 'grounder': {_RETRAIN}")
    try:
        grounder = Grounder.from_json(doc["grounder"])
    except InputError as exc:
        raise FormatError(path, None, f"{exc}: {_RETRAIN}") from None
    return StoredModel(model, grounder, dict(doc.get("trained_on") or {}), str(path))


def load_model(path: str | Path) -> StoredModel:
    """Load a model file written by :func:`save_model`."""
    return model_from_document(read_document(path), path)
