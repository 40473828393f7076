"""Which files are universal files (by their suffix): light, for the commands' dispatch."""

from __future__ import annotations

from pathlib import Path

UFF_SUFFIXES = (".uff", ".unv", ".uf", ".bunv")


def is_uff(path: str | Path) -> bool:
    """Whether ``path`` names a universal file (by its suffix)."""
    return Path(path).suffix.lower() in UFF_SUFFIXES
