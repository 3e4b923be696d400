"""The campaign store (docs/store.md), a package of one job per module:

- ``core``: the ``Store`` class -- commits by copy-on-write of the index, recordings, metadata, runs;
- ``files``: the files on disk (index, sample files in ``<store>.d/``, temporaries, orphans);
- ``metadata``: run metadata, channel labels and the change history inside the index;
- ``check``: validation of everything read, and ``harvib check``;
- ``read``: the read path (chunks inflated outside HDF5, recordings read in threads);
- ``lock``: the writer's OS lock.

``from ingest.store import Store`` (or ``from ingest import Store``) is what callers need.
"""

from ingest.store.check import StoreDamaged
from ingest.store.core import (
    ENV_ALLOW_EXTERNAL,
    LAYOUT_VERSION,
    RUN_KINDS,
    Batch,
    RecordingInfo,
    StaleMetadata,
    Store,
    StoreWriteError,
    WriteResult,
)

__all__ = [
    "ENV_ALLOW_EXTERNAL",
    "LAYOUT_VERSION",
    "RUN_KINDS",
    "Batch",
    "RecordingInfo",
    "StaleMetadata",
    "Store",
    "StoreDamaged",
    "StoreWriteError",
    "WriteResult",
]
