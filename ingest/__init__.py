"""Ingest DHDAS (and UFF/CSV) exports into one ``Recording`` type and a campaign HDF5 ``Store``.

The names below are loaded on first use (PEP 562), so ``import ingest`` stays cheap for commands
that need only the store.
"""

from importlib import import_module

_EXPORTS = {
    "Channel": "ingest.recording", "Recording": "ingest.recording",
    "IngestError": "ingest.errors", "IngestWarning": "ingest.errors",
    "group_channel_files": "ingest.merge", "merge_recordings": "ingest.merge",
    "read_file": "ingest.sniff", "sniff_format": "ingest.sniff",
    "Store": "ingest.store",
}  # fmt: skip

__all__ = sorted(_EXPORTS)


def __getattr__(name: str):
    if name not in _EXPORTS:
        raise AttributeError(f"module 'ingest' has no attribute {name!r}")
    value = getattr(import_module(_EXPORTS[name]), name)
    globals()[name] = value
    return value
