"""The import contract (pyproject ``[tool.importlinter]``) holds, and it does fail on an upward import."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from needs import REPO

PACKAGES = ("harvib", "ingest", "toolkit", "reports", "dashboard", "sample_data")
LINT = Path(sys.executable).parent / "lint-imports"


def _lint(root: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONPATH": str(root)}
    return subprocess.run(
        [str(LINT), str(root / "pyproject.toml"), "--no-cache"],
        cwd=root,
        env=env,
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.fixture
def tree_copy(tmp_path) -> Path:
    for pkg in PACKAGES:
        shutil.copytree(
            REPO / pkg,
            tmp_path / pkg,
            ignore=shutil.ignore_patterns("__pycache__", "*.h5", "*.pdf", "campaign"),
        )
    shutil.copy(REPO / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def test_the_repository_keeps_its_layers():
    proc = _lint(REPO)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]


@pytest.mark.parametrize(
    "module,upward",
    [
        ("ingest/store/core.py", "toolkit.signals"),
        ("toolkit/spectra.py", "reports"),
        ("harvib/base/units.py", "harvib.cli.common"),
    ],
)
def test_an_upward_import_breaks_the_contract(tree_copy, module, upward):
    path = tree_copy / module
    path.write_text(path.read_text() + f"\nimport {upward}  # deliberate upward import\n")
    proc = _lint(tree_copy)
    assert proc.returncode != 0 and "BROKEN" in proc.stdout, proc.stdout[-3000:]
    assert module.replace("/", ".").removesuffix(".py") in proc.stdout
