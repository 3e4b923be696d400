"""Root of the tests: its presence puts ``tests/`` on sys.path, so every folder can import ``needs``.

It also orders the test files for the two xdist workers (pyproject: ``-n 2 --dist loadfile
--no-loadscope-reorder``): the files in ``LONGEST_FIRST`` run first, longest first, and the rest after in
collection order. Each worker takes the next file when it is free, so the long files no longer end the
run on one worker while the other waits (longest-processing-time-first scheduling). The seconds are one
2-core run's per-file totals (``--junitxml``, 2026-12-20); a stale figure costs balance, never a result.
"""

from __future__ import annotations

# per-file seconds of one run, longest first (tests/<path>: s)
LONGEST_FIRST: dict[str, float] = {
    "tests/reports/test_report_build.py": 119.0,
    "tests/dashboard/test_browser.py": 99.0,
    "tests/test_readme_commands.py": 70.0,
    "tests/cli/test_demo.py": 59.0,
    "tests/dashboard/test_browser_glance.py": 44.0,
    "tests/cli/test_plan_cli.py": 37.0,
    "tests/dashboard/test_browser_store_delete.py": 34.0,
    "tests/cli/test_three_points_e2e.py": 33.0,
    "tests/dashboard/test_browser_comfort.py": 29.0,
    "tests/cli/test_compare_channels_cli.py": 28.0,
    "tests/dashboard/test_dashboard_pages.py": 28.0,
    "tests/ingest/test_hostile_corpus.py": 28.0,
    "tests/dashboard/test_browser_calibration_joint.py": 25.0,
    "tests/dashboard/test_browser_campaign.py": 23.0,
    "tests/dashboard/test_browser_model_channels.py": 23.0,
}


def pytest_collection_modifyitems(session, config, items) -> None:
    """Stable sort: files of ``LONGEST_FIRST`` by their seconds, descending; all others after, unmoved."""
    rank = {path: -seconds for path, seconds in LONGEST_FIRST.items()}

    def key(item) -> float:
        path = item.nodeid.split("::", 1)[0]
        return rank.get(path, 0.0)

    items.sort(key=key)
