"""Fixtures of the dashboard tests."""

import pytest
from dashboard_helpers import build_store


@pytest.fixture(scope="session")
def small_store(tmp_path_factory) -> str:
    """A store with one recording ``field_run`` (X/Y/Z at 200 Hz, 20 s, Z = 1.5 sin 2 Hz + 0.4 sin 7.5 Hz)."""
    return build_store(tmp_path_factory.mktemp("dash_store"))
