"""What the tests need from the machine: the ``../shared`` folder beside the checkout, tools such as
Chromium and pdftoppm.

``require`` skips a test off CI when a tool or data folder is missing, and fails it in CI
(``CI`` set, as ``.ci/run`` runs), where everything the tests need is installed.
"""

from __future__ import annotations

import os
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared"  # laid beside the checkout (and beside CI's clone)


def require(ok: bool, reason: str) -> None:
    if ok:
        return
    if os.environ.get("CI"):
        pytest.fail(f"{reason} (CI must provide it; see .ci/run)")
    pytest.skip(reason)
