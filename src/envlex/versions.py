"""The installed version of a distribution, read from the name of its metadata directory.

Plan caches, the planner's command memo and the compiled-domain cache are keyed by the
versions of unified-planning, the planner packages and ``pddl``. ``importlib.metadata``
answers, but importing it (with the ``email`` package it parses metadata with) and searching
every path costs about as much as parsing the instruction. A wheel's installer names the
directory ``{name}-{version}.dist-info`` (the name escaped, ``up_fast_downward``), so one
listing of each ``sys.path`` directory gives every version; ``importlib.metadata`` remains
the fallback for what the listing does not settle (egg-info layouts, several copies).
"""

from __future__ import annotations

import os
import re
import sys
from functools import cache


def normalized(name: str) -> str:
    """A distribution's name as its metadata directory spells it (PEP 503, ``_`` for runs of
    ``-``, ``_`` and ``.``, lower case)."""
    return re.sub(r"[-_.]+", "_", name).lower()


@cache
def installed_version(dist: str) -> str | None:
    """The version of the installed distribution ``dist``, None when it is not installed.

    The first ``sys.path`` directory holding ``dist``'s metadata decides, as for
    ``importlib.metadata.version``, which answers when that directory is not one
    ``{name}-{version}.dist-info`` alone."""
    want = normalized(dist)
    for entry in sys.path:
        found = _versions_in(entry or ".").get(want)
        if found is None:
            continue
        if len(found) == 1 and found[0] is not None:
            return found[0]
        break  # several copies, or an egg-info: importlib decides
    return _metadata_version(dist)


def version_label(dist: str) -> str:
    """:func:`installed_version`, ``?`` for a distribution that is not installed: the form
    planner identities (and so the plan cache) record it in."""
    return installed_version(dist) or "?"


@cache
def _versions_in(directory: str) -> dict[str, list[str | None]]:
    # normalized name -> the versions of its metadata directories in ``directory``, None for
    # one whose name does not give it (an egg-info)
    out: dict[str, list[str | None]] = {}
    try:
        names = os.listdir(directory)
    except OSError:
        return out
    for entry in names:
        if entry.endswith(".dist-info"):
            name, sep, version = entry[: -len(".dist-info")].partition("-")
            if sep and version and "-" not in version:
                out.setdefault(normalized(name), []).append(version)
                continue
        if entry.endswith((".dist-info", ".egg-info")):
            stem = entry.rpartition(".")[0]
            out.setdefault(normalized(stem.partition("-")[0]), []).append(None)
    return out


def _metadata_version(dist: str) -> str | None:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(dist)
    except PackageNotFoundError:
        return None
