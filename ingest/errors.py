"""Error and warning types of the ingest layer (they name the file and, when known, the line)."""

from __future__ import annotations

import os

from harvib.base.errors import HarvibError, HarvibWarning


class IngestError(HarvibError):
    """An export that cannot be read: ``path``, ``line`` (1-based, or None) and what was expected."""

    def __init__(self, path: str | os.PathLike | None, line: int | None, problem: str):
        self.path = "" if path is None else os.fspath(path)
        self.line = line
        self.problem = problem
        where = os.path.basename(self.path) or "<input>"
        if line is not None:
            where = f"{where}, line {line}"
        super().__init__(f"{where}: {problem}")

    def __reduce__(self):  # keep the three fields through pickling (multiprocessing, hypothesis)
        return (type(self), (self.path, self.line, self.problem))


class IngestWarning(HarvibWarning):
    """Something odd in an export that was accepted; the text is also kept in ``Recording.warnings``."""
