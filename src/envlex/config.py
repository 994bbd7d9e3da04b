"""Configuration: ``data/envlex.toml`` defaults, overridden by a user file and options."""

from __future__ import annotations

import copy
import tomllib
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from envlex.errors import InputError

PROJECT_ROOT = Path(__file__).resolve().parents[2]
DEFAULTS = PROJECT_ROOT / "data" / "envlex.toml"
DOMAIN_FILE = PROJECT_ROOT / "domains" / "household.pddl"


def _merge(base: dict[str, Any], over: Mapping[str, Any]) -> dict[str, Any]:
    out = copy.deepcopy(base)
    for key, val in over.items():
        if isinstance(val, Mapping) and isinstance(out.get(key), dict):
            out[key] = _merge(out[key], val)
        else:
            out[key] = val
    return out


def read_toml(path: str | Path, what: str = "configuration") -> dict[str, Any]:
    """The tables of a TOML file; an unreadable or malformed file is an :class:`InputError`
    naming the file and ``what`` it should hold."""
    path = Path(path)
    try:
        with path.open("rb") as fh:
            return tomllib.load(fh)
    except OSError as exc:
        raise InputError(f"{path}: cannot read {what}: {exc.strerror}") from None
    except tomllib.TOMLDecodeError as exc:
        raise InputError(f"{path}: invalid TOML: {exc}") from None


def load_config(
    path: str | Path | None = None, overrides: Mapping[str, Any] | None = None
) -> dict[str, Any]:
    """The effective configuration: defaults, then ``./envlex.toml`` or ``path``, then overrides."""
    cfg = read_toml(DEFAULTS)
    user = Path(path) if path else Path("envlex.toml")
    if path or user.is_file():
        cfg = _merge(cfg, read_toml(user))
    return _merge(cfg, overrides or {})


#: Cache directories (``[cache]`` keys) and their defaults, relative to the working directory.
CACHE_DEFAULTS: Mapping[str, str] = {
    "models": ".cache/model",
    "model_files": ".cache/model-files",
    "demo_models": ".cache/model-demo",
    "domain": ".cache/domain",
    "results": ".cache/results",
}


def cache_dir(config: Mapping[str, Any] | None, key: str) -> Path | None:
    """The ``[cache] key`` directory of ``config`` (its default when unset); ``None`` when the
    configuration sets it to ``""`` (that cache off)."""
    if key not in CACHE_DEFAULTS:
        raise KeyError(f"unknown cache {key!r}; known: {', '.join(CACHE_DEFAULTS)}")
    section = (config or {}).get("cache")
    value = section.get(key, CACHE_DEFAULTS[key]) if isinstance(section, Mapping) else None
    if value is None:
        value = CACHE_DEFAULTS[key]
    if not isinstance(value, str):
        raise InputError(f"[cache] {key} must be a directory name, not {value!r}")
    return Path(value) if value else None
