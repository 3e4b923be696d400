"""Plain delimited files (``.csv``) from other tools: optional ``name [unit]`` header row, fs from the user."""

from __future__ import annotations

from ingest.dhdas_txt import read_dhdas_txt
from ingest.recording import Recording


def read_csv(path: str, *, fs: float | None = None, channels: list[str] | None = None) -> Recording:
    """Read a plain CSV: the DHDAS text reader without a DHDAS header (fs must be given or a time column present)."""
    return read_dhdas_txt(path, fs=fs, channels=channels, source_format="csv")
