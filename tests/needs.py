"""What the tests need from the machine: tools such as Chromium, pdftoppm and Octave.

``require`` skips a test off CI when a tool or data folder is missing, and fails it in CI
(``CI`` set, as ``.ci/run`` runs), where everything the tests need is installed.
"""

from __future__ import annotations

import os
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


def require(ok: bool, reason: str) -> None:
    if ok:
        return
    if os.environ.get("CI"):
        pytest.fail(f"{reason} (CI must provide it; see .ci/run)")
    pytest.skip(reason)


ROOT = os.geteuid() == 0


def require_root(what: str) -> None:
    """``what`` needs root: CI runs as root (.ci/run), so there a non-root run fails instead of skipping."""
    require(ROOT, f"{what} needs root (CI runs as root)")


def mount_tmpfs(mnt: Path, options: str) -> None:
    """Mount a tmpfs with ``options`` (``size=20m``) at ``mnt``: the full-disk and read-only-mount tests."""
    require_root("mounting a tmpfs")
    res = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(mnt)], capture_output=True, text=True
    )
    require(res.returncode == 0, f"cannot mount a tmpfs here ({res.stderr.strip()}): needs CAP_SYS_ADMIN")
