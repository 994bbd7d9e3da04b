"""The project's exceptions: each carries a message fit to show a user as it is."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any


class EnvlexError(Exception):
    """Base class; the CLI prints the message (no traceback) and exits with ``exit_code``."""

    exit_code = 1


class InputError(EnvlexError):
    """Bad input from the user: a malformed file, an unknown name, a bad option."""

    exit_code = 2


class FormatError(InputError):
    """A malformed data file, located by path and line."""

    def __init__(self, path: str | Path, line: int | None, message: str) -> None:
        where = f"{path}:{line}" if line is not None else str(path)
        super().__init__(f"{where}: {message}")
        self.path = str(path)
        self.line = line
        self.message = message


class PlannerUnavailable(EnvlexError):
    """A configured planner cannot run here (missing package, binary or Java)."""

    exit_code = 2


def read_json_file(path: str | Path, *, missing: str, invalid: Callable[[Any], str]) -> Any:
    """Parse a JSON file; a missing file raises :class:`InputError` with ``missing``, an
    unreadable one or bad JSON a :class:`FormatError` (bad JSON located by line, with the
    message ``invalid(exc)`` for the ``json.JSONDecodeError``)."""
    import json

    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise InputError(missing) from None
    except (OSError, UnicodeDecodeError) as exc:
        why = getattr(exc, "strerror", None) or exc
        raise FormatError(path, None, f"cannot read: {why}") from None
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise FormatError(path, exc.lineno, invalid(exc)) from None
