"""The installed versions read from metadata directory names agree with importlib.metadata."""

from __future__ import annotations

from importlib import metadata

import pytest

from envlex import versions
from envlex.versions import installed_version, normalized


@pytest.mark.parametrize(
    "dist", ["pddl", "unified-planning", "up-fast-downward", "up_symk", "envlex", "numpy"]
)
def test_installed_versions_are_importlibs(dist: str) -> None:
    assert installed_version(dist) == metadata.version(dist)


def test_a_missing_distribution_has_no_version() -> None:
    assert installed_version("envlex-no-such-distribution") is None


def test_names_are_normalized_as_metadata_directories_spell_them() -> None:
    assert normalized("Up-Fast.Downward") == normalized("up_fast_downward") == "up_fast_downward"


def test_an_egg_info_or_a_second_copy_is_left_to_importlib(tmp_path, monkeypatch) -> None:
    (tmp_path / "pkg_a-1.0.dist-info").mkdir()
    (tmp_path / "pkg_a-2.0.dist-info").mkdir()
    (tmp_path / "pkg_b-3.0-py3.11.egg-info").mkdir()
    (tmp_path / "pkg_c-4.0.dist-info").mkdir()
    asked: list[str] = []

    def from_importlib(dist: str) -> str:
        asked.append(dist)
        return "from importlib"

    monkeypatch.setattr(versions, "_metadata_version", from_importlib)
    monkeypatch.setattr(versions.sys, "path", [str(tmp_path)])
    versions.installed_version.cache_clear()
    versions._versions_in.cache_clear()
    try:
        assert installed_version("pkg-c") == "4.0"
        assert installed_version("pkg-a") == "from importlib"
        assert installed_version("pkg-b") == "from importlib"
        assert asked == ["pkg-a", "pkg-b"]
    finally:
        versions.installed_version.cache_clear()
        versions._versions_in.cache_clear()
