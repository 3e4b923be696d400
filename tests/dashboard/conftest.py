"""Fixtures of the dashboard tests."""

import pytest
from dashboard_helpers import build_store


@pytest.fixture(scope="session", autouse=True)
def dashboard_root(tmp_path_factory):
    """The tests' stores live under pytest's temporary folder: make it the dashboard's root folder."""
    import os

    root = str(tmp_path_factory.getbasetemp())
    old = os.environ.get("HARVIB_ROOT")
    os.environ["HARVIB_ROOT"] = root
    yield root
    if old is None:
        os.environ.pop("HARVIB_ROOT", None)
    else:
        os.environ["HARVIB_ROOT"] = old


@pytest.fixture(scope="session")
def small_store(tmp_path_factory) -> str:
    """A store with one recording ``field_run`` (X/Y/Z at 200 Hz, 20 s, Z = 1.5 sin 2 Hz + 0.4 sin 7.5 Hz)."""
    return build_store(tmp_path_factory.mktemp("dash_store"))
