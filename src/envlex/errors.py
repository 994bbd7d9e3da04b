"""The project's exceptions: each carries a message fit to show a user as it is."""

from __future__ import annotations

from pathlib import Path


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
